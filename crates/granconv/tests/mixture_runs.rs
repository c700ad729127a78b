//! A mixture of rough disks through the run driver: a run resumed from a
//! checkpoint of it ends bit for bit where the uninterrupted run ends
//! (spins and species in the saved state), and the summary's species
//! block adds up.

use granconv::Config;
use granconv::run::{Hooks, RunState, execute_with};

const TEXT: &str = "[system]\nn = 400\n[collisions]\nqn = 10\ntangential = 0.2\nspin_at_walls = \"thermal\"\n[run]\ncycle = 40\nwarmup_cycles = 2\ncycles = 4\ncheckpoint_every = 1\n[measure]\nwindow_cycles = 1\ngrid = [6, 6]\ncirculation_grid = [6, 6]\ncorrelation_grid = [3, 3]\n[[species]]\nname = \"small\"\nfraction = 0.8\n[[species]]\nname = \"large\"\nfraction = 0.2\ndiameter = 1.6\n[[collisions.pair_restitution]]\nspecies = [\"small\", \"large\"]\nrestitution = 0.8\n";

fn without_timings(s: &granconv::Summary) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap();
    for key in ["cpu_seconds", "wall_seconds", "collisions_per_second"] {
        v.as_object_mut().unwrap().remove(key);
    }
    v
}

#[test]
fn a_resumed_rough_mixture_run_ends_bit_for_bit_where_the_straight_run_ends() {
    let config = Config::from_toml(TEXT, "test", &[]).unwrap();
    let mut states: Vec<RunState<'static>> = Vec::new();
    let mut save = |s: &RunState<'_>| -> std::io::Result<()> {
        states.push(s.to_owned_state());
        Ok(())
    };
    let straight = execute_with(
        &config,
        None,
        Hooks { progress: &mut |_| {}, snapshots: None, checkpoint: Some(&mut save), interrupt: None },
    )
    .unwrap();
    // the state after the first measured cycle
    let middle = states.iter().find(|s| s.next_cycle == 4).expect("a checkpoint every cycle").clone();
    let resumed = execute_with(
        &config,
        Some(middle),
        Hooks { progress: &mut |_| {}, snapshots: None, checkpoint: None, interrupt: None },
    )
    .unwrap();
    assert_eq!(without_timings(&straight.summary), without_timings(&resumed.summary));
    let (a, b) = (straight.measurements.species.unwrap(), resumed.measurements.species.unwrap());
    for (x, y) in a.fields.iter().zip(&b.fields) {
        for (p, q) in [(&x.temperature, &y.temperature), (&x.rotational_temperature, &y.rotational_temperature)] {
            assert!(p.iter().zip(q).all(|(u, v)| u.to_bits() == v.to_bits()));
        }
    }
    let s = &straight.summary;
    let m = s.mixture.as_ref().expect("a mixture reports its species");
    assert_eq!(m.species.iter().map(|k| k.count).sum::<usize>(), 400);
    assert_eq!(m.species[1].count, 80);
    assert!(m.rotational_temperature.unwrap() > 0.0);
    // N T = Σ N_s T_s, window by window, so for the means too
    let weighted: f64 = m.species.iter().map(|k| k.count as f64 * k.temperature).sum::<f64>() / 400.0;
    assert!((weighted - m.translational_temperature).abs() < 1e-12 * weighted);
    assert!(s.energy.ledger_error < 1e-10);
}

#[test]
fn a_checkpoint_of_a_mixture_does_not_resume_a_monodisperse_config() {
    let mut states: Vec<RunState<'static>> = Vec::new();
    let mut save = |s: &RunState<'_>| -> std::io::Result<()> {
        states.push(s.to_owned_state());
        Ok(())
    };
    let short = Config::from_toml(&TEXT.replace("cycles = 4", "cycles = 1"), "test", &[]).unwrap();
    execute_with(
        &short,
        None,
        Hooks { progress: &mut |_| {}, snapshots: None, checkpoint: Some(&mut save), interrupt: None },
    )
    .unwrap();
    let plain = Config::from_toml("[system]\nn = 400\n", "test", &[]).unwrap();
    let err = execute_with(
        &plain,
        Some(states.remove(0)),
        Hooks { progress: &mut |_| {}, snapshots: None, checkpoint: None, interrupt: None },
    )
    .err()
    .expect("refused");
    assert!(err.to_string().contains("mixture"), "{err}");
}
