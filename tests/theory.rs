//! `granconv theory` as a user meets it: the files it writes, the numbers
//! beside a run, and one-line errors for what the theory does not cover.

mod common;
use common::{granconv, ok};

#[test]
fn theory_writes_the_conductive_state_growth_rates_and_onsets() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("theory");
    let r = granconv(&["theory", "--set", "collisions.qn=2", "--points", "32", "--out", out.to_str().unwrap()]);
    ok(&r);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("onset, box (elastic sides): qN_c = "), "{stdout}");
    assert!(stdout.contains("onset, channel (periodic): qN_c = "), "{stdout}");
    for f in [
        "theory.json",
        "conductive.csv",
        "growth-rates.csv",
        "conductive-temperature.png",
        "conductive-density.svg",
        "growth-rates.png",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("theory.json")).unwrap()).unwrap();
    let box_onset = json["onset"]["box_walls"]["qn_critical"].as_f64().unwrap();
    let channel_onset = json["onset"]["channel"]["qn_critical"].as_f64().unwrap();
    // the box's one roll goes unstable before the channel's pair (tests in the library pin the numbers)
    assert!(box_onset > 1.0 && box_onset < channel_onset, "{box_onset} {channel_onset}");
    assert_eq!(json["jump"], "kinetic");
    // Δ of the headline (kinetic jump) is below the no-jump one: the jump takes part of the drop
    assert!(json["conductive"]["delta"].as_f64() < json["conductive_other_jump"]["delta"].as_f64());
    // conductive.csv: 201 heights, numpy-readable (one comment line, one header)
    let csv = std::fs::read_to_string(out.join("conductive.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[1], "height,density,area_fraction,T,heat_flux");
    assert_eq!(lines.len(), 2 + 201);
    let last: Vec<f64> = lines[lines.len() - 1].split(',').map(|v| v.parse().unwrap()).collect();
    assert!(last[4].abs() < 1e-8, "no heat flux through the lid: {}", last[4]);
}

#[test]
fn theory_beside_a_run_reads_its_config_and_profiles() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = granconv(&[
        "run",
        "--set",
        "system.n=300",
        "--set",
        "collisions.qn=1",
        "--set",
        "run.cycles=2",
        "--set",
        "run.cycle=20",
        "--out",
        run.to_str().unwrap(),
        "-q",
        "--no-plots",
    ]);
    ok(&r);
    let out = dir.path().join("theory");
    let r = granconv(&[
        "theory",
        "--run",
        run.to_str().unwrap(),
        "--no-onset",
        "--points",
        "32",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&r);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("N = 300, qN = 1"), "{stdout}");
    assert!(stdout.contains("the run: Δ = ") && !stdout.contains("n/a"), "{stdout}");
    assert!(out.join("conductive-temperature.png").is_file());
}

#[test]
fn configs_the_theory_does_not_cover_exit_2_with_one_line_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("theory");
    for (sets, key) in [
        (vec!["walls.bottom=vibrating", "walls.amplitude=0.5", "walls.frequency=0.05"], "walls.bottom"),
        (vec!["collisions.pairs=false"], "collisions.pairs"),
        (vec!["system.froude=0"], "system.froude"),
    ] {
        let mut args = vec!["theory", "--no-onset", "--out", out.to_str().unwrap()];
        for s in &sets {
            args.push("--set");
            args.push(s);
        }
        let r = granconv(&args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{sets:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(key) && stderr.contains("does not cover"), "{stderr}");
        assert!(!out.exists(), "nothing written for a refused config");
    }
    let r = granconv(&["theory", "--points", "4", "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("points"));
    let r = granconv(&["theory", "--jump", "maybe"]);
    assert_eq!(r.status.code(), Some(2));
    let r = granconv(&["theory", "--run", dir.path().to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("not a run folder"));
}

#[test]
fn a_sweep_report_sets_the_runs_below_onset_beside_the_conductive_state() {
    // a small box below its predicted onset (qN_c ≈ 10 at N = 150): the
    // report's hydrodynamic section has the qN = 1 row and the T(y) figure
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        "name = \"small-box\"\nseeds = 1\n[set]\nsystem.n = 150\nwalls.sides = \"elastic\"\nrun.cycle = 100\n\
         run.warmup_cycles = 2\nrun.cycles = 4\nmeasure.grid = [6, 6]\nmeasure.circulation_grid = [6, 6]\n\
         [vary]\n\"collisions.qn\" = [0, 1]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    ok(&granconv(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2", "--no-plots"]));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("puts the onset of this box (modes k = πj/W) at qN_c = "), "{report}");
    let row = report.lines().find(|l| l.starts_with("| 1 | ")).unwrap_or_else(|| panic!("{report}"));
    // MD Δ ± error, then the two predictions, both positive
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let (kinetic, none): (f64, f64) = (cells[3].parse().unwrap(), cells[4].parse().unwrap());
    assert!(kinetic > 0.0 && none > kinetic, "{row}");
    assert!(report.contains("The MD's Δ lies between the two predictions at "), "{report}");
    assert!(report.contains("(hydrodynamics-profiles.png)"), "{report}");
    let png = std::fs::read(out.join("hydrodynamics-profiles.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}
