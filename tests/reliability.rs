//! Reliability: checkpoints and bit-identical resume after SIGTERM and
//! kill -9, damaged checkpoints, the inelastic-collapse guard and the TC
//! model, hostile inputs.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

/// A run long enough to be interrupted (~2 s), with a checkpoint every cycle.
const RUN: [&str; 16] = [
    "--set",
    "system.n=1000",
    "--set",
    "run.cycle=100",
    "--set",
    "run.warmup_cycles=4",
    "--set",
    "run.cycles=40",
    "--set",
    "run.checkpoint_every=1",
    "--set",
    "measure.snapshot_every=3",
    "--set",
    "measure.grid=[10, 10]",
    "--no-plots",
    "-q",
];

fn straight_run(dir: &Path) {
    let mut args = vec!["run", "--out", dir.to_str().unwrap()];
    args.extend(RUN);
    let r = granconv(&args);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
}

/// Starts the run, waits for its first checkpoint plus `extra`, then stops
/// it with `signal` (libc's number).
fn interrupted_run(dir: &Path, signal: i32, extra: Duration) -> Output {
    let mut args = vec!["run", "--out", dir.to_str().unwrap()];
    args.extend(RUN);
    signal_after_checkpoint(Path::new(env!("CARGO_BIN_EXE_granconv")), &args, dir, signal, extra)
}

fn resume(dir: &Path) -> Output {
    granconv(&["run", "--resume", dir.to_str().unwrap(), "-q", "--no-plots"])
}

fn same_files(a: &Path, b: &Path) {
    assert_eq!(summary_without_timings(a), summary_without_timings(b));
    // every array of fields.npz, bit for bit (its metadata holds the timings)
    let open = |d: &Path| ndarray_npy::NpzReader::new(std::fs::File::open(d.join("fields.npz")).unwrap()).unwrap();
    let (mut x, mut y) = (open(a), open(b));
    let names = x.names().unwrap();
    assert!(names.len() > 10);
    for name in names.iter().filter(|n| !n.starts_with("metadata_json")) {
        let (p, q): (ndarray::ArrayD<f64>, ndarray::ArrayD<f64>) = (x.by_name(name).unwrap(), y.by_name(name).unwrap());
        assert_eq!(p.shape(), q.shape(), "{name}");
        assert!(p.iter().zip(q.iter()).all(|(u, v)| u.to_bits() == v.to_bits()), "{name} differs after resume");
    }
    for file in ["windows.csv", "profiles.csv", "snapshots.lammpstrj"] {
        let (x, y) = (std::fs::read(a.join(file)).unwrap(), std::fs::read(b.join(file)).unwrap());
        assert!(x == y, "{file} differs after resume");
    }
}

#[test]
fn a_run_stopped_by_sigterm_resumes_to_bit_identical_results() {
    let tmp = tempfile::tempdir().unwrap();
    let (straight, stopped) = (tmp.path().join("straight"), tmp.path().join("stopped"));
    straight_run(&straight);
    let r = interrupted_run(&stopped, libc::SIGTERM, Duration::from_millis(300));
    let stderr = String::from_utf8_lossy(&r.stderr);
    if r.status.code() == Some(0) {
        panic!("the run finished before the signal arrived; make RUN longer");
    }
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--resume"), "says how to resume: {stderr}");
    assert!(stopped.join("partial.json").exists());
    assert!(!stopped.join("summary.json").exists());
    let r = resume(&stopped);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    same_files(&straight, &stopped);
    assert!(!stopped.join("partial.json").exists(), "a finished run no longer says to resume it");
    // a finished run cannot be resumed again
    assert_eq!(resume(&stopped).status.code(), Some(2));
}

#[test]
fn a_run_killed_with_sigkill_loses_at_most_the_work_since_its_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let (straight, killed) = (tmp.path().join("straight"), tmp.path().join("killed"));
    straight_run(&straight);
    let r = interrupted_run(&killed, libc::SIGKILL, Duration::from_millis(500));
    assert_eq!(r.status.code(), None, "killed by a signal");
    assert!(!killed.join("summary.json").exists());
    let r = resume(&killed);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    same_files(&straight, &killed);
}

#[test]
fn damaged_checkpoints_are_refused_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let r = interrupted_run(&dir, libc::SIGTERM, Duration::from_millis(0));
    assert_eq!(r.status.code(), Some(1));
    let path = dir.join("checkpoint.bin");
    let good = std::fs::read(&path).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("truncated", good[..good.len() / 2].to_vec()),
        ("corrupted", {
            let mut b = good.clone();
            let k = b.len() - 10;
            b[k] ^= 1;
            b
        }),
        ("not a granconv checkpoint", b"garbage".to_vec()),
        // a format from the future: refused by its number
        ("checkpoint format 99", {
            let mut b = good.clone();
            b[8] = 99;
            b
        }),
        // written by granconv c3bb800 (format 2): refused, never misread
        (
            "checkpoint format 2, this granconv (0.1.0) reads format 7",
            std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/checkpoints/format2.bin"))
                .unwrap(),
        ),
    ];
    for (expected, bytes) in cases {
        std::fs::write(&path, bytes).unwrap();
        let r = resume(&dir);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{expected}: {stderr}");
        assert!(stderr.contains(expected), "expected `{expected}` in {stderr}");
    }
    let r = granconv(&["run", "--resume", tmp.path().join("nowhere").to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn inelastic_collapse_is_detected_and_the_tc_model_prevents_it() {
    let collapsing = [
        "--set",
        "system.n=500",
        "--set",
        "system.area_fraction=0.4",
        "--set",
        "collisions.q=0.4",
        "--set",
        "system.froude=0",
        "--set",
        "walls.bottom=elastic",
        "--set",
        "run.warmup_cycles=0",
        "--set",
        "run.cycles=4",
        "--set",
        "run.cycle=50",
        "--set",
        "measure.grid=[5, 5]",
        "-q",
        "--no-plots",
    ];
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("a");
    let mut args = vec!["run", "--out", out.to_str().unwrap()];
    args.extend(collapsing);
    let r = granconv(&args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("inelastic collapse") && stderr.contains("collisions.tc"), "{stderr}");
    let out = tmp.path().join("b");
    let mut args = vec!["run", "--out", out.to_str().unwrap(), "--set", "collisions.tc=1e-3"];
    args.extend(collapsing);
    let r = granconv(&args);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    let s = summary_without_timings(&out);
    assert!(s["tc_elastic_collisions"].as_u64().unwrap() > 0);
}

#[test]
fn a_small_tc_leaves_the_measurements_of_a_normal_run_unchanged() {
    use granconv::io::config::Config;
    let base = ["system.n=800", "collisions.qn=20", "run.cycle=50", "run.warmup_cycles=20", "run.cycles=30"];
    let run = |tc: &str| {
        let mut sets: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        sets.push(format!("collisions.tc={tc}"));
        let config = Config::from_toml("", "test", &sets).unwrap();
        granconv::run::execute(&config, &mut |_| {}, None).unwrap().summary
    };
    let (off, on) = (run("0"), run("1e-4"));
    assert_eq!(off.tc_elastic_collisions, 0);
    // t_c = 1e-4 is ~1e-4 of a mean free time: a few collisions at most
    assert!(on.tc_elastic_collisions < on.pair_collisions / 1000, "{}", on.tc_elastic_collisions);
    let (a, b) = (&off.measured, &on.measured);
    for (name, x, ex, y, ey) in [
        ("delta", a.delta, a.delta_err, b.delta, b.delta_err),
        ("heat_flux_base", a.heat_flux_base, a.heat_flux_base_err, b.heat_flux_base, b.heat_flux_base_err),
        (
            "temperature",
            a.granular_temperature,
            a.granular_temperature_err,
            b.granular_temperature,
            b.granular_temperature_err,
        ),
    ] {
        let err = (ex * ex + ey * ey).sqrt();
        assert!((x - y).abs() < 4.0 * err, "{name}: {x} ± {ex} vs {y} ± {ey}");
    }
}

#[test]
fn hostile_values_and_places_give_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    for (set, expected) in [
        ("system.froude=nan", "`system.froude`: must be a finite number"),
        ("system.area_fraction=inf", "`system.area_fraction`: must be a finite number"),
        ("system.n=0", "`system.n`: must be at least 1"),
        ("collisions.q=-0.1", "`collisions.q`: must be in [0, 0.5)"),
        ("collisions.tc=-1", "`collisions.tc`: must be 0 (off) or positive"),
        ("measure.grid=[500, 500]", "`measure.grid`: [500, 500] cells do not fit"),
        ("measure.grid=[0, 3]", "`measure.grid`: needs at least 1 cells"),
        ("measure.window_cycles=3", "must be a multiple of measure.window_cycles"),
        ("system.area_fraction=0.95", "close-packing"),
        ("system.n=\"many\"", "invalid type"),
    ] {
        let r = granconv(&["run", "--out", out.to_str().unwrap(), "--set", set, "-q"]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{set}: {stderr}");
        assert!(stderr.contains(expected), "{set}: expected `{expected}` in {stderr}");
        assert!(!out.exists(), "{set} left {}", out.display());
    }
    // a place nothing can be written to: an I/O failure, exit 1
    let r = granconv(&["run", "--out", "/proc/granconv-cannot-write-here", "-q"]);
    assert_eq!(r.status.code(), Some(1), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cannot create the output folder"));
}

/// Runs the config of `sets` for `long` and for `short` measured cycles,
/// extends the short run to `long` with `--resume --cycles`, and checks
/// that its folder equals the long run's file by file; returns both folders.
fn extended_equals_longer(tmp: &Path, sets: &[&str], short: &str, long: &str) -> (PathBuf, PathBuf) {
    let (long_dir, short_dir) = (tmp.join("long"), tmp.join("short"));
    let run = |dir: &Path, cycles: &str| {
        let set = format!("run.cycles={cycles}");
        let mut args = vec!["run", "--out", dir.to_str().unwrap(), "--set", &set, "-q", "--no-plots"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let r = granconv(&args);
        assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    };
    run(&long_dir, long);
    run(&short_dir, short);
    let r = granconv(&["run", "--resume", short_dir.to_str().unwrap(), "--cycles", long, "-q", "--no-plots"]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    same_files(&long_dir, &short_dir);
    (long_dir, short_dir)
}

#[test]
fn a_finished_run_extended_equals_the_longer_run_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let sets = [
        "system.n=500",
        "run.cycle=50",
        "run.warmup_cycles=2",
        "run.checkpoint_every=0",
        "measure.snapshot_every=3",
        "measure.window_cycles=2",
        "measure.grid=[8, 8]",
    ];
    let (long, short) = extended_equals_longer(tmp.path(), &sets, "4", "10");
    let config = |d: &Path| std::fs::read_to_string(d.join("config.toml")).unwrap();
    assert_eq!(config(&long), config(&short));
    // fewer cycles than measured, or not a multiple of the window: refused, nothing changed
    for (cycles, message) in [("6", "has measured 10 cycles already"), ("11", "multiple of measure.window_cycles")] {
        let r = granconv(&["run", "--resume", short.to_str().unwrap(), "--cycles", cycles, "-q"]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(message), "{stderr}");
    }
    assert!(short.join("summary.json").exists());
}

#[test]
fn a_run_started_from_another_runs_state_continues_its_disks_and_keeps_the_ledger() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let short = [
        "--set",
        "system.n=500",
        "--set",
        "run.cycle=50",
        "--set",
        "run.warmup_cycles=2",
        "--set",
        "run.cycles=4",
        "-q",
        "--no-plots",
    ];
    let mut args = vec!["run", "--out", a.to_str().unwrap()];
    args.extend(short);
    ok(&granconv(&args));
    // a quench: stronger dissipation and a thermal top from a's final state (walls.temperature
    // would change g too: Fr = m g L / T_base)
    let r = granconv(&[
        "run",
        "--from",
        a.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
        "--set",
        "collisions.qn=40",
        "--set",
        "walls.top=thermal",
        "-q",
        "--no-plots",
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    let (sa, sb) = (summary_without_timings(&a), summary_without_timings(&b));
    assert_eq!(sb["config"]["collisions"]["qn"], 40.0);
    assert_eq!(sb["config"]["run"]["cycles"], 4, "the source's config, changed by --set");
    let (end_a, start_b) = (sa["energy"]["final"].as_f64().unwrap(), sb["energy"]["initial"].as_f64().unwrap());
    assert!((end_a - start_b).abs() < 1e-12 * end_a, "b starts where a ended: {end_a} {start_b}");
    assert!(sb["energy"]["ledger_error"].as_f64().unwrap() < 1e-10);
    // N, the box and the side walls stay
    for (set, key) in [
        ("system.n=400", "system.n"),
        ("walls.sides=periodic", "walls.sides"),
        ("system.area_fraction=0.2", "system.area_fraction"),
    ] {
        let out = tmp.path().join("c");
        let r = granconv(&["run", "--from", a.to_str().unwrap(), "--out", out.to_str().unwrap(), "--set", set, "-q"]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("`{key}`")) && stderr.contains("keeps N, the box, the side walls and the species"),
            "{stderr}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn a_run_on_a_vibrating_base_extended_equals_the_longer_run_bit_for_bit() {
    // the checkpoint holds the plate's look-again events like any other
    let tmp = tempfile::tempdir().unwrap();
    let sets = [
        "system.n=500",
        "run.cycle=50",
        "run.warmup_cycles=2",
        "walls.bottom=vibrating",
        "walls.amplitude=0.05",
        "walls.frequency=1.5",
        "walls.waveform=sawtooth",
        "measure.snapshot_every=3",
        "measure.grid=[8, 8]",
    ];
    extended_equals_longer(tmp.path(), &sets, "3", "8");
}
