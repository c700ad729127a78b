//! Measurements against theory and identities, and the files they go into,
//! read back as a user's tools would.

mod common;
use common::granconv;

use granconv::io::config::Config;
use granconv::run::{RunResult, execute};
use std::path::Path;

fn run(sets: &[&str]) -> RunResult {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let config = Config::from_toml("", "test", &sets).expect("valid test config");
    execute(&config, &mut |_| {}, None).expect("run")
}

#[test]
fn elastic_gas_on_a_thermal_base_has_uniform_temperature_and_no_delta() {
    // A small box: the error of a mean temperature over a run of duration
    // τ_run is ~ sqrt(2 τ_E / (N τ_run)) with τ_E ~ N / (rate of base hits)
    // the energy's correlation time, so it falls with fewer disks at the
    // same cost. 3.1e6 collisions give a window-to-window error near 0.35%.
    let r = run(&[
        "system.n=100",
        "collisions.q=0.0",
        "run.cycle=100",
        "run.warmup_cycles=20",
        "run.cycles=600",
        "measure.grid=[1, 4]",
        "measure.circulation_grid=[4, 4]",
        "measure.correlation_grid=[4, 4]",
        "measure.sample_interval=2.0",
        "measure.window_cycles=6",
    ]);
    let m = &r.measurements;
    let t = m.temperature;
    assert!(t.err < 0.004, "the run is too short to test 1%: error {}", t.err);
    assert!((t.mean - 1.0).abs() < 0.01 && (t.mean - 1.0).abs() < 4.0 * t.err, "T = {} ± {}", t.mean, t.err);
    // each of the 4 rows holds a quarter of the disks: twice the error, 3σ
    for row in m.fields.profiles() {
        assert!((row.temperature - 1.0).abs() < 3.0 * 2.0 * 0.0035, "T({}) = {}", row.height, row.temperature);
    }
    assert!(m.delta.mean.abs() < 3.0 * m.delta.err, "Δ = {} ± {}", m.delta.mean, m.delta.err);
    assert!(m.delta.err < 0.01, "Δ error {} is too large to test anything", m.delta.err);
    // no dissipation and no flow: no heat flux on average, no circulation
    assert!(m.dissipation_rate.mean.abs() < 1e-12);
    assert!(m.heat_flux_base.mean.abs() < 3.0 * m.heat_flux_base.err);
    assert!(m.circulation.mean.abs() < 3.0 * m.circulation.err);
}

#[test]
fn in_a_steady_state_the_heat_entering_the_base_is_dissipated() {
    let r = run(&["system.n=800", "collisions.qn=20", "run.cycle=50", "run.warmup_cycles=20", "run.cycles=40"]);
    let m = &r.measurements;
    let (q, d) = (m.heat_flux_base, m.dissipation_rate);
    let err = (q.err * q.err + d.err * d.err).sqrt();
    assert!(q.mean > 0.0 && d.mean > 0.0);
    assert!((q.mean - d.mean).abs() < 3.0 * err, "Q(0) = {} ± {}, dissipation {} ± {}", q.mean, q.err, d.mean, d.err);
    // the measurement is precise enough to mean something
    assert!(err < 0.1 * q.mean, "errors {err} vs {}", q.mean);
    // dissipation makes the base hotter than the top
    assert!(m.delta.mean > 5.0 * m.delta.err);
}

#[test]
fn window_scalars_are_consistent_with_the_run_and_the_engine() {
    let r = run(&["system.n=400", "run.cycle=20", "run.warmup_cycles=2", "run.cycles=6", "measure.window_cycles=2"]);
    let m = &r.measurements;
    assert_eq!(m.windows.len(), 3);
    assert_eq!(r.summary.measured.windows, 3);
    let last = m.windows.last().unwrap();
    assert_eq!(last.collisions_per_particle, 160.0);
    assert!((last.energy - r.summary.energy.final_).abs() < 1e-9 * last.energy.abs());
    // the summary's scalars are the window means
    let mean_phi = m.windows.iter().map(|w| w.circulation).sum::<f64>() / 3.0;
    assert!((r.summary.measured.circulation - mean_phi).abs() < 1e-15);
    // the density field integrates to N
    let f = &m.fields;
    let total: f64 = f.mean_count.iter().sum();
    assert!((total - 400.0).abs() < 1e-9, "{total}");
}

fn short_channel(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "run",
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--set",
        "system.n=500",
        "--set",
        "walls.sides=periodic",
        "--set",
        "run.cycle=20",
        "--set",
        "run.warmup_cycles=1",
        "--set",
        "run.cycles=4",
        "--set",
        "measure.grid=[8, 6]",
    ];
    args.extend(extra);
    let r = granconv(&args);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn fields_npz_and_vti_hold_the_arrays_and_shapes_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    short_channel(&out, &[]);
    let file = std::fs::File::open(out.join("fields.npz")).unwrap();
    let mut npz = ndarray_npy::NpzReader::new(file).unwrap();
    let x: ndarray::Array1<f64> = npz.by_name("x").unwrap();
    let y: ndarray::Array1<f64> = npz.by_name("y").unwrap();
    assert_eq!((x.len(), y.len()), (8, 6));
    for name in [
        "density",
        "area_fraction",
        "ux",
        "uy",
        "mass_flux_x",
        "mass_flux_y",
        "temperature",
        "temperature_x",
        "temperature_y",
    ] {
        let a: ndarray::Array2<f64> = npz.by_name(name).unwrap();
        assert_eq!(a.dim(), (6, 8), "{name}");
    }
    let w: ndarray::Array3<f64> = npz.by_name("window_ux").unwrap();
    assert_eq!(w.dim(), (4, 6, 8));
    let c: ndarray::Array2<f64> = npz.by_name("circulation_ux").unwrap();
    assert_eq!(c.dim(), (10, 10));
    // the roll series: one first mode per block of samples, at increasing times
    let t: ndarray::Array1<f64> = npz.by_name("roll_time").unwrap();
    let re: ndarray::Array1<f64> = npz.by_name("roll_mode_re").unwrap();
    let im: ndarray::Array1<f64> = npz.by_name("roll_mode_im").unwrap();
    assert!(t.len() > 10 && re.len() == t.len() && im.len() == t.len());
    assert!(t.windows(2).into_iter().all(|w| w[1] > w[0]));
    let meta: ndarray::Array1<u8> = npz.by_name("metadata_json").unwrap();
    let meta: serde_json::Value = serde_json::from_slice(meta.as_slice().unwrap()).unwrap();
    assert_eq!(meta["n"], 500);
    assert_eq!(meta["config"]["walls"]["sides"], "periodic");
    // the density written is the density measured: Σ n · cell area = N
    let density: ndarray::Array2<f64> = npz.by_name("density").unwrap();
    let cell = (x[1] - x[0]) * (y[1] - y[0]);
    assert!((density.sum() * cell - 500.0).abs() < 1e-6);

    let vti = std::fs::read_to_string(out.join("fields.vti")).unwrap();
    assert!(vti.contains("<VTKFile type=\"ImageData\"") && vti.contains("WholeExtent=\"0 8 0 6 0 0\""));
    let arrays: Vec<&str> = vti.split("<DataArray").skip(1).collect();
    assert_eq!(arrays.len(), 8);
    for a in arrays {
        let (head, body) = a.split_once('>').unwrap();
        let values = body.split("</DataArray>").next().unwrap().split_whitespace().count();
        let components = if head.contains("NumberOfComponents=\"3\"") { 3 } else { 1 };
        assert_eq!(values, 48 * components, "{head}");
    }
    let profiles = std::fs::read_to_string(out.join("profiles.csv")).unwrap();
    let mut lines = profiles.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(lines.next().unwrap(), "height,density,area_fraction,T_x,T_y,T,ux,uy");
    assert_eq!(lines.count(), 6);
    let windows = std::fs::read_to_string(out.join("windows.csv")).unwrap();
    assert_eq!(windows.lines().filter(|l| !l.starts_with('#')).count(), 5);
    for picture in ["velocity-density", "velocity-temperature", "profiles", "windows-mass-flux"] {
        let png = std::fs::read(out.join(format!("{picture}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{picture}.png");
        assert!(std::fs::read_to_string(out.join(format!("{picture}.svg"))).unwrap().contains("<svg"));
    }
    // and `granconv plot` redraws them from the files
    std::fs::remove_file(out.join("profiles.png")).unwrap();
    let r = granconv(&["plot", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(out.join("profiles.png").exists());
    let r = granconv(&["plot", tmp.path().to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn snapshots_are_lammps_dump_frames_that_parse() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    short_channel(&out, &["--set", "measure.snapshot_every=2", "--no-plots"]);
    let text = std::fs::read_to_string(out.join("snapshots.lammpstrj")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut k = 0;
    let mut frames = 0;
    while k < lines.len() {
        assert_eq!(lines[k], "ITEM: TIMESTEP");
        let step: u64 = lines[k + 1].parse().unwrap();
        assert_eq!(lines[k + 2], "ITEM: TIME");
        let _time: f64 = lines[k + 3].parse().unwrap();
        assert_eq!(lines[k + 4], "ITEM: NUMBER OF ATOMS");
        let n: usize = lines[k + 5].parse().unwrap();
        assert_eq!(n, 500);
        assert_eq!(lines[k + 6], "ITEM: BOX BOUNDS pp ff pp");
        let bound = |l: &str| -> (f64, f64) {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (v[0], v[1])
        };
        let (x0, x1) = bound(lines[k + 7]);
        let (y0, y1) = bound(lines[k + 8]);
        assert_eq!(lines[k + 10], "ITEM: ATOMS id type x y z vx vy vz radius");
        let mut ids = vec![];
        for line in &lines[k + 11..k + 11 + n] {
            let v: Vec<f64> = line.split_whitespace().map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), 9);
            assert!(v[2] >= x0 && v[2] <= x1 && v[3] >= y0 && v[3] <= y1, "{line}");
            ids.push(v[0] as usize);
        }
        ids.sort();
        assert_eq!(ids, (1..=n).collect::<Vec<_>>());
        assert_eq!(step, (frames as u64 + 1) * 2 * 500 * 20 / 2 + 500 * 20 / 2);
        frames += 1;
        k += 11 + n;
    }
    assert_eq!(frames, 2);
}

#[test]
fn the_roll_speed_does_not_depend_on_the_averaging_window() {
    // the same trajectory cut into windows of 100 and of 50 collisions per
    // particle: the speed comes from its own fine series of samples
    let base = ["system.n=400", "walls.sides=\"periodic\"", "collisions.qn=20", "measure.grid=[10, 10]"];
    let mut long = base.to_vec();
    long.extend(["run.cycle=100", "run.warmup_cycles=10", "run.cycles=10"]);
    let mut short = base.to_vec();
    short.extend(["run.cycle=50", "run.warmup_cycles=20", "run.cycles=20"]);
    let (a, b) = (run(&long).summary.measured, run(&short).summary.measured);
    assert!(a.roll_speed.unwrap().is_finite() && a.roll_speed_err.unwrap() > 0.0);
    assert_eq!(a.roll_speed, b.roll_speed);
    assert_eq!(a.roll_speed_err, b.roll_speed_err);
    assert_ne!(a.windows, b.windows);
    // a box has no roll speed
    assert!(run(&["system.n=200", "run.warmup_cycles=1", "run.cycles=2"]).summary.measured.roll_speed.is_none());
}
