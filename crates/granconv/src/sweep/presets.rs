//! Built-in sweeps: the paper's two systems (`granconv sweep --preset NAME`).
//!
//! Statistics: three seeds per qN (both roll senses occur, and a bootstrap
//! over seeds gives the fit errors), 20 warm-up cycles (at least ≈ 4,500 time units,
//! about one thermal relaxation time N sqrt(π/T)) and 80 measured cycles of
//! 250 collisions per particle. Both presets together are 78 runs, about
//! 21 minutes on 2 cores (measured: 688 s + 559 s).

/// (name, what it is, sweep-file text)
pub const PRESETS: &[(&str, &str, &str)] = &[
    ("paper-box", "the paper's box, elastic sides, qN 0 to 50 (Figs. 2 and 3)", PAPER_BOX),
    ("paper-channel", "the paper's periodic channel, qN 0 to 40 (Figs. 4 and 5)", PAPER_CHANNEL),
    ("vibrated-box", "the paper's box at qN = 20 on vibrating bases of one plate speed", VIBRATED_BOX),
];

pub const VIBRATED_BOX: &str = r#"# granconv preset `vibrated-box`: the paper's box at qN = 20 with a vibrating
# base in place of the thermal one (docs/vibrated-box.md compares the two).
# The sines share one speed, Aω = 0.58 (⟨V²⟩ = 0.168), so to leading order
# in A they inject the same power, chosen near the thermal base's
# Q(0) = 0.0188 at qN = 20; A spans a factor 10 at that speed. The sawtooth
# has the same ⟨V²⟩ but, always rising, injects at first order in V: more.
name = "vibrated-box"
seeds = 2

[set]
"walls.sides" = "elastic"
"walls.bottom" = "vibrating"
"collisions.qn" = 20
"run.warmup_cycles" = 20
"run.cycles" = 80

[zip]
"walls.waveform" = ["sine", "sine", "sine", "sawtooth"]
"walls.amplitude" = [0.02, 0.05, 0.2, 0.05]
"walls.frequency" = [4.615, 1.846, 0.4615, 4.101]
"#;

pub const PAPER_BOX: &str = r#"# granconv preset `paper-box`: the paper's box (PRL 85, 1230, Figs. 2 and 3).
# N = 2300, area fraction 0.18, Fr = 0.1, thermal base, elastic top and sides.
name = "paper-box"
seeds = 3

[set]
"walls.sides" = "elastic"
"run.warmup_cycles" = 20
"run.cycles" = 80

[vary]
"collisions.qn" = [0, 2, 4, 6, 8, 10, 13, 16, 20, 25, 30, 34, 38, 44, 50]

[analysis]
# The paper sees one- and two-roll states coexist from qN = 34 on, where a
# single square-root law cannot hold; the onset fit uses qN <= 32.
fit_max_qn = 32
"#;

pub const PAPER_CHANNEL: &str = r#"# granconv preset `paper-channel`: the paper's periodic channel (PRL 85, 1230, Figs. 4 and 5).
# N = 2300, area fraction 0.18, Fr = 0.1, thermal base, elastic top, periodic sides.
name = "paper-channel"
seeds = 3

[set]
"walls.sides" = "periodic"
"run.warmup_cycles" = 20
"run.cycles" = 80

[vary]
"collisions.qn" = [0, 4, 8, 12, 16, 20, 24, 28, 32, 36, 40]
"#;

/// The text of a preset, or a message listing them.
pub fn preset(name: &str) -> Result<&'static str, String> {
    PRESETS.iter().find(|(n, _, _)| *n == name).map(|(_, _, text)| *text).ok_or_else(|| {
        let names: Vec<String> = PRESETS.iter().map(|(n, what, _)| format!("{n} ({what})")).collect();
        format!("no preset `{name}`; the presets are: {}", names.join(", "))
    })
}
