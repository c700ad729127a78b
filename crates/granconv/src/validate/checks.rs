//! The checks themselves. Each builds its system from config overrides (so
//! the same code path as `granconv run`), runs it, and compares.

use super::theory::*;
use super::{Figure, Level, Outcome, Row};
use crate::engine::{Observer, Simulation, Stop, Wall};
use crate::io::config::Config;
use crate::observe::stats::block_mean_error;
use crate::plot::{Series, Style};
use plotters::style::{BLACK, BLUE, RED, RGBColor};

fn sim(sets: &[String]) -> Simulation {
    let config = Config::from_toml("", "validate", sets).expect("validation configs are valid");
    Simulation::new(config.resolve().params).expect("validation systems can be placed")
}

pub(super) fn sets(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

pub(super) fn points(label: &str, data: Vec<(f64, f64)>, colour: RGBColor) -> Series {
    Series::new(label, data, Style::Points, colour)
}

pub(super) fn line(label: &str, data: Vec<(f64, f64)>, colour: RGBColor) -> Series {
    Series::new(label, data, Style::Line, colour)
}

/// The least-squares slope of y against x.
pub(super) fn least_squares_slope(pts: &[(f64, f64)]) -> f64 {
    let m = pts.len() as f64;
    let (sx, sy) = (pts.iter().map(|p| p.0).sum::<f64>() / m, pts.iter().map(|p| p.1).sum::<f64>() / m);
    pts.iter().map(|p| (p.0 - sx) * (p.1 - sy)).sum::<f64>() / pts.iter().map(|p| (p.0 - sx).powi(2)).sum::<f64>()
}

pub(super) fn figure(name: &str, title: &str, x: &str, y: &str, series: Vec<Series>) -> Figure {
    Figure { name: name.into(), title: title.into(), x_label: x.into(), y_label: y.into(), series }
}

/// Check 1: A closed elastic box under gravity conserves E = Σ (v²/2 + g y).
pub fn energy_conservation(level: Level) -> Outcome {
    let n = level.pick(500, 2000);
    let total: u64 = level.pick(1_000_000, 20_000_000);
    let mut s =
        sim(&sets(&[&format!("system.n={n}"), "system.froude=2.0", "walls.bottom=elastic", "collisions.q=0.0"]));
    let e0 = s.total_energy();
    let mut drift = vec![];
    let mut worst: f64 = 0.0;
    for k in 1..=40 {
        s.run(Stop::PairCollisions(total * k / 40), &mut ()).expect("runs");
        let d = (s.total_energy() - e0) / e0;
        worst = worst.max(d.abs());
        drift.push((s.counters().pair_collisions as f64, d));
    }
    Outcome {
        rows: vec![Row::new(
            "energy-conservation",
            &format!("max |ΔE/E| over {total} collisions"),
            0.0,
            worst,
            f64::NAN,
            1e-10,
        )],
        figure: figure(
            "energy-conservation",
            "Closed elastic box under gravity",
            "pair collisions",
            "(E - E0) / E0",
            vec![points("measured", drift, BLUE), line("exact: 0", vec![(0.0, 0.0), (total as f64, 0.0)], BLACK)],
        ),
    }
}

/// Check 2: With a thermal base and dissipation, E(t) - E(0) = injected - dissipated.
pub fn energy_ledger(level: Level) -> Outcome {
    let n = level.pick(500, 2000);
    let total: u64 = level.pick(1_000_000, 20_000_000);
    let mut s = sim(&sets(&[&format!("system.n={n}"), "collisions.qn=20"]));
    let e0 = s.total_energy();
    let (mut change, mut booked) = (vec![], vec![]);
    let mut worst: f64 = 0.0;
    for k in 1..=40 {
        s.run(Stop::PairCollisions(total * k / 40), &mut ()).expect("runs");
        worst = worst.max(s.ledger_error());
        let c = s.counters();
        let x = c.pair_collisions as f64;
        change.push((x, s.total_energy() - e0));
        booked.push((x, c.injected() - c.dissipated.value()));
    }
    Outcome {
        rows: vec![Row::new("energy-ledger", "max |E - E0 - injected + dissipated| / E0", 0.0, worst, f64::NAN, 1e-10)],
        figure: figure(
            "energy-ledger",
            "Energy ledger, thermal base, qN = 20",
            "pair collisions",
            "energy",
            vec![points("E(t) - E(0)", change, BLUE), line("injected - dissipated", booked, RED)],
        ),
    }
}

/// Counts of disk centres in horizontal slabs and their kinetic energy.
struct Slabs {
    edges: Vec<f64>,
    counts: Vec<f64>,
    v2: Vec<f64>,
    vx: Vec<f64>,
    keep_vx_every: u64,
    samples: u64,
}

impl Slabs {
    fn new(edges: Vec<f64>, keep_vx_every: u64) -> Self {
        let k = edges.len() - 1;
        Slabs { edges, counts: vec![0.0; k], v2: vec![0.0; k], vx: vec![], keep_vx_every, samples: 0 }
    }
    fn bin(&self, y: f64) -> Option<usize> {
        if y < self.edges[0] || y >= *self.edges.last().unwrap() {
            return None;
        }
        Some(self.edges.partition_point(|&e| e <= y) - 1)
    }
}

impl Observer for Slabs {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.samples += 1;
        let keep = self.keep_vx_every > 0 && self.samples.is_multiple_of(self.keep_vx_every);
        for i in 0..sim.n() {
            let st = sim.state_at(i, time);
            if let Some(b) = self.bin(st.y) {
                self.counts[b] += 1.0;
                self.v2[b] += st.vx * st.vx + st.vy * st.vy;
            }
            if keep {
                self.vx.push(st.vx);
            }
        }
    }
}

/// Check 3: Ideal gas (pairs off) under gravity: n(y) ∝ exp(-g y / T), T(y) = T_wall.
pub fn barometric_ideal_gas(level: Level) -> Outcome {
    let n = level.pick(2000, 8000);
    let mut s = sim(&sets(&[&format!("system.n={n}"), "collisions.pairs=false", "system.froude=3.0"]));
    let (height, width, g) = (s.params().height, s.params().width, s.params().gravity);
    s.run(Stop::WallCollisions(20 * n as u64), &mut ()).expect("runs");
    // a disk crosses the box in ~ L / sqrt(T): samples that far apart are
    // nearly independent
    s.set_sample_interval(height);
    let bins = level.pick(10, 20);
    let edges: Vec<f64> = (0..=bins).map(|k| height * k as f64 / bins as f64).collect();
    let mut slabs = Slabs::new(edges.clone(), 0);
    let hits = s.counters().wall_collisions;
    s.run(Stop::WallCollisions(hits + level.pick(1500, 4000) * n as u64), &mut slabs).expect("runs");
    let samples = slabs.samples as f64;
    let (lo, hi) = (0.5, height - 0.5);
    let cdf = |y: f64| (1.0 - (-g * (y.clamp(lo, hi) - lo)).exp()) / (1.0 - (-g * (hi - lo)).exp());
    let mut worst_n: f64 = 0.0;
    let mut worst_t: f64 = 0.0;
    let (mut measured, mut theory) = (vec![], vec![]);
    let mut tol_n: f64 = 0.0;
    let mut tol_t: f64 = 0.0;
    for b in 0..bins {
        let expected = n as f64 * samples * (cdf(edges[b + 1]) - cdf(edges[b]));
        let mid = 0.5 * (edges[b] + edges[b + 1]);
        let area = width * (edges[b + 1] - edges[b]) * samples;
        measured.push((mid, slabs.counts[b] / area));
        theory.push((mid, expected / area));
        worst_n = worst_n.max((slabs.counts[b] / expected - 1.0).abs());
        // 4σ of the count, the variance tripled for residual correlation
        tol_n = tol_n.max(4.0 * (3.0 / expected).sqrt());
        let t = slabs.v2[b] / (2.0 * slabs.counts[b]);
        worst_t = worst_t.max((t - 1.0).abs());
        tol_t = tol_t.max(4.0 * (3.0 / slabs.counts[b]).sqrt());
    }
    let smooth: Vec<(f64, f64)> = (0..=100)
        .map(|k| lo + (hi - lo) * k as f64 / 100.0)
        .map(|y| (y, barometric_profile(n as f64, width, lo, hi, g, 1.0, y)))
        .collect();
    Outcome {
        rows: vec![
            Row::new("barometric-ideal-gas", "max |n(y)/n_baro(y) - 1| over slabs", 0.0, worst_n, tol_n / 4.0, tol_n),
            Row::new("barometric-ideal-gas", "max |T(y) - T_wall| over slabs", 0.0, worst_t, tol_t / 4.0, tol_t),
        ],
        figure: figure(
            "barometric-ideal-gas",
            &format!("Ideal gas, Fr = 3: density ({} samples)", slabs.samples),
            "height y / σ",
            "number density",
            vec![
                points("measured (slab mean)", measured, BLUE),
                line("n0 exp(-g y / T)", smooth, BLACK),
                points("slab theory", theory, RED),
            ],
        ),
    }
}

/// Check 4: Elastic disks on a thermal base under strong gravity: Maxwellian
/// velocities, uniform T, and the hydrostatic profile of the Henderson EOS.
pub fn elastic_equilibrium(level: Level) -> Outcome {
    let n = level.pick(1000, 3000);
    let mut s = sim(&sets(&[&format!("system.n={n}"), "collisions.q=0.0", "system.froude=2.5"]));
    let (height, width, g) = (s.params().height, s.params().width, s.params().gravity);
    // relax for several thermal relaxation times N sqrt(π/T) (docs/MODEL.md)
    let per_particle = |c: u64| c * n as u64 / 2;
    s.run(Stop::PairCollisions(per_particle(level.pick(4000, 6000))), &mut ()).expect("runs");
    s.set_sample_interval(2.0);
    let bins = 16;
    let edges: Vec<f64> = (0..=bins).map(|k| height * k as f64 / bins as f64).collect();
    let mut slabs = Slabs::new(edges.clone(), 5);
    let start = s.counters().pair_collisions;
    s.run(Stop::PairCollisions(start + per_particle(level.pick(8000, 20000))), &mut slabs).expect("runs");
    let samples = slabs.samples as f64;
    let profile = hydrostatic_profile(n as f64, width, 0.5, height - 0.5, g, 1.0, 400);
    let henderson_at = |y: f64| {
        let k = profile.partition_point(|p| p.0 < y).min(profile.len() - 1);
        profile[k].1
    };
    let mut rows = vec![];
    let mut measured = vec![];
    let mut worst: f64 = 0.0;
    let mut worst_ideal: f64 = 0.0;
    let mut worst_t: f64 = 0.0;
    // the first and last slabs hold the layering of the fluid against the
    // walls, which a local equation of state does not describe
    for b in 1..bins - 1 {
        let (y0, y1) = (edges[b], edges[b + 1]);
        let density = slabs.counts[b] / (width * (y1 - y0) * samples);
        // a profile's mean over the slab, by the midpoint rule on 20 points
        let slab_mean =
            |f: &dyn Fn(f64) -> f64| (0..20).map(|k| f(y0 + (y1 - y0) * (k as f64 + 0.5) / 20.0)).sum::<f64>() / 20.0;
        let theory = slab_mean(&henderson_at);
        let ideal = slab_mean(&|y| barometric_profile(n as f64, width, 0.5, height - 0.5, g, 1.0, y));
        measured.push((0.5 * (y0 + y1), density));
        worst = worst.max((density / theory - 1.0).abs());
        worst_ideal = worst_ideal.max((density / ideal - 1.0).abs());
        let t = slabs.v2[b] / (2.0 * slabs.counts[b]);
        worst_t = worst_t.max((t - 1.0).abs());
    }
    // Henderson is accurate to about 1% below φ = 0.5; sampling adds ~1%
    rows.push(Row::new(
        "elastic-equilibrium",
        "max |n(y)/n_Henderson(y) - 1| (inner slabs)",
        0.0,
        worst,
        f64::NAN,
        0.04,
    ));
    // the test has power only if the ideal gas would miss by far more
    rows.push(Row::at_least("elastic-equilibrium", "max |n(y)/n_ideal(y) - 1|: the EOS matters", 0.2, worst_ideal));
    rows.push(Row::new("elastic-equilibrium", "max |T(y) - 1| (inner slabs)", 0.0, worst_t, f64::NAN, 0.03));
    // Maxwellian: kurtosis of vx is 3, and vx is N(0, 1)
    let v = &slabs.vx;
    let m2 = v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64;
    let m4 = v.iter().map(|x| x.powi(4)).sum::<f64>() / v.len() as f64;
    let kurtosis = m4 / (m2 * m2);
    // values 10 time units apart are nearly independent: error sqrt(24/n)
    let kurtosis_err = (24.0 / v.len() as f64).sqrt();
    rows.push(Row::new("elastic-equilibrium", "kurtosis of vx", 3.0, kurtosis, kurtosis_err, 4.0 * kurtosis_err));
    let d = ks_distance(v.clone(), |x| normal_cdf(x, 1.0));
    rows.push(Row::new(
        "elastic-equilibrium",
        "KS distance of vx to N(0, T_wall)",
        0.0,
        d,
        f64::NAN,
        ks_critical(v.len()),
    ));
    let smooth: Vec<(f64, f64)> = profile.iter().step_by(4).copied().collect();
    let ideal: Vec<(f64, f64)> =
        smooth.iter().map(|&(y, _)| (y, barometric_profile(n as f64, width, 0.5, height - 0.5, g, 1.0, y))).collect();
    Outcome {
        rows,
        figure: figure(
            "elastic-equilibrium",
            "Elastic disks, thermal base, Fr = 2.5: density",
            "height y / σ",
            "number density",
            vec![
                points("measured", measured, BLUE),
                line("hydrostatic, Henderson EOS", smooth, BLACK),
                line("ideal gas", ideal, RED),
            ],
        ),
    }
}

/// Check 5: Collision frequency against Enskog in a gravity-free elastic system.
pub fn collision_frequency(level: Level) -> Outcome {
    let n = level.pick(2000, 8000);
    let mut s = sim(&sets(&[
        &format!("system.n={n}"),
        "collisions.q=0.0",
        "system.froude=0.0",
        "walls.bottom=elastic",
        "walls.sides=periodic",
    ]));
    let (width, height) = (s.params().width, s.params().height);
    s.run(Stop::PairCollisions(20 * n as u64), &mut ()).expect("runs");
    let (c0, t0) = (s.counters().pair_collisions, s.time());
    let blocks = 10;
    let per_block = level.pick(60, 100) * n as u64 / 2;
    let mut rates = vec![];
    let (mut prev_c, mut prev_t) = (c0, t0);
    for k in 1..=blocks {
        s.run(Stop::PairCollisions(c0 + k * per_block), &mut ()).expect("runs");
        let (c, t) = (s.counters().pair_collisions, s.time());
        rates.push(2.0 * (c - prev_c) as f64 / (n as f64 * (t - prev_t)));
        (prev_c, prev_t) = (c, t);
    }
    let (omega, err) = block_mean_error(&rates);
    let temperature = s.kinetic_temperature();
    // centres reach y in [σ/2, L - σ/2]: that is the area they fill
    let density = n as f64 / (width * (height - 1.0));
    let theory = enskog_frequency(density, temperature);
    let series: Vec<(f64, f64)> = rates.iter().enumerate().map(|(k, &r)| (k as f64, r)).collect();
    Outcome {
        // Enskog neglects velocity correlations: accurate to ~2% at φ = 0.18
        rows: vec![Row::new("enskog-frequency", "collision frequency ω per disk", theory, omega, err, 0.03 * theory)],
        figure: figure(
            "enskog-frequency",
            &format!("Collision frequency, φ = 0.18, T = {temperature:.4}"),
            "block",
            "ω",
            vec![
                points("measured", series, BLUE),
                line("Enskog", vec![(0.0, theory), ((blocks - 1) as f64, theory)], BLACK),
            ],
        ),
    }
}

/// Kinetic temperature and collisions per particle at each sample.
#[derive(Default)]
struct Cooling {
    points: Vec<(f64, f64, f64)>,
}

impl Observer for Cooling {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        let c = 2.0 * sim.counters().pair_collisions as f64 / sim.n() as f64;
        self.points.push((time, c, sim.kinetic_temperature_at(time)));
    }
}

/// Check 6: Free cooling: Haff's law before clusters form.
pub fn haff_cooling(level: Level) -> Outcome {
    let n = level.pick(4000, 16000);
    let q = 0.005;
    let r = 1.0 - 2.0 * q;
    let mut s = sim(&sets(&[
        &format!("system.n={n}"),
        &format!("collisions.q={q}"),
        "system.froude=0.0",
        "walls.bottom=elastic",
        "walls.sides=periodic",
    ]));
    let (width, height) = (s.params().width, s.params().height);
    // a few elastic-like collisions to lose the lattice-free RSA start
    s.run(Stop::PairCollisions(5 * n as u64 / 2), &mut ()).expect("runs");
    let (start_time, start_t) = (s.time(), s.kinetic_temperature());
    s.set_sample_interval(0.25);
    let mut cooling = Cooling::default();
    // 60 collisions per particle: T falls by e^-0.6; clusters need far more
    s.run(Stop::PairCollisions(s.counters().pair_collisions + 60 * n as u64 / 2), &mut cooling).expect("runs");
    // least-squares slope of ln T against collisions per particle
    let pts: Vec<(f64, f64)> = cooling.points.iter().map(|&(_, c, t)| (c, t.ln())).collect();
    let slope = least_squares_slope(&pts);
    let expected = -(1.0 - r * r) / 2.0;
    let density = n as f64 / (width * (height - 1.0));
    let omega0 = enskog_frequency(density, start_t);
    let mut worst: f64 = 0.0;
    let (mut measured, mut haff) = (vec![], vec![]);
    for &(time, _, t) in cooling.points.iter().step_by(20) {
        let theory = haff_temperature(start_t, omega0, r, time - start_time);
        worst = worst.max((t / theory - 1.0).abs());
        measured.push((time - start_time, t));
        haff.push((time - start_time, theory));
    }
    Outcome {
        rows: vec![
            // fluctuations of T over N disks: ~1/sqrt(N) per sample, averaged
            Row::new("haff-cooling", "d ln T / dc", expected, slope, f64::NAN, 0.03 * expected.abs()),
            // Enskog's ω(T0) enters t0: its ~2% error grows to ~1% in T here
            Row::new("haff-cooling", "max |T(t)/T_Haff(t) - 1|", 0.0, worst, f64::NAN, 0.02),
        ],
        figure: figure(
            "haff-cooling",
            &format!("Free cooling, r = {r}: T(t)"),
            "time",
            "T",
            vec![points("measured", measured, BLUE), line("Haff: T0 / (1 + t/t0)²", haff, BLACK)],
        ),
    }
}

/// Largest |P_x| seen at any sample, in exact engine units.
#[derive(Default)]
struct MomentumWatch {
    worst: i128,
    samples: u64,
    trace: Vec<(f64, f64)>,
}

impl Observer for MomentumWatch {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        let p = sim.momentum_x_exact();
        self.worst = self.worst.max(p.abs());
        self.samples += 1;
        if self.samples.is_multiple_of(50) {
            self.trace.push((time, sim.momentum_x()));
        }
    }
}

/// Check 7: Periodic channel with dissipation: P_x exactly zero all along.
pub fn channel_momentum(level: Level) -> Outcome {
    let n = level.pick(1000, 2300);
    let mut s = sim(&sets(&[&format!("system.n={n}"), "walls.sides=periodic", "collisions.qn=30"]));
    s.set_sample_interval(0.5);
    let mut watch = MomentumWatch::default();
    s.run(Stop::PairCollisions(level.pick(1_000_000, 10_000_000)), &mut watch).expect("runs");
    Outcome {
        rows: vec![Row::new(
            "channel-momentum",
            &format!("max |P_x| over {} samples", watch.samples),
            0.0,
            watch.worst as f64,
            f64::NAN,
            0.0,
        )],
        figure: figure(
            "channel-momentum",
            "Periodic channel, qN = 30: total P_x",
            "time",
            "P_x",
            vec![points("measured", watch.trace, BLUE)],
        ),
    }
}

/// Thermal wall: outgoing velocities, and centre density next to each wall.
struct WallWatch {
    outgoing: Vec<f64>,
    thin: f64,
    bottom_slabs: [f64; 4],
    top_slabs: [f64; 4],
    samples: u64,
}

impl Observer for WallWatch {
    fn wall_hit(&mut self, wall: Wall, _: f64, _: [f64; 2], after: [f64; 2]) {
        if wall == Wall::Bottom && self.outgoing.len() < 400_000 {
            self.outgoing.push(after[1]);
        }
    }
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.samples += 1;
        let top = sim.params().height - 0.5;
        for i in 0..sim.n() {
            let y = sim.state_at(i, time).y;
            let (db, dt) = (y - 0.5, top - y);
            if db >= 0.0 && db < 4.0 * self.thin {
                self.bottom_slabs[(db / self.thin) as usize] += 1.0;
            }
            if dt >= 0.0 && dt < 4.0 * self.thin {
                self.top_slabs[(dt / self.thin) as usize] += 1.0;
            }
        }
    }
}

/// Contact density from four thin slabs: a straight-line fit extrapolated
/// to the wall.
fn contact_density(slabs: &[f64; 4], thin: f64, width: f64, samples: f64) -> f64 {
    let ys: Vec<f64> = (0..4).map(|k| (k as f64 + 0.5) * thin).collect();
    let ns: Vec<f64> = slabs.iter().map(|c| c / (width * thin * samples)).collect();
    let (my, mn) = (ys.iter().sum::<f64>() / 4.0, ns.iter().sum::<f64>() / 4.0);
    let slope = ys.iter().zip(&ns).map(|(y, n)| (y - my) * (n - mn)).sum::<f64>()
        / ys.iter().map(|y| (y - my).powi(2)).sum::<f64>();
    mn - slope * my
}

/// Check 8: The thermal wall emits the flux-weighted Maxwellian, and the pressure
/// on each wall (momentum transferred per time and length) is the contact
/// value n(wall) T.
pub fn thermal_wall(level: Level) -> Outcome {
    let n = level.pick(1000, 3000);
    let mut s = sim(&sets(&[&format!("system.n={n}"), "collisions.q=0.0"]));
    let width = s.params().width;
    s.run(Stop::PairCollisions(level.pick(2000, 4000) * n as u64 / 2), &mut ()).expect("runs");
    s.set_sample_interval(0.5);
    let thin = 0.05;
    let mut watch = WallWatch { outgoing: vec![], thin, bottom_slabs: [0.0; 4], top_slabs: [0.0; 4], samples: 0 };
    let (c0, t0) = (*s.counters(), s.time());
    s.run(Stop::PairCollisions(c0.pair_collisions + level.pick(12000, 30000) * n as u64 / 2), &mut watch)
        .expect("runs");
    let (c, duration) = (s.counters(), s.time() - t0);
    let d = ks_distance(watch.outgoing.clone(), |v| 1.0 - (-0.5 * v * v).exp());
    let samples = watch.samples as f64;
    let temperature = 1.0;
    let mut rows = vec![Row::new(
        "thermal-wall",
        "KS distance of outgoing v_y to the flux Maxwellian",
        0.0,
        d,
        f64::NAN,
        ks_critical(watch.outgoing.len()),
    )];
    let mut series = vec![];
    for (wall, slabs, impulse) in [
        ("bottom", &watch.bottom_slabs, c.impulse_bottom - c0.impulse_bottom),
        ("top", &watch.top_slabs, c.impulse_top - c0.impulse_top),
    ] {
        let pressure = impulse / (width * duration);
        let contact = contact_density(slabs, thin, width, samples) * temperature;
        // the thin slabs hold few disks: their Poisson error, with the
        // variance tripled for correlated samples, dominates
        let counts: f64 = slabs.iter().sum();
        let rel = (3.0 / counts.max(1.0)).sqrt() * 2.0;
        rows.push(Row::new(
            "thermal-wall",
            &format!("{wall} wall: p / (n_contact T)"),
            1.0,
            pressure / contact,
            rel,
            4.0 * rel + 0.01,
        ));
        series.push(points(
            &format!("{wall} slabs"),
            slabs.iter().enumerate().map(|(k, c)| ((k as f64 + 0.5) * thin, c / (width * thin * samples))).collect(),
            if wall == "bottom" { BLUE } else { RED },
        ));
        series.push(line(
            &format!("{wall}: p / T"),
            vec![(0.0, pressure / temperature), (4.0 * thin, pressure / temperature)],
            if wall == "bottom" { BLUE } else { RED },
        ));
    }
    Outcome {
        rows,
        figure: figure(
            "thermal-wall",
            "Density of centres next to the walls, and p / T",
            "distance of the centre from contact / σ",
            "number density",
            series,
        ),
    }
}
