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

/// A fully periodic box (no walls in y either) takes a given state: another
/// run's comes back bit for bit, in 2D and 3D; a disk just past the top is
/// wrapped to the bottom; two particles touching across the y seam are an
/// overlap (the nearest image in y), one σ and a little apart they are not.
#[test]
fn a_fully_periodic_box_takes_given_states_with_the_y_seam_wrapped() {
    use granconv_engine::{DepthBox, Three};
    let flat = Params {
        n: 400,
        gravity: 0.0,
        restitution: 1.0,
        bottom: HorizontalWall::Elastic,
        top: HorizontalWall::Elastic,
        periodic_y: true,
        ..params()
    };
    let mut a = Simulation::new(flat.clone()).unwrap();
    a.run(Stop::PairCollisions(20_000), &mut ()).unwrap();
    let states = a.disk_states();
    let b = Simulation::from_disk_states(flat.clone(), Monodisperse, &states).unwrap();
    for (s, t) in states.iter().zip(&b.disk_states()) {
        assert_eq!([s.x, s.y, s.vx, s.vy].map(f64::to_bits), [t.x, t.y, t.vx, t.vy].map(f64::to_bits));
    }
    let cube = Params::periodic_cube(500, 0.3);
    let mut c = Simulation::<Monodisperse, Three>::build(cube.clone(), Monodisperse).unwrap();
    c.run(Stop::PairCollisions(20_000), &mut ()).unwrap();
    let (states, depth) = (c.disk_states(), c.depth_states());
    let d = Simulation::<Monodisperse, Three>::from_states(cube.clone(), Monodisperse, &states, &depth).unwrap();
    // (the energy summed in another memory order: equal to round-off)
    assert!((d.total_energy() / c.total_energy() - 1.0).abs() < 1e-13);
    let bits = |v: &[(f64, f64)]| v.iter().map(|&(z, vz)| [z.to_bits(), vz.to_bits()]).collect::<Vec<_>>();
    assert_eq!(bits(&d.depth_states()), bits(&depth));
    assert_eq!(d.disk_states(), states);

    // two particles alone, the first near the bottom
    let two = |y: f64| [DiskState { x: 10.0, y: 0.2, vx: 0.1, vy: 0.0 }, DiskState { x: 10.0, y, vx: -0.1, vy: 0.0 }];
    let pair = Params { n: 2, ..flat.clone() };
    let e = Simulation::from_disk_states(pair.clone(), Monodisperse, &two(39.8)).err().unwrap();
    assert!(matches!(e, InitError::Overlap { a: 0, b: 1, .. }), "0.4 apart across the seam: {e}");
    assert!(Simulation::from_disk_states(pair.clone(), Monodisperse, &two(39.1)).is_ok(), "1.1 apart");
    let wrapped = Simulation::from_disk_states(pair.clone(), Monodisperse, &two(40.0 + 1e-6)).err().unwrap();
    assert!(matches!(wrapped, InitError::Overlap { .. }), "40 + 1e-6 is wrapped to 1e-6, 0.2 from the first");
    let e = Simulation::from_disk_states(pair, Monodisperse, &two(41.0)).err().unwrap();
    assert!(matches!(e, InitError::Outside { id: 1, .. }), "{e}");
    // the same pair of spheres in a periodic cube of side 40
    let box3 = Params { depth: Some(DepthBox { length: 40.0, walls: SideWalls::Periodic }), shell: 0.3, ..flat };
    let box3 = Params { n: 2, ..box3 };
    let z = [(5.0, 0.0), (5.0, 0.0)];
    let e = Simulation::<Monodisperse, Three>::from_states(box3.clone(), Monodisperse, &two(39.8), &z).err().unwrap();
    assert!(matches!(e, InitError::Overlap { a: 0, b: 1, .. }), "{e}");
    assert!(Simulation::<Monodisperse, Three>::from_states(box3, Monodisperse, &two(39.1), &z).is_ok());
}
