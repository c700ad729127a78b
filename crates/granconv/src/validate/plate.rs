//! Checks of the vibrating base (docs/MODEL.md, "The vibrating base";
//! VALIDATION.md gives each derivation and tolerance).

use super::checks::{figure, line, points};
use super::{Level, Outcome, Row};
use crate::boundary::{HorizontalWall, SideWalls};
use crate::engine::plate::audit::audit;
use crate::engine::plate::{Plate, Waveform};
use crate::engine::{DiskState, Monodisperse, Observer, Params, Simulation, Stop, Wall};
use crate::observe::stats::block_mean_error;
use plotters::style::{BLACK, BLUE, RED};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::f64::consts::{PI, TAU};

fn params(n: usize, width: f64, height: f64, gravity: f64, restitution: f64, plate: Plate, pairs: bool) -> Params {
    Params {
        n,
        width,
        height,
        gravity,
        restitution,
        bottom: HorizontalWall::Vibrating(plate),
        top: HorizontalWall::Elastic,
        sides: SideWalls::Elastic,
        wall_temperature: 1.0,
        pair_collisions: pairs,
        shell: 0.6,
        seed: 1,
        tc: 0.0,
        depth: None,
        periodic_y: false,
    }
}

/// Check: predicted plate contact times against a brute-force scan.
pub fn contact_times(level: Level) -> Outcome {
    let cases = level.pick(20_000, 100_000);
    let mut rows = vec![];
    let mut series = vec![];
    for (waveform, seed, colour) in [(Waveform::Sine, 11, BLUE), (Waveform::Sawtooth, 12, RED)] {
        let a = audit(waveform, cases, seed);
        rows.push(Row::new(
            &format!("plate-contact-times-{waveform}"),
            &format!("cases of {cases} where prediction and brute force disagree"),
            0.0,
            a.failures.len() as f64,
            f64::NAN,
            0.0,
        ));
        rows.push(Row::new(
            &format!("plate-contact-times-{waveform}"),
            &format!("max |t - t_brute| ({} contacts, {} grazes, {} misses)", a.hits, a.grazes, a.misses),
            0.0,
            a.worst,
            f64::NAN,
            1e-10,
        ));
        let shares: Vec<(f64, f64)> = [a.hits, a.grazes, a.misses, a.failures.len()]
            .iter()
            .enumerate()
            .map(|(k, &c)| (k as f64 + if waveform == Waveform::Sine { -0.1 } else { 0.1 }, c as f64 / cases as f64))
            .collect();
        series.push(points(&format!("{waveform}"), shares, colour));
    }
    Outcome {
        rows,
        figure: figure(
            "plate-contact-times",
            "Plate contacts: 0 agree, 1 grazes confirmed, 2 no contact, 3 disagree",
            "outcome",
            "fraction of cases",
            series,
        ),
    }
}

/// Watches the gap between each disk and the plate at every sample.
struct Gap {
    lowest: f64,
}

impl Observer for Gap {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        let floor = sim.params().bottom.displacement(time) + 0.5;
        for i in 0..sim.n() {
            self.lowest = self.lowest.min(sim.state_at(i, time).y - floor);
        }
    }
}

/// Check: the ledger and the lowest disk over a long run on the plate,
/// for both waveforms.
pub fn ledger_and_gap(level: Level) -> Outcome {
    let (n, total): (usize, u64) = level.pick((1000, 1_000_000), (2300, 10_000_000));
    let side = (n as f64 * PI / (4.0 * 0.18)).sqrt();
    let mut rows = vec![];
    let mut series = vec![];
    for (waveform, colour) in [(Waveform::Sine, BLUE), (Waveform::Sawtooth, RED)] {
        let plate = Plate { amplitude: 0.05, frequency: 2.0, phase: 0.0, waveform, restitution: 1.0 };
        let mut sim = Simulation::new(params(n, side, side, 0.1 / side, 1.0 - 2.0 * 20.0 / n as f64, plate, true))
            .expect("the system can be placed");
        // samples at all phases of the plate (1/π is no multiple of its period)
        sim.set_sample_interval(1.0 / PI);
        let mut gap = Gap { lowest: f64::INFINITY };
        let mut ledger = vec![];
        let mut worst: f64 = 0.0;
        for k in 1..=40 {
            sim.run(Stop::PairCollisions(total * k / 40), &mut gap).expect("runs");
            worst = worst.max(sim.ledger_error());
            ledger.push((sim.counters().pair_collisions as f64, sim.ledger_error()));
        }
        rows.push(Row::new(
            &format!("plate-ledger-{waveform}"),
            &format!("max |E - E0 - injected + dissipated| / E0 over {total} collisions"),
            0.0,
            worst,
            f64::NAN,
            1e-10,
        ));
        rows.push(Row::at_least(
            &format!("plate-gap-{waveform}"),
            "lowest (y - R - y_plate) at any sample",
            -1e-9,
            gap.lowest,
        ));
        series.push(points(&format!("{waveform}"), ledger, colour));
    }
    Outcome {
        rows,
        figure: figure(
            "plate-ledger",
            &format!("Energy ledger on a vibrating base, N = {n}, qN = 20, A = 0.05, f = 2"),
            "pair collisions",
            "ledger error",
            series,
        ),
    }
}

#[derive(Default)]
struct Impacts(Vec<f64>);

impl Observer for Impacts {
    fn wall_hit(&mut self, wall: Wall, time: f64, _: [f64; 2], _: [f64; 2]) {
        if wall == Wall::Bottom {
            self.0.push(time);
        }
    }
}

/// Check: the bouncing ball's period-1 orbit. A period-1 orbit (every
/// flight one period T) lands where it took off, so the ball leaves with
/// u = gT/2 and arrives with −u; the rule u = V − e(−u − V) fixes the
/// plate's velocity at impact, Aω cos θ = gT(1 − e)/(2(1 + e)):
/// cos θ = π(1 − e)/(Γ(1 + e)), from Γ₁ = π(1 − e)/(1 + e) on (Luck &
/// Mehta, PRE 48, 3988 (1993); Tufillaro, Abbott & Reilly (1992)), stable
/// for sin θ > 0 up to Γ₂ = sqrt(Γ₁² + (2(1 + e²)/(1 + e)²)²). Started 2%
/// off the orbit, the ball must settle on it: after 400 bounces the
/// perturbation has shrunk by at least e⁴⁰⁰, so only round-off is left.
pub fn bouncing_ball(level: Level) -> Outcome {
    let points_n = level.pick(8, 20);
    let (g, f) = (1.0, 1.0);
    let omega = TAU * f;
    let mut rows = vec![];
    let mut series = vec![];
    for (e, colour) in [(0.5, BLUE), (0.8, RED)] {
        let gamma1 = PI * (1.0 - e) / (1.0 + e);
        let gamma2 = (gamma1 * gamma1 + (2.0 * (1.0 + e * e) / ((1.0 + e) * (1.0 + e))).powi(2)).sqrt();
        let mut measured = vec![];
        let (mut worst, mut worst_flight): (f64, f64) = (0.0, 0.0);
        for k in 0..points_n {
            let gamma = gamma1 + (gamma2 - gamma1) * (k as f64 + 0.5) / points_n as f64;
            let theta = (gamma1 / gamma).acos();
            let plate = Plate {
                amplitude: gamma * g / (omega * omega),
                frequency: f,
                phase: theta,
                waveform: Waveform::Sine,
                restitution: e,
            };
            let p = params(1, 10.0, 50.0, g, 1.0, plate, false);
            let start = DiskState { x: 5.0, y: plate.position(0.0) + 0.5 + 1e-12, vx: 0.0, vy: -1.02 * g / (2.0 * f) };
            let mut sim = Simulation::from_disk_states(p, Monodisperse, &[start]).expect("one disk fits");
            let mut impacts = Impacts::default();
            sim.run(Stop::WallCollisions(400), &mut impacts).expect("runs");
            let t = &impacts.0;
            let last = t[t.len() - 1];
            let phase = (omega * last + theta).rem_euclid(TAU);
            worst = worst.max((phase - theta).abs());
            worst_flight = worst_flight.max((last - t[t.len() - 2] - 1.0 / f).abs());
            measured.push((gamma, phase));
        }
        rows.push(Row::new(
            &format!("bouncing-ball-e{e}"),
            &format!("max |θ - arccos(π(1-e)/(Γ(1+e)))|, {points_n} Γ in (Γ₁, Γ₂) = ({gamma1:.3}, {gamma2:.3})"),
            0.0,
            worst,
            f64::NAN,
            1e-9,
        ));
        rows.push(Row::new(&format!("bouncing-ball-e{e}"), "max |flight time - T|", 0.0, worst_flight, f64::NAN, 1e-9));
        let curve: Vec<(f64, f64)> = (0..=100)
            .map(|k| gamma1 + (gamma2 - gamma1) * k as f64 / 100.0)
            .map(|gm| (gm, (gamma1 / gm).min(1.0).acos()))
            .collect();
        series.push(points(&format!("e = {e}, after 400 bounces"), measured, colour));
        series.push(line(&format!("e = {e}, closed form"), curve, BLACK));
    }
    Outcome {
        rows,
        figure: figure(
            "bouncing-ball",
            "Period-1 orbit of a ball on a sinusoidal plate",
            "Γ = Aω²/g",
            "impact phase θ (rad)",
            series,
        ),
    }
}

/// Counts the centres of arriving disks (v_y < 0) and their m v_y² in
/// unit-height bins above the plate's stroke.
struct NearPlate {
    bottom: f64,
    counts: [f64; 4],
    v2: [f64; 4],
    samples: usize,
}

impl Observer for NearPlate {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.samples += 1;
        for i in 0..sim.n() {
            let s = sim.state_at(i, time);
            let k = (s.y - self.bottom).floor();
            if s.vy < 0.0 && (0.0..4.0).contains(&k) {
                self.counts[k as usize] += 1.0;
                self.v2[k as usize] += s.vy * s.vy;
            }
        }
    }
}

/// Check: the power of a plate of small amplitude. Disks arriving with
/// v < 0 at a plate moving at V, at rate n f(v)(V − v) per unit length,
/// gain 2mV(V − v) each (elastic in the plate's frame); over a period
/// (⟨V⟩ = ⟨V³⟩ = 0) to leading order in V/√(T/m):
///   P = 2mn ⟨V ∫ f(v)(V − v)² dv⟩ = 4 m n(0) ⟨V²⟩ √(T(0)/(2πm)).
/// Here in an ideal gas (disks pass through each other) under a thermal
/// lid at T = 1 that takes back what the plate gives: the gas is steady
/// and the disks arriving at the plate come from the lid (g is weak
/// enough that all but 1% of the disks leaving the plate reach it), so
/// they are Maxwellian, as the formula assumes. The formula's
/// n f(v) for v < 0 is the arriving half of the gas, so n(0) is twice the
/// density of arriving disks, extrapolated from four bins above the
/// stroke, and T(0) their m⟨v_y²⟩ there (the leaving disks are hotter by
/// what the plate gave them).
pub fn small_amplitude_power(level: Level) -> Outcome {
    let (n, duration) = level.pick((50_000, 500.0), (200_000, 1000.0));
    let height = 20.0;
    let width = n as f64 * PI / (4.0 * 0.3 * height);
    let plate = Plate { amplitude: 0.02, frequency: 1.6, phase: 0.0, waveform: Waveform::Sine, restitution: 1.0 };
    let mut p = params(n, width, height, 0.0005, 1.0, plate, false);
    p.top = HorizontalWall::Thermal;
    p.shell = 5.0;
    let mut sim = Simulation::new(p).expect("the system can be placed");
    sim.run(Stop::Time(10.0), &mut ()).expect("runs");
    sim.set_sample_interval(0.5);
    let bottom = 0.5 + plate.reach();
    let mut near = NearPlate { bottom, counts: [0.0; 4], v2: [0.0; 4], samples: 0 };
    let blocks = 10;
    let mut powers = vec![];
    let mut series = vec![];
    let t0 = sim.time();
    for k in 1..=blocks {
        let (e0, s0) = (sim.counters().injected_bottom.value(), sim.time());
        sim.run(Stop::Time(t0 + duration * k as f64 / blocks as f64), &mut near).expect("runs");
        let power = (sim.counters().injected_bottom.value() - e0) / (width * (sim.time() - s0));
        powers.push(power);
        series.push((sim.time(), power));
    }
    let (power, err) = block_mean_error(&powers);
    // n(y) from the four bins (centres 0.5, 1.5, 2.5, 3.5 above the stroke),
    // a straight line extrapolated down to the plate's mean contact height
    let density: Vec<f64> = near.counts.iter().map(|c| 2.0 * c / (width * near.samples as f64)).collect();
    let xs = [0.5, 1.5, 2.5, 3.5];
    let mean_x = 2.0;
    let mean_n = density.iter().sum::<f64>() / 4.0;
    let slope = xs.iter().zip(&density).map(|(x, d)| (x - mean_x) * (d - mean_n)).sum::<f64>() / 5.0;
    let n0 = mean_n + slope * (-plate.amplitude - mean_x);
    let t_near = (near.v2[0] + near.v2[1]) / (near.counts[0] + near.counts[1]);
    let theory = 4.0 * n0 * plate.mean_square_velocity() * (t_near / TAU).sqrt();
    let (t_first, t_last) = (series[0].0, series[series.len() - 1].0);
    Outcome {
        rows: vec![Row::new(
            "plate-power",
            &format!(
                "P / (4 m n(0) ⟨V²⟩ sqrt(T(0)/2πm)), Aω = {:.2}, n(0) = {n0:.4}, T(0) = {t_near:.3}",
                plate.amplitude * plate.omega()
            ),
            1.0,
            power / theory,
            err / theory,
            0.05,
        )],
        figure: figure(
            "plate-power",
            "Power of a small-amplitude plate into an ideal gas",
            "time",
            "P per unit length",
            vec![
                points("measured (blocks)", series, BLUE),
                line("theory", vec![(t_first, theory), (t_last, theory)], BLACK),
            ],
        ),
    }
}

/// Steady temperature of a dilute bed on a sine plate, balancing the
/// plate's power P = 4 m n(0)⟨V²⟩ √(T/2πm) with the dissipation of a
/// dilute isothermal atmosphere n(y) = n(0) e^{−mgy/T} (n(0) = N_l mg/Tσ,
/// N_l = Nσ/W layers), whose collisions (2D Enskog frequency
/// 2nσ√(πT/m), each losing (1 − e²)T on average) dissipate
/// ∫ √π n² σ (1 − e²) T^{3/2} m^{−1/2} dy:
///   T = (2√2/π) m (Aω)² / ((1 − e²) N_l),
/// the two-dimensional form of Kumaran's dilute-limit result
/// (J. Fluid Mech. 364, 163 (1998)): T ∝ (Aω)², independent of g.
pub fn dilute_bed_temperature(a_omega: f64, restitution: f64, layers: f64) -> f64 {
    2.0 * 2f64.sqrt() / PI * a_omega * a_omega / ((1.0 - restitution * restitution) * layers)
}

/// Kinetic temperature at each sample.
#[derive(Default)]
struct Temperatures(Vec<f64>);

impl Observer for Temperatures {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.0.push(sim.kinetic_temperature_at(time));
    }
}

/// Check (a published result): the temperature of a dilute vibrated bed
/// grows as (Aω)² (Kumaran 1998; McNamara & Luding, PRE 58, 2247 (1998)
/// find the same exponent 2 in dilute 2D beds, and smaller ones, 1.3–1.5,
/// in dense beds as Warr, Huntley & Jacques measured, PRE 52, 5583
/// (1995)). One layer (N_l = 1) of disks with e = 0.99 under g = 0.01 on a
/// plate of A = 0.005: the fitted exponent, and the prefactor against the
/// dilute balance above.
pub fn vibrated_bed_scaling(level: Level) -> Outcome {
    let (n, a_omegas, periods): (usize, Vec<f64>, f64) =
        level.pick((300, vec![0.1, 0.2, 0.4], 6.0), (600, vec![0.1, 0.14, 0.2, 0.28, 0.4], 12.0));
    let (e, g, amplitude) = (0.99, 0.01, 0.005);
    let width = n as f64; // one layer
    let mut measured = vec![];
    let mut rows = vec![];
    let mut logs = vec![];
    for &aw in &a_omegas {
        let t_theory = dilute_bed_temperature(aw, e, 1.0);
        let scale_height = t_theory / g;
        let height = 12.0 * scale_height;
        let plate = Plate {
            amplitude,
            frequency: aw / (TAU * amplitude),
            phase: 0.0,
            waveform: Waveform::Sine,
            restitution: 1.0,
        };
        let mut p = params(n, width, height, g, e, plate, true);
        p.shell = 5.0;
        // start near the steady state: barometric heights, Maxwellian at T
        let states = barometric_start(n, width, height, scale_height, t_theory, plate.reach() + 0.5, 7);
        let mut sim = Simulation::from_disk_states(p, Monodisperse, &states).expect("a dilute start fits");
        // the energy relaxes in τ = 2T / (power per disk); run a few τ
        let power = 4.0 * (g / t_theory) * plate.mean_square_velocity() * (t_theory / TAU).sqrt();
        let tau = 2.0 * t_theory / power;
        sim.run(Stop::Time(2.0 * tau), &mut ()).expect("runs");
        sim.set_sample_interval(tau / 200.0);
        let mut temps = Temperatures::default();
        sim.run(Stop::Time((2.0 + periods) * tau), &mut temps).expect("runs");
        let blocks: Vec<f64> =
            temps.0.chunks(temps.0.len() / 10).map(|c| c.iter().sum::<f64>() / c.len() as f64).collect();
        let (t, err) = block_mean_error(&blocks);
        measured.push((aw, t, err, t_theory));
        logs.push((aw.ln(), t.ln()));
    }
    // least-squares slope of ln T against ln Aω
    let k = logs.len() as f64;
    let (mx, my) = (logs.iter().map(|p| p.0).sum::<f64>() / k, logs.iter().map(|p| p.1).sum::<f64>() / k);
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx;
    // its error from the temperatures' relative errors
    let slope_err =
        (measured.iter().zip(&logs).map(|(m, l)| ((l.0 - mx) / sxx * m.2 / m.1).powi(2)).sum::<f64>()).sqrt();
    rows.push(Row::new(
        "vibrated-bed-exponent",
        "d ln T / d ln(Aω), dilute bed (N_l = 1, e = 0.99)",
        2.0,
        slope,
        slope_err,
        0.05,
    ));
    let ratios: Vec<f64> = measured.iter().map(|m| m.1 / m.3).collect();
    let ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let ratio_err = (measured.iter().map(|m| (m.2 / m.3).powi(2)).sum::<f64>()).sqrt() / ratios.len() as f64;
    rows.push(Row::new(
        "vibrated-bed-prefactor",
        "T / ((2√2/π) m (Aω)² / ((1 - e²) N_l)), mean over Aω",
        1.0,
        ratio,
        ratio_err,
        0.05,
    ));
    let theory: Vec<(f64, f64)> = (0..=40)
        .map(|j| a_omegas[0] * (a_omegas[a_omegas.len() - 1] / a_omegas[0]).powf(j as f64 / 40.0))
        .map(|aw| (aw.log10(), dilute_bed_temperature(aw, e, 1.0).log10()))
        .collect();
    let data: Vec<(f64, f64)> = measured.iter().map(|m| (m.0.log10(), m.1.log10())).collect();
    Outcome {
        rows,
        figure: figure(
            "vibrated-bed-scaling",
            "Dilute vibrated bed: T against the plate's speed (Kumaran 1998, 2D)",
            "log10 Aω  (units of sqrt(T0/m))",
            "log10 T  (units of T0)",
            vec![points("measured", data, BLUE), line("dilute theory, slope 2", theory, BLACK)],
        ),
    }
}

/// N disks at heights from the barometric law of scale height `scale`
/// above `floor`, x uniform, no two overlapping, Maxwellian at T.
fn barometric_start(n: usize, width: f64, height: f64, scale: f64, t: f64, floor: f64, seed: u64) -> Vec<DiskState> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut placed: Vec<DiskState> = Vec::with_capacity(n);
    while placed.len() < n {
        let x = rng.random_range(0.5..width - 0.5);
        let y = floor + 1e-6 - scale * (1.0 - rng.random::<f64>()).ln();
        if y > height - 0.5 || placed.iter().any(|d| (d.x - x).powi(2) + (d.y - y).powi(2) < 1.0 + 1e-9) {
            continue;
        }
        let vx: f64 = rng.sample::<f64, _>(StandardNormal) * t.sqrt();
        let vy: f64 = rng.sample::<f64, _>(StandardNormal) * t.sqrt();
        placed.push(DiskState { x, y, vx, vy });
    }
    placed
}
