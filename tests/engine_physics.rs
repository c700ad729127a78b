//! Physics of the engine against exact identities and textbook results
//! (docs/MODEL.md, "Textbook checks"). Seeds are fixed; each tolerance is derived
//! from the statistics of the run, not tuned.

use granconv::engine::{Observer, Simulation, Stop, Wall};
use granconv::io::config::Config;

fn sim(sets: &[&str]) -> Simulation {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let config = Config::from_toml("", "test", &sets).expect("valid test config");
    Simulation::new(config.resolve().params).expect("placeable")
}

#[test]
fn closed_elastic_box_with_gravity_conserves_energy_to_round_off() {
    let mut s = sim(&["system.n=800", "system.froude=2.0", "walls.bottom=elastic", "collisions.q=0.0"]);
    let e0 = s.total_energy();
    let mut worst: f64 = 0.0;
    for k in 1..=10 {
        s.run(Stop::PairCollisions(k * 120_000), &mut ()).unwrap();
        worst = worst.max((s.total_energy() - e0).abs() / e0);
    }
    assert!(s.counters().pair_collisions >= 1_000_000);
    assert!(worst < 1e-10, "relative energy drift {worst:e}");
}

#[test]
fn energy_ledger_closes_with_a_thermal_base_and_dissipation() {
    let mut s = sim(&["system.n=800", "collisions.qn=20"]);
    for k in 1..=10 {
        s.run(Stop::PairCollisions(k * 100_000), &mut ()).unwrap();
        assert!(s.ledger_error() < 1e-10, "ledger error {:e} after {k} steps", s.ledger_error());
    }
    let c = s.counters();
    // the ledger is not trivially closed: energy really flowed both ways
    assert!(c.injected_bottom.value() > s.initial_energy() && c.dissipated.value() > s.initial_energy());
}

#[test]
fn periodic_channel_keeps_total_horizontal_momentum_exactly_zero() {
    let mut s = sim(&["system.n=1000", "walls.sides=periodic", "collisions.qn=30"]);
    assert_eq!(s.momentum_x_exact(), 0);
    for k in 1..=10 {
        s.run(Stop::PairCollisions(k * 100_000), &mut ()).unwrap();
        assert_eq!(s.momentum_x_exact(), 0, "after {k} steps");
    }
    assert_eq!(s.momentum_x(), 0.0);
}

#[test]
fn long_runs_do_not_overlap() {
    for sides in ["elastic", "periodic"] {
        let mut s =
            sim(&["system.n=1500", &format!("walls.sides={sides}"), "collisions.qn=40", "system.area_fraction=0.3"]);
        s.run(Stop::PairCollisions(2_000_000), &mut ()).unwrap();
        let d = s.min_distance();
        assert!(d > 1.0 - 1e-9, "{sides}: min distance {d}");
        assert!(s.ledger_error() < 1e-10);
    }
}

#[test]
fn a_large_system_keeps_its_indexes_small_and_its_disks_apart() {
    // N = 6 * 10^4 takes the narrow neighbour rows (a few lists spill into
    // wider rows); after 36 collisions a disk (renumberings with spilled
    // lists, calendar rebuilds) no pair overlaps, the ledger is closed, and the derived
    // indexes hold what docs say: neighbour rows 32 bytes a disk plus the
    // spilled lists, the calendar (ring heads, reserved pool) about 20,
    // the grid about 37
    let n = 60_000;
    let mut s = sim(&[&format!("system.n={n}"), "collisions.qn=20"]);
    s.run(Stop::PairCollisions(18 * n as u64), &mut ()).unwrap();
    assert!(s.counters().events > 50 * n as u64, "a renumbering after the first");
    let d = s.min_distance();
    assert!(d > 1.0 - 1e-9, "min distance {d}");
    assert!(s.ledger_error() < 1e-10);
    let per_disk = |part: &str| {
        let bytes = s.memory().iter().find(|p| p.0 == part).unwrap().1;
        bytes as f64 / n as f64
    };
    assert_eq!(per_disk("disks"), 96.0);
    let (rows, calendar, grid) = (per_disk("neighbours"), per_disk("calendar"), per_disk("grid"));
    assert!((32.0..34.0).contains(&rows), "neighbour rows {rows} bytes a disk");
    assert!(calendar < 24.0, "calendar {calendar} bytes a disk");
    assert!(grid < 40.0, "grid {grid} bytes a disk");
}

/// Collects the velocities of disks at the bottom wall.
#[derive(Default)]
struct BaseHits {
    incoming: Vec<f64>,
    outgoing: Vec<f64>,
}

impl Observer for BaseHits {
    fn wall_hit(&mut self, wall: Wall, _: f64, before: [f64; 2], after: [f64; 2]) {
        if wall == Wall::Bottom {
            self.incoming.push(-before[1]);
            self.outgoing.push(after[1]);
        }
    }
}

/// Kolmogorov-Smirnov distance to the flux-weighted Maxwellian at T = 1,
/// F(v) = 1 - exp(-v²/2).
fn ks_flux_maxwellian(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    v.iter()
        .enumerate()
        .map(|(k, &x)| {
            let f = 1.0 - (-0.5 * x * x).exp();
            (f - k as f64 / n).abs().max((f - (k + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn thermal_base_emits_the_flux_weighted_maxwellian_and_at_equilibrium_absorbs_it() {
    let mut s = sim(&["system.n=600", "collisions.q=0.0", "system.froude=1.0"]);
    s.run(Stop::PairCollisions(300_000), &mut ()).unwrap();
    let mut hits = BaseHits::default();
    s.run(Stop::PairCollisions(1_300_000), &mut hits).unwrap();
    let n = hits.outgoing.len();
    assert!(n > 20_000, "{n} hits");
    // 1.95/sqrt(n) is the KS critical value at significance 0.001
    let critical = 1.95 / (n as f64).sqrt();
    let d_out = ks_flux_maxwellian(hits.outgoing);
    assert!(d_out < critical, "outgoing D = {d_out}, critical {critical}");
    // at q = 0 the gas is in equilibrium at T = 1, so the flux arriving at the
    // wall has the same distribution; successive hits are weakly correlated,
    // so allow twice the critical distance
    let d_in = ks_flux_maxwellian(hits.incoming);
    assert!(d_in < 2.0 * critical, "incoming D = {d_in}, critical {critical}");
}

/// Histogram of heights and per-bin kinetic temperature at uniform times.
struct HeightProfile {
    bins: usize,
    height: f64,
    counts: Vec<f64>,
    v2: Vec<f64>,
    samples: usize,
}

impl Observer for HeightProfile {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.samples += 1;
        for i in 0..sim.n() {
            let st = sim.state_at(i, time);
            let b = ((st.y / self.height * self.bins as f64) as usize).min(self.bins - 1);
            self.counts[b] += 1.0;
            self.v2[b] += st.vx * st.vx + st.vy * st.vy;
        }
    }
}

#[test]
fn ideal_gas_under_gravity_follows_the_barometric_law_at_the_wall_temperature() {
    // pairs off: each disk is an independent particle bouncing between a
    // thermal floor and an elastic ceiling, so n(y) ∝ exp(-g y / T) exactly
    let mut s = sim(&["system.n=2000", "collisions.pairs=false", "system.froude=3.0"]);
    let (height, g) = (s.params().height, s.params().gravity);
    s.run(Stop::WallCollisions(40_000), &mut ()).unwrap();
    // a disk crosses the box in a time ~ L / sqrt(T): sample at that
    // interval so that samples are nearly independent
    s.set_sample_interval(height);
    let bins = 10;
    let mut profile = HeightProfile { bins, height, counts: vec![0.0; bins], v2: vec![0.0; bins], samples: 0 };
    s.run(Stop::WallCollisions(40_000 + 600_000), &mut profile).unwrap();
    let total: f64 = profile.counts.iter().sum();
    // expected fraction of centres in each bin: exp(-g y) on [σ/2, L - σ/2]
    let (lo, hi) = (0.5, height - 0.5);
    let cdf = |y: f64| (1.0 - (-g * (y.clamp(lo, hi) - lo)).exp()) / (1.0 - (-g * (hi - lo)).exp());
    for b in 0..bins {
        let (y0, y1) = (b as f64 * height / bins as f64, (b + 1) as f64 * height / bins as f64);
        let expected = total * (cdf(y1) - cdf(y0));
        // binomial error of a count over independent samples is ≈ sqrt(count);
        // allow 4σ with the variance tripled for the correlation left between
        // samples one crossing time apart
        let tolerance = 4.0 * (3.0 * expected).sqrt();
        assert!(
            (profile.counts[b] - expected).abs() < tolerance,
            "bin {b}: {} vs {expected:.0} ± {tolerance:.0}",
            profile.counts[b]
        );
        // the mean of 2·count squared velocity components has relative error
        // sqrt(1/count); same 4σ and correlation allowance as above
        let t = profile.v2[b] / (2.0 * profile.counts[b]);
        let t_tolerance = 4.0 * (3.0 / profile.counts[b]).sqrt();
        assert!((t - 1.0).abs() < t_tolerance, "bin {b}: T = {t} ± {t_tolerance}");
    }
    // gravity is strong enough here that the law is really tested
    assert!(profile.counts[0] > 2.0 * profile.counts[bins - 1]);
    assert!(profile.samples > 100, "{} samples", profile.samples);
}

/// Kinetic temperature Σv²/2N at each sample.
#[derive(Default)]
struct TemperatureSeries(Vec<f64>);

impl Observer for TemperatureSeries {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.0.push(sim.kinetic_temperature_at(time));
    }
}

#[test]
fn elastic_disks_with_a_thermal_base_equilibrate_at_the_wall_temperature() {
    // few disks: the error of the time-averaged temperature falls as
    // 1/sqrt(duration) at a cost ∝ N (see tests/measurements.rs)
    let mut s = sim(&["system.n=100", "collisions.q=0.0"]);
    s.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
    s.set_sample_interval(2.0);
    let mut t = TemperatureSeries::default();
    s.run(Stop::PairCollisions(4_200_000), &mut t).unwrap();
    let (mean, err) = granconv::observe::stats::block_mean_error(&t.0);
    assert!(err < 0.005, "too short to test 1%: error {err}");
    assert!((mean - 1.0).abs() < 0.01 && (mean - 1.0).abs() < 4.0 * err, "T = {mean} ± {err}");
}
