//! `granconv validate --quick` is part of the test suite: every physics
//! check must pass, and the table and figures must be written.

use std::process::Command;

#[test]
fn quick_validation_passes_and_writes_its_table_and_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("validation");
    let r = Command::new(env!("CARGO_BIN_EXE_granconv"))
        .args(["validate", "--quick", "--out", out.to_str().unwrap()])
        .output()
        .expect("binary runs");
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(0), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() >= 16, "{csv}");
    assert!(rows.iter().all(|r| r.ends_with(",true")), "{csv}");
    let md = std::fs::read_to_string(out.join("validation.md")).unwrap();
    for check in [
        "energy-conservation",
        "energy-ledger",
        "barometric-ideal-gas",
        "elastic-equilibrium",
        "enskog-frequency",
        "haff-cooling",
        "channel-momentum",
        "thermal-wall",
        "spheres-equilibrium",
        "spheres-haff",
        "spheres-rough-cooling",
    ] {
        assert!(md.contains(check), "{check} missing from the table");
        assert!(out.join(format!("{check}.png")).exists() && out.join(format!("{check}.svg")).exists());
    }
}

#[test]
fn a_failing_selection_is_reported_by_name() {
    // no check matches: an empty table is a usage mistake, not a pass
    let r = Command::new(env!("CARGO_BIN_EXE_granconv"))
        .args([
            "validate",
            "--only",
            "no-such-check",
            "--out",
            tempfile::tempdir().unwrap().path().join("v").to_str().unwrap(),
        ])
        .output()
        .expect("binary runs");
    assert_eq!(r.status.code(), Some(2), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no-such-check"));
}
