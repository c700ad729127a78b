//! The Slurm job array of a sweep, submitted to a real Slurm. Needs a
//! running cluster (`sbatch` on PATH); `.ci/run` starts a one-node cluster on
//! loopback (ci/slurm-up.sh) and runs this with `--ignored`.

mod common;
use common::*;

use std::process::Command;
use std::time::{Duration, Instant};

#[test]
#[ignore = "needs a Slurm cluster: .ci/run starts one (ci/slurm-up.sh)"]
fn the_emitted_job_array_runs_under_slurm_and_collects() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("sweep.toml");
    std::fs::write(&sweep, TINY).unwrap();
    let out = tmp.path().join("on-slurm");
    ok(&granconv(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--emit",
        "slurm",
        "--jobs",
        "2",
    ]));
    // sbatch --wait returns when every task of the array has ended
    let start = Instant::now();
    let mut child = Command::new("sbatch")
        .args(["--wait", "--parsable"])
        .arg(out.join("sweep.sbatch"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sbatch on PATH");
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            let _ = Command::new("scancel").arg("--user=root").status();
            panic!("the array did not finish in 5 minutes");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let submitted = child.wait_with_output().unwrap();
    let logs: Vec<_> = std::fs::read_dir(out.join("logs")).unwrap().map(|e| e.unwrap().path()).collect();
    let log_text: String = logs.iter().map(|p| std::fs::read_to_string(p).unwrap_or_default()).collect();
    assert!(
        submitted.status.success(),
        "sbatch: {}{}\ntask logs:\n{log_text}",
        String::from_utf8_lossy(&submitted.stdout),
        String::from_utf8_lossy(&submitted.stderr)
    );
    assert_eq!(logs.len(), 4, "one log per array task: {logs:?}");
    let collected = granconv(&["collect", out.to_str().unwrap()]);
    ok(&collected);
    assert!(String::from_utf8_lossy(&collected.stdout).contains("collected 4 of 4 runs"));
    // the same sweep run locally gives the same runs, bit for bit
    let local = tmp.path().join("local");
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", local.to_str().unwrap(), "--no-plots", "-q"]));
    for name in ["0000-qn0-seed1", "0001-qn0-seed2", "0002-qn10-seed1", "0003-qn10-seed2"] {
        assert_eq!(
            summary_without_timings(&out.join("runs").join(name)),
            summary_without_timings(&local.join("runs").join(name)),
            "{name}"
        );
    }
    let runs_csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs_csv.lines().filter(|l| !l.starts_with('#')).count(), 5);
}
