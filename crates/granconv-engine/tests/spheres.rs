//! Hard spheres (3D) from the same engine source as the disks: exact
//! identities (energy, momentum, no overlap by an audit independent of the
//! engine's grid) and equilibrium statistical mechanics (Maxwell,
//! Carnahan–Starling, Enskog) in a fully periodic cube; Haff's law for
//! inelastic spheres; walls in a box.
//!
//! Tolerances: each statistical check states its standard error and the
//! model error of the theory it compares with (docs/MODEL.md, "Spheres").

use granconv_engine::boundary::{HorizontalWall, SideWalls};
use granconv_engine::{DepthBox, Monodisperse, Observer, Params, ParticleKind, Simulation, Stop, Three, Wall};
use std::f64::consts::PI;

/// N elastic unit spheres in a periodic cube at volume fraction `phi`.
fn cube(n: usize, phi: f64, restitution: f64, seed: u64) -> Params {
    // the 3D bench's shells, 0.15σ (the box below keeps 2D's 0.6)
    Params { restitution, seed, ..Params::periodic_cube(n, phi) }
}

type Spheres = Simulation<Monodisperse, Three>;

fn spheres(p: Params) -> Spheres {
    Simulation::<Monodisperse, Three>::build(p, Monodisperse).unwrap()
}

/// Smallest centre distance over all pairs (the engine's all-pairs audit,
/// which does not use its grid).
fn audit_min_distance(s: &Spheres) -> f64 {
    s.min_distance_all_pairs()
}

/// Every sphere inside the box: a radius from each wall, in [0, L) along a
/// periodic axis.
fn all_inside(s: &Spheres) -> bool {
    let p = s.params();
    let t = s.time();
    (0..s.n()).all(|i| {
        let a = s.state_at(i, t);
        let z = s.depth_at(i, t).0;
        let inside = |x: f64, length: f64, periodic: bool| {
            if periodic { (0.0..length).contains(&x) } else { x >= 0.5 - 1e-9 && x <= length - 0.5 + 1e-9 }
        };
        inside(a.x, p.width, p.sides == SideWalls::Periodic)
            && inside(a.y, p.height, p.periodic_y)
            && inside(z, s.depth(), p.depth.unwrap().walls == SideWalls::Periodic)
    })
}

/// Σ r_ij · J_i over pair collisions (the collisional virial) and their
/// number.
#[derive(Default)]
struct Virial {
    sum: f64,
    collisions: u64,
}

impl Observer<Monodisperse, Three> for Virial {
    fn pair_collision(&mut self, _time: f64, virial: f64) {
        self.sum += virial;
        self.collisions += 1;
    }
}

/// Total momentum (x and z from the exact fixed point, y summed).
fn momentum(s: &Spheres) -> [f64; 3] {
    let t = s.time();
    let mut p = [s.momentum_x(), 0.0, s.momentum_z()];
    for i in 0..s.n() {
        p[1] += s.state_at(i, t).vy;
    }
    p
}

/// Σ m v_z summed from the spheres' velocities (not from the engine's
/// fixed-point sum), to check that v_z is what the fixed point says.
fn momentum_z_from_velocities(s: &Spheres) -> f64 {
    (0..s.n()).map(|i| s.depth_at(i, s.time()).1).sum()
}

#[test]
fn elastic_spheres_keep_energy_momentum_and_never_overlap() {
    // 10^6 collisions here; the 10^7 of the issue: `cargo test --release
    // --test spheres -- --ignored`
    for (phi, collisions) in [(0.1, 400_000u64), (0.45, 1_000_000)] {
        let mut s = spheres(cube(1000, phi, 1.0, 3));
        let p0 = momentum(&s);
        let mut v = Virial::default();
        s.run(Stop::PairCollisions(collisions), &mut v).unwrap();
        assert!(s.ledger_error() < 1e-10, "phi {phi}: ledger {:e}", s.ledger_error());
        // both horizontal momenta exact in the periodic cube (x and z in
        // fixed point); y summed in floating point, to round-off
        assert_eq!(s.momentum_x_exact(), 0, "phi {phi}");
        assert_eq!(s.momentum_z_exact(), 0, "phi {phi}");
        assert!(momentum_z_from_velocities(&s).abs() < 1e-10, "phi {phi}: v_z does not follow p_z");
        let p = momentum(&s);
        assert!((p[1] - p0[1]).abs() < 1e-9, "phi {phi}: momentum y {} -> {}", p0[1], p[1]);
        let audit = audit_min_distance(&s);
        assert!(audit > 1.0 - 1e-9, "phi {phi}: two spheres {audit} apart");
        assert!((s.min_distance() - audit).abs() < 1e-12 || s.min_distance() > audit, "the grid missed a pair");
        assert!(all_inside(&s), "phi {phi}");
        assert_eq!(v.collisions, s.counters().pair_collisions);
    }
}

#[test]
#[ignore = "10^7 collisions: about 15 s in release"]
fn elastic_spheres_keep_energy_over_ten_million_collisions() {
    let mut s = spheres(cube(4000, 0.3, 1.0, 5));
    s.run(Stop::PairCollisions(10_000_000), &mut ()).unwrap();
    assert!(s.ledger_error() < 1e-10, "ledger {:e}", s.ledger_error());
    assert!(audit_min_distance(&s) > 1.0 - 1e-9);
}

/// Kolmogorov–Smirnov distance of a sample from N(0, T).
fn ks_gaussian(mut x: Vec<f64>, temperature: f64) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    let cdf = |v: f64| 0.5 * (1.0 + erf(v / (2.0 * temperature).sqrt()));
    x.iter()
        .enumerate()
        .map(|(k, &v)| (cdf(v) - k as f64 / n).abs().max(((k + 1) as f64 / n - cdf(v)).abs()))
        .fold(0.0, f64::max)
}

/// erf to 1.2e-7 (Numerical Recipes' erfc by Chebyshev fit), plenty for a
/// KS distance resolved to 1e-3.
fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 { 1.0 - erfc } else { erfc - 1.0 }
}

/// Blocks of the equilibrium measurement: 20, so that the standard error
/// estimated from them is itself good to about 16% (10 blocks left it at
/// 24%, and at φ = 0.45 a realisation whose error came out high failed the
/// check that the statistics resolve Z under 1%).
const BLOCKS: u64 = 20;

/// How far Carnahan–Starling's Z and contact value may lie from the hard
/// spheres' true ones at φ ≤ 0.45: 0.4%. CS lies below the equation of
/// state: by 0.26% at φ = 0.3 (the virial series with the known B₂ … B₁₀
/// sums to 3.984 there, CS gives 3.974) and 0.3–0.4% at 0.45 (Kolafa,
/// Labík & Malijevský, PCCP 6, 2335 (2004)).
const CS_MODEL_ERROR: f64 = 0.004;

/// The standard error of the mean of independent blocks.
fn standard_error(blocks: &[f64]) -> f64 {
    let k = blocks.len() as f64;
    let mean = blocks.iter().sum::<f64>() / k;
    (blocks.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (k - 1.0) / k).sqrt()
}

/// The Carnahan–Starling compressibility factor P/(nT) and contact value
/// g(σ) of hard spheres.
fn carnahan_starling(phi: f64) -> (f64, f64) {
    let z = (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3);
    let g = (1.0 - 0.5 * phi) / (1.0 - phi).powi(3);
    (z, g)
}

/// Equilibrium of elastic spheres in a periodic cube, after the lattice
/// melts (100 collisions a sphere):
/// - velocities Maxwellian at T = 2E/3N: the KS distance of the 3N
///   components below 1.95/√(3N) (the 0.1% point; the components of a
///   snapshot are independent up to the constraint Σp = 0);
/// - the pressure from the collisional virial, Z = 1 + Σ r·J / (3 N T t),
///   against Carnahan–Starling within CS's model error (0.4%) plus 3
///   standard errors of 20 blocks, and that sum under the 1%;
/// - the pair collision rate per sphere against Enskog's ν/2 = 2 n σ² g(σ)
///   √(π T/m) with the CS g(σ), to the same tolerance (exact in
///   equilibrium given the true contact value, so the model error is CS's);
/// - and, model-free, the identity between the two that holds for any
///   contact value: Z − 1 = ν σ √(π m / T) / 6, to the statistics alone:
///   3 standard errors of the difference over the 20 blocks (each 4 × 10⁴
///   collisions, far longer than the fluid's correlation time, so the
///   blocks are independent where single collisions, at φ = 0.45, are
///   not).
#[test]
fn elastic_spheres_reach_maxwell_carnahan_starling_and_enskog() {
    for phi in [0.1, 0.3, 0.45] {
        let n = 2000;
        let mut s = spheres(cube(n, phi, 1.0, 7));
        s.run(Stop::PairCollisions(100 * n as u64), &mut ()).unwrap();
        let temperature = s.kinetic_temperature();
        let t = s.time();
        let mut components = Vec::with_capacity(3 * n);
        for i in 0..n {
            let a = s.state_at(i, t);
            components.extend([a.vx, a.vy, s.depth_at(i, t).1]);
        }
        let ks = ks_gaussian(components, temperature);
        assert!(ks < 1.95 / ((3 * n) as f64).sqrt(), "phi {phi}: KS distance {ks}");

        // 20 blocks of 4 × 10^4 collisions: Z and the rate per block, their
        // means and standard errors
        let (t0, c0) = (s.time(), s.counters().pair_collisions);
        let mut v = Virial::default();
        let (mut zs, mut rates, mut gaps) = (Vec::new(), Vec::new(), Vec::new());
        for block in 1..=BLOCKS {
            let (tb, cb, vb) = (s.time(), s.counters().pair_collisions, v.sum);
            s.run(Stop::PairCollisions(c0 + block * 40_000), &mut v).unwrap();
            let dt = s.time() - tb;
            zs.push(1.0 + (v.sum - vb) / (3.0 * n as f64 * temperature * dt));
            rates.push((s.counters().pair_collisions - cb) as f64 / (n as f64 * dt));
            // the block's Z − 1 less its ν σ √(π m / T) / 6 (ν = 2 × the
            // pair rate per sphere)
            gaps.push(zs[zs.len() - 1] - 1.0 - 2.0 * rates[rates.len() - 1] * (PI / temperature).sqrt() / 6.0);
        }
        let duration = s.time() - t0;
        let collisions = (s.counters().pair_collisions - c0) as f64;
        let z = 1.0 + v.sum / (3.0 * n as f64 * temperature * duration);
        let (z_cs, g_cs) = carnahan_starling(phi);
        let z_error = standard_error(&zs) / z;
        // the model error: CS against the simulated equation of state
        let tolerance = CS_MODEL_ERROR + 3.0 * z_error;
        assert!(tolerance < 0.01, "phi {phi}: the statistics resolve Z to {z_error}");
        assert!((z / z_cs - 1.0).abs() < tolerance, "phi {phi}: Z = {z} ± {}, CS {z_cs}", z_error * z);
        let density = n as f64 / s.params().volume();
        let rate = collisions / (n as f64 * duration);
        let enskog = 2.0 * density * g_cs * (PI * temperature).sqrt();
        let rate_error = standard_error(&rates) / rate;
        let tolerance = CS_MODEL_ERROR + 3.0 * rate_error;
        assert!(
            (rate / enskog - 1.0).abs() < tolerance,
            "phi {phi}: rate {rate} ± {}, Enskog {enskog}",
            rate_error * rate
        );
        let identity = 2.0 * rate * (PI / temperature).sqrt() / 6.0;
        let gap_error = standard_error(&gaps);
        eprintln!(
            "phi {phi}: KS {ks:.4} (limit {:.4}); Z {z:.5} ± {:.5} CS {z_cs:.5} ({:+.3}%); rate {rate:.5} ± {:.5} Enskog {enskog:.5} ({:+.3}%); Z-1 {:.5} identity {identity:.5} (gap ± {gap_error:.5})",
            1.95 / ((3 * n) as f64).sqrt(),
            z_error * z,
            100.0 * (z / z_cs - 1.0),
            rate_error * rate,
            100.0 * (rate / enskog - 1.0),
            z - 1.0
        );
        assert!(
            (z - 1.0 - identity).abs() < 3.0 * gap_error,
            "phi {phi}: Z - 1 = {} against ν σ √(π/T)/6 = {identity}, ± {gap_error} (20 blocks)",
            z - 1.0
        );
    }
}

/// Haff's law for inelastic spheres at α = 0.9 in a periodic cube: T(t) =
/// T₀ / (1 + ζ₀ t / 2)², with ζ₀ = (4√π/3) n σ² g(σ) √T₀ (1 − α²)(1 +
/// 3a₂/16) and the Sonine coefficient a₂ of van Noije & Ernst (1998) for
/// d = 3. Followed to T₀/4 (about 30 collisions a sphere), before the
/// shearing and clustering instabilities of the 27.6σ box have grown. Tolerance: 2% for the
/// theory (Enskog's molecular chaos at φ = 0.1, and the higher Sonine
/// terms, are each below 1% here: Brilliantov & Pöschel 2004) plus 3
/// standard errors of the temperature of 4000 spheres (√(2/3N) ≈ 1.3%).
#[test]
fn inelastic_spheres_cool_by_haff_s_law() {
    let (n, phi, alpha) = (4000, 0.1, 0.9);
    let mut s = spheres(cube(n, phi, alpha, 9));
    // a homogeneous start: the lattice melted elastically first
    s.set_restitution(1.0).unwrap();
    s.run(Stop::PairCollisions(20 * n as u64), &mut ()).unwrap();
    s.set_restitution(alpha).unwrap();
    let t0 = s.time();
    let temperature0 = s.kinetic_temperature();
    let density = n as f64 / s.params().volume();
    let (_, g) = carnahan_starling(phi);
    let a2 = 16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha)
        / (81.0 - 17.0 * alpha + 30.0 * alpha * alpha * (1.0 - alpha));
    let zeta0 =
        4.0 * PI.sqrt() / 3.0 * density * g * temperature0.sqrt() * (1.0 - alpha * alpha) * (1.0 + 3.0 * a2 / 16.0);
    // t at which Haff's T is T0/4: 1 + ζ₀t/2 = 2
    let duration = 2.0 / zeta0;
    let mut worst = 0.0f64;
    for k in 1..=4 {
        let t = t0 + duration * k as f64 / 4.0;
        s.run(Stop::Time(t), &mut ()).unwrap();
        let haff = temperature0 / (1.0 + zeta0 * (t - t0) / 2.0).powi(2);
        let measured = s.kinetic_temperature_at(t);
        eprintln!(
            "Haff: t - t0 = {:.3}: T {measured:.5}, Haff {haff:.5} ({:+.3}%)",
            t - t0,
            100.0 * (measured / haff - 1.0)
        );
        worst = worst.max((measured / haff - 1.0).abs());
    }
    let tolerance = 0.02 + 3.0 * (2.0 / (3.0 * n as f64)).sqrt();
    assert!(worst < tolerance, "Haff: worst relative deviation {worst} (tolerance {tolerance})");
    assert!(s.ledger_error() < 1e-10, "ledger {:e}", s.ledger_error());
    // inelastic pairs move momentum too: both periodic directions exact
    assert_eq!((s.momentum_x_exact(), s.momentum_z_exact()), (0, 0));
}

/// Spheres in a closed box under gravity (thermal base, elastic top,
/// elastic side and depth walls, a quasi-2D container 3σ deep): the ledger
/// closes, every sphere stays inside, none overlap (audited), and each
/// depth wall is hit.
#[derive(Default)]
struct DepthHits([u64; 2]);

impl Observer<Monodisperse, Three> for DepthHits {
    fn wall_hit(&mut self, wall: Wall, _time: f64, before: [f64; 2], after: [f64; 2]) {
        match wall {
            Wall::Front => self.0[0] += 1,
            Wall::Back => self.0[1] += 1,
            _ => {}
        }
        if matches!(wall, Wall::Front | Wall::Back) {
            assert_eq!(before, after, "a depth wall changes v_z alone");
        }
    }
}

#[test]
fn spheres_in_a_quasi_two_dimensional_box_under_gravity() {
    for (walls, depth) in [(SideWalls::Elastic, 3.0), (SideWalls::Periodic, 8.0)] {
        let p = Params {
            n: 800,
            width: 30.0,
            height: 30.0,
            gravity: 0.05,
            restitution: 0.95,
            bottom: HorizontalWall::Thermal,
            top: HorizontalWall::Elastic,
            sides: SideWalls::Elastic,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.6,
            seed: 2,
            tc: 0.0,
            depth: Some(DepthBox { length: depth, walls }),
            periodic_y: false,
        };
        let mut s = spheres(p);
        let mut hits = DepthHits::default();
        s.run(Stop::PairCollisions(300_000), &mut hits).unwrap();
        assert!(s.ledger_error() < 1e-10, "{walls}: ledger {:e}", s.ledger_error());
        assert!(audit_min_distance(&s) > 1.0 - 1e-9, "{walls}");
        assert!(all_inside(&s), "{walls}");
        if walls == SideWalls::Elastic {
            assert!(hits.0[0] > 1000 && hits.0[1] > 1000, "{:?}", hits.0);
        } else {
            assert_eq!(hits.0, [0, 0]);
        }
    }
}

/// A box that does not fit the dimension is refused, naming what is wrong.
#[test]
fn bad_boxes_are_refused_by_name() {
    let mut p = cube(100, 0.1, 1.0, 1);
    p.depth = Some(DepthBox { length: 0.5, walls: SideWalls::Elastic });
    p.periodic_y = false;
    let err = Simulation::<Monodisperse, Three>::build(p.clone(), Monodisperse).err().unwrap().to_string();
    assert!(err.contains("cannot hold a sphere"), "{err}");
    p.depth = Some(DepthBox { length: 3.0, walls: SideWalls::Periodic });
    let err = Simulation::<Monodisperse, Three>::build(p.clone(), Monodisperse).err().unwrap().to_string();
    assert!(err.contains("narrower than three neighbour cells"), "{err}");
    p.depth = None;
    let err = Simulation::<Monodisperse, Three>::build(p.clone(), Monodisperse).err().unwrap().to_string();
    assert!(err.contains("needs its depth"), "{err}");
    let mut flat = cube(100, 0.1, 1.0, 1);
    let err = Simulation::with_kind(flat.clone(), Monodisperse).err().unwrap().to_string();
    assert!(err.contains("depth is given for a 2D box"), "{err}");
    flat.depth = None;
    flat.gravity = 0.1;
    let err = Simulation::with_kind(flat, Monodisperse).err().unwrap().to_string();
    assert!(err.contains("periodic under gravity"), "{err}");
}

/// A fully periodic 2D box (no walls, no gravity): elastic disks keep their
/// energy and x momentum exactly and never overlap (audited in 2D by the
/// same all-pairs rule).
#[test]
fn a_fully_periodic_square_of_disks_conserves_and_never_overlaps() {
    let side = (1000.0 * PI / (4.0 * 0.3)).sqrt();
    let mut p = cube(1000, 0.3, 1.0, 4);
    p.width = side;
    p.height = side;
    p.depth = None;
    let mut s = Simulation::with_kind(p, Monodisperse).unwrap();
    s.run(Stop::PairCollisions(300_000), &mut ()).unwrap();
    assert!(s.ledger_error() < 1e-10);
    assert_eq!(s.momentum_x_exact(), 0);
    let t = s.time();
    let pos: Vec<_> = (0..s.n()).map(|i| s.state_at(i, t)).collect();
    let mut best = f64::INFINITY;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let mut dx = pos[i].x - pos[j].x;
            dx -= side * (dx / side).round();
            let mut dy = pos[i].y - pos[j].y;
            dy -= side * (dy / side).round();
            best = best.min((dx * dx + dy * dy).sqrt());
        }
    }
    assert!(best > 1.0 - 1e-9, "two disks {best} apart");
    assert!(pos.iter().all(|a| (0.0..side).contains(&a.x) && (0.0..side).contains(&a.y)));
}

/// Equipartition of an elastic binary mixture of spheres (every fourth a
/// sphere of diameter 1.5 and mass 3): in equilibrium both species have
/// the same temperature T_a = m_a ⟨v²⟩_a / 3. Averaged over 20 snapshots
/// 5 collisions a sphere apart (each snapshot's species temperature has
/// relative spread √(2/(3 N_a)), the snapshots about independent), the
/// ratio must be 1 within 3 standard errors of the snapshots' ratios. The
/// collisions per species pair are counted as in 2D.
#[test]
fn an_elastic_binary_mixture_of_spheres_shares_its_energy_equally() {
    use granconv_engine::{Grain, Mixture};
    let n = 2000;
    let grains: Vec<Grain> =
        (0..n).map(|k| if k % 4 == 0 { Grain::new(1.5, 3.0, 1) } else { Grain::new(1.0, 1.0, 0) }).collect();
    let volume: f64 = grains.iter().map(|g| PI * (2.0 * g.radius).powi(3) / 6.0).sum();
    // φ = 0.2: the lattice start places every sphere at the largest
    // diameter (0.42 so counted)
    let mut p = cube(n, 0.2, 1.0, 13);
    let side = (volume / 0.2).cbrt();
    p.width = side;
    p.height = side;
    p.depth = Some(DepthBox { length: side, walls: SideWalls::Periodic });
    let mix = Mixture { grains: grains.clone(), species: 2, pair_restitution: None, roughness: None };
    let mut s = Simulation::<Mixture, Three>::build(p, mix).unwrap();
    s.run(Stop::PairCollisions(100 * n as u64), &mut ()).unwrap();
    let mut ratios = Vec::new();
    for k in 1..=20u64 {
        s.run(Stop::PairCollisions((100 + 5 * k) * n as u64), &mut ()).unwrap();
        let t = s.time();
        let mut sums = [0.0f64; 2];
        let mut counts = [0usize; 2];
        for i in 0..n {
            let a = s.state_at(i, t);
            let vz = s.depth_at(i, t).1;
            let species = s.kind().species(i);
            let m = s.kind().mass(i);
            sums[species] += m * (a.vx * a.vx + a.vy * a.vy + vz * vz);
            counts[species] += 1;
        }
        ratios.push((sums[1] / counts[1] as f64) / (sums[0] / counts[0] as f64));
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let error = standard_error(&ratios);
    eprintln!("mixture: T_large / T_small = {mean:.4} ± {error:.4}");
    assert!((mean - 1.0).abs() < 3.0 * error, "T_large / T_small = {mean} ± {error}");
    assert!(error < 0.02, "the snapshots resolve the ratio to {error}");
    assert!(s.ledger_error() < 1e-10);
    // unequal masses: both periodic momenta stay exactly zero, and Σ m v_z
    // from the velocities agrees with the fixed point to round-off
    assert_eq!((s.momentum_x_exact(), s.momentum_z_exact()), (0, 0));
    let pz: f64 = (0..n).map(|i| s.kind().mass(i) * s.depth_at(i, s.time()).1).sum();
    assert!(pz.abs() < 1e-10, "Σ m v_z = {pz:e}");
    let pairs = s.species_pair_collisions();
    assert_eq!(pairs.iter().sum::<u64>(), s.counters().pair_collisions);
    assert!(pairs[1] > 0 && pairs[3] > 0 && pairs[0] > 0, "{pairs:?}");
    assert!(s.min_distance_all_pairs() > 1.0 - 1e-9, "overlap");
}

/// The volume fraction of sphere centres in slabs 1σ thick, averaged over
/// samples, kept in blocks.
struct Slabs {
    area: f64,
    per_block: u64,
    samples: u64,
    blocks: Vec<Vec<f64>>,
    /// Σ m v² / 3N per block, averaged over its samples.
    temperatures: Vec<f64>,
}

impl Observer<Monodisperse, Three> for Slabs {
    fn sample(&mut self, sim: &Spheres, time: f64) {
        if self.samples.is_multiple_of(self.per_block) {
            self.blocks.push(vec![0.0; sim.params().height.ceil() as usize]);
            self.temperatures.push(0.0);
        }
        *self.temperatures.last_mut().unwrap() += sim.kinetic_temperature_at(time) / self.per_block as f64;
        let weight = PI / 6.0 / (self.area * self.per_block as f64);
        let block = self.blocks.last_mut().unwrap();
        let top = block.len() - 1;
        for i in 0..sim.n() {
            let y = sim.state_at(i, time).y;
            block[(y as usize).min(top)] += weight;
        }
        self.samples += 1;
    }
}

/// d(φ Z_CS)/dφ: the CS compressibility, (1 + 4φ + 4φ² − 4φ³ + φ⁴)/(1 − φ)⁴.
fn cs_compressibility(phi: f64) -> f64 {
    (1.0 + 4.0 * phi + 4.0 * phi * phi - 4.0 * phi.powi(3) + phi.powi(4)) / (1.0 - phi).powi(4)
}

/// The local-density profile of an isothermal hard-sphere gas under
/// gravity: dφ/dy = −(m g/T) φ / (d(φZ)/dφ), by RK4 in steps of 0.01σ,
/// from φ(y0) = `start` to `y1` (`g` is m g / T); returns the mean φ over
/// each 1σ slab from y0.
fn lda_profile(start: f64, y0: f64, y1: f64, g: f64) -> Vec<f64> {
    let slope = |phi: f64| -g * phi / cs_compressibility(phi);
    let steps_per_slab = 100;
    let h = 1.0 / steps_per_slab as f64;
    let mut phi = start;
    let mut slabs = Vec::new();
    let mut y = y0;
    while y + 1.0 <= y1 + 1e-9 {
        // the slab's mean by the trapezoid rule over its steps
        let mut sum = 0.5 * phi;
        for k in 0..steps_per_slab {
            let k1 = slope(phi);
            let k2 = slope(phi + 0.5 * h * k1);
            let k3 = slope(phi + 0.5 * h * k2);
            let k4 = slope(phi + h * k3);
            phi += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            sum += if k + 1 == steps_per_slab { 0.5 * phi } else { phi };
        }
        slabs.push(sum / steps_per_slab as f64);
        y += 1.0;
    }
    slabs
}

/// Hydrostatics of elastic spheres under gravity (thermal base at T = 1,
/// elastic top 60σ up, x and z periodic 12σ): the gas is isothermal and
/// its density follows the local-density approximation with the CS
/// equation of state, dp/dy = −m g n, p = n T Z_CS. Compared in 1σ slabs
/// from 3σ (below, the wall layers the fluid: no local theory holds) to
/// 23σ, the profile's start chosen so that the theory holds as many
/// spheres above 3σ as the run. Tolerance per slab: 3 standard errors of
/// 10 blocks plus a model error of 2% (CS's 0.4%, and the gradient
/// corrections to the local approximation, of order (σ ∂y ln n)² ≈
/// (σ m g/T)² = 1% at the base, with a coefficient of order one).
#[test]
fn spheres_under_gravity_follow_the_local_density_approximation() {
    let (width, height, g) = (12.0, 60.0, 0.1);
    let p = Params {
        n: 800,
        width,
        height,
        gravity: g,
        restitution: 1.0,
        bottom: HorizontalWall::Thermal,
        top: HorizontalWall::Elastic,
        sides: SideWalls::Periodic,
        wall_temperature: 1.0,
        pair_collisions: true,
        shell: 0.15,
        seed: 17,
        tc: 0.0,
        depth: Some(DepthBox { length: width, walls: SideWalls::Periodic }),
        periodic_y: false,
    };
    let mut s = spheres(p);
    s.run(Stop::Time(2000.0), &mut ()).unwrap();
    let mut slabs =
        Slabs { area: width * width, per_block: 400, samples: 0, blocks: Vec::new(), temperatures: Vec::new() };
    s.set_sample_interval(1.0);
    s.run(Stop::Time(2000.0 + 4000.0), &mut slabs).unwrap();
    let blocks = &slabs.blocks;
    assert_eq!(blocks.len(), 10);
    // isothermal at the wall's temperature in the mean; the energy of 800
    // spheres exchanged through one wall fluctuates by √(2/3N) = 2.9% over
    // hundreds of time units (a run of 3 × 10^4 wanders 0.96–1.05), so the
    // blocks' error is no error of T: it is held to the canonical spread,
    // and the theory takes the measured T
    let t = slabs.temperatures.iter().sum::<f64>() / 10.0;
    eprintln!("hydrostatics: T = {t:.5}");
    assert!((t - 1.0).abs() < 3.0 * (2.0 / (3.0 * 800.0_f64)).sqrt(), "T = {t}");
    let (first, last) = (3usize, 23usize);
    let mean = |k: usize| blocks.iter().map(|b| b[k]).sum::<f64>() / blocks.len() as f64;
    let error = |k: usize| standard_error(&blocks.iter().map(|b| b[k]).collect::<Vec<_>>());
    // the measured amount above 3σ, in units of φ·σ
    let above: f64 = (first..height as usize).map(mean).sum();
    let g = g / t;
    let amount = |start: f64| lda_profile(start, first as f64, height - 0.5, g).iter().sum::<f64>();
    let (mut lo, mut hi) = (1e-6, 0.6);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if amount(mid) < above { lo = mid } else { hi = mid }
    }
    let theory = lda_profile(0.5 * (lo + hi), first as f64, height - 0.5, g);
    let mut worst = 0.0f64;
    for k in first..last {
        let (md, e, lda) = (mean(k), error(k), theory[k - first]);
        let deviation = (md - lda).abs() / (3.0 * e + 0.02 * lda);
        eprintln!("y {k}-{}: φ {md:.5} ± {e:.5}, LDA {lda:.5} ({:+.2}%)", k + 1, 100.0 * (md / lda - 1.0));
        worst = worst.max(deviation);
    }
    assert!(worst < 1.0, "a slab lies {worst} tolerances from the LDA");
    assert!(s.ledger_error() < 1e-10);
}

/// The all-pairs audit measures what it says: two disks placed 1.25σ apart
/// across the periodic seam of a channel (x = 0.5 and x = W − 0.75), the
/// others far apart, give 1.25 (not W − 1.25, the distance without the
/// image).
#[test]
fn the_all_pairs_audit_finds_the_nearest_image() {
    use granconv_engine::DiskState;
    let mut p = cube(4, 0.1, 1.0, 1);
    (p.width, p.height, p.depth, p.periodic_y, p.gravity) = (20.0, 20.0, None, false, 0.0);
    let at = |x: f64, y: f64| DiskState { x, y, vx: 0.1, vy: 0.0 };
    let states = [at(0.5, 5.0), at(19.25, 5.0), at(10.0, 15.0), at(5.0, 12.0)];
    let s = Simulation::from_disk_states(p, Monodisperse, &states).unwrap();
    assert!((s.min_distance_all_pairs() - 1.25).abs() < 1e-12, "{}", s.min_distance_all_pairs());
}

/// FNV-1a of 64-bit words.
fn fnv(words: impl IntoIterator<Item = u64>) -> u64 {
    words.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, w| {
        w.to_le_bytes().iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
    })
}

/// The fingerprint of a 3D trajectory, as the repository keeps for 2D
/// runs (tests/fingerprints): an inelastic cube of 1000 spheres (α = 0.95)
/// after 10^5 collisions, every bit of its time, counters and states. A change
/// that alters 3D trajectories must update this value on purpose, in its
/// commit, and say so.
#[test]
fn a_cube_of_inelastic_spheres_keeps_its_fingerprint() {
    let mut s = spheres(cube(1000, 0.3, 0.95, 21));
    s.run(Stop::PairCollisions(100_000), &mut ()).unwrap();
    let t = s.time();
    let mut states: Vec<(u32, [f64; 6])> = (0..s.n())
        .map(|i| {
            let a = s.state_at(i, t);
            let (z, vz) = s.depth_at(i, t);
            (s.disk_id(i), [a.x, a.y, z, a.vx, a.vy, vz])
        })
        .collect();
    states.sort_unstable_by_key(|s| s.0);
    let c = s.counters();
    let words = [t.to_bits(), c.events, c.pair_collisions, c.shell_rebuilds, c.dissipated.value().to_bits()]
        .into_iter()
        .chain(states.iter().flat_map(|(_, v)| v.map(f64::to_bits)));
    let print = fnv(words);
    assert_eq!(print, 0x6fb6_f58d_6a1b_cac5, "3D fingerprint {print:#018x}");
}

/// Given positions and velocities of spheres: a running box's state read
/// back (`disk_states`, `depth_states`) starts a simulation holding exactly
/// those numbers; two spheres on one x-y spot but apart in z are no
/// overlap, two that touch through the periodic depth are; z outside the
/// depth walls and a non-finite v_z are refused naming the sphere.
#[test]
fn given_sphere_states_are_taken_bit_for_bit_and_checked_in_three_dimensions() {
    use granconv_engine::{DiskState, InitError};
    let box_of = |n: usize, walls: SideWalls| Params {
        n,
        width: 12.0,
        height: 12.0,
        gravity: 0.05,
        restitution: 0.9,
        bottom: HorizontalWall::Thermal,
        top: HorizontalWall::Elastic,
        sides: SideWalls::Elastic,
        wall_temperature: 1.0,
        pair_collisions: true,
        shell: 0.3,
        seed: 4,
        tc: 0.0,
        depth: Some(DepthBox { length: 6.0, walls }),
        periodic_y: false,
    };
    let mut s = spheres(box_of(300, SideWalls::Elastic));
    s.run(Stop::PairCollisions(5_000), &mut ()).unwrap();
    let (xy, z) = (s.disk_states(), s.depth_states());
    let t =
        Simulation::<Monodisperse, Three>::from_states(box_of(300, SideWalls::Elastic), Monodisperse, &xy, &z).unwrap();
    assert_eq!(t.disk_states(), xy);
    assert_eq!(t.depth_states(), z);
    let at = |x: f64, y: f64| DiskState { x, y, vx: 0.1, vy: 0.0 };
    let two = |walls, depth: [(f64, f64); 2]| {
        Simulation::<Monodisperse, Three>::from_states(
            box_of(2, walls),
            Monodisperse,
            &[at(5.0, 5.0), at(5.0, 5.0)],
            &depth,
        )
    };
    assert!(two(SideWalls::Elastic, [(1.0, 0.0), (2.5, 0.0)]).is_ok());
    assert!(matches!(two(SideWalls::Elastic, [(1.0, 0.0), (1.9, 0.0)]), Err(InitError::Overlap { a: 0, b: 1, .. })));
    assert!(matches!(two(SideWalls::Periodic, [(0.2, 0.0), (5.6, 0.0)]), Err(InitError::Overlap { .. })));
    assert!(matches!(two(SideWalls::Elastic, [(1.0, 0.0), (5.8, 0.0)]), Err(InitError::OutsideDepth { id: 1, .. })));
    assert!(matches!(two(SideWalls::Elastic, [(1.0, f64::NAN), (3.0, 0.0)]), Err(InitError::NotFinite { id: 0 })));
    // periodic: z wraps into [0, D)
    let w = two(SideWalls::Periodic, [(-1.0, 0.0), (2.5, 0.0)]).unwrap();
    let zs: Vec<f64> = w.depth_states().iter().map(|d| d.0).collect();
    assert!(zs.contains(&5.0) && zs.contains(&2.5), "{zs:?}");
}
