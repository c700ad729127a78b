//! Rough spheres (3D): 3-vector spins, κ = I/(m R²), the tangential rule of
//! `collision::rough_sphere_impulse` in the engine. Exact identities only
//! (one contact's slip, momentum and angular momentum; energy of elastic
//! perfectly rough spheres; the ledger with thermal spins at a wall; no
//! overlap by the all-pairs audit; exact horizontal momenta); the
//! two-temperature cooling against Huthmann & Zippelius is a statistical
//! check in `granconv validate` (`spheres-rough-cooling`).

use granconv_engine::boundary::{HorizontalWall, SideWalls};
use granconv_engine::{
    DepthBox, DiskState, Grain, Mixture, Params, ParticleKind, Roughness, Simulation, Stop, Three, WallSpin,
};

type Rough = Simulation<Mixture, Three>;

fn rough(tangential: f64, inertia: f64, wall_spin: WallSpin) -> Option<Roughness> {
    Some(Roughness { tangential, inertia, wall_spin })
}

/// Two rough spheres of different sizes and masses meet off-centre in y
/// and z, far from every wall, with thermal 3-vector spins: at the contact
/// the contact points' tangential slip g_t becomes −β g_t (every
/// component), the total angular momentum Σ m r × v + I ω is kept (no
/// forces in free flight, so about the origin), and the energy lost is what
/// the ledger books.
#[test]
fn one_rough_sphere_contact_reverses_the_slip_by_beta_and_keeps_the_angular_momentum() {
    for beta in [-1.0, -0.5, 0.0, 0.5, 1.0] {
        let p = Params {
            n: 2,
            width: 40.0,
            height: 40.0,
            gravity: 0.0,
            restitution: 0.8,
            bottom: HorizontalWall::Elastic,
            top: HorizontalWall::Elastic,
            sides: SideWalls::Elastic,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.3,
            seed: 5,
            tc: 0.0,
            depth: Some(DepthBox { length: 40.0, walls: SideWalls::Elastic }),
            periodic_y: false,
        };
        let kind = Mixture {
            grains: vec![Grain::new(1.0, 1.0, 0), Grain::new(1.6, 2.0, 1)],
            species: 2,
            pair_restitution: None,
            roughness: rough(beta, 0.4, WallSpin::Keep),
        };
        let states =
            [DiskState { x: 15.0, y: 20.3, vx: 1.0, vy: 0.0 }, DiskState { x: 22.0, y: 20.0, vx: -0.5, vy: 0.05 }];
        let depth = [(20.4, 0.02), (20.0, -0.03)];
        let mut sim: Rough = Simulation::from_states(p, kind, &states, &depth).unwrap();
        let radius = [sim.kind().radius(0), sim.kind().radius(1)];
        assert!(sim.spin(0).iter().all(|w| *w != 0.0), "thermal spins in every component");
        // a snapshot of both spheres: positions, velocities, spins, its time
        type Snap = ([[f64; 3]; 2], [[f64; 3]; 2], [[f64; 3]; 2], f64);
        let snap = |sim: &Rough| -> Snap {
            let t = sim.time();
            let (a, b) = (sim.state_at(0, t), sim.state_at(1, t));
            let (za, zb) = (sim.depth_at(0, t), sim.depth_at(1, t));
            (
                [[a.x, a.y, za.0], [b.x, b.y, zb.0]],
                [[a.vx, a.vy, za.1], [b.vx, b.vy, zb.1]],
                [sim.spin(0), sim.spin(1)],
                t,
            )
        };
        // the slip at time t of a snapshot taken at t0 (free flight without
        // gravity: straight lines, spins constant)
        let slip = |(r, v, w, t0): Snap, t: f64| -> [f64; 3] {
            let d: [f64; 3] = std::array::from_fn(|k| r[0][k] - r[1][k] + (v[0][k] - v[1][k]) * (t - t0));
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let n = d.map(|x| x / l);
            let s: [f64; 3] = std::array::from_fn(|k| radius[0] * w[0][k] + radius[1] * w[1][k]);
            let sxn = [s[1] * n[2] - s[2] * n[1], s[2] * n[0] - s[0] * n[2], s[0] * n[1] - s[1] * n[0]];
            let g: [f64; 3] = std::array::from_fn(|k| v[0][k] - v[1][k] - sxn[k]);
            let gn = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
            std::array::from_fn(|k| g[k] - gn * n[k])
        };
        while sim.counters().pair_collisions == 0 {
            let (l0, e0) = (sim.angular_momentum_vector(), sim.total_energy());
            let before = snap(&sim);
            let events = sim.counters().events;
            sim.run(Stop::Events(events + 1), &mut ()).unwrap();
            if sim.counters().pair_collisions == 1 {
                let tc = sim.time();
                let (g0, g1) = (slip(before, tc), slip(snap(&sim), tc));
                for k in 0..3 {
                    assert!((g1[k] + beta * g0[k]).abs() < 1e-12, "β = {beta}: slip {g0:?} -> {g1:?}");
                }
                assert!(g0.iter().map(|x| x * x).sum::<f64>() > 1e-4, "β = {beta}: a slipping contact");
                let l1 = sim.angular_momentum_vector();
                for k in 0..3 {
                    assert!((l1[k] - l0[k]).abs() < 1e-12 * l0[k].abs().max(1.0), "β = {beta}: L {l0:?} -> {l1:?}");
                }
                let lost = e0 - sim.total_energy();
                assert!((lost - sim.counters().dissipated.value()).abs() < 1e-13, "β = {beta}: ledger");
                if beta == -1.0 {
                    assert_eq!([sim.spin(0), sim.spin(1)], before.2, "smooth: spins untouched");
                }
            }
        }
    }
}

/// Unit rough spheres, one species, in a periodic cube.
fn rough_cube(n: usize, phi: f64, restitution: f64, beta: f64, seed: u64) -> Rough {
    let p = Params { restitution, seed, ..Params::periodic_cube(n, phi) };
    let kind = Mixture {
        grains: vec![Grain::new(1.0, 1.0, 0); n],
        species: 1,
        pair_restitution: None,
        roughness: rough(beta, 0.4, WallSpin::Keep),
    };
    Simulation::build(p, kind).unwrap()
}

/// Elastic, perfectly rough spheres (r = 1, β = 1) conserve translational
/// plus rotational energy to round-off over 10⁶ collisions while the two
/// exchange energy; both horizontal momenta (x, z periodic) stay exactly
/// zero; no two overlap (all-pairs audit). Smooth spheres of the same kind
/// (β = −1) never touch their spins.
#[test]
fn elastic_perfectly_rough_spheres_keep_their_energy_and_exchange_it_with_the_spins() {
    let mut s = rough_cube(1000, 0.25, 1.0, 1.0, 3);
    let (e0, rot0) = (s.total_energy(), s.rotational_energy());
    assert!(rot0 > 0.0);
    let mut worst = 0.0f64;
    let mut exchanged = 0.0f64;
    for k in 1..=10u64 {
        s.run(Stop::PairCollisions(100_000 * k), &mut ()).unwrap();
        worst = worst.max(((s.total_energy() - e0) / e0).abs());
        exchanged = exchanged.max(((s.rotational_energy() - rot0) / e0).abs());
    }
    assert!(worst < 1e-10, "|ΔE/E| = {worst:e}");
    assert!(exchanged > 1e-3, "the spins take part: |ΔE_rot|/E = {exchanged:e}");
    assert!(s.ledger_error() < 1e-10);
    assert_eq!((s.momentum_x_exact(), s.momentum_z_exact()), (0, 0));
    assert!(s.min_distance_all_pairs() > 1.0 - 1e-9, "overlap");
    // the rotational temperature counts three degrees of freedom a sphere
    let per_sphere: f64 =
        (0..s.n()).map(|i| s.moment_of_inertia(i) * s.spin(i).iter().map(|w| w * w).sum::<f64>()).sum();
    assert!((s.rotational_temperature() - per_sphere / (3.0 * s.n() as f64)).abs() < 1e-12);

    let mut smooth = rough_cube(500, 0.25, 0.9, -1.0, 4);
    let spins: Vec<[f64; 3]> = (0..smooth.n()).map(|i| smooth.spin(i)).collect();
    // 40 collisions a sphere (longer, the cooled gas turns into a coherent
    // flow whose spheres leave their shells thousands of times a collision)
    smooth.run(Stop::PairCollisions(20_000), &mut ()).unwrap();
    // spins belong to the particles: compare by id
    let now: Vec<[f64; 3]> = {
        let mut v = vec![[0.0; 3]; smooth.n()];
        for i in 0..smooth.n() {
            v[smooth.disk_id(i) as usize] = smooth.spin(i);
        }
        v
    };
    let then: Vec<[f64; 3]> = {
        let fresh = rough_cube(500, 0.25, 0.9, -1.0, 4);
        let mut v = vec![[0.0; 3]; fresh.n()];
        for i in 0..fresh.n() {
            v[fresh.disk_id(i) as usize] = fresh.spin(i);
        }
        v
    };
    assert_eq!(spins.len(), then.len());
    assert_eq!(now, then, "β = −1: no torque, the spins are the ones drawn at the start");
}

/// Inelastic rough spheres of two sizes in a quasi-2D box under gravity
/// over a thermal base that redraws the spins (WallSpin::Thermal): the
/// ledger (pair dissipation, rotational included, and the base's work on
/// v_y and on the spins) closes to 10⁻¹⁰, every sphere stays inside, none
/// overlap (audited). The same with the spin kept at the wall.
#[test]
fn rough_spheres_over_a_thermal_base_close_the_ledger() {
    for wall_spin in [WallSpin::Thermal, WallSpin::Keep] {
        let n = 600;
        let p = Params {
            n,
            width: 25.0,
            height: 40.0,
            gravity: 0.05,
            restitution: 0.9,
            bottom: HorizontalWall::Thermal,
            top: HorizontalWall::Elastic,
            sides: SideWalls::Elastic,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.3,
            seed: 8,
            tc: 0.0,
            depth: Some(DepthBox { length: 5.0, walls: SideWalls::Elastic }),
            periodic_y: false,
        };
        let grains: Vec<Grain> =
            (0..n).map(|k| if k % 4 == 0 { Grain::new(1.3, 2.2, 1) } else { Grain::new(1.0, 1.0, 0) }).collect();
        let kind = Mixture { grains, species: 2, pair_restitution: None, roughness: rough(0.2, 0.4, wall_spin) };
        let mut s: Rough = Simulation::build(p, kind).unwrap();
        let rot0 = s.rotational_energy();
        s.run(Stop::PairCollisions(300_000), &mut ()).unwrap();
        assert!(s.ledger_error() < 1e-10, "{wall_spin:?}: ledger {:e}", s.ledger_error());
        assert!(s.min_distance_all_pairs() > 1.0 - 1e-9, "{wall_spin:?}: overlap");
        assert!((s.rotational_energy() - rot0).abs() > 1e-3 * rot0, "{wall_spin:?}: spins changed");
        let t = s.time();
        for i in 0..n {
            let (a, (z, _)) = (s.state_at(i, t), s.depth_at(i, t));
            let r = s.kind().radius(i);
            assert!(
                a.x >= r - 1e-9 && a.x <= 25.0 - r + 1e-9 && a.y >= r - 1e-9 && z >= r - 1e-9 && z <= 5.0 - r + 1e-9
            );
        }
    }
}

/// The fingerprint of a rough 3D trajectory (every bit of time, counters,
/// states and the three spin components after 2 × 10⁴ collisions of an
/// inelastic rough cube, r = 0.98, β = 0.3): a change that alters rough-sphere
/// trajectories must update it on purpose, in its commit, and say so.
#[test]
fn a_cube_of_rough_spheres_keeps_its_fingerprint() {
    let mut s = rough_cube(1000, 0.3, 0.98, 0.3, 21);
    // 40 collisions a sphere: the gas cools by e^-6, still a gas
    s.run(Stop::PairCollisions(20_000), &mut ()).unwrap();
    let t = s.time();
    let mut rows: Vec<(u32, [f64; 9])> = (0..s.n())
        .map(|i| {
            let a = s.state_at(i, t);
            let (z, vz) = s.depth_at(i, t);
            let w = s.spin(i);
            (s.disk_id(i), [a.x, a.y, z, a.vx, a.vy, vz, w[0], w[1], w[2]])
        })
        .collect();
    rows.sort_unstable_by_key(|r| r.0);
    let c = s.counters();
    let words = [t.to_bits(), c.events, c.pair_collisions, c.shell_rebuilds, c.dissipated.value().to_bits()]
        .into_iter()
        .chain(rows.iter().flat_map(|(_, v)| v.map(f64::to_bits)));
    let print = words.fold(0xcbf2_9ce4_8422_2325u64, |h, w| {
        w.to_le_bytes().iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
    });
    assert_eq!(print, 0x43fa_e9d8_8b45_dd04, "rough 3D fingerprint {print:#018x}");
}
