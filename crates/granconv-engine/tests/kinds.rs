//! The particle-kind seam: disks of unequal masses through the same event
//! loop. Identities to round-off: Σ m v_x exactly zero in a periodic
//! channel, the energy ledger closed, energy conserved when everything is
//! elastic, no overlap, per-disk data permuted with the disks, and a kind
//! of unit masses giving the monodisperse trajectory bit for bit.

use granconv_engine::boundary::{HorizontalWall, SideWalls};
use granconv_engine::{Monodisperse, Params, ParticleKind, PerDiskMass, Simulation, Stop};

fn params(sides: SideWalls, bottom: HorizontalWall, restitution: f64) -> Params {
    Params {
        n: 500,
        width: 50.0,
        height: 40.0,
        gravity: 0.02,
        restitution,
        bottom,
        top: HorizontalWall::Elastic,
        sides,
        wall_temperature: 1.0,
        pair_collisions: true,
        shell: 0.6,
        seed: 4,
        tc: 0.0,
        depth: None,
        periodic_y: false,
    }
}

/// Masses 1, 2 and 3 by initial number (the kind's data k is disk id k's).
fn mass_of(id: u32) -> f64 {
    1.0 + (id % 3) as f64
}

fn mixture(n: usize) -> PerDiskMass {
    PerDiskMass { diameter: 1.0, masses: (0..n as u32).map(mass_of).collect() }
}

#[test]
fn unequal_masses_keep_the_channel_momentum_exactly_zero_and_the_ledger_closed() {
    let p = params(SideWalls::Periodic, HorizontalWall::Thermal, 0.9);
    let mut sim = Simulation::with_kind(p.clone(), mixture(p.n)).unwrap();
    assert_eq!(sim.momentum_x_exact(), 0);
    for k in 1..=10 {
        sim.run(Stop::PairCollisions(k * 50_000), &mut ()).unwrap();
        assert_eq!(sim.momentum_x_exact(), 0, "Σ p_x after {} collisions", k * 50_000);
        assert!(sim.ledger_error() < 1e-10, "ledger {}", sim.ledger_error());
        assert!(sim.min_distance() > 1.0 - 1e-9, "overlap: {}", sim.min_distance());
    }
    // the masses moved with their disks through every renumbering
    for i in 0..sim.n() {
        assert_eq!(sim.kind().mass(i), mass_of(sim.disk_id(i)));
    }
}

#[test]
fn elastic_disks_of_unequal_masses_conserve_energy_in_a_closed_box() {
    let p = params(SideWalls::Elastic, HorizontalWall::Elastic, 1.0);
    let mut sim = Simulation::with_kind(p.clone(), mixture(p.n)).unwrap();
    let e0 = sim.total_energy();
    sim.run(Stop::PairCollisions(400_000), &mut ()).unwrap();
    let drift = (sim.total_energy() - e0).abs() / e0;
    assert!(drift < 1e-10, "relative energy drift {drift}");
    // elastic walls inject nothing; elastic pairs lose only round-off
    assert_eq!(sim.counters().injected(), 0.0);
    assert!(sim.counters().dissipated.value().abs() < 1e-10 * e0);
}

#[test]
fn a_kind_of_unit_masses_gives_the_monodisperse_trajectory_bit_for_bit() {
    let p = params(SideWalls::Periodic, HorizontalWall::Thermal, 0.8);
    let mut a = Simulation::new(p.clone()).unwrap();
    let mut b = Simulation::with_kind(p.clone(), PerDiskMass { diameter: 1.0, masses: vec![1.0; p.n] }).unwrap();
    a.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
    b.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    for i in 0..a.n() {
        let (s, t) = (a.state_at(i, a.time()), b.state_at(i, b.time()));
        assert_eq!(a.disk_id(i), b.disk_id(i));
        assert_eq!([s.x, s.y, s.vx, s.vy].map(f64::to_bits), [t.x, t.y, t.vx, t.vy].map(f64::to_bits));
    }
    assert_eq!(a.counters(), b.counters());
    assert_eq!(Monodisperse.contact(0, 1), 1.0);
}

#[test]
fn bad_kinds_are_refused() {
    let p = params(SideWalls::Elastic, HorizontalWall::Thermal, 0.9);
    let short = PerDiskMass { diameter: 1.0, masses: vec![1.0; 3] };
    let e = Simulation::with_kind(p.clone(), short).err().unwrap();
    assert!(e.to_string().contains("3 masses for 500 disks"), "{e}");
    let negative = PerDiskMass { diameter: 1.0, masses: vec![-1.0; p.n] };
    assert!(Simulation::with_kind(p, negative).err().unwrap().to_string().contains("positive"));
}
