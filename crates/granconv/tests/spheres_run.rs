//! Runs of spheres (`system.dimensions = 3`) through the one run API: the
//! depth-averaged fields and the 3D grid book every sphere, the fluxes are
//! per unit area of the base, an elastic gas between two walls at one
//! temperature is at that temperature with three degrees of freedom, a
//! resumed run is the uninterrupted one bit for bit, and the 3D keys are
//! refused by name where they do not apply.

use granconv::Config;
use granconv::run::{Hooks, RunState, execute_with};

fn config(extra: &[&str]) -> Config {
    let mut sets: Vec<String> = [
        "system.dimensions=3",
        "system.n=600",
        "system.depth=4",
        "collisions.qn=10",
        "run.cycle=20",
        "run.warmup_cycles=0",
        "run.cycles=4",
        "measure.window_cycles=1",
        "measure.grid=[6, 6]",
        "measure.circulation_grid=[6, 6]",
        "measure.correlation_grid=[3, 3]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    sets.extend(extra.iter().map(|s| s.to_string()));
    Config::from_toml("", "test", &sets).unwrap()
}

fn hooks(progress: &mut dyn FnMut(granconv::run::Progress)) -> Hooks<'_> {
    Hooks { progress, snapshots: None, checkpoint: None, interrupt: None }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// Identities of the bookkeeping, each exact up to rounding: every sample
/// counts every sphere once (in the depth-averaged grid and in the 3D
/// grid), the densities are per unit volume, the 3D grid averaged over the
/// depth is the depth-averaged field, T = (T_x + T_y + T_z)/3, and the
/// base's heat flux per unit area times W D and each window's duration
/// adds up to the energy the base gave.
#[test]
fn a_quasi_2d_run_of_spheres_books_every_sphere_once_and_its_fluxes_per_unit_area() {
    let c = config(&[]);
    let r = execute_with(&c, None, hooks(&mut |_| {})).unwrap();
    let (s, m) = (&r.summary, &r.measurements);
    let n = 600.0;
    assert_eq!(s.depth, Some(4.0));
    assert!(s.energy.ledger_error < 1e-9, "{}", s.energy.ledger_error);
    assert!(s.min_distance > 1.0 - 1e-9, "{}", s.min_distance);
    let f = &m.fields;
    let (w, h, d) = (s.width, s.height, 4.0);
    assert!(close(w * h * d * s.config.system.volume_fraction(), n * std::f64::consts::PI / 6.0, 1e-12));
    let cells = f.grid.cells();
    assert!(close(f.mean_count.iter().sum::<f64>(), n, 1e-12));
    let cell_volume = f.grid.dx() * f.grid.dy() * d;
    assert!(close(f.number_density.iter().sum::<f64>() * cell_volume, n, 1e-12));
    // unit spheres: the volume fraction is π/6 of the number density
    for c in 0..cells {
        assert!(close(f.area_fraction[c], f.number_density[c] * std::f64::consts::PI / 6.0, 1e-12));
        if f.mean_count[c] > 0.0 {
            let mean = (f.temperature_x[c] + f.temperature_y[c] + f.temperature_z[c]) / 3.0;
            assert!(close(f.temperature[c], mean, 1e-12), "cell {c}");
        }
    }
    let v = m.volume.as_ref().expect("a 3D run has its 3D fields");
    assert_eq!((v.nx, v.ny), (6, 6));
    assert!(v.nz >= 1 && close(v.spacing[2] * v.nz as f64, d, 1e-12));
    assert!(close(v.mean_count.iter().sum::<f64>(), n, 1e-12));
    let (density, ux) = v.depth_average();
    for c in 0..cells {
        assert!(close(density[c], f.number_density[c], 1e-9), "cell {c}: {} {}", density[c], f.number_density[c]);
        if f.mean_count[c] > 0.0 {
            assert!((ux[c] - f.ux[c]).abs() < 1e-9, "cell {c}: {} {}", ux[c], f.ux[c]);
        }
    }
    // Q(0) per unit area of the base: Σ_w Q_w W D Δt_w = the energy given
    let mut before = 0.0;
    let mut given = 0.0;
    for win in &m.windows {
        given += win.heat_flux_base * w * d * (win.time - before);
        before = win.time;
    }
    assert!(close(given, s.energy.injected, 1e-9), "{given} {}", s.energy.injected);
}

/// Elastic spheres between a thermal base and a thermal lid at T = 1, no
/// gravity: the equilibrium at T = 1. The mean of 2E/3N at the ends of 40
/// windows of 20 collisions per sphere (nearly independent) is 1 within 4
/// of its standard errors; the sampled kinetic temperature Σ m v²/3N, its
/// average over many more states, too. Counting two degrees of freedom
/// would give 1.5.
#[test]
fn elastic_spheres_between_two_walls_at_one_temperature_are_at_it_with_three_degrees_of_freedom() {
    let c = config(&["collisions.qn=0", "walls.top=thermal", "system.froude=0", "run.cycles=40"]);
    let r = execute_with(&c, None, hooks(&mut |_| {})).unwrap();
    let t: Vec<f64> = r.measurements.windows.iter().map(|w| 2.0 * w.energy / (3.0 * 600.0)).collect();
    let mean = t.iter().sum::<f64>() / t.len() as f64;
    let var = t.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (t.len() - 1) as f64;
    let se = (var / t.len() as f64).sqrt();
    assert!((mean - 1.0).abs() < 4.0 * se, "T = {mean} ± {se}");
    assert!((r.summary.temperature - 1.0).abs() < 4.0 * se, "T = {} ± {se}", r.summary.temperature);
    // the profiles' components agree with each other within their spread
    let rows = r.measurements.fields.profiles();
    let tz: f64 = rows.iter().map(|p| p.temperature_z.unwrap()).sum::<f64>() / rows.len() as f64;
    let tx: f64 = rows.iter().map(|p| p.temperature_x).sum::<f64>() / rows.len() as f64;
    assert!((tz - tx).abs() < 0.05, "T_z {tz} T_x {tx}");
}

/// A 3D run resumed from a checkpoint taken half-way gives the
/// uninterrupted run's summary bit for bit: smooth spheres, and rough ones
/// (the checkpoint carries their 3-vector spins).
#[test]
fn a_3d_run_resumed_from_its_checkpoint_is_the_uninterrupted_run_bit_for_bit() {
    resumes_bit_for_bit(&[]);
    resumes_bit_for_bit(&["collisions.tangential=0.3"]);
}

fn resumes_bit_for_bit(extra: &[&str]) {
    let mut sets = vec!["run.checkpoint_every=2", "walls.depth=periodic", "system.depth=6"];
    sets.extend_from_slice(extra);
    let c = config(&sets);
    let whole = execute_with(&c, None, hooks(&mut |_| {})).unwrap();
    let mut saved: Option<RunState<'static>> = None;
    let mut save = |state: &RunState<'_>| -> std::io::Result<()> {
        if saved.is_none() {
            saved = Some(state.to_owned_state());
        }
        Ok(())
    };
    let mut progress = |_| {};
    let h = Hooks { progress: &mut progress, snapshots: None, checkpoint: Some(&mut save), interrupt: None };
    execute_with(&c, None, h).unwrap();
    let state = saved.expect("a checkpoint after 2 cycles");
    assert_eq!(state.next_cycle, 3);
    let resumed = execute_with(&c, Some(state), hooks(&mut |_| {})).unwrap();
    let strip = |s: &granconv::Summary| {
        let mut v = serde_json::to_value(s).unwrap();
        for k in ["cpu_seconds", "wall_seconds", "collisions_per_second"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert_eq!(strip(&whole.summary), strip(&resumed.summary));
    assert_eq!(whole.measurements.fields.temperature_z, resumed.measurements.fields.temperature_z);
    if !extra.is_empty() {
        let t_rot = whole.summary.mixture.as_ref().and_then(|m| m.rotational_temperature);
        assert!(t_rot.is_some_and(|t| t > 0.0), "{t_rot:?}");
    }
}

/// A checkpoint of disks does not resume a run of spheres: the error says
/// what each holds.
#[test]
fn a_checkpoint_of_the_other_dimension_is_refused() {
    let disks = Config::from_toml("", "test", &["system.n=200".into(), "run.cycles=1".into()]).unwrap();
    let mut saved: Option<RunState<'static>> = None;
    let mut save = |state: &RunState<'_>| -> std::io::Result<()> {
        saved = Some(state.to_owned_state());
        Ok(())
    };
    let mut progress = |_| {};
    let h = Hooks { progress: &mut progress, snapshots: None, checkpoint: Some(&mut save), interrupt: None };
    execute_with(&disks, None, h).unwrap();
    let e = execute_with(&config(&[]), saved, hooks(&mut |_| {})).err().expect("refused");
    let text = e.to_string();
    assert!(text.contains("unit disks (2D)") && text.contains("unit spheres (3D)"), "{text}");
}

/// Each bad combination of the dimension's keys is refused naming its key.
#[test]
fn the_dimensions_keys_are_refused_by_name_where_they_do_not_apply() {
    let cases: &[(&[&str], &str)] = &[
        (&["system.dimensions=4"], "system.dimensions"),
        (&["system.depth=5"], "system.depth"),
        (&["system.depth_ratio=1"], "system.depth_ratio"),
        (&["system.volume_fraction=0.2"], "system.volume_fraction"),
        (&["walls.depth=periodic"], "walls.depth"),
        (&["system.dimensions=3"], "system.depth"),
        (&["system.dimensions=3", "system.depth=5", "system.area_fraction=0.2"], "system.area_fraction"),
        (&["system.dimensions=3", "system.depth=5", "system.depth_ratio=1"], "system.depth"),
        (&["system.dimensions=3", "system.depth=0.5"], "system.depth"),
        (&["system.dimensions=3", "system.depth=-1"], "system.depth"),
        (&["system.dimensions=3", "system.depth=2", "walls.depth=periodic"], "walls.depth"),
        (&["system.dimensions=3", "system.depth=5", "system.volume_fraction=0.8"], "system.volume_fraction"),
    ];
    for (sets, key) in cases {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = Config::from_toml("", "test", &sets).expect_err(&format!("{sets:?} must be refused"));
        assert_eq!(e.key, *key, "{sets:?}: {e}");
    }
    // a cube is one line: depth_ratio = 1 with aspect_ratio = 1
    let cube = Config::from_toml("", "t", &["system.dimensions=3".into(), "system.depth_ratio=1".into()]).unwrap();
    let (w, h, d) = (cube.width(), cube.height(), cube.depth().unwrap());
    assert!(close(w, h, 1e-12) && close(h, d, 1e-12));
    assert!(close(w * h * d * 0.12, 2300.0 * std::f64::consts::PI / 6.0, 1e-12));
    // the resolved config names every value a 3D run used, and reads back
    let text = cube.to_toml();
    assert!(text.contains("volume_fraction = 0.12") && text.contains("depth = \"elastic\""), "{text}");
    assert!(!text.contains("area_fraction"), "{text}");
    assert_eq!(Config::from_toml(&text, "back", &[]).unwrap(), cube);
}
