//! Helpers shared by the command-line tests.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub fn granconv(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_granconv")).args(args).output().expect("binary runs")
}

/// Asserts exit code 0, showing what the command printed otherwise.
pub fn ok(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `granconv run --out OUT -q ARGS` refused as bad input: exit 2, one line
/// naming `message`, and nothing left at OUT.
pub fn refused_run(out: &Path, args: &[&str], message: &str) {
    let mut all = vec!["run", "--out", out.to_str().unwrap(), "-q"];
    all.extend(args);
    let r = granconv(&all);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains(message), "expected `{message}` in {err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists(), "nothing left behind");
}

/// A finished run's summary.json without the fields that time the run.
pub fn summary_without_timings(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("finished run");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["cpu_seconds", "wall_seconds", "collisions_per_second"] {
        v.as_object_mut().unwrap().remove(key);
    }
    v
}

/// A sweep of 2 qN × 2 seeds of a small channel, a fraction of a second a run.
pub const TINY: &str = r#"
name = "tiny"
seeds = 2
[set]
system.n = 150
walls.sides = "periodic"
run.cycle = 100
run.warmup_cycles = 2
run.cycles = 6
run.checkpoint_every = 1
measure.grid = [6, 6]
measure.circulation_grid = [6, 6]
measure.correlation_grid = [3, 3]
[vary]
"collisions.qn" = [0, 10]
"#;

/// Starts `binary` with `args` (a run writing into `dir`), waits for its
/// first checkpoint plus `extra`, then sends it `signal` (libc's number)
/// and returns what it printed.
pub fn signal_after_checkpoint(binary: &Path, args: &[&str], dir: &Path, signal: i32, extra: Duration) -> Output {
    let child = Command::new(binary).args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    while !dir.join("checkpoint.bin").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint appeared");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(extra);
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, signal) };
    child.wait_with_output().unwrap()
}
