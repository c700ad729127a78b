//! The vibrating base in the event loop: the bouncing ball's period-1
//! orbit, and the energy ledger and the no-disk-below-the-plate invariant
//! of a granular gas on the plate.

use granconv_engine::boundary::{HorizontalWall, SideWalls};
use granconv_engine::plate::{Plate, Waveform};
use granconv_engine::{DiskState, Monodisperse, Observer, Params, Simulation, Stop, Wall};
use std::f64::consts::{PI, TAU};

fn params(n: usize, width: f64, height: f64, gravity: f64, restitution: f64, plate: Plate) -> Params {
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
        pair_collisions: n > 1,
        shell: 0.6,
        seed: 1,
        tc: 0.0,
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

/// One ball on a sinusoidal plate y_p = A(1 + sin(ωt + φ)) with
/// restitution e in the plate's frame. A period-1 orbit (every flight one
/// period T = 2π/ω, impacts at one phase θ) lands where it took off, so
/// it leaves with u = gT/2 and arrives with −u; the rule
/// u = V − e(−u − V) gives the plate velocity at impact
/// V = Aω cos θ = gT(1 − e)/(2(1 + e)), i.e.
///   cos θ = π(1 − e)/(Γ(1 + e)),   Γ = Aω²/g,
/// which exists from Γ₁ = π(1 − e)/(1 + e) on (Luck & Mehta, PRE 48, 3988
/// (1993); Tufillaro, Abbott & Reilly, "An experimental approach to
/// nonlinear dynamics and chaos" (1992), ch. 3). The orbit impacting
/// while the plate decelerates (sin θ > 0) is the stable one up to
/// Γ₂ = sqrt(Γ₁² + (2(1 + e²)/(1 + e)²)²). Started 2% off the orbit, the
/// ball must settle on it: each flight lasts T and each impact comes at θ,
/// to 1e-9 (the perturbation decays by at least e per bounce, so after
/// 300 bounces only round-off is left).
#[test]
fn a_bouncing_ball_settles_on_the_period_one_orbit_of_the_closed_form() {
    let (g, f) = (1.0, 1.0);
    let (omega, period) = (TAU * f, 1.0 / f);
    for (e, gamma) in [(0.5, 1.1), (0.5, 1.3), (0.5, 1.5), (0.8, 0.4), (0.8, 0.7), (0.8, 1.0)] {
        let gamma1 = PI * (1.0 - e) / (1.0 + e);
        let gamma2 = (gamma1 * gamma1 + (2.0 * (1.0 + e * e) / ((1.0 + e) * (1.0 + e))).powi(2)).sqrt();
        assert!(gamma > gamma1 && gamma < gamma2);
        let theta = (gamma1 / gamma).acos();
        let amplitude = gamma * g / (omega * omega);
        let plate = Plate { amplitude, frequency: f, phase: theta, waveform: Waveform::Sine, restitution: e };
        let p = params(1, 10.0, 50.0, g, 1.0, plate);
        let u = g * period / 2.0;
        let start = DiskState { x: 5.0, y: plate.position(0.0) + 0.5 + 1e-12, vx: 0.0, vy: -1.02 * u };
        let mut sim = Simulation::from_disk_states(p, Monodisperse, &[start]).unwrap();
        let mut impacts = Impacts::default();
        sim.run(Stop::WallCollisions(300), &mut impacts).unwrap();
        let t = &impacts.0;
        assert_eq!(t.len(), 300);
        for k in 250..300 {
            let flight = t[k] - t[k - 1];
            let phase = (omega * t[k] + theta).rem_euclid(TAU);
            assert!((flight - period).abs() < 1e-9, "e {e} Γ {gamma}: flight {flight}");
            assert!((phase - theta).abs() < 1e-9, "e {e} Γ {gamma}: phase {phase}, closed form {theta}");
        }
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

/// A granular gas on the plate (the paper's box at qN = 20, 1000 disks):
/// the ledger E − E0 = injected − dissipated closes to 1e-10 and no disk is
/// ever more than 1e-9 below the plate, sampled every 0.25 time units over
/// 10⁶ collisions, for both waveforms (10⁷ in `granconv validate --full`).
#[test]
fn the_ledger_closes_and_no_disk_goes_below_the_plate() {
    for waveform in [Waveform::Sine, Waveform::Sawtooth] {
        let plate = Plate { amplitude: 0.05, frequency: 2.0, phase: 0.0, waveform, restitution: 1.0 };
        let side = (1000.0 * PI / (4.0 * 0.18)).sqrt();
        let mut sim = Simulation::new(params(1000, side, side, 0.1 / side, 1.0 - 2.0 * 20.0 / 1000.0, plate)).unwrap();
        sim.set_sample_interval(0.25);
        let mut gap = Gap { lowest: f64::INFINITY };
        sim.run(Stop::PairCollisions(1_000_000), &mut gap).unwrap();
        assert!(sim.ledger_error() < 1e-10, "{waveform}: ledger {}", sim.ledger_error());
        assert!(gap.lowest >= -1e-9, "{waveform}: a disk {} below the plate", -gap.lowest);
        assert!(sim.counters().injected_bottom.value() > 0.0);
        assert!(sim.min_distance() > 1.0 - 1e-9);
    }
}
