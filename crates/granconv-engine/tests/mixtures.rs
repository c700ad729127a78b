//! Mixtures and rough disks through the particle-kind seam: identities to
//! round-off. One species of unit smooth disks is the monodisperse
//! trajectory bit for bit; elastic rough disks (r = 1, β = 1) conserve
//! translational + rotational energy; an inelastic rough binary mixture
//! keeps the ledger closed (rotational energy in it), Σ p_x exactly zero in
//! a periodic channel, no overlap at any size; one rough collision turns
//! g_t into −β g_t, conserves the angular momentum and loses the stated
//! energy.

use granconv_engine::boundary::{HorizontalWall, SideWalls};
use granconv_engine::{DiskState, Grain, Mixture, Params, ParticleKind, Roughness, Simulation, Stop, WallSpin};

fn params(sides: SideWalls, bottom: HorizontalWall, restitution: f64, gravity: f64) -> Params {
    Params {
        n: 500,
        width: 60.0,
        height: 50.0,
        gravity,
        restitution,
        bottom,
        top: HorizontalWall::Elastic,
        sides,
        wall_temperature: 1.0,
        pair_collisions: true,
        shell: 0.6,
        seed: 9,
        tc: 0.0,
        depth: None,
        periodic_y: false,
    }
}

/// Every fifth disk (by id) large: diameter 2, mass 4; the others unit disks.
fn binary(n: usize, roughness: Option<Roughness>) -> Mixture {
    let grains =
        (0..n).map(|k| if k.is_multiple_of(5) { Grain::new(2.0, 4.0, 1) } else { Grain::new(1.0, 1.0, 0) }).collect();
    Mixture { grains, species: 2, pair_restitution: None, roughness }
}

fn rough(tangential: f64, wall_spin: WallSpin) -> Option<Roughness> {
    Some(Roughness { tangential, inertia: 0.5, wall_spin })
}

#[test]
fn one_species_of_unit_smooth_disks_is_the_monodisperse_trajectory_bit_for_bit() {
    let p = params(SideWalls::Periodic, HorizontalWall::Thermal, 0.9, 0.02);
    let unit =
        Mixture { grains: vec![Grain::new(1.0, 1.0, 0); p.n], species: 1, pair_restitution: None, roughness: None };
    let mut a = Simulation::new(p.clone()).unwrap();
    let mut b = Simulation::with_kind(p, unit).unwrap();
    a.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
    b.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    for (s, t) in a.disk_states().iter().zip(b.disk_states()) {
        assert_eq!([s.x, s.y, s.vx, s.vy].map(f64::to_bits), [t.x, t.y, t.vx, t.vy].map(f64::to_bits));
    }
    assert_eq!(a.counters().dissipated.value().to_bits(), b.counters().dissipated.value().to_bits());
}

#[test]
fn elastic_perfectly_rough_disks_conserve_translational_plus_rotational_energy() {
    let p = params(SideWalls::Elastic, HorizontalWall::Elastic, 1.0, 0.02);
    let mut sim = Simulation::with_kind(p.clone(), binary(p.n, rough(1.0, WallSpin::Keep))).unwrap();
    let e0 = sim.total_energy();
    let rot0 = sim.rotational_energy();
    sim.run(Stop::PairCollisions(400_000), &mut ()).unwrap();
    let drift = (sim.total_energy() - e0).abs() / e0;
    assert!(drift < 1e-10, "energy drift {drift:e}");
    // energy did flow between translation and rotation
    assert!((sim.rotational_energy() - rot0).abs() > 1e-3 * rot0);
    // the ledger books round-off only
    assert!(sim.counters().dissipated.value().abs() < 1e-10 * e0);
}

#[test]
fn an_inelastic_rough_mixture_keeps_the_ledger_closed_and_the_channel_momentum_zero() {
    for spin in [WallSpin::Keep, WallSpin::Thermal] {
        let p = params(SideWalls::Periodic, HorizontalWall::Thermal, 0.9, 0.02);
        let mut sim = Simulation::with_kind(p.clone(), binary(p.n, rough(0.3, spin))).unwrap();
        assert_eq!(sim.momentum_x_exact(), 0);
        for k in 1..=8 {
            sim.run(Stop::PairCollisions(k * 50_000), &mut ()).unwrap();
            assert_eq!(sim.momentum_x_exact(), 0, "{spin:?}: Σ p_x after {} collisions", k * 50_000);
            assert!(sim.ledger_error() < 1e-10, "{spin:?}: ledger {:e}", sim.ledger_error());
            assert!(sim.min_distance() > 1.0 - 1e-9, "{spin:?}: overlap {}", sim.min_distance());
        }
        // sizes and masses moved with their disks through every renumbering
        for i in 0..sim.n() {
            let large = sim.disk_id(i).is_multiple_of(5);
            assert_eq!(sim.kind().radius(i), if large { 1.0 } else { 0.5 });
            assert_eq!(sim.kind().species(i), large as usize);
        }
        assert!(sim.rotational_temperature() > 0.0);
    }
}

#[test]
fn one_rough_collision_reverses_the_contact_slip_by_beta_and_conserves_angular_momentum() {
    for beta in [-1.0, -0.5, 0.0, 0.5, 1.0] {
        let mut p = params(SideWalls::Elastic, HorizontalWall::Elastic, 0.8, 0.0);
        p.n = 2;
        p.width = 40.0;
        p.height = 40.0;
        let kind = Mixture {
            grains: vec![Grain::new(1.0, 1.0, 0), Grain::new(2.0, 3.0, 1)],
            species: 2,
            pair_restitution: None,
            roughness: rough(beta, WallSpin::Keep),
        };
        // an off-centre approach along x, far from every wall
        let states =
            [DiskState { x: 15.0, y: 20.3, vx: 1.0, vy: 0.1 }, DiskState { x: 22.0, y: 20.0, vx: -0.5, vy: 0.0 }];
        let mut sim = Simulation::from_disk_states(p, kind, &states).unwrap();
        // g_t of the two disks at time t, from states taken at time t0 (free flight: straight lines)
        let slip = |sim: &Simulation<Mixture>, s: [DiskState; 2], w: [f64; 2], t0: f64, t: f64| {
            let (a, b) = (s[0], s[1]);
            let dx = a.x - b.x + (a.vx - b.vx) * (t - t0);
            let dy = a.y - b.y + (a.vy - b.vy) * (t - t0);
            let d = (dx * dx + dy * dy).sqrt();
            let (tx, ty) = (-dy / d, dx / d);
            (a.vx - b.vx) * tx + (a.vy - b.vy) * ty - (sim.kind().radius(0) * w[0] + sim.kind().radius(1) * w[1])
        };
        let now = |sim: &Simulation<Mixture>| {
            let t = sim.time();
            ([sim.state_at(0, t), sim.state_at(1, t)], [sim.spin(0), sim.spin(1)], t)
        };
        while sim.counters().pair_collisions == 0 {
            let (l0, e0) = (sim.angular_momentum(), sim.total_energy());
            let (s0, w0, t0) = now(&sim);
            let events = sim.counters().events;
            sim.run(Stop::Events(events + 1), &mut ()).unwrap();
            if sim.counters().pair_collisions == 1 {
                let tc = sim.time();
                let g0 = slip(&sim, s0, w0, t0, tc);
                let (s1, w1, _) = now(&sim);
                let g1 = slip(&sim, s1, w1, tc, tc);
                assert!((g1 + beta * g0).abs() < 1e-12, "β = {beta}: g_t {g0} → {g1}");
                assert!((sim.angular_momentum() - l0).abs() < 1e-12 * l0.abs().max(1.0), "β = {beta}: L");
                let lost = e0 - sim.total_energy();
                assert!((lost - sim.counters().dissipated.value()).abs() < 1e-13, "β = {beta}: ledger");
                assert!(g0.abs() > 0.01, "β = {beta}: a slipping contact");
            }
        }
    }
}

#[test]
fn bad_mixtures_are_refused() {
    let p = params(SideWalls::Elastic, HorizontalWall::Thermal, 0.9, 0.02);
    let mut m = binary(p.n, rough(2.0, WallSpin::Keep));
    assert!(Simulation::with_kind(p.clone(), m.clone()).is_err());
    m.roughness = rough(0.0, WallSpin::Keep);
    m.roughness.as_mut().unwrap().inertia = 0.0;
    assert!(Simulation::with_kind(p.clone(), m.clone()).is_err());
    m.roughness = None;
    m.grains[3].radius = -1.0;
    assert!(Simulation::with_kind(p.clone(), m.clone()).is_err());
    let mut m = binary(p.n, None);
    m.pair_restitution = Some(vec![0.9, 0.8, 0.8]);
    assert!(Simulation::with_kind(p, m).is_err());
}
