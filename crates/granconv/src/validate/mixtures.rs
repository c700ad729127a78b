//! The checks of mixtures and rough disks (VALIDATION.md §15–19): each
//! builds its system from a config with `[[species]]` and
//! `[collisions]` keys (the same path as `granconv run`) and compares with
//! the kinetic theory of `kinetic.rs`.

use super::checks::{figure, least_squares_slope, line, points, sets};
use super::kinetic::{self, Component, RoughCooling};
use super::{Level, Outcome, Row};
use crate::engine::{
    Dim, DiskState, Grain, Mixture, Observer, ParticleKind, Roughness, Simulation, SpinData, Stop, Three, WallSpin,
};
use crate::io::config::Config;
use crate::observe::stats::block_mean_error;
use crate::species::Table;
use plotters::style::{BLACK, BLUE, RED, RGBColor};

const GREEN: RGBColor = RGBColor(0, 140, 70);

/// A simulation of the config text (with `sets` on top) on the mixture kind.
fn mixture_sim(text: &str, sets: &[String]) -> (Simulation<Mixture>, Config) {
    let config = Config::from_toml(text, "validate", sets).expect("validation configs are valid");
    let table = Table::of(&config).expect("a mixture or rough disks");
    let sim =
        Simulation::with_kind(config.resolve().params, table.mixture()).expect("validation systems can be placed");
    (sim, config)
}

/// Species a (σ = 1, m = 1) and b of a binary mixture, as the theory sees them.
fn binary_components(xb: f64, db: f64, mb: f64) -> [Component; 2] {
    [Component { fraction: 1.0 - xb, diameter: 1.0, mass: 1.0 }, Component { fraction: xb, diameter: db, mass: mb }]
}

/// Binary mixture config text: species "a" and "b".
fn binary(n: usize, phi: f64, xb: f64, db: f64, mb: f64) -> String {
    format!(
        "[system]\nn = {n}\narea_fraction = {phi}\n[[species]]\nname = \"a\"\nfraction = {}\n[[species]]\nname = \"b\"\nfraction = {xb}\ndiameter = {db}\nmass = {mb}\n",
        1.0 - xb
    )
}

/// T_tr and T_rot of each species and of the gas at uniform times, with the
/// clock c = 2 · pair collisions / N.
#[derive(Default)]
struct Temperatures {
    /// (c, T_tr, T_rot, [T_tr of each species])
    rows: Vec<(f64, f64, f64, Vec<f64>)>,
    /// The cumulants of the whole gas at each sample (one species of
    /// equal disks): a20 = ⟨v⁴⟩/(2⟨v²⟩²) − 1, a02 = ⟨ω⁴⟩/(3⟨ω²⟩²) − 1,
    /// a11 = ⟨v²ω²⟩/(⟨v²⟩⟨ω²⟩) − 1 (all zero for a Maxwellian with
    /// independent Gaussian spins).
    cumulants: Vec<[f64; 3]>,
}

impl<K: ParticleKind, D: Dim> Observer<K, D> for Temperatures {
    fn sample(&mut self, sim: &Simulation<K, D>, time: f64) {
        let s = sim.kind().species_count();
        let (mut e, mut count) = (vec![0.0; s], vec![0usize; s]);
        let mut rot = 0.0;
        let (mut v2, mut v4, mut w2, mut w4, mut vw) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..sim.n() {
            let st = sim.state_at(i, time);
            let vz = sim.depth_at(i, time).1;
            let k = sim.kind().species(i);
            let speed2 = st.vx * st.vx + st.vy * st.vy + vz * vz;
            e[k] += sim.kind().mass(i) * speed2;
            count[k] += 1;
            let spin2: f64 = sim.spin_vector(i).iter().map(|w| w * w).sum();
            rot += sim.moment_of_inertia(i) * spin2;
            v2 += speed2;
            v4 += speed2 * speed2;
            w2 += spin2;
            w4 += spin2 * spin2;
            vw += speed2 * spin2;
        }
        // d translational and r rotational degrees of freedom: for Gaussian
        // components ⟨v⁴⟩ = (1 + 2/d) ⟨v²⟩², ⟨ω⁴⟩ = (1 + 2/r) ⟨ω²⟩²
        let (d, r) = (D::D as f64, <D::Spin as SpinData>::ROTATIONS as f64);
        let n = sim.n() as f64;
        let (v2, v4, w2, w4, vw) = (v2 / n, v4 / n, w2 / n, w4 / n, vw / n);
        self.cumulants.push([
            v4 / ((1.0 + 2.0 / d) * v2 * v2) - 1.0,
            w4 / ((1.0 + 2.0 / r) * w2 * w2) - 1.0,
            vw / (v2 * w2) - 1.0,
        ]);
        let c = 2.0 * sim.counters().pair_collisions as f64 / n;
        let per: Vec<f64> = e.iter().zip(&count).map(|(e, &k)| e / (d * k.max(1) as f64)).collect();
        self.rows.push((c, e.iter().sum::<f64>() / (d * n), rot / (r * n), per));
    }
}

/// Check 15: rough disks keep the identities: elastic and perfectly rough
/// (r = 1, β = 1) conserve translational + rotational energy; inelastic
/// and rough the ledger stays closed with Σ p_x exactly zero in a
/// channel; smooth (β = −1) the mixture kind of one unit species gives the
/// monodisperse trajectory bit for bit.
pub fn rough_identities(level: Level) -> Outcome {
    let n = level.pick(600, 2300);
    let collisions: u64 = level.pick(400_000, 10_000_000);
    let text = binary(n, 0.15, 0.2, 2.0, 4.0);
    let (mut elastic, _) = mixture_sim(
        &text,
        &sets(&["collisions.q=0", "collisions.tangential=1", "walls.bottom=elastic", "system.froude=1"]),
    );
    let e0 = elastic.total_energy();
    let (mut worst, mut drift) = (0.0f64, vec![]);
    let rot0 = elastic.rotational_energy();
    for k in 1..=20 {
        elastic.run(Stop::PairCollisions(collisions * k / 20), &mut ()).expect("runs");
        let d = (elastic.total_energy() - e0) / e0;
        worst = worst.max(d.abs());
        drift.push((elastic.counters().pair_collisions as f64, d));
    }
    let exchanged = (elastic.rotational_energy() - rot0).abs() / e0;
    let (mut channel, _) =
        mixture_sim(&text, &sets(&["collisions.qn=20", "collisions.tangential=0.3", "walls.sides=periodic"]));
    let (mut ledger, mut momentum) = (0.0f64, 0i128);
    for k in 1..=20 {
        channel.run(Stop::PairCollisions(collisions * k / 20), &mut ()).expect("runs");
        ledger = ledger.max(channel.ledger_error());
        momentum = momentum.max(channel.momentum_x_exact().abs());
    }
    // one unit smooth species on the mixture kind against the zero-sized kind
    let mono = Config::from_toml("[system]\nn = 500\n", "validate", &[]).expect("valid");
    let mut a = Simulation::new(mono.resolve().params).expect("placed");
    let one = Config::from_toml("[system]\nn = 500\n[[species]]\nname = \"disks\"\n", "validate", &[]).expect("valid");
    let mut b =
        Simulation::with_kind(one.resolve().params, Table::of(&one).expect("species").mixture()).expect("placed");
    a.run(Stop::PairCollisions(collisions / 4), &mut ()).expect("runs");
    b.run(Stop::PairCollisions(collisions / 4), &mut ()).expect("runs");
    let bits = |s: &DiskState| [s.x, s.y, s.vx, s.vy].map(f64::to_bits);
    let differing = a.disk_states().iter().zip(b.disk_states()).filter(|(p, q)| bits(p) != bits(q)).count();
    Outcome {
        rows: vec![
            Row::new(
                "rough-identities",
                &format!("r = 1, β = 1: max |ΔE/E| over {collisions} collisions (E with I ω²/2)"),
                0.0,
                worst,
                f64::NAN,
                1e-10,
            ),
            Row::at_least(
                "rough-identities",
                "r = 1, β = 1: |ΔE_rot|/E exchanged (the spins take part)",
                1e-3,
                exchanged,
            ),
            Row::new(
                "rough-identities",
                "qN = 20, β = 0.3, thermal base: max ledger error",
                0.0,
                ledger,
                f64::NAN,
                1e-10,
            ),
            Row::new(
                "rough-identities",
                "channel, masses 1 and 4: max |Σ p_x| (engine units, exact)",
                0.0,
                momentum as f64,
                f64::NAN,
                0.0,
            ),
            Row::new(
                "rough-identities",
                "one smooth unit species as a mixture: disks differing from the monodisperse run",
                0.0,
                differing as f64,
                f64::NAN,
                0.0,
            ),
        ],
        figure: figure(
            "rough-identities",
            "Elastic, perfectly rough binary mixture in a closed box",
            "pair collisions",
            "(E(t) − E(0)) / E(0)",
            vec![points("measured", drift, BLUE)],
        ),
    }
}

/// One freely cooling run: samples about every quarter collision per
/// particle (the interval stretched as the gas cools, t ∝ 1/√T) up to
/// `until` collisions per particle.
fn cool<K: ParticleKind, D: Dim>(sim: &mut Simulation<K, D>, until: f64) -> Temperatures {
    let n = sim.n() as f64;
    let density = n / sim.params().volume();
    // the dilute collision frequency of unit particles at T = 1:
    // 2 n σ √π (disks), 4 n σ² √π (spheres)
    let omega0 = if D::THREE { 4.0 } else { 2.0 } * density * std::f64::consts::PI.sqrt();
    let mut temps = Temperatures::default();
    let mut interval = 0.25 / omega0;
    let steps = (2.0 * until).round() as usize;
    for step in 1..=steps {
        sim.set_sample_interval(interval);
        sim.run(Stop::PairCollisions((step as f64 * 0.5 * n / 2.0) as u64), &mut temps).expect("runs");
        if let Some(last) = temps.rows.last() {
            interval = 0.25 / (omega0 * last.1.sqrt());
        }
    }
    temps
}

/// Mean and standard error over independent runs.
fn over_runs(values: &[f64]) -> (f64, f64) {
    let m = values.len() as f64;
    let mean = values.iter().sum::<f64>() / m;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0);
    (mean, (var / m).sqrt())
}

/// Check 16: the homogeneous cooling of rough disks (r = 0.9, κ = 1/2,
/// β = −0.5, 0, 0.5, no gravity, φ = 0.05) against the two-temperature
/// theory: T_rot/T_tr and T_tr over c ∈ [10, 20] collisions per particle,
/// relative to the theory started from each run's first sample. 500 disks:
/// the box is 16 mean free paths wide, below the shear instability's
/// length at r = 0.9, so the gas stays homogeneous.
pub fn rough_cooling(level: Level) -> Outcome {
    let (n, r, kappa) = (500, 0.9, 0.5);
    let build = |beta: f64, seed: u64| {
        let text = format!(
            "[system]\nn = {n}\narea_fraction = 0.05\nfroude = 0\n[walls]\nbottom = \"elastic\"\nsides = \"periodic\"\n[collisions]\nq = {}\ntangential = {beta}\ninertia = {kappa}\n",
            (1.0 - r) / 2.0
        );
        mixture_sim(&text, &sets(&[&format!("run.seed={seed}")])).0
    };
    let title = "Rough disks cooling freely, r = 0.9, κ = 1/2";
    two_temperature_cooling(level, "rough-cooling", title, n, |beta| RoughCooling::new(r, beta, kappa), build)
}

/// Check 22: Huthmann & Zippelius's own case, rough spheres cooling freely
/// (PRE 56, R6275 (1997)): r = 0.9, solid spheres (κ = 2/5), β = −0.5, 0,
/// 0.5, φ = 0.05 in a periodic cube, the same rows as check 16 against
/// the theory in d = 3 (VALIDATION.md §22). 1000 spheres: the cube is 10
/// mean free paths wide, below the clustering length at r = 0.9.
pub fn rough_spheres_cooling(level: Level) -> Outcome {
    let (n, r, kappa) = (1000, 0.9, 0.4);
    let build = |beta: f64, seed: u64| {
        let params = crate::engine::Params { restitution: r, seed, ..crate::engine::Params::periodic_cube(n, 0.05) };
        let kind = Mixture {
            grains: vec![Grain::new(1.0, 1.0, 0); n],
            species: 1,
            pair_restitution: None,
            roughness: Some(Roughness { tangential: beta, inertia: kappa, wall_spin: WallSpin::Keep }),
        };
        Simulation::<Mixture, Three>::build(params, kind).expect("validation systems can be placed")
    };
    let title = "Rough spheres cooling freely, r = 0.9, κ = 2/5";
    let theory = |beta| RoughCooling::in_dimensions(r, beta, kappa, 3);
    two_temperature_cooling(level, "spheres-rough-cooling", title, n, theory, build)
}

/// The rows of checks 16 and 22: for β = −0.5, 0, 0.5, runs built by
/// `build(β, seed)` cool to c = 20; their T_rot/T_tr and d ln T_tr/dc over
/// c ∈ [10, 20] against the two-temperature theory (`theory(β)`), and the long-time ratio where the
/// transient has died out.
fn two_temperature_cooling<D: Dim>(
    level: Level,
    name: &str,
    title: &str,
    n: usize,
    theory: impl Fn(f64) -> RoughCooling,
    build: impl Fn(f64, u64) -> Simulation<Mixture, D>,
) -> Outcome {
    let seeds = level.pick(8, 40);
    let mut rows = vec![];
    let mut series = vec![];
    let colours = [BLUE, RED, GREEN];
    for (k, beta) in [-0.5, 0.0, 0.5].into_iter().enumerate() {
        let h = theory(beta);
        let (mut ratio_runs, mut plain_runs, mut rate_runs) = (vec![], vec![], vec![]);
        let (mut cumulant_sum, mut cumulant_means) = (vec![], vec![vec![], vec![], vec![]]);
        let mut curve = vec![];
        let mut theory_curve = vec![];
        for seed in 1..=seeds {
            let mut sim = build(beta, seed);
            let temps = cool(&mut sim, 20.0);
            let first = &temps.rows[0];
            let (mut ratio, mut plain) = (vec![], vec![]);
            for (row, a) in temps.rows.iter().zip(&temps.cumulants) {
                if row.0 >= 10.0 {
                    cumulant_sum.push(a.iter().map(|x| x.abs()).sum::<f64>());
                    for (acc, x) in cumulant_means.iter_mut().zip(a) {
                        acc.push(*x);
                    }
                }
            }
            // d ln T_tr / dc over [10, 20]: measured, and the theory's from the state at c = 10
            let window: Vec<&(f64, f64, f64, Vec<f64>)> = temps.rows.iter().filter(|row| row.0 >= 10.0).collect();
            let pts: Vec<(f64, f64)> = window.iter().map(|row| (row.0, row.1.ln())).collect();
            let w0 = window[0];
            let theory_pts: Vec<(f64, f64)> =
                window.iter().map(|row| (row.0, h.evolve(w0.1, w0.2, row.0 - w0.0).0.ln())).collect();
            rate_runs.push(least_squares_slope(&pts) / least_squares_slope(&theory_pts));
            for row in &temps.rows {
                let (a, b) = h.evolve(first.1, first.2, row.0 - first.0);
                if row.0 >= 10.0 {
                    ratio.push((row.2 / row.1) / (b / a));
                    plain.push(row.2 / row.1);
                }
                if seed == 1 {
                    curve.push((row.0, row.2 / row.1));
                    theory_curve.push((row.0, b / a));
                }
            }
            ratio_runs.push(ratio.iter().sum::<f64>() / ratio.len() as f64);
            plain_runs.push(plain.iter().sum::<f64>() / plain.len() as f64);
        }
        let (ratio, ratio_err) = over_runs(&ratio_runs);
        let (rate, rate_err) = over_runs(&rate_runs);
        let (plain, plain_err) = over_runs(&plain_runs);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let a = [mean(&cumulant_means[0]), mean(&cumulant_means[1]), mean(&cumulant_means[2])];
        // the theory closes its equations with Maxwellian velocities and
        // Gaussian spins, uncorrelated: its own error is of first order in
        // the cumulants a20, a02, a11 the runs measure (reported beside
        // each row); the tolerance is the 3% asked of it plus 3σ
        let cumulants = format!("a20 = {:.3}, a02 = {:.3}, a11 = {:.3}", a[0], a[1], a[2]);
        rows.push(Row::new(
            name,
            &format!("β = {beta}: (T_rot/T_tr) / theory, c ∈ [10, 20] ({seeds} runs of {n}; {cumulants})"),
            1.0,
            ratio,
            ratio_err,
            0.03 + 3.0 * ratio_err,
        ));
        rows.push(Row::new(
            name,
            &format!("β = {beta}: d ln T_tr/dc measured / theory, c ∈ [10, 20]"),
            1.0,
            rate,
            rate_err,
            0.03 + 3.0 * rate_err,
        ));
        // the long-time ratio itself, where the transient (the gap of M's
        // eigenvalues) has died out by c = 10
        let [[m11, m12], [m21, m22]] = h.m;
        let gap = ((m11 - m22) * (m11 - m22) + 4.0 * m12 * m21).sqrt();
        if (-gap * 10.0).exp() < 0.05 {
            rows.push(Row::new(
                name,
                &format!("β = {beta}: long-time T_rot/T_tr, c ∈ [10, 20]"),
                h.ratio(),
                plain,
                plain_err,
                0.03 * h.ratio() + 3.0 * plain_err,
            ));
        }
        series.push(points(&format!("β = {beta} (seed 1)"), curve.into_iter().step_by(4).collect(), colours[k]));
        series.push(line(&format!("theory, β = {beta}"), theory_curve, colours[k]));
    }
    Outcome { rows, figure: figure(name, title, "collisions per particle c", "T_rot / T_tr", series) }
}

/// Check 17: an elastic binary mixture at equilibrium (no gravity): equal
/// species temperatures, and each species pair's collision rate against
/// Enskog's with the Jenkins–Mancini contact values.
pub fn mixture_collisions(level: Level) -> Outcome {
    let n = level.pick(3000, 12000);
    let collisions: u64 = level.pick(1_500_000, 20_000_000);
    let (xb, db, mb, phi) = (0.3, 2.0, 4.0, 0.15);
    let text = binary(n, phi, xb, db, mb);
    let (mut sim, config) = mixture_sim(
        &text,
        &sets(&["collisions.q=0", "system.froude=0", "walls.bottom=elastic", "walls.sides=periodic"]),
    );
    // lose the lattice-free start
    sim.run(Stop::PairCollisions(10 * n as u64), &mut ()).expect("runs");
    let t = sim.kinetic_temperature();
    let start = (sim.time(), sim.species_pair_collisions().to_vec());
    sim.set_sample_interval(0.5);
    let mut temps = Temperatures::default();
    sim.run(Stop::PairCollisions(sim.counters().pair_collisions + collisions), &mut temps).expect("runs");
    let elapsed = sim.time() - start.0;
    let counts: Vec<u64> = sim.species_pair_collisions().iter().zip(&start.1).map(|(a, b)| a - b).collect();
    let (w, l) = (sim.params().width, sim.params().height);
    let c = binary_components(xb, db, mb);
    let numbers: Vec<f64> = Table::of(&config).expect("species").species.iter().map(|s| s.count as f64).collect();
    // a centre is at least a radius from the walls: the area it can be in
    let area = |k: usize| w * (l - c[k].diameter);
    let density = [numbers[0] / area(0), numbers[1] / area(1)];
    let phi_bulk: f64 = (0..2).map(|k| density[k] * std::f64::consts::PI * c[k].diameter.powi(2) / 4.0).sum();
    let mut rows = vec![];
    let ratios: Vec<f64> = temps.rows.iter().map(|r| r.3[0] / r.3[1]).collect();
    let (ratio, err) = block_mean_error(&ratios);
    rows.push(Row::new("mixture-collisions", "T_a / T_b at equilibrium", 1.0, ratio, err, 3.0 * err));
    let mut bars = vec![];
    for (k, (i, j, name)) in [(0, 0, "a–a"), (0, 1, "a–b"), (1, 1, "b–b")].into_iter().enumerate() {
        let chi = kinetic::contact_value(phi_bulk, &c, i, j);
        // the pair's centres meet where both can be: a strip of height L − max(σ_i, σ_j)
        let reach = w * (l - c[i].diameter.max(c[j].diameter));
        let expected = kinetic::equilibrium_collision_rate(&density, &c, chi, i, j, t) * reach;
        let measured = counts[i * 2 + j] as f64 / elapsed;
        let err = measured / (counts[i * 2 + j] as f64).sqrt();
        rows.push(Row::new(
            "mixture-collisions",
            &format!("{name} collisions per unit time (box), χ = {chi:.4}"),
            expected,
            measured,
            err,
            0.03 * expected,
        ));
        bars.push((k as f64, measured / expected));
    }
    Outcome {
        rows,
        figure: figure(
            "mixture-collisions",
            &format!("Elastic mixture, φ = {phi}, x_b = {xb}, σ_b = {db}, m_b = {mb}: rate / Enskog"),
            "pair (0: a–a, 1: a–b, 2: b–b)",
            "measured / Enskog",
            vec![
                points("measured / Enskog–Jenkins–Mancini", bars, BLUE),
                line("1", vec![(0.0, 1.0), (2.0, 1.0)], BLACK),
            ],
        ),
    }
}

/// Check 18: an inelastic binary mixture cooling freely (r = 0.9 for every
/// pair, x_b = 1/2, σ_b = 1.5, m_b = 3, φ = 0.1): the temperature ratio
/// against Garzó & Dufty's homogeneous cooling state.
pub fn mixture_cooling(level: Level) -> Outcome {
    let n = level.pick(3000, 12000);
    let (xb, db, mb, phi, r) = (0.5, 1.5, 3.0, 0.1, 0.9);
    let text = binary(n, phi, xb, db, mb);
    let (mut sim, _) = mixture_sim(
        &text,
        &sets(&[
            &format!("collisions.q={}", (1.0 - r) / 2.0),
            "system.froude=0",
            "walls.bottom=elastic",
            "walls.sides=periodic",
        ]),
    );
    let temps = cool(&mut sim, 30.0);
    let c = binary_components(xb, db, mb);
    let (w, l) = (sim.params().width, sim.params().height);
    let counts = [n as f64 * (1.0 - xb), n as f64 * xb];
    let density = [counts[0] / (w * (l - 1.0)), counts[1] / (w * (l - db))];
    let phi_bulk = kinetic::area_fraction(density[0] + density[1], &c);
    let chi: Vec<Vec<f64>> =
        (0..2).map(|i| (0..2).map(|j| kinetic::contact_value(phi_bulk, &c, i, j)).collect()).collect();
    let alpha = vec![vec![r; 2]; 2];
    let expected = kinetic::hcs_temperature_ratio(&density, &c, &chi, &alpha);
    let late: Vec<f64> = temps.rows.iter().filter(|row| row.0 >= 5.0).map(|row| row.3[0] / row.3[1]).collect();
    let (ratio, err) = block_mean_error(&late);
    Outcome {
        rows: vec![Row::new(
            "mixture-cooling",
            &format!("T_a/T_b for c ≥ 5 (r = {r}, x_b = {xb}, σ_b = {db}, m_b = {mb}, φ = {phi})"),
            expected,
            ratio,
            err,
            0.03 * expected,
        )],
        figure: figure(
            "mixture-cooling",
            "Binary mixture cooling freely: T_a / T_b",
            "collisions per particle c",
            "T_a / T_b",
            vec![
                points(
                    "measured",
                    temps.rows.iter().step_by(4).map(|row| (row.0, row.3[0] / row.3[1])).collect(),
                    BLUE,
                ),
                line("Garzó–Dufty (Maxwellian)", vec![(0.0, expected), (30.0, expected)], BLACK),
            ],
        ),
    }
}

/// Per-species height histograms over blocks of samples.
struct Heights {
    bins: usize,
    height: f64,
    blocks: Vec<Vec<Vec<f64>>>,
    current: Vec<Vec<f64>>,
    samples: usize,
    per_block: usize,
}

impl<K: ParticleKind> Observer<K> for Heights {
    fn sample(&mut self, sim: &Simulation<K>, time: f64) {
        for i in 0..sim.n() {
            let y = sim.state_at(i, time).y;
            let b = ((y / self.height * self.bins as f64) as usize).min(self.bins - 1);
            self.current[sim.kind().species(i)][b] += 1.0;
        }
        self.samples += 1;
        if self.samples.is_multiple_of(self.per_block) {
            let s = self.current.len();
            let block = std::mem::replace(&mut self.current, vec![vec![0.0; self.bins]; s]);
            self.blocks
                .push(block.into_iter().map(|h| h.into_iter().map(|v| v / self.per_block as f64).collect()).collect());
        }
    }
}

/// Check 19: an elastic binary mixture on a thermal base under gravity
/// (x_b = 0.2, σ_b = 2, m_b = 4, Fr = 0.5, φ = 0.1): each species' density
/// profile against the equilibrium of scaled-particle theory (local
/// density approximation), by χ² over the bins away from the walls.
pub fn mixture_hydrostatics(level: Level) -> Outcome {
    let n = level.pick(600, 2400);
    let (xb, db, mb, phi, fr) = (0.2, 2.0, 4.0, 0.1, 0.5);
    let text = binary(n, phi, xb, db, mb);
    let (mut sim, config) = mixture_sim(&text, &sets(&["collisions.q=0", &format!("system.froude={fr}")]));
    let (w, l, g) = (sim.params().width, sim.params().height, sim.params().gravity);
    // equilibrate: the thermal base sets T = 1 everywhere, and the heavy
    // species sinks (its drift D m g/T crosses the box in ~10³ time units)
    sim.run(Stop::PairCollisions(500 * n as u64), &mut ()).expect("runs");
    let bins = 30;
    // blocks longer than the time a density fluctuation takes to relax
    // over a scale height, so that they are independent
    let per_block = 1000;
    let blocks = level.pick(20, 40);
    let mut heights =
        Heights { bins, height: l, blocks: vec![], current: vec![vec![0.0; bins]; 2], samples: 0, per_block };
    sim.set_sample_interval(1.0);
    while heights.blocks.len() < blocks {
        let t = sim.time() + 50.0;
        sim.run(Stop::Time(t), &mut heights).expect("runs");
    }
    let table = Table::of(&config).expect("species");
    let counts: Vec<f64> = table.species.iter().map(|s| s.count as f64).collect();
    let c = binary_components(xb, db, mb);
    // theory on a fine grid, averaged into the bins
    let fine = 20;
    let profile = kinetic::equilibrium_profiles(&c, &counts, w, l, g, 1.0, bins * fine);
    let dy = l / bins as f64;
    let mut rows = vec![];
    let mut series = vec![];
    for (k, colour) in [(0usize, BLUE), (1usize, RED)] {
        let (mut chi2, mut dof) = (0.0, 0usize);
        let (mut measured, mut theory) = (vec![], vec![]);
        for b in 0..bins {
            let values: Vec<f64> = heights.blocks.iter().map(|blk| blk[k][b] / (w * dy)).collect();
            let (mean, err) = block_mean_error(&values);
            let expected: f64 = (0..fine).map(|f| profile[b * fine + f][k]).sum::<f64>() / fine as f64;
            let y = (b as f64 + 0.5) * dy;
            measured.push((y, mean));
            theory.push((y, expected));
            // the bulk: two largest diameters from either wall
            if y > 2.0 * db && y < l - 2.0 * db && err > 0.0 {
                chi2 += ((mean - expected) / err).powi(2);
                dof += 1;
            }
        }
        let name = if k == 0 { "a (σ = 1, m = 1)" } else { "b (σ = 2, m = 4)" };
        let reduced = chi2 / dof as f64;
        // the χ² of `dof` normal deviates: mean 1, standard deviation √(2/dof)
        rows.push(Row::new(
            "mixture-hydrostatics",
            &format!("species {name}: χ² / dof of n(y) over {dof} bulk bins"),
            1.0,
            reduced,
            f64::NAN,
            3.0 * (2.0 / dof as f64).sqrt(),
        ));
        series.push(points(&format!("{name} measured"), measured, colour));
        series.push(line(&format!("{name}: scaled-particle theory"), theory, colour));
    }
    Outcome {
        rows,
        figure: figure(
            "mixture-hydrostatics",
            &format!("Elastic mixture on a thermal base, Fr = {fr}, φ = {phi}: n_s(y)"),
            "y / σ",
            "n_s",
            series,
        ),
    }
}
