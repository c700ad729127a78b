//! What a finished sweep gives: a table of runs, a table averaged over seeds,
//! onset fits and the paper's figures with a report.
//!
//! - `runs.csv`: one row per finished run: index, name, the varied keys, then
//!   every number of its summary.json (with its `_err`), plus |Φ|.
//! - `aggregated.csv`: one row per combination of the varied keys other than
//!   `run.seed`: for every quantity its mean over seeds, its standard error
//!   (the spread of the seeds over sqrt(count); with one seed, the run's own
//!   block error) and the count.
//! - `fits.json`: the onset fits (module `fit`).
//!
//! CSV files start with one `#` comment line (provenance): pandas reads them
//! with `comment="#"`, numpy with `genfromtxt(..., names=True, delimiter=",")`.

pub mod fit;
pub mod patterns;
pub mod report;
pub mod windows;

use crate::boundary::SideWalls;
use crate::sweep::Plan;
use fit::{Group, OnsetFit};
use serde::Serialize;
use std::path::Path;

/// One finished run: its varied values and the numbers of its summary.
#[derive(Clone, Debug)]
pub struct RunRow {
    pub index: usize,
    pub name: String,
    pub values: Vec<(String, toml::Value)>,
    pub scalars: Vec<(String, f64)>,
    pub periodic: bool,
}

impl RunRow {
    pub fn get(&self, key: &str) -> f64 {
        self.scalars.iter().find(|(k, _)| k == key).map_or(f64::NAN, |(_, v)| *v)
    }
}

/// The finished runs of a sweep folder.
pub struct Collected {
    pub plan: Plan,
    pub columns: Vec<String>,
    pub rows: Vec<RunRow>,
    /// Names of the runs without a summary.json.
    pub missing: Vec<String>,
}

/// The numbers of a summary.json, in the file's order; nested objects other
/// than the config are flattened as `object_key`, nulls read as NaN.
fn numbers(value: &serde_json::Value, prefix: &str, out: &mut Vec<(String, f64)>) {
    if let serde_json::Value::Object(map) = value {
        for (k, v) in map {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}_{k}") };
            match v {
                serde_json::Value::Number(n) => out.push((key, n.as_f64().unwrap_or(f64::NAN))),
                serde_json::Value::Null => out.push((key, f64::NAN)),
                serde_json::Value::Object(_) if k != "config" => numbers(v, &key, out),
                _ => {}
            }
        }
    }
}

/// Reads every finished run of the sweep in `dir`.
pub fn collect(dir: &Path) -> Result<Collected, String> {
    let plan = Plan::read(dir)?;
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for r in &plan.runs {
        let path = dir.join("runs").join(&r.name).join(crate::run_folder::SUMMARY);
        let Ok(text) = std::fs::read_to_string(&path) else {
            missing.push(r.name.clone());
            continue;
        };
        let json: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: not a summary: {e}", path.display()))?;
        let mut scalars = Vec::new();
        numbers(&json, "", &mut scalars);
        let circulation = scalars.iter().find(|(k, _)| k == "circulation").map_or(f64::NAN, |p| p.1);
        let circulation_err = scalars.iter().find(|(k, _)| k == "circulation_err").map_or(f64::NAN, |p| p.1);
        scalars.push(("abs_circulation".into(), circulation.abs()));
        scalars.push(("abs_circulation_err".into(), circulation_err));
        scalars.extend(derived_columns(&dir.join("runs").join(&r.name), &r.config, &scalars));
        rows.push(RunRow {
            index: r.index,
            name: r.name.clone(),
            values: r.values.clone(),
            scalars,
            periodic: r.config.walls.sides == SideWalls::Periodic,
        });
    }
    let columns = rows.first().map(|r| r.scalars.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default();
    Ok(Collected { plan, columns, rows, missing })
}

/// The pattern measures of one run from its stored windows
/// ([`patterns::derive`]); NaN columns when its files cannot be read.
fn derived_columns(run: &Path, config: &crate::Config, scalars: &[(String, f64)]) -> Vec<(String, f64)> {
    let get = |k: &str| scalars.iter().find(|(c, _)| c == k).map_or(f64::NAN, |p| p.1);
    let periodic = config.walls.sides == SideWalls::Periodic;
    let names: &[&str] = if periodic {
        &["c_tot_main_grid", "c_tot_main_grid_err", "c_tot_extrapolated", "c_tot_main_grid_extrapolated"]
    } else {
        &[
            "two_roll_fraction",
            "mean_abs_circulation",
            "mean_abs_circulation_err",
            "reversals",
            "circulation_main_grid",
            "circulation_main_grid_err",
            "circulation_circles",
            "circulation_circles_err",
        ]
    };
    let missing = || names.iter().chain(&["measured_time"]).map(|n| (n.to_string(), f64::NAN)).collect();
    let Ok(stored) = crate::io::npz::read_fields(&run.join(crate::run_folder::FIELDS_NPZ), get("width"), get("height"))
    else {
        return missing();
    };
    let phi = window_column(&run.join(crate::run_folder::WINDOWS_CSV), "circulation").unwrap_or_default();
    let corr = crate::io::config::MeasureConfig::grid_cells(config.measure.correlation_grid);
    let d = patterns::derive(
        &stored.field.grid,
        corr,
        periodic,
        &stored.window_ux,
        &stored.window_uy,
        &stored.window_density,
        &phi,
    );
    let mut columns = d.columns;
    // the measured span: from the first window's start to the last's end
    let t = &stored.window_time;
    let measured =
        if t.len() >= 2 { (t[t.len() - 1] - t[0]) * t.len() as f64 / (t.len() - 1) as f64 } else { f64::NAN };
    columns.push(("measured_time".into(), measured));
    columns
}

/// One column of a CSV file with a `#` comment line and a header.
pub fn window_column(path: &Path, column: &str) -> Option<Vec<f64>> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let k = lines.next()?.split(',').position(|h| h == column)?;
    Some(lines.filter_map(|l| l.split(',').nth(k).and_then(|v| v.parse().ok())).collect())
}

fn cell(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { "nan".into() }
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

/// Quantities worth averaging: every column but errors and bookkeeping.
fn averaged_columns(columns: &[String]) -> Vec<&String> {
    columns.iter().filter(|c| !c.ends_with("_err") && c.as_str() != "seed").collect()
}

/// The varied keys that do not make a series: runs differing only in these
/// are points of one curve against qN.
pub const WITHIN_SERIES: [&str; 3] = ["run.seed", "collisions.qn", "collisions.q"];

/// Varied keys and their values.
pub type Values = Vec<(String, toml::Value)>;

/// Rows grouped by the varied values other than `skip` keys, in order of appearance.
pub fn groups<'a>(rows: impl IntoIterator<Item = &'a RunRow>, skip: &[&str]) -> Vec<(Values, Vec<&'a RunRow>)> {
    let mut out: Vec<(Values, Vec<&RunRow>)> = Vec::new();
    for r in rows {
        let key: Vec<(String, toml::Value)> =
            r.values.iter().filter(|(k, _)| !skip.contains(&k.as_str())).cloned().collect();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(r),
            None => out.push((key, vec![r])),
        }
    }
    out
}

/// Mean and standard error over seeds (see the module's text).
pub fn mean_stderr(members: &[&RunRow], column: &str) -> (f64, f64) {
    let finite: Vec<&&RunRow> = members.iter().filter(|r| r.get(column).is_finite()).collect();
    let v: Vec<f64> = finite.iter().map(|r| r.get(column)).collect();
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / n;
    if v.len() == 1 {
        // the one run with a value: its own block error
        return (mean, finite[0].get(&format!("{column}_err")));
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

impl Collected {
    fn comment(&self) -> String {
        format!(
            "# granconv {} sweep `{}`: {} of {} runs finished (configs in configs/, seeds in the seed column)",
            env!("CARGO_PKG_VERSION"),
            self.plan.name,
            self.rows.len(),
            self.plan.runs.len()
        )
    }

    /// runs.csv
    pub fn runs_csv(&self) -> String {
        let mut s = self.comment() + "\n";
        let mut header = vec!["index".to_string(), "name".to_string()];
        header.extend(self.plan.vary.iter().cloned());
        header.extend(self.columns.iter().cloned());
        s.push_str(&header.join(","));
        s.push('\n');
        for r in &self.rows {
            let mut line = vec![r.index.to_string(), r.name.clone()];
            line.extend(r.values.iter().map(|(_, v)| value_text(v)));
            line.extend(self.columns.iter().map(|c| cell(r.get(c))));
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// aggregated.csv
    pub fn aggregated_csv(&self) -> String {
        let mut s = self.comment() + "\n";
        let keys: Vec<&String> = self.plan.vary.iter().filter(|k| k.as_str() != "run.seed").collect();
        let columns = averaged_columns(&self.columns);
        let mut header: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
        header.push("count".into());
        for c in &columns {
            header.push(format!("{c}_mean"));
            header.push(format!("{c}_stderr"));
        }
        s.push_str(&header.join(","));
        s.push('\n');
        for (key, members) in groups(&self.rows, &["run.seed"]) {
            let mut line: Vec<String> = key.iter().map(|(_, v)| value_text(v)).collect();
            line.push(members.len().to_string());
            for c in &columns {
                let (m, e) = mean_stderr(&members, c);
                line.push(cell(m));
                line.push(cell(e));
            }
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// The onset fits of each series (the runs that differ only in qN and seed).
    pub fn fits(&self) -> Vec<SeriesFit> {
        let mut out = Vec::new();
        let a = &self.plan.analysis;
        for (key, members) in groups(&self.rows, &WITHIN_SERIES) {
            let periodic = members[0].periodic;
            for &(observable, transform, baseline) in fitted_observables(periodic) {
                let fit =
                    fit_runs_scaled(&members, observable, transform, baseline, |qn| a.in_fit_range(qn), a.bootstrap);
                out.push(SeriesFit {
                    series: key.iter().map(|(k, v)| (k.clone(), value_text(v))).collect(),
                    observable: observable.to_string(),
                    model: match baseline {
                        Some(Some(c)) => format!("b {c} + A sqrt(qN - qN_c) above qN_c, b {c} below"),
                        Some(None) => "b + A sqrt(qN - qN_c) above qN_c, b below".into(),
                        None => "A sqrt(qN - qN_c) above qN_c, 0 below, fitted to |Φ|".into(),
                    },
                    qn_range: (a.fit_min_qn, a.fit_max_qn),
                    fit,
                });
            }
        }
        out
    }
}

pub fn identity(v: f64) -> f64 {
    v
}

/// (observable, transform before fitting, baseline: None, constant, or ∝
/// a column).
pub type Fitted = (&'static str, fn(f64) -> f64, Option<Option<&'static str>>);

/// The onset fits of a series. The channel's C_tot has a fluctuation floor
/// ∝ T (docs/MODEL.md), so its baseline is b T; C_tot / T has a constant one.
/// The box's |Φ| of the run's mean has none; ⟨|Φ|⟩ over windows has the
/// noise floor of one window's Φ.
pub fn fitted_observables(periodic: bool) -> &'static [Fitted] {
    if periodic {
        &[
            ("c_tot", identity, Some(Some("temperature"))),
            ("c_tot_over_t", identity, Some(None)),
            ("c_tot_main_grid", identity, Some(Some("temperature"))),
        ]
    } else {
        // |mean Φ| (0 below onset) and the mean over windows of |Φ|, whose
        // floor is the noise of one window's Φ
        &[("circulation", f64::abs, None), ("mean_abs_circulation", identity, Some(None))]
    }
}

/// Fits the onset of `observable` (after `transform`) to the runs whose qN
/// passes `in_range`, with `bootstrap` resamples over seeds.
pub fn fit_runs(
    members: &[&RunRow],
    observable: &str,
    transform: fn(f64) -> f64,
    baseline: bool,
    in_range: impl Fn(f64) -> bool,
    bootstrap: u64,
) -> Option<OnsetFit> {
    fit_runs_scaled(members, observable, transform, baseline.then_some(None), in_range, bootstrap)
}

/// [`fit_runs`] with the baseline's regressor: `baseline` None for no
/// baseline, Some(None) for a constant one, Some(Some(column)) for one
/// proportional to that column of each run (C_tot's floor ∝ T).
pub fn fit_runs_scaled(
    members: &[&RunRow],
    observable: &str,
    transform: fn(f64) -> f64,
    baseline: Option<Option<&str>>,
    in_range: impl Fn(f64) -> bool,
    bootstrap: u64,
) -> Option<OnsetFit> {
    let scale = baseline.flatten();
    let baseline = baseline.is_some();
    let mut by_qn: Vec<Group> = Vec::new();
    for r in members.iter().filter(|r| in_range(r.get("qn"))) {
        let (x, v, e) = (r.get("qn"), r.get(observable), r.get(&format!("{observable}_err")));
        match by_qn.iter_mut().find(|g| g.x == x) {
            Some(g) => {
                g.runs.push((v, e));
                g.scale.push(scale.map_or(1.0, |c| r.get(c)));
            }
            None => by_qn.push(Group { x, runs: vec![(v, e)], scale: vec![scale.map_or(1.0, |c| r.get(c))] }),
        }
    }
    fit::fit_with_bootstrap(&by_qn, transform, baseline, bootstrap as usize, 20001)
}

/// One fitted observable of one series.
#[derive(Clone, Debug, Serialize)]
pub struct SeriesFit {
    /// The varied keys (other than qN and seed) that define the series.
    pub series: Vec<(String, String)>,
    pub observable: String,
    pub model: String,
    pub qn_range: (Option<f64>, Option<f64>),
    /// None when too few runs are in range.
    pub fit: Option<OnsetFit>,
}

/// A collected sweep: what [`analyse`] found and wrote.
pub struct CollectReport {
    pub collected: Collected,
    pub fits: Vec<SeriesFit>,
    /// The figures' names (each written as NAME.png and NAME.svg).
    pub figures: Vec<String>,
}

/// The finished runs of a sweep folder; none finished is an error.
pub fn finished_runs(dir: &Path) -> Result<Collected, crate::Error> {
    let collected = collect(dir).map_err(crate::Error::Input)?;
    if collected.rows.is_empty() {
        return Err(crate::Error::Failure(format!(
            "no run in {} has finished yet (none has a summary.json)",
            dir.display()
        )));
    }
    Ok(collected)
}

/// The onset fits of a collected sweep, and its figures and report.md drawn
/// into `dir`.
pub fn figures(dir: &Path, collected: &Collected) -> Result<(Vec<SeriesFit>, Vec<String>), crate::Error> {
    let fits = collected.fits();
    let names = report::write(dir, collected, &fits).map_err(|e| crate::Error::Failure(format!("cannot draw: {e}")))?;
    Ok((fits, names))
}

/// `granconv collect`: runs.csv, aggregated.csv, fits.json, the figures and
/// report.md of the sweep folder `dir`, from the runs finished so far.
pub fn analyse(dir: &Path) -> Result<CollectReport, crate::Error> {
    let collected = finished_runs(dir)?;
    let write = |name: &str, text: &str| {
        crate::io::output::write_atomic(&dir.join(name), text.as_bytes()).map_err(crate::Error::from)
    };
    write("runs.csv", &collected.runs_csv())?;
    write("aggregated.csv", &collected.aggregated_csv())?;
    let (fits, figures) = figures(dir, &collected)?;
    let record = serde_json::json!({
        "granconv": env!("CARGO_PKG_VERSION"),
        "sweep": collected.plan.name,
        "runs_collected": collected.rows.len(),
        "analysis": collected.plan.analysis,
        "fits": fits,
    });
    write("fits.json", &serde_json::to_string_pretty(&record).map_err(|e| crate::Error::Failure(e.to_string()))?)?;
    Ok(CollectReport { collected, fits, figures })
}
