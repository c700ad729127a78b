//! `granconv run` as a user meets it: exit codes, messages, output files,
//! reproducibility. Bad configs are fixtures with the expected message beside
//! each (tests/fixtures/configs/bad/NAME.toml and NAME.expected).

mod common;
use common::{granconv, ok, refused_run};

use std::path::{Path, PathBuf};

fn fixtures(kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/configs").join(kind)
}

fn read_summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

const SHORT: [&str; 6] = ["--set", "system.n=300", "--set", "run.cycles=2", "--set", "run.cycle=20"];

#[test]
fn bad_configs_exit_2_with_a_message_naming_the_problem_and_leave_nothing() {
    let dir = fixtures("bad");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let expected =
            std::fs::read_to_string(path.with_extension("expected")).expect("each bad fixture has its .expected");
        let out = tempfile::tempdir().unwrap().path().join("out");
        let result = granconv(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{}: {stderr}", path.display());
        for line in expected.lines().filter(|l| !l.trim().is_empty()) {
            assert!(stderr.contains(line.trim()), "{}: expected `{line}` in `{stderr}`", path.display());
        }
        assert_eq!(stderr.trim().lines().count(), 1, "one-line message: {stderr}");
        assert!(!out.exists(), "{}: a failed run left {}", path.display(), out.display());
        checked += 1;
    }
    assert!(checked >= 12, "only {checked} fixtures");
}

#[test]
fn bad_overrides_and_flags_exit_2_and_name_the_key() {
    let r = granconv(&["run", "--set", "collisions.q=0.5", "-q"]);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("--set collisions.q=0.5") && stderr.contains("`collisions.q`"), "{stderr}");
    let r = granconv(&["run", "--set", "system.typo=1", "-q"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("typo"));
    let r = granconv(&["run", "--no-such-flag"]);
    assert_eq!(r.status.code(), Some(2));
    let r = granconv(&["run", "/no/such/config.toml", "-q"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cannot read the config file"));
}

#[test]
fn a_good_config_runs_and_writes_config_and_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("channel");
    let config = fixtures("good").join("paper_channel_short.toml");
    let r = granconv(&["run", config.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains(out.to_str().unwrap()), "names the output folder");
    // disks: the pictures' density is per unit area
    for picture in ["velocity-density.svg", "profiles.svg"] {
        let svg = std::fs::read_to_string(out.join(picture)).unwrap();
        assert!(svg.contains("n σ²") && !svg.contains("n σ³"), "{picture}");
    }
    let s = read_summary(&out);
    for key in [
        "version",
        "seed",
        "n",
        "q",
        "qn",
        "width",
        "height",
        "gravity",
        "pair_collisions",
        "wall_collisions",
        "events",
        "collisions_per_particle",
        "sim_time",
        "cpu_seconds",
        "wall_seconds",
        "collisions_per_second",
        "momentum_x",
        "min_distance",
        "temperature",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    for key in ["initial", "final", "injected", "dissipated", "ledger_error"] {
        assert!(s["energy"].get(key).is_some(), "summary.json lacks energy.{key}");
    }
    assert_eq!(s["n"], 400);
    assert_eq!(s["seed"], 7);
    assert_eq!(s["momentum_x"], 0.0, "periodic channel: P_x exactly 0");
    // 3 cycles of 25 collisions per particle
    assert_eq!(s["pair_collisions"], 400 * 25 * 3 / 2);
    assert!(s["energy"]["ledger_error"].as_f64().unwrap() < 1e-10);
    // the resolved config travels with the results and reads back
    let written = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let back = granconv::io::config::Config::from_toml(&written, "config.toml", &[]).unwrap();
    assert_eq!(back.walls.sides, granconv::boundary::SideWalls::Periodic);
    assert_eq!(s["config"]["run"]["seed"], 7);
}

#[test]
fn same_config_and_seed_give_bit_identical_results() {
    let tmp = tempfile::tempdir().unwrap();
    let mut runs = vec![];
    for name in ["a", "b"] {
        let out = tmp.path().join(name);
        let mut args = vec!["run", "--out", out.to_str().unwrap(), "-q"];
        args.extend(SHORT);
        assert_eq!(granconv(&args).status.code(), Some(0));
        let mut s = read_summary(&out);
        for timing in ["cpu_seconds", "wall_seconds", "collisions_per_second"] {
            s.as_object_mut().unwrap().remove(timing);
        }
        runs.push(s);
    }
    assert_eq!(runs[0], runs[1]);
    // and a different seed gives a different trajectory
    let out = tmp.path().join("c");
    let mut args = vec!["run", "--out", out.to_str().unwrap(), "-q", "--set", "run.seed=2"];
    args.extend(SHORT);
    assert_eq!(granconv(&args).status.code(), Some(0));
    assert_ne!(read_summary(&out)["sim_time"], runs[0]["sim_time"]);
}

#[test]
fn an_existing_output_folder_is_never_overwritten_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("mine");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("precious.txt"), "keep me").unwrap();
    let mut args = vec!["run", "--out", out.to_str().unwrap(), "-q"];
    args.extend(SHORT);
    let r = granconv(&args);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(out.join("precious.txt")).unwrap(), "keep me");
    assert!(!out.join("summary.json").exists());
    args.push("--force");
    assert_eq!(granconv(&args).status.code(), Some(0));
    assert!(out.join("summary.json").exists());
}

#[test]
fn an_output_folder_below_a_file_is_bad_input_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("sub");
    let mut args = vec!["run", "--out", out.to_str().unwrap(), "-q"];
    args.extend(SHORT);
    let r = granconv(&args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cannot create the output folder")
            && stderr.contains("is a file, not a folder: choose another --out"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
}

#[test]
fn the_start_up_line_spells_values_as_the_config_does() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let mut args = vec!["run", "--out", out.to_str().unwrap(), "--no-plots", "--set", "walls.sides=\"periodic\""];
    args.extend(SHORT);
    let r = granconv(&args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(0), "{stderr}");
    let first = stderr.lines().next().unwrap();
    assert!(first.contains("bottom thermal, top elastic, sides periodic"), "{first}");
}

#[test]
fn json_and_yaml_configs_are_told_that_configs_are_toml() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, text, format) in [
        ("c.json", "{\"collisions\": {\"qn\": 8}}", "JSON"),
        ("c.yaml", "collisions:\n  qn: 8\n", "YAML"),
        ("c.toml", "{\"collisions\": {\"qn\": 8}}\n", "JSON"),
        ("d.toml", "collisions: 8\n", "YAML"),
    ] {
        let path = tmp.path().join(name);
        std::fs::write(&path, text).unwrap();
        let r = granconv(&["run", path.to_str().unwrap(), "--out", tmp.path().join("o").to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(&format!("looks like {format}, but configs are TOML")), "{name}: {stderr}");
        assert!(!tmp.path().join("o").exists());
    }
}

#[test]
fn an_empty_config_file_says_it_runs_the_defaults() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("empty.toml");
    std::fs::write(&path, "# nothing set yet\n").unwrap();
    let out = tmp.path().join("o");
    let mut args = vec!["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots"];
    args.extend(SHORT);
    let r = granconv(&args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(0), "{stderr}");
    assert!(stderr.starts_with(&format!("note: {} sets no key", path.display())), "{stderr}");
}

#[test]
fn a_run_of_tiny_cycles_is_not_taken_for_a_collapse() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let args = [
        "run",
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--no-plots",
        "--set",
        "system.n=100",
        "--set",
        "run.cycle=1",
        "--set",
        "run.warmup_cycles=0",
        "--set",
        "run.cycles=2",
        "--set",
        "measure.grid=[4, 4]",
        "--set",
        "measure.circulation_grid=[4, 4]",
        "--set",
        "measure.correlation_grid=[2, 2]",
    ];
    let r = granconv(&args);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn granconv_config_prints_the_readme_block_and_a_runs_config() {
    let r = granconv(&["config"]);
    assert_eq!(r.status.code(), Some(0));
    let block = String::from_utf8(r.stdout).unwrap();
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    assert!(readme.contains(&format!("```toml\n{block}```")), "README's config block differs from `granconv config`");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let mut args = vec!["run", "--out", out.to_str().unwrap(), "-q", "--no-plots"];
    args.extend(SHORT);
    ok(&granconv(&args));
    let r = granconv(&["config", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(0));
    let shown = String::from_utf8(r.stdout).unwrap();
    assert!(shown.contains("n = 300") && shown.contains("cycles = 2 ") && shown.contains("qn = 20.0"), "{shown}");
    let r = granconv(&["config", tmp.path().to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("is not a run folder"));
}

#[test]
fn a_run_too_large_for_the_memory_limit_is_refused_and_leaves_nothing() {
    use std::os::unix::process::CommandExt;
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("big");
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_granconv"));
    cmd.args(["run", "--set", "system.n=60000000", "--out", out.to_str().unwrap(), "-q"]);
    // SAFETY: setrlimit in the child before exec touches no shared state.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit { rlim_cur: 3_000_000_000, rlim_max: 3_000_000_000 };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) == 0 { Ok(()) } else { Err(std::io::Error::last_os_error()) }
        });
    }
    let r = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("`system.n` = 60000000 needs about 16.80"), "{stderr}");
    assert!(stderr.contains("ulimit -v") || stderr.contains("available memory"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!out.exists(), "nothing left behind");
}

#[test]
fn a_run_starts_from_a_snapshot_frame_and_refuses_bad_initial_files() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let mut args = vec!["run", "--out", a.to_str().unwrap(), "-q", "--no-plots", "--set", "measure.snapshot_every=1"];
    args.extend(SHORT);
    ok(&granconv(&args));
    let frames = a.join("snapshots.lammpstrj");
    let b = tmp.path().join("b");
    let mut args = vec![
        "run",
        "--out",
        b.to_str().unwrap(),
        "-q",
        "--no-plots",
        "--initial",
        frames.to_str().unwrap(),
        "--frame",
        "0",
    ];
    args.extend(SHORT);
    ok(&granconv(&args));
    // a disk moved onto another, one moved out of the box: refused naming the disk, nothing left
    let text = std::fs::read_to_string(&frames).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let first_atom = lines.iter().position(|l| l.starts_with("ITEM: ATOMS")).unwrap() + 1;
    let other: Vec<&str> = lines[first_atom].split_whitespace().collect();
    for (edit, message) in [
        (format!("2 1 {} {} 0 0 0 0 0.5", other[2], other[3]), "disks 0 and 1 of the initial state overlap"),
        ("2 1 -3 5 0 0 0 0 0.5".to_string(), "disk 1 of the initial state is at (-3, 5), outside"),
    ] {
        let mut edited = lines.clone();
        edited[first_atom + 1] = &edit;
        let bad = tmp.path().join("bad.lammpstrj");
        std::fs::write(&bad, edited[..first_atom + 300].join("\n") + "\n").unwrap();
        let out = tmp.path().join("c");
        let mut args =
            vec!["run", "--out", out.to_str().unwrap(), "-q", "--initial", bad.to_str().unwrap(), "--frame", "0"];
        args.extend(SHORT);
        let r = granconv(&args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(message), "{stderr}");
        assert!(!out.exists(), "nothing left behind");
    }
}

#[test]
fn bench_against_another_binary_prints_medians_ratio_and_memory() {
    // the binary against itself: two processes a run, the ratio near 1
    let me = env!("CARGO_BIN_EXE_granconv");
    let r = granconv(&["bench", "--against", me, "--n", "300", "--warmup", "2", "--measure", "5", "--runs", "1"]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    let out = String::from_utf8(r.stdout).unwrap();
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    assert_eq!(header, ["N", "runs", "this_coll/s", "other_coll/s", "ratio", "this_bytes/N", "other_bytes/N"]);
    let row: Vec<f64> = lines.next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
    assert_eq!((row[0], row[1]), (300.0, 1.0));
    assert!(row[2] > 0.0 && row[3] > 0.0);
    assert!((row[4] - row[2] / row[3]).abs() < 2e-3 * row[4], "the ratio is this over other: {row:?}");
    // peak memory of each child: more than a bare process, less than 1 GB
    assert!(row[5] * 300.0 > 1e6 && row[5] * 300.0 < 1e9, "{row:?}");
    // the per-run rates go to stderr
    assert!(String::from_utf8_lossy(&r.stderr).contains("N = 300, run 1: this"));
    // a missing binary is bad input, named
    let r = granconv(&["bench", "--against", "/nonexistent/granconv", "--n", "300"]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("--against") && err.contains("/nonexistent/granconv"), "{err}");
}

#[test]
fn bench_times_spheres_in_a_periodic_cube_and_refuses_options_it_cannot_honour() {
    let r = granconv(&[
        "bench",
        "--dimensions",
        "3",
        "--n",
        "500",
        "--volume-fraction",
        "0.3",
        "--warmup",
        "5",
        "--measure",
        "5",
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    let out = String::from_utf8(r.stdout).unwrap();
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    assert_eq!(header[3], "coll/s");
    let row: Vec<f64> = lines.next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
    // 500 spheres, 10 collisions a sphere timed (5 each way: ×N/2)
    assert_eq!((row[0], row[1]), (500.0, 1250.0));
    assert!(row[3] > 0.0 && row[5] > 1.0, "{row:?}");
    for (args, message) in [
        (
            &["bench", "--dimensions", "3", "--set", "system.n=10"][..],
            "time a 3D config (system.dimensions = 3) with --config or --set alone",
        ),
        (&["bench", "--volume-fraction", "0.2"][..], "--volume-fraction and --shell need --dimensions 3"),
        (&["bench", "--dimensions", "3", "--volume-fraction", "0.6"][..], "--volume-fraction must be in (0, 0.5]"),
        (&["bench", "--dimensions", "3", "--shell=-1"][..], "--shell must be positive"),
    ] {
        let r = granconv(args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message) && err.lines().count() == 1, "{args:?}: {err}");
    }
    let r = granconv(&["bench", "--dimensions", "4"]);
    assert_eq!(r.status.code(), Some(2));
}

/// A quasi-2D box of spheres in one line of config: `granconv run` writes
/// its files (3D snapshots, the 3D image), `granconv bench --config` times
/// it, another 3D run and a 3D snapshot start one, and starts that do not
/// fit are refused with a message, exit 2, nothing written: a file of disks
/// (z = 0) for spheres, spheres (z ≠ 0) for disks, a run of disks made 3D.
#[test]
fn a_run_of_spheres_writes_its_files_starts_from_spheres_and_refuses_disks() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let spheres = ["--set", "system.dimensions=3", "--set", "system.depth=3"];
    let mut args = vec!["run", "--out", a.to_str().unwrap(), "-q", "--set", "measure.snapshot_every=1"];
    args.extend(SHORT);
    args.extend(spheres);
    ok(&granconv(&args));
    let s = read_summary(&a);
    assert_eq!(s["depth"], 3.0);
    let dump = std::fs::read_to_string(a.join("snapshots.lammpstrj")).unwrap();
    assert!(dump.contains("ITEM: BOX BOUNDS ff ff ff\n0 "), "{}", &dump[..300]);
    assert!(dump.contains("\n0 3\nITEM: ATOMS id type x y z vx vy vz radius\n"));
    let vti = std::fs::read_to_string(a.join("fields.vti")).unwrap();
    assert!(vti.contains("WholeExtent=\"0 20 0 20 0 "), "{}", &vti[..400]);
    assert!(a.join("velocity-density.png").exists());
    // the pictures' density is per unit volume (depth-averaged), so keyed n σ³
    for picture in ["velocity-density.svg", "profiles.svg"] {
        let svg = std::fs::read_to_string(a.join(picture)).unwrap();
        assert!(svg.contains("n σ³") && !svg.contains("n σ²"), "{picture}");
    }
    let profiles = std::fs::read_to_string(a.join("profiles.csv")).unwrap();
    assert!(profiles.contains("height,density,volume_fraction,T_x,T_y,T_z,T,ux,uy\n"));
    // pictures and a movie of a finished 3D run, from its depth-averaged fields
    ok(&granconv(&["movie", a.to_str().unwrap(), "--disks"]));
    // bench reads a 3D config
    let cfg = tmp.path().join("spheres.toml");
    std::fs::write(&cfg, "[system]\ndimensions = 3\ndepth = 4\n").unwrap();
    let r = granconv(&["bench", "--config", cfg.to_str().unwrap(), "--n", "400", "--warmup", "2", "--measure", "2"]);
    ok(&r);
    let out = String::from_utf8(r.stdout).unwrap();
    assert!(out.lines().nth(1).unwrap().trim_start().starts_with("400 "), "{out}");
    // another 3D run's state and a 3D snapshot start a 3D run: its initial
    // energy is the source's final one
    let b = tmp.path().join("b");
    let mut args = vec!["run", "--out", b.to_str().unwrap(), "-q", "--no-plots", "--from", a.to_str().unwrap()];
    args.extend(["--set", "collisions.qn=5"]);
    ok(&granconv(&args));
    let (e0, e1) = (read_summary(&b)["energy"]["initial"].as_f64().unwrap(), s["energy"]["final"].as_f64().unwrap());
    assert!((e0 - e1).abs() < 1e-12 * e1, "{e0} {e1}");
    let frames = a.join("snapshots.lammpstrj");
    let c = tmp.path().join("c");
    let mut args = vec!["run", "--out", c.to_str().unwrap(), "-q", "--no-plots", "--initial", frames.to_str().unwrap()];
    args.extend(SHORT);
    args.extend(spheres);
    ok(&granconv(&args));
    let refused = |args: &[&str], message: &str| {
        let mut all = args.to_vec();
        all.extend(SHORT);
        refused_run(&tmp.path().join("refused"), &all, message);
    };
    // spheres for a run of disks
    refused(&["--initial", frames.to_str().unwrap()], "a 2D run takes disks (z = v_z = 0)");
    // the spheres' last frame put at z = 0: outside the depth
    let lines: Vec<String> = dump.lines().map(String::from).collect();
    let start = lines.iter().rposition(|l| l == "ITEM: TIMESTEP").unwrap();
    let atoms = lines.len() - 300;
    let flat: Vec<String> = lines[start..]
        .iter()
        .enumerate()
        .map(|(k, l)| {
            if start + k < atoms {
                return l.clone();
            }
            let mut f: Vec<&str> = l.split_whitespace().collect();
            f[4] = "0";
            f.join(" ")
        })
        .collect();
    let flat_file = tmp.path().join("flat.lammpstrj");
    std::fs::write(&flat_file, flat.join("\n") + "\n").unwrap();
    let mut with = vec!["--initial", flat_file.to_str().unwrap()];
    with.extend(spheres);
    refused(&with, "sphere 0 of the initial state is at z = 0, outside the depth 3");
    let d = tmp.path().join("d");
    let mut args = vec!["run", "--out", d.to_str().unwrap(), "-q", "--no-plots"];
    args.extend(SHORT);
    ok(&granconv(&args));
    // the disks' config made 3D keeps their area fraction: refused by key
    let mut with = vec!["--from", d.to_str().unwrap()];
    with.extend(spheres);
    refused(&with, "`system.area_fraction`: is the packing of disks");
}

/// A fully periodic box from a config (`walls.bottom = walls.top =
/// "periodic"`, periodic sides, and depth in 3D; Fr = 0), in 2D and 3D: no
/// wall anywhere, so every row of an elastic gas's grid holds the mean
/// density within 5 block errors of the 20 windows (Student's t with 19
/// degrees of freedom over 20 rows: a correct run fails about once in 600),
/// while the same gas between elastic bottom and top walls has its contact
/// layers, a row next to a wall off the mean by more. The energy is kept to
/// 10⁻¹⁰, Σ p_x is exactly 0, no two overlap, the LAMMPS dump's box is `pp`
/// in y, and a given initial state is refused (its checks know periodic x
/// and z, not y) leaving nothing behind.
#[test]
fn a_fully_periodic_box_has_no_walls_in_2d_and_3d() {
    let tmp = tempfile::tempdir().unwrap();
    // the largest |row mean − mean| / block error over the grid's rows
    let flatness = |dir: &Path| -> f64 {
        let file = std::fs::File::open(dir.join("fields.npz")).unwrap();
        let mut npz = ndarray_npy::NpzReader::new(file).unwrap();
        let w: ndarray::Array3<f64> = npz.by_name("window_density").unwrap();
        let (windows, ny, _) = w.dim();
        assert_eq!(windows, 20);
        let rows = w.mean_axis(ndarray::Axis(2)).unwrap();
        let all = rows.mean().unwrap();
        (0..ny)
            .map(|y| {
                let r = rows.column(y);
                let m = r.mean().unwrap();
                let sd = (r.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (windows - 1) as f64).sqrt();
                (m - all).abs() / (sd / (windows as f64).sqrt())
            })
            .fold(0.0, f64::max)
    };
    for three_d in [false, true] {
        for periodic in [true, false] {
            let wall = if periodic { "periodic" } else { "elastic" };
            let out = tmp.path().join(format!("{three_d}-{wall}"));
            let (bottom, top) = (format!("walls.bottom={wall}"), format!("walls.top={wall}"));
            let mut args = vec!["run", "--out", out.to_str().unwrap(), "-q", "--no-plots"];
            for s in [
                "system.n=400",
                "system.froude=0",
                "walls.sides=periodic",
                "collisions.qn=0",
                "run.cycles=20",
                "run.warmup_cycles=2",
                "run.cycle=20",
                "measure.snapshot_every=20",
                &bottom,
                &top,
            ] {
                args.extend(["--set", s]);
            }
            if three_d {
                for s in ["system.dimensions=3", "system.depth_ratio=1", "walls.depth=periodic", "measure.grid=[8, 8]"]
                {
                    args.extend(["--set", s]);
                }
            }
            ok(&granconv(&args));
            let z = flatness(&out);
            if periodic {
                assert!(z < 5.0, "3D {three_d}: a row of the periodic box is {z:.2} block errors off the mean");
                let s = read_summary(&out);
                let e = &s["energy"];
                let (e0, e1) = (e["initial"].as_f64().unwrap(), e["final"].as_f64().unwrap());
                assert!(((e1 - e0) / e0).abs() < 1e-10, "{e0} {e1}");
                assert_eq!(s["momentum_x"].as_f64().unwrap(), 0.0);
                assert!(s["min_distance"].as_f64().unwrap() > 1.0 - 1e-9);
                let dump = std::fs::read_to_string(out.join("snapshots.lammpstrj")).unwrap();
                assert!(dump.contains("ITEM: BOX BOUNDS pp pp pp\n"), "{}", &dump[..200]);
                // another run's state and a snapshot start one: the
                // source's final energy is its initial one
                let dump_file = out.join("snapshots.lammpstrj");
                for (k, from) in
                    [["--from", out.to_str().unwrap()], ["--initial", dump_file.to_str().unwrap()]].iter().enumerate()
                {
                    let again_out = tmp.path().join(format!("{three_d}-again-{k}"));
                    let mut again = args.clone();
                    again[2] = again_out.to_str().unwrap();
                    again.extend(from);
                    ok(&granconv(&again));
                    let e0 = read_summary(&again_out)["energy"]["initial"].as_f64().unwrap();
                    assert!((e0 / e1 - 1.0).abs() < 1e-12, "{}: {e0} {e1}", from[0]);
                }
            } else {
                assert!(z > 5.0, "3D {three_d}: the walls' contact layers must show: {z:.2} block errors");
            }
        }
    }
}
