//! Starting from given positions and velocities: another run's state comes
//! back bit for bit, Σ p_x = 0 survives, and bad states are refused naming
//! the disk.

use granconv_engine::boundary::{HorizontalWall, SideWalls};
use granconv_engine::{DiskState, InitError, Monodisperse, Params, Simulation, Stop};

fn params() -> Params {
    Params {
        n: 400,
        width: 40.0,
        height: 40.0,
        gravity: 0.01,
        restitution: 0.9,
        bottom: HorizontalWall::Thermal,
        top: HorizontalWall::Elastic,
        sides: SideWalls::Periodic,
        wall_temperature: 1.0,
        pair_collisions: true,
        shell: 0.6,
        seed: 9,
        tc: 0.0,
        depth: None,
        periodic_y: false,
    }
}

#[test]
fn another_runs_state_starts_a_run_bit_for_bit() {
    let mut a = Simulation::new(params()).unwrap();
    a.run(Stop::PairCollisions(40_000), &mut ()).unwrap();
    let states = a.disk_states();
    let b = Simulation::from_disk_states(params(), Monodisperse, &states).unwrap();
    let back = b.disk_states();
    for (s, t) in states.iter().zip(&back) {
        assert_eq!([s.x, s.y, s.vx, s.vy].map(f64::to_bits), [t.x, t.y, t.vx, t.vy].map(f64::to_bits));
    }
    assert_eq!(b.momentum_x_exact(), 0, "a channel's zero momentum survives");
    assert_eq!(b.time(), 0.0);
    let mut b = b;
    b.run(Stop::PairCollisions(40_000), &mut ()).unwrap();
    assert!(b.ledger_error() < 1e-10 && b.min_distance() > 1.0 - 1e-9);
}

#[test]
fn bad_initial_states_are_refused_naming_the_disk() {
    let a = Simulation::new(params()).unwrap();
    let good = a.disk_states();
    let mut outside = good.clone();
    outside[17].y = 0.2;
    match Simulation::from_disk_states(params(), Monodisperse, &outside) {
        Err(e @ InitError::Outside { id: 17, .. }) => assert!(e.to_string().contains("disk 17")),
        other => panic!("{:?}", other.err()),
    }
    let mut overlapping = good.clone();
    overlapping[5] = DiskState { x: good[3].x, y: good[3].y + 0.5, ..good[5] };
    let e = Simulation::from_disk_states(params(), Monodisperse, &overlapping).err().unwrap();
    assert!(matches!(e, InitError::Overlap { a: 3, b: 5, .. } | InitError::Outside { id: 5, .. }), "{e}");
    let e = Simulation::from_disk_states(params(), Monodisperse, &good[..10]).err().unwrap();
    assert!(e.to_string().contains("has 10 disks, the config 400"), "{e}");
    let mut nan = good;
    nan[0].vx = f64::NAN;
    assert!(matches!(Simulation::from_disk_states(params(), Monodisperse, &nan), Err(InitError::NotFinite { id: 0 })));
}
