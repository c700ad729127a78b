//! `granconv run` on a mixture of rough disks: the species' files, the
//! snapshot columns OVITO reads, and one smooth unit species written out
//! giving the default run's results bit for bit.

mod common;
use common::{granconv, ok, refused_run, summary_without_timings};

const MIXTURE: &str = "[system]\nn = 500\n[collisions]\nqn = 10\ntangential = 0.0\n[run]\ncycle = 40\nwarmup_cycles = 1\ncycles = 2\n[measure]\nsnapshot_every = 1\n[[species]]\nname = \"small\"\nfraction = 0.9\n[[species]]\nname = \"large\"\nfraction = 0.1\ndiameter = 2.0\n";

#[test]
fn a_mixture_run_writes_its_species_and_snapshots_with_radius_type_and_spin() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("mix.toml");
    std::fs::write(&config, MIXTURE).unwrap();
    let out = tmp.path().join("run");
    ok(&granconv(&["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]));
    let s = summary_without_timings(&out);
    let species = s["mixture"]["species"].as_array().unwrap();
    assert_eq!(species.len(), 2);
    assert_eq!(species[1]["name"], "large");
    assert_eq!(species[1]["count"], 50);
    assert_eq!(species[1]["mass"], 4.0, "mass ∝ d² by default");
    assert!(s["mixture"]["rotational_temperature"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(out.join("species-profiles.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap() == "species,height,density,area_fraction,T,T_rot");
    assert_eq!(csv.lines().filter(|l| l.starts_with("large,")).count(), 20);
    for name in ["species-density.png", "species-profiles.png", "fields.vti"] {
        assert!(out.join(name).exists(), "{name}");
    }
    let vti = std::fs::read_to_string(out.join("fields.vti")).unwrap();
    assert!(vti.contains("Name=\"density_large\"") && vti.contains("Name=\"rotational_temperature\""));
    let mut npz = ndarray_npy::NpzReader::new(std::fs::File::open(out.join("fields.npz")).unwrap()).unwrap();
    let names = npz.names().unwrap();
    for name in ["density_small", "temperature_large", "rotational_temperature_large", "mass_density"] {
        assert!(names.iter().any(|n| n.starts_with(name)), "{name} in {names:?}");
    }
    let large: ndarray::Array2<f64> = npz.by_name("area_fraction_large").unwrap();
    let small: ndarray::Array2<f64> = npz.by_name("area_fraction_small").unwrap();
    let all: ndarray::Array2<f64> = npz.by_name("area_fraction").unwrap();
    assert!(large.iter().zip(&small).zip(&all).all(|((a, b), c)| (a + b - c).abs() < 1e-12));
    let dump = std::fs::read_to_string(out.join("snapshots.lammpstrj")).unwrap();
    assert!(dump.contains("ITEM: ATOMS id type x y z vx vy vz radius mass omegaz"));
    let rows: Vec<&str> = dump.lines().skip_while(|l| !l.starts_with("ITEM: ATOMS")).skip(1).take(500).collect();
    let big = rows.iter().filter(|r| r.split(' ').nth(1) == Some("2")).count();
    assert_eq!(big, 50);
    assert!(rows.iter().filter(|r| r.split(' ').nth(1) == Some("2")).all(|r| r.split(' ').nth(8) == Some("1")));
}

/// Rough spheres through `granconv run`: κ = 2/5 by default in 3D, the
/// spins 3-vectors written as `omegax omegay omegaz` (OVITO's names), the
/// rotational temperature over three degrees of freedom in the summary,
/// and the ledger closed with the spins' energy in it.
#[test]
fn a_run_of_rough_spheres_writes_three_spin_components_and_books_their_energy() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("rough.toml");
    let text = "[system]\ndimensions = 3\nn = 400\ndepth = 4\n[collisions]\nqn = 10\ntangential = 0.3\n[run]\ncycle = 20\nwarmup_cycles = 0\ncycles = 2\n[measure]\nsnapshot_every = 1\ngrid = [6, 6]\ncirculation_grid = [6, 6]\ncorrelation_grid = [3, 3]\n";
    std::fs::write(&config, text).unwrap();
    let out = tmp.path().join("run");
    ok(&granconv(&["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q", "--no-plots"]));
    let s = summary_without_timings(&out);
    assert_eq!(s["config"]["collisions"]["inertia"], 0.4, "a solid sphere's κ by default");
    let t_rot = s["mixture"]["rotational_temperature"].as_f64().unwrap();
    assert!(t_rot > 0.0, "{t_rot}");
    assert!(s["energy"]["ledger_error"].as_f64().unwrap() < 1e-9);
    let dump = std::fs::read_to_string(out.join("snapshots.lammpstrj")).unwrap();
    assert!(dump.contains("ITEM: ATOMS id type x y z vx vy vz radius mass omegax omegay omegaz"), "{}", &dump[..400]);
    let last = dump.rfind("ITEM: ATOMS").unwrap();
    let rows: Vec<Vec<f64>> =
        dump[last..].lines().skip(1).map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 400);
    // every component turns, and the last frame (the run's end) holds the
    // spins' energy the summary reports, Σ (I/2)|ω|² with I = 0.4 m R²
    for k in 10..13 {
        assert!(rows.iter().filter(|r| r[k] != 0.0).count() == 400, "column {k}");
    }
    let e: f64 = rows.iter().map(|r| 0.2 * r[9] * r[8] * r[8] * (r[10] * r[10] + r[11] * r[11] + r[12] * r[12])).sum();
    let want = s["mixture"]["rotational_energy"].as_f64().unwrap();
    assert!((e / want - 1.0).abs() < 1e-12, "{e} {want}");
    assert_eq!(s["mixture"]["species"][0]["name"], "spheres");
}

/// A rough run started from another rough run's snapshot (LAMMPS dump or
/// GSD) or folder (`--from`) takes its spins, not thermal ones: its initial
/// energy, the spins' included, is the source's final energy. Spins that do
/// not fit are refused with a message, exit 2, nothing written: a sphere's
/// given as a scalar (`omegaz` alone), a disk spinning about x, spins for
/// smooth particles.
#[test]
fn rough_runs_start_from_the_spins_of_a_snapshot_and_refuse_spins_that_do_not_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let energy = |dir: &std::path::Path, which: &str| summary_without_timings(dir)["energy"][which].as_f64().unwrap();
    let refused = |args: &[&str], message: &str| refused_run(&tmp.path().join("refused"), args, message);
    let base = "[collisions]\nqn = 10\ntangential = 0.3\n[run]\ncycle = 20\nwarmup_cycles = 0\ncycles = 2\n[measure]\nsnapshot_every = 1\ngrid = [6, 6]\ncirculation_grid = [6, 6]\ncorrelation_grid = [3, 3]\n";
    for (dims, system) in [(3, "[system]\ndimensions = 3\nn = 400\ndepth = 4\n"), (2, "[system]\nn = 400\n")] {
        let config = tmp.path().join(format!("rough{dims}.toml"));
        std::fs::write(&config, format!("{system}{base}")).unwrap();
        let c = config.to_str().unwrap();
        let source = tmp.path().join(format!("source{dims}"));
        ok(&granconv(&["run", c, "--out", source.to_str().unwrap(), "-q", "--no-plots"]));
        let (e_final, dump) = (energy(&source, "final"), source.join("snapshots.lammpstrj"));
        // from the dump's last frame and from the folder: the same energy
        // to round-off (a thermal redraw of the spins would miss by ~1%)
        for (k, from) in
            [["--initial", dump.to_str().unwrap()], ["--from", source.to_str().unwrap()]].iter().enumerate()
        {
            let out = tmp.path().join(format!("from{dims}-{k}"));
            ok(&granconv(&["run", c, "--out", out.to_str().unwrap(), "-q", "--no-plots", from[0], from[1]]));
            let e0 = energy(&out, "initial");
            assert!((e0 / e_final - 1.0).abs() < 1e-12, "{dims}D {}: {e0} against {e_final}", from[0]);
        }
        // GSD: float32 positions and velocities, float64 spins
        let gsd = tmp.path().join(format!("gsd{dims}"));
        let g = gsd.to_str().unwrap();
        ok(&granconv(&["run", c, "--out", g, "-q", "--no-plots", "--set", "measure.snapshot_format=gsd"]));
        let out = tmp.path().join(format!("from-gsd{dims}"));
        let frames = gsd.join("snapshots.gsd");
        ok(&granconv(&[
            "run",
            c,
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--no-plots",
            "--initial",
            frames.to_str().unwrap(),
        ]));
        let (e0, e1) = (energy(&out, "initial"), energy(&gsd, "final"));
        assert!((e0 / e1 - 1.0).abs() < 1e-6, "{dims}D GSD: {e0} against {e1}");
        // the same dump for smooth particles: refused, their spins would be lost
        let smooth = tmp.path().join(format!("smooth{dims}.toml"));
        std::fs::write(&smooth, format!("{system}{}", base.replace("tangential = 0.3\n", ""))).unwrap();
        refused(&[smooth.to_str().unwrap(), "--initial", dump.to_str().unwrap()], "this run's particles are smooth");
        // the last frame with its spin columns changed
        let text = std::fs::read_to_string(&dump).unwrap();
        let start = text.rfind("ITEM: TIMESTEP").unwrap();
        let (head, frame) = text[start..].split_at(text[start..].find("ITEM: ATOMS").unwrap());
        let mut lines: Vec<String> = frame.lines().map(String::from).collect();
        let edited = tmp.path().join(format!("edited{dims}.lammpstrj"));
        if dims == 3 {
            // a sphere's spin as a disk's scalar: `omegaz` alone
            lines[0] = lines[0].replace(" omegax omegay omegaz", " omegaz");
            for l in lines.iter_mut().skip(1) {
                let f: Vec<&str> = l.split(' ').collect();
                *l = [&f[..10], &f[12..]].concat().join(" ");
            }
            std::fs::write(&edited, format!("{head}{}\n", lines.join("\n"))).unwrap();
            refused(&[c, "--initial", edited.to_str().unwrap()], "spins given as scalars in 3D");
        } else {
            // a disk spinning about x
            lines[0] = lines[0].replace(" omegaz", " omegax omegay omegaz");
            for (k, l) in lines.iter_mut().skip(1).enumerate() {
                let f: Vec<&str> = l.split(' ').collect();
                let wx = if k == 7 { "0.5" } else { "0" };
                *l = [&f[..10], &[wx, "0"], &f[10..]].concat().join(" ");
            }
            std::fs::write(&edited, format!("{head}{}\n", lines.join("\n"))).unwrap();
            refused(&[c, "--initial", edited.to_str().unwrap()], "spins about x or y");
        }
    }
}

#[test]
fn one_smooth_unit_species_written_out_gives_the_default_results_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let base = "[system]\nn = 400\n[run]\ncycle = 40\nwarmup_cycles = 1\ncycles = 2\n";
    let (a, b) = (tmp.path().join("a.toml"), tmp.path().join("b.toml"));
    std::fs::write(&a, base).unwrap();
    std::fs::write(&b, format!("{base}[[species]]\nname = \"disks\"\n")).unwrap();
    let (ra, rb) = (tmp.path().join("ra"), tmp.path().join("rb"));
    ok(&granconv(&["run", a.to_str().unwrap(), "--out", ra.to_str().unwrap(), "-q", "--no-plots"]));
    ok(&granconv(&["run", b.to_str().unwrap(), "--out", rb.to_str().unwrap(), "-q", "--no-plots"]));
    let (sa, sb) = (summary_without_timings(&ra), summary_without_timings(&rb));
    for key in ["delta", "heat_flux_base", "circulation", "c_tot", "pair_collisions", "sim_time", "energy"] {
        assert_eq!(sa[key], sb[key], "{key}");
    }
    assert_eq!(std::fs::read(ra.join("profiles.csv")).unwrap(), std::fs::read(rb.join("profiles.csv")).unwrap());
}

#[test]
fn granconv_config_comments_the_species_keys() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("mix.toml");
    std::fs::write(&config, MIXTURE).unwrap();
    let out = granconv(&["config", config.to_str().unwrap()]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("[[species]]").count(), 2, "{text}");
    assert!(text.contains("fraction = 0.1") && text.contains("# number fraction"), "{text}");
    assert!(text.contains("tangential = 0.0") && text.contains("# rough disks or spheres: β"), "{text}");
}
