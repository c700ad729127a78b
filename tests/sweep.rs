//! Sweeps: expansion, local parallel runs, resume after a half-written run,
//! the manifest and the Slurm script, collect, and bad sweep input.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command;

fn write_sweep(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    path
}

const NAMES: [&str; 4] = ["0000-qn0-seed1", "0001-qn0-seed2", "0002-qn10-seed1", "0003-qn10-seed2"];

fn run_tiny(base: &Path) -> PathBuf {
    let sweep = write_sweep(base, TINY);
    let out = base.join("out");
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2", "--no-plots"]));
    out
}

#[test]
fn a_sweep_runs_every_combination_and_collects_them() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_tiny(tmp.path());
    let manifest = std::fs::read_to_string(out.join("manifest.tsv")).unwrap();
    let lines: Vec<&str> = manifest.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines.len(), 4);
    for (k, name) in NAMES.iter().enumerate() {
        assert_eq!(lines[k], format!("{k}\t{name}\truns/{name}\tconfigs/{name}.toml"));
        let s = summary_without_timings(&out.join("runs").join(name));
        assert_eq!(s["seed"], if k % 2 == 0 { 1 } else { 2 });
        assert_eq!(s["qn"].as_f64(), Some(if k < 2 { 0.0 } else { 10.0 }));
        assert_eq!(s["config"]["walls"]["sides"], "periodic");
        assert!(s["roll_speed"].is_f64(), "channels report the roll speed");
    }
    // runs.csv: a row per run with the varied keys and the summary's numbers
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut rows = runs.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    for col in
        ["index", "name", "collisions.qn", "run.seed", "delta", "delta_err", "c_tot", "c_tot_err", "abs_circulation"]
    {
        assert!(header.contains(&col), "{col} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = rows.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let c_tot: Vec<f64> = rows.iter().map(|r| r[col("c_tot")].parse().unwrap()).collect();
    for (k, name) in NAMES.iter().enumerate() {
        let s = summary_without_timings(&out.join("runs").join(name));
        assert_eq!(c_tot[k], s["c_tot"].as_f64().unwrap());
    }
    // aggregated.csv: seeds averaged, with the standard error of the two
    let agg = std::fs::read_to_string(out.join("aggregated.csv")).unwrap();
    let mut lines = agg.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert!(!header.contains(&"run.seed"));
    assert_eq!(rows[0][at("collisions.qn")], "0");
    assert_eq!(rows[0][at("count")], "2");
    let mean: f64 = rows[1][at("c_tot_mean")].parse().unwrap();
    let stderr: f64 = rows[1][at("c_tot_stderr")].parse().unwrap();
    assert!((mean - (c_tot[2] + c_tot[3]) / 2.0).abs() < 1e-15);
    assert!((stderr - (c_tot[2] - c_tot[3]).abs() / 2.0).abs() < 1e-15);
    // C_tot recomputed from the stored windows is the run's own C_tot
    for name in NAMES {
        let dir = out.join("runs").join(name);
        let s = summary_without_timings(&dir);
        let (w, h) = (s["width"].as_f64().unwrap(), s["height"].as_f64().unwrap());
        let stored = granconv::io::npz::read_fields(&dir.join("fields.npz"), w, h).unwrap();
        let merged = |k| {
            granconv::analysis::windows::c_tot_merged(
                [6, 6],
                [3, 3],
                true,
                &stored.window_ux,
                &stored.window_uy,
                &stored.window_density,
                k,
            )
            .unwrap()
        };
        let own = s["c_tot"].as_f64().unwrap();
        assert!((merged(1) - own).abs() <= 1e-12 * own.abs().max(1e-6), "{name}: {} vs {own}", merged(1));
        assert!(merged(3).is_finite());
    }
    // fits, figures, report
    let fits: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fits.json")).unwrap()).unwrap();
    assert_eq!(fits["granconv"], env!("CARGO_PKG_VERSION"));
    let observables: Vec<&str> =
        fits["fits"].as_array().unwrap().iter().map(|f| f["observable"].as_str().unwrap()).collect();
    assert_eq!(observables, ["c_tot", "c_tot_over_t", "c_tot_main_grid"]);
    // two qN values cannot place an onset with a baseline: no fit, and the report says why
    assert!(fits["fits"].as_array().unwrap().iter().all(|f| f["fit"].is_null()), "{fits}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("C_tot against the averaging window"), "{report}");
    assert!(report.contains("No onset fit of `c_tot`") && report.contains("this series has 2 (0, 10)"), "{report}");
    assert!(!report.contains("-inf") && !report.contains("0.00 ± 0.00"), "{report}");
    // no zero printed with a sign (the old window table's -0.00000)
    let signed_zero = |t: &str| t.starts_with("-0") && t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.');
    assert!(!report.split([' ', '|']).any(signed_zero), "{report}");
    // not a preset: no comparison with the paper
    assert!(report.contains("This report is about this sweep alone") && !report.contains("(paper)"), "{report}");
    assert!(!report.contains("qN_c = 18") && !report.contains("0.0013"), "{report}");
    // six windows: windows of 4 and more cycles cannot be merged twice
    assert!(report.contains("| n/a |"), "{report}");
    // C_tot on both grids in runs.csv
    let runs_header = runs.lines().find(|l| !l.starts_with('#')).unwrap();
    assert!(runs_header.contains(",c_tot_main_grid,") && runs_header.contains(",c_tot_extrapolated,"), "{runs_header}");
    // the hydrodynamic prediction for this channel, beside the measurement
    assert!(report.contains("### Granular hydrodynamics"), "{report}");
    assert!(report.contains("puts the onset of this channel (modes k = 2πj/W) at qN_c = "), "{report}");
    for figure in ["fig2-delta-heat-flux", "fig5-c-tot", "c-tot-over-t", "roll-speed"] {
        assert!(report.contains(&format!("{figure}.png")), "{figure} in the report");
        let png = std::fs::read(out.join(format!("{figure}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(out.join(format!("{figure}.svg")).exists());
    }
    // granconv plot redraws the figures of a sweep folder
    std::fs::remove_file(out.join("fig5-c-tot.png")).unwrap();
    ok(&granconv(&["plot", out.to_str().unwrap()]));
    assert!(out.join("fig5-c-tot.png").exists());
}

#[test]
fn runs_made_one_by_one_under_runs_are_collected_like_a_sweep() {
    // e.g. runs started with --from, which a sweep file cannot express
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("hysteresis");
    for (name, qn) in [("a", "0"), ("b", "6"), ("c", "12")] {
        let out = dir.join("runs").join(name);
        ok(&granconv(&[
            "run",
            "-q",
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "system.n=150",
            "--set",
            "run.cycle=50",
            "--set",
            "run.cycles=4",
            "--set",
            "measure.grid=[6, 6]",
            "--set",
            "measure.circulation_grid=[6, 6]",
            "--set",
            &format!("collisions.qn={qn}"),
        ]));
    }
    ok(&granconv(&["collect", dir.to_str().unwrap(), "-q"]));
    let runs = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut lines = runs.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // the one key that differs is the varied one; the box's pattern columns follow
    assert_eq!(&header[..3], ["index", "name", "collisions.qn"]);
    for col in ["two_roll_fraction", "reversals", "circulation_main_grid", "circulation_circles", "measured_time"] {
        assert!(header.contains(&col), "{col} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.iter().map(|r| (r[1], r[2])).collect::<Vec<_>>(), [("a", "0.0"), ("b", "6.0"), ("c", "12.0")]);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("# Sweep `hysteresis`") && report.contains("two-roll windows"), "{report}");
    // granconv plot draws such a folder's figures and its runs' pictures
    std::fs::remove_file(dir.join("fig3-circulation.png")).unwrap();
    ok(&granconv(&["plot", dir.to_str().unwrap(), "--runs"]));
    assert!(dir.join("fig3-circulation.png").exists() && dir.join("runs/b/velocity-density.png").exists());
    // a folder with neither a plan nor runs is refused by name
    let r = granconv(&["collect", tmp.path().join("nothing").to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn a_sweep_started_again_skips_finished_runs_and_redoes_half_written_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_tiny(tmp.path());
    let runs = out.join("runs");
    let before: Vec<serde_json::Value> = NAMES.iter().map(|n| summary_without_timings(&runs.join(n))).collect();
    let untouched = std::fs::metadata(runs.join(NAMES[0]).join("summary.json")).unwrap().modified().unwrap();
    // run 1: killed after writing half its results (no summary.json);
    // run 2: a folder with only a damaged checkpoint and junk;
    // run 3: its config.toml is someone else's
    std::fs::remove_file(runs.join(NAMES[1]).join("summary.json")).unwrap();
    std::fs::write(runs.join(NAMES[1]).join("fields.npz"), b"half").unwrap();
    std::fs::remove_dir_all(runs.join(NAMES[2])).unwrap();
    std::fs::create_dir_all(runs.join(NAMES[2])).unwrap();
    std::fs::write(runs.join(NAMES[2]).join("checkpoint.bin"), b"GRANCONVjunk").unwrap();
    std::fs::write(runs.join(NAMES[2]).join("stray.txt"), b"junk").unwrap();
    std::fs::write(runs.join(NAMES[3]).join("config.toml"), b"[system]\nn = 7\n").unwrap();
    let sweep = tmp.path().join("sweep.toml");
    let again = granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots"]);
    ok(&again);
    let log = String::from_utf8_lossy(&again.stderr);
    assert!(log.contains("1 finished already"), "{log}");
    for (k, name) in NAMES.iter().enumerate() {
        assert_eq!(summary_without_timings(&runs.join(name)), before[k], "run {name} redone identically");
    }
    assert!(!runs.join(NAMES[2]).join("stray.txt").exists());
    assert_eq!(std::fs::metadata(runs.join(NAMES[0]).join("summary.json")).unwrap().modified().unwrap(), untouched);
    // a third time: nothing to do
    let third = granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots"]);
    ok(&third);
    assert!(String::from_utf8_lossy(&third.stderr).contains("4 finished already"));
}

/// One run of ~2 s with a checkpoint every cycle, long enough to interrupt.
const SLOW: &str = r#"
name = "slow"
[set]
system.n = 1000
run.cycle = 100
run.warmup_cycles = 4
run.cycles = 40
run.checkpoint_every = 1
measure.grid = [10, 10]
[vary]
"collisions.qn" = [20]
"#;

#[test]
fn an_interrupted_run_of_a_sweep_continues_from_its_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = write_sweep(tmp.path(), SLOW);
    let out = tmp.path().join("out");
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--emit", "slurm"]));
    // the run, as a Slurm task would start it, stopped by SIGTERM after its first checkpoint
    let manifest = out.join("manifest.tsv");
    let child = Command::new(env!("CARGO_BIN_EXE_granconv"))
        .args(["run", "--manifest", manifest.to_str().unwrap(), "--index", "0", "--no-plots", "-q"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let dir = out.join("runs").join("0000-qn20");
    let start = std::time::Instant::now();
    while !dir.join("checkpoint.bin").exists() {
        assert!(start.elapsed().as_secs() < 60, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(150));
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let stopped = child.wait_with_output().unwrap();
    assert_eq!(stopped.status.code(), Some(1), "{}", String::from_utf8_lossy(&stopped.stderr));
    assert!(dir.join("partial.json").exists() && !dir.join("summary.json").exists());
    // the sweep continues it from the checkpoint, and the result is the straight run's
    let again = granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots"]);
    ok(&again);
    assert!(String::from_utf8_lossy(&again.stderr).contains("1 to continue from checkpoints"));
    let straight = tmp.path().join("straight");
    let config = out.join("configs").join("0000-qn20.toml");
    ok(&granconv(&["run", config.to_str().unwrap(), "--out", straight.to_str().unwrap(), "--no-plots", "-q"]));
    assert_eq!(summary_without_timings(&dir), summary_without_timings(&straight));
}

#[test]
fn a_manifest_line_run_by_hand_equals_granconv_run_with_its_config() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = write_sweep(tmp.path(), TINY);
    let out = tmp.path().join("out");
    let emit =
        granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--emit", "slurm", "--jobs", "3"]);
    ok(&emit);
    let stdout = String::from_utf8_lossy(&emit.stdout);
    assert!(stdout.contains("sbatch") && stdout.contains("parallel -j 3"), "{stdout}");
    assert!(!out.join("runs").join(NAMES[0]).exists(), "--emit runs nothing");
    // the script is valid bash and asks for the array of the manifest
    let script = out.join("sweep.sbatch");
    let check = Command::new("bash").arg("-n").arg(&script).output().unwrap();
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("#SBATCH --array=0-3%3"), "{text}");
    // the tiny runs ask for the floor of 256 MiB
    assert!(text.contains("#SBATCH --mem=256M\n"), "{text}");
    assert!(text.contains("run --manifest") && text.contains("--index \"$SLURM_ARRAY_TASK_ID\""), "{text}");
    assert!(text.contains(env!("CARGO_BIN_EXE_granconv")));
    // line 2 by hand, and the same config through granconv run
    let manifest = out.join("manifest.tsv");
    ok(&granconv(&["run", "--manifest", manifest.to_str().unwrap(), "--index", "2", "-q", "--no-plots"]));
    let by_hand = tmp.path().join("by-hand");
    let config = out.join("configs").join(format!("{}.toml", NAMES[2]));
    ok(&granconv(&["run", config.to_str().unwrap(), "--out", by_hand.to_str().unwrap(), "-q", "--no-plots"]));
    assert_eq!(summary_without_timings(&out.join("runs").join(NAMES[2])), summary_without_timings(&by_hand));
    // a finished line is skipped; an index past the end is refused
    let again = granconv(&["run", "--manifest", manifest.to_str().unwrap(), "--index", "2"]);
    ok(&again);
    assert!(String::from_utf8_lossy(&again.stderr).contains("finished already"));
    let past = granconv(&["run", "--manifest", manifest.to_str().unwrap(), "--index", "4"]);
    assert_eq!(past.status.code(), Some(2));
    let err = String::from_utf8_lossy(&past.stderr);
    assert!(err.contains("--index 4 is out of range") && err.contains("4 runs"), "{err}");
    let no_index = granconv(&["run", "--manifest", manifest.to_str().unwrap()]);
    assert_eq!(no_index.status.code(), Some(2));
    // collect works on what has finished and names the rest
    let collected = granconv(&["collect", out.to_str().unwrap()]);
    ok(&collected);
    assert!(String::from_utf8_lossy(&collected.stdout).contains("collected 1 of 4 runs"));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Not finished") && report.contains(NAMES[0]));
}

#[test]
fn bad_sweeps_exit_2_naming_the_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &str); 8] = [
        ("[vary]\n\"collisions.qn\" = 5\n", "expected a non-empty list"),
        ("[vary]\n\"system.nn\" = [1, 2]\n", "system.nn"),
        ("[vary]\n\"collisions.qm\" = [0, 1]\n", "[vary] \"collisions.qm\": `collisions.qm`: unknown field `qm`"),
        ("[set]\n\"system.n\" = 2.5\n", "[set] \"system.n\": `system.n`: expected an integer, got 2.5"),
        ("seeds = 2\n[vary]\n\"run.seed\" = [1]\n", "not both"),
        ("[vary]\n\"system.n\" = [-5]\n", "system.n"),
        ("colour = 3\n", "colour"),
        ("[analysis]\nfit_min_qn = 10\nfit_max_qn = 5\n", "fit_min_qn"),
    ];
    for (k, (text, message)) in cases.iter().enumerate() {
        let sweep = tmp.path().join(format!("bad{k}.toml"));
        std::fs::write(&sweep, text).unwrap();
        let out = tmp.path().join(format!("out{k}"));
        let r = granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(r.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(message), "{text}: {err}");
        assert!(!err.contains("--set"), "names no flag the user did not type: {err}");
        assert!(!out.exists(), "nothing written for a bad sweep");
    }
    let r = granconv(&["sweep", "--preset", "paper-moon"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("paper-box"));
    // a folder holding another sweep is not overwritten without --force
    let sweep = write_sweep(tmp.path(), TINY);
    let out = tmp.path().join("taken");
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--emit", "slurm"]));
    let other = write_sweep(tmp.path(), &TINY.replace("[0, 10]", "[0, 20]"));
    let r = granconv(&["sweep", other.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("holds another sweep"));
    let r = granconv(&["sweep", other.to_str().unwrap(), "--out", out.to_str().unwrap(), "--emit", "slurm", "--force"]);
    ok(&r);
    // --set may not touch a varied key
    let r = granconv(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--set",
        "collisions.qn=3",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("varied by the sweep"));
}

#[test]
fn the_presets_expand_to_the_papers_systems() {
    let tmp = tempfile::tempdir().unwrap();
    for (preset, sides, runs, top) in [("paper-box", "elastic", 45, 50.0), ("paper-channel", "periodic", 33, 40.0)] {
        let out = tmp.path().join(preset);
        ok(&granconv(&["sweep", "--preset", preset, "--out", out.to_str().unwrap(), "--emit", "slurm"]));
        let plan: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
        let list = plan["runs"].as_array().unwrap();
        assert_eq!(list.len(), runs);
        let last = out.join("configs").join(format!("{}.toml", list[runs - 1]["name"].as_str().unwrap()));
        let config = std::fs::read_to_string(last).unwrap();
        assert!(config.contains(&format!("sides = \"{sides}\"")), "{config}");
        assert!(config.contains(&format!("qn = {top:?}")), "{config}");
        assert!(config.contains("n = 2300"), "{config}");
    }
}

#[test]
fn a_run_held_by_another_process_is_left_alone() {
    use std::os::fd::AsRawFd;
    let tmp = tempfile::tempdir().unwrap();
    let sweep = write_sweep(tmp.path(), TINY);
    let out = tmp.path().join("out");
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--emit", "slurm"]));
    // another process (here: this test) is running run 1
    let busy = out.join("runs").join(NAMES[1]);
    std::fs::create_dir_all(&busy).unwrap();
    std::fs::write(busy.join("stray.txt"), b"its files").unwrap();
    let lock = std::fs::File::create(out.join("runs").join(format!(".{}.lock", NAMES[1]))).unwrap();
    assert_eq!(unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) }, 0);
    let manifest = out.join("manifest.tsv");
    let r = granconv(&["run", "--manifest", manifest.to_str().unwrap(), "--index", "1", "-q"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("being run by another process"));
    let r = granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots"]);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains(&format!("run {} skipped", NAMES[1])) && err.contains("1 runs failed"), "{err}");
    assert!(busy.join("stray.txt").exists(), "the other process's files are untouched");
    for name in [NAMES[0], NAMES[2], NAMES[3]] {
        assert!(out.join("runs").join(name).join("summary.json").exists());
    }
    // once it is released, the sweep finishes the run
    drop(lock);
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots", "-q"]));
    assert!(busy.join("summary.json").exists() && !busy.join("stray.txt").exists());
}
