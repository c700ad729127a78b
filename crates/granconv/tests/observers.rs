//! A library user's observer beside the built-in measurements: it is told
//! of every sample, wall hit and window end of the measured cycles, and the
//! run's results do not depend on it.

use granconv::Config;
use granconv::engine::{Dim, Observer, ParticleKind, Simulation, Wall};
use granconv::run::{Hooks, execute_observed, execute_with};

#[derive(Default)]
struct Tally {
    samples: u64,
    bottom_hits: u64,
    windows: u64,
    last_sample_time: f64,
}

// generic over the particle kind and the dimension: the same observer sees any run
impl<K: ParticleKind, D: Dim> Observer<K, D> for Tally {
    fn sample(&mut self, _: &Simulation<K, D>, time: f64) {
        assert!(time > self.last_sample_time, "samples come in time order");
        self.last_sample_time = time;
        self.samples += 1;
    }
    fn wall_hit(&mut self, wall: Wall, _: f64, before: [f64; 2], after: [f64; 2]) {
        if wall == Wall::Bottom {
            assert!(before[1] <= 0.0 && after[1] >= 0.0);
            self.bottom_hits += 1;
        }
    }
    fn end_window(&mut self, _: &Simulation<K, D>) {
        self.windows += 1;
    }
}

fn config() -> Config {
    let text = "[system]\nn = 300\n[run]\ncycle = 40\nwarmup_cycles = 2\ncycles = 6\n[measure]\nwindow_cycles = 2\ngrid = [6, 6]\ncirculation_grid = [6, 6]\ncorrelation_grid = [3, 3]\n";
    Config::from_toml(text, "test", &[]).unwrap()
}

fn hooks(progress: &mut dyn FnMut(granconv::run::Progress)) -> Hooks<'_> {
    Hooks { progress, snapshots: None, checkpoint: None, interrupt: None }
}

#[test]
fn a_users_observers_see_the_measured_cycles_and_change_nothing() {
    let config = config();
    let plain = execute_with(&config, None, hooks(&mut |_| {})).unwrap();
    let (mut a, mut b) = (Tally::default(), Tally::default());
    let observed = execute_observed(&config, None, hooks(&mut |_| {}), &mut (&mut a, &mut b)).unwrap();
    let strip = |s: &granconv::Summary| {
        let mut v = serde_json::to_value(s).unwrap();
        for k in ["cpu_seconds", "wall_seconds", "collisions_per_second"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert_eq!(strip(&plain.summary), strip(&observed.summary));
    let m = &observed.summary.measured;
    assert_eq!(a.samples, m.samples);
    assert_eq!(a.windows as usize, m.windows);
    assert_eq!(m.windows, 3);
    assert!(a.bottom_hits > 0);
    assert_eq!((a.samples, a.bottom_hits, a.windows), (b.samples, b.bottom_hits, b.windows));
}
