//! Regression fingerprints: SHA-256 hashes of the outputs of five small runs
//! (a box, a periodic channel, an ideal gas, a TC run with a thermal top,
//! and a run interrupted by SIGTERM and resumed), compared with the hashes
//! stored in `tests/fingerprints/reference.txt`.
//!
//! A change that alters trajectories fails this test; it must say so in its
//! commit and update the reference on purpose:
//!
//! ```sh
//! GRANCONV_UPDATE_FINGERPRINTS=1 cargo test --release --test fingerprints
//! ```
//!
//! `GRANCONV_BIN=path/to/granconv` runs another binary (e.g. one built from
//! an older commit) instead of this build's, to compare two versions.
//!
//! Hashed: summary.json without its timings (cpu/wall seconds, collisions
//! per second), every entry of fields.npz (its metadata likewise without
//! timings), windows.csv, profiles.csv, fields.vti and snapshots.lammpstrj,
//! byte for byte (`sha256sum` gives the same hashes for the plain files).

mod common;

use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

const CASES: [&str; 5] = ["box", "channel", "ideal", "tc", "vibrating"];
const TIMINGS: [&str; 3] = ["cpu_seconds", "wall_seconds", "collisions_per_second"];
const PLAIN_FILES: [&str; 4] = ["windows.csv", "profiles.csv", "fields.vti", "snapshots.lammpstrj"];

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fingerprints")
}

fn binary() -> PathBuf {
    std::env::var_os("GRANCONV_BIN").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_granconv")), PathBuf::from)
}

fn granconv(args: &[&str]) -> Output {
    granconv_with(args, &[])
}

/// `granconv` with these environment variables set for the run.
fn granconv_with(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(binary()).envs(env.iter().copied()).args(args).output().expect("binary runs")
}

fn stored() -> String {
    std::fs::read_to_string(fixtures().join("reference.txt")).expect("tests/fingerprints/reference.txt")
}

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

fn without_timings(mut v: serde_json::Value) -> Vec<u8> {
    let map = v.as_object_mut().expect("a JSON object");
    for key in TIMINGS {
        assert!(map.remove(key).is_some(), "{key} missing");
    }
    serde_json::to_vec(&v).unwrap()
}

/// `name sha256` lines for one finished run folder.
fn fingerprint(dir: &Path) -> Vec<(String, String)> {
    let mut lines = Vec::new();
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    lines.push(("summary.json".to_string(), hex(&without_timings(summary))));
    let mut npz = zip::ZipArchive::new(std::fs::File::open(dir.join("fields.npz")).unwrap()).unwrap();
    for k in 0..npz.len() {
        let mut entry = npz.by_index(k).unwrap();
        let name = entry.name().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "metadata_json.npy" {
            // .npy version 1: magic (6), version (2), header length (2, LE)
            let start = 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
            let meta: serde_json::Value = serde_json::from_slice(&bytes[start..]).unwrap();
            bytes = without_timings(meta);
        }
        lines.push((format!("fields.npz:{name}"), hex(&bytes)));
    }
    for file in PLAIN_FILES {
        lines.push((file.to_string(), hex(&std::fs::read(dir.join(file)).unwrap())));
    }
    lines
}

fn run_case(case: &str, out: &Path) {
    run_case_with(case, out, &[]);
}

/// `run_case` with these environment variables set for the run.
fn run_case_with(case: &str, out: &Path, env: &[(&str, &str)]) {
    let config = fixtures().join(format!("{case}.toml"));
    let r = granconv_with(&["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots", "-q"], env);
    common::ok(&r);
}

/// The engine's baseline event loop (`GRANCONV_PORTABLE_LOOP` set; on a CPU
/// with x86-64-v3 a run otherwise takes the loop compiled for it) gives the
/// same outputs bit for bit: the stored fingerprints of the box and the
/// vibrating base.
#[test]
fn the_portable_event_loop_gives_the_stored_fingerprints() {
    let tmp = tempfile::tempdir().unwrap();
    let stored = stored();
    for case in ["box", "vibrating"] {
        let out = tmp.path().join(case);
        run_case_with(case, &out, &[("GRANCONV_PORTABLE_LOOP", "1")]);
        for (name, hash) in fingerprint(&out) {
            let line = format!("{case} {name} {hash}");
            assert!(stored.lines().any(|s| s == line), "the portable loop differs: {line}");
        }
    }
}

/// Runs `resumed.toml`, stops it with SIGTERM after its second checkpoint
/// and continues it with `--resume`.
fn run_interrupted(out: &Path) {
    let config = fixtures().join("resumed.toml");
    let args = ["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots", "-q"];
    let stopped = common::signal_after_checkpoint(&binary(), &args, out, libc::SIGTERM, Duration::from_millis(150));
    assert_eq!(stopped.status.code(), Some(1), "the run must be interrupted, not finish: make resumed.toml longer");
    common::ok(&granconv(&["run", "--resume", out.to_str().unwrap(), "--no-plots", "-q"]));
}

fn render(all: &[(String, Vec<(String, String)>)]) -> String {
    let mut text = String::from(
        "# SHA-256 of the outputs of tests/fingerprints/*.toml (tests/fingerprints.rs).\n\
         # Update only on purpose, in the commit that changes trajectories:\n\
         # GRANCONV_UPDATE_FINGERPRINTS=1 cargo test --release --test fingerprints\n",
    );
    for (case, lines) in all {
        for (name, hash) in lines {
            text.push_str(&format!("{case} {name} {hash}\n"));
        }
    }
    text
}

#[test]
fn outputs_match_the_stored_fingerprints() {
    let tmp = tempfile::tempdir().unwrap();
    let mut all = Vec::new();
    for case in CASES {
        let out = tmp.path().join(case);
        run_case(case, &out);
        all.push((case.to_string(), fingerprint(&out)));
    }
    // the interrupted-and-resumed run against its own straight run, and both
    // against the reference
    let straight = tmp.path().join("resumed-straight");
    run_case("resumed", &straight);
    let resumed = tmp.path().join("resumed");
    run_interrupted(&resumed);
    assert_eq!(fingerprint(&straight), fingerprint(&resumed), "resuming changed the results");
    all.push(("resumed".to_string(), fingerprint(&resumed)));

    let text = render(&all);
    let reference = fixtures().join("reference.txt");
    if std::env::var_os("GRANCONV_UPDATE_FINGERPRINTS").is_some() {
        std::fs::write(&reference, &text).unwrap();
        return;
    }
    let stored = stored();
    let differing: Vec<&str> =
        text.lines().filter(|l| !l.starts_with('#')).filter(|l| !stored.lines().any(|s| s == *l)).collect();
    assert!(
        differing.is_empty()
            && stored.lines().filter(|l| !l.starts_with('#')).count()
                == text.lines().filter(|l| !l.starts_with('#')).count(),
        "outputs differ from tests/fingerprints/reference.txt (a change of trajectories must update it on purpose):\n{}",
        differing.join("\n")
    );
}
