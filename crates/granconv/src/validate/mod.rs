//! `granconv validate`: independent physics checks against exact identities
//! and textbook theory (docs/MODEL.md, "Textbook checks"; VALIDATION.md gives the
//! theory, the sources and how each tolerance is derived).
//!
//! Each check runs its own small simulation with a fixed seed and returns
//! rows of (expected, measured ± error, tolerance, pass) and a figure of
//! measurement against theory.

mod checks;
mod hydro;
pub mod kinetic;
mod mixtures;
mod plate;
pub mod spheres;
pub mod theory;

use crate::plot::Series;
use serde::Serialize;

/// How big the runs are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// About a minute on two cores: what CI runs.
    Quick,
    /// More disks and longer runs, for tighter statistics.
    Full,
}

impl Level {
    /// `quick` when Quick, `full` when Full.
    pub fn pick<T>(self, quick: T, full: T) -> T {
        match self {
            Level::Quick => quick,
            Level::Full => full,
        }
    }
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub check: String,
    pub quantity: String,
    pub expected: f64,
    pub measured: f64,
    /// Statistical standard error of `measured` (NaN for exact identities).
    pub error: f64,
    /// Largest |measured - expected| that passes.
    pub tolerance: f64,
    /// "within": passes when |measured - expected| ≤ tolerance;
    /// "at_least": passes when measured ≥ expected.
    pub kind: &'static str,
    pub pass: bool,
}

impl Row {
    pub fn new(check: &str, quantity: &str, expected: f64, measured: f64, error: f64, tolerance: f64) -> Row {
        let pass = (measured - expected).abs() <= tolerance && measured.is_finite();
        Row {
            check: check.into(),
            quantity: quantity.into(),
            expected,
            measured,
            error,
            tolerance,
            kind: "within",
            pass,
        }
    }

    /// A row that passes when `measured` is at least `bound`.
    pub fn at_least(check: &str, quantity: &str, bound: f64, measured: f64) -> Row {
        Row {
            check: check.into(),
            quantity: quantity.into(),
            expected: bound,
            measured,
            error: f64::NAN,
            tolerance: f64::NAN,
            kind: "at_least",
            pass: measured >= bound,
        }
    }
}

/// A figure of one check.
pub struct Figure {
    pub name: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// What one check produced.
pub struct Outcome {
    pub rows: Vec<Row>,
    pub figure: Figure,
}

/// A named check.
pub type NamedCheck = (&'static str, fn(Level) -> Outcome);

/// All checks, in the order of the table.
pub fn all_checks() -> Vec<NamedCheck> {
    vec![
        ("energy-conservation", checks::energy_conservation),
        ("energy-ledger", checks::energy_ledger),
        ("barometric-ideal-gas", checks::barometric_ideal_gas),
        ("elastic-equilibrium", checks::elastic_equilibrium),
        ("enskog-frequency", checks::collision_frequency),
        ("haff-cooling", checks::haff_cooling),
        ("channel-momentum", checks::channel_momentum),
        ("thermal-wall", checks::thermal_wall),
        ("plate-contact-times", plate::contact_times),
        ("plate-ledger", plate::ledger_and_gap),
        ("bouncing-ball", plate::bouncing_ball),
        ("plate-power", plate::small_amplitude_power),
        ("vibrated-bed-scaling", plate::vibrated_bed_scaling),
        ("conductive-state", hydro::conductive_state),
        ("rough-identities", mixtures::rough_identities),
        ("rough-cooling", mixtures::rough_cooling),
        ("mixture-collisions", mixtures::mixture_collisions),
        ("mixture-cooling", mixtures::mixture_cooling),
        ("mixture-hydrostatics", mixtures::mixture_hydrostatics),
        ("spheres-equilibrium", spheres::equilibrium),
        ("spheres-haff", spheres::haff),
        ("spheres-rough-cooling", mixtures::rough_spheres_cooling),
    ]
}

/// Runs the checks on up to `threads` threads; results come back in table order.
pub fn run_checks(level: Level, threads: usize, only: Option<&str>, mut done: impl FnMut(&str)) -> Vec<Outcome> {
    let checks: Vec<_> = all_checks().into_iter().filter(|(name, _)| only.is_none_or(|o| name.contains(o))).collect();
    let mut results: Vec<Option<Outcome>> = (0..checks.len()).map(|_| None).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(checks.len().max(1)) {
            let tx = tx.clone();
            let (checks, next) = (&checks, &next);
            scope.spawn(move || {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some((_, check)) = checks.get(k) else { break };
                    let outcome = check(level);
                    if tx.send((k, outcome)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (k, outcome) in rx {
            done(checks[k].0);
            results[k] = Some(outcome);
        }
    });
    results.into_iter().map(|o| o.expect("every check ran")).collect()
}

fn number(v: f64) -> String {
    if !v.is_finite() {
        "—".into()
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.3e}")
    } else {
        format!("{v:.5}")
    }
}

/// The table as Markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| check | quantity | expected | measured ± error | tolerance | result |\n|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let measured = if r.error.is_finite() {
            format!("{} ± {}", number(r.measured), number(r.error))
        } else {
            number(r.measured)
        };
        let expected = if r.kind == "at_least" { format!("≥ {}", number(r.expected)) } else { number(r.expected) };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            md_cell(&r.check),
            md_cell(&r.quantity),
            expected,
            measured,
            number(r.tolerance),
            if r.pass { "pass" } else { "FAIL" }
        ));
    }
    s
}

/// A table cell's text with `|` escaped, so that quantities like |Φ| do
/// not split the row.
pub fn md_cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The table as CSV.
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from("check,quantity,kind,expected,measured,error,tolerance,pass\n");
    for r in rows {
        s.push_str(&format!(
            "{},\"{}\",{},{},{},{},{},{}\n",
            r.check, r.quantity, r.kind, r.expected, r.measured, r.error, r.tolerance, r.pass
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_cells_escape_bars() {
        assert_eq!(md_cell("|Φ| at qN = 20"), "\\|Φ\\| at qN = 20");
        let row = Row {
            check: "c".into(),
            quantity: "|P_x|".into(),
            kind: "within",
            expected: 0.0,
            measured: 0.0,
            error: f64::NAN,
            tolerance: 1.0,
            pass: true,
        };
        let table = markdown(&[row]);
        let line = table.lines().nth(2).unwrap();
        // seven unescaped bars: six cells
        let bars = line.match_indices('|').filter(|(k, _)| *k == 0 || &line[k - 1..*k] != "\\").count();
        assert_eq!(bars, 7, "{line}");
    }
}
