//! Sweeps: a base config and lists of values, expanded into runs.
//!
//! A sweep file (TOML) names a base config, keys fixed for every run
//! (`[set]`) and keys to vary (`[vary]`, each a list); every combination of
//! the varied values is one run (the last key varies fastest). Keys listed
//! under `[zip]` (lists of one length) vary together, as one more axis:
//! the k-th values of all of them make one case. The plan is
//! written into the sweep folder as files any scheduler can use:
//!
//! ```text
//! DIR/sweep.toml            the sweep file as given (or the preset's text)
//! DIR/plan.json             the runs, their varied values and folders
//! DIR/manifest.tsv          one line per run: index, name, folder, config
//! DIR/configs/NAME.toml     the full config of each run
//! DIR/runs/NAME/            each run's output (summary.json marks it finished)
//! ```
//!
//! Local sweeps, `granconv run --manifest`, Slurm arrays and GNU parallel all
//! go through the same manifest, so a run is the same run wherever it ran.

pub mod local;
pub mod presets;
pub mod slurm;

use crate::io::config::{Config, ConfigError, first_line};
use crate::io::output::{OutputError, write_atomic};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The sweep file as written by the user.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Shown in reports and used as the default folder name.
    pub name: Option<String>,
    /// A run config file (relative to the sweep file); default: the built-in.
    pub base: Option<PathBuf>,
    /// Shorthand for `[vary] "run.seed" = [1, …, seeds]`.
    pub seeds: Option<u64>,
    /// Keys set for every run, e.g. `"walls.sides" = "periodic"` or `[set.walls] sides = "periodic"`.
    #[serde(default)]
    pub set: toml::Table,
    /// Keys to vary, each with a list of values.
    #[serde(default)]
    pub vary: toml::Table,
    /// Keys varied together: lists of one length, the k-th values of all
    /// of them make one case (e.g. amplitudes and frequencies of a plate).
    #[serde(default)]
    pub zip: toml::Table,
    #[serde(default)]
    pub analysis: AnalysisConfig,
}

/// How `granconv collect` fits the onset of convection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisConfig {
    /// Only runs with qN in [fit_min_qn, fit_max_qn] enter the onset fits
    /// (absent: no limit).
    pub fit_min_qn: Option<f64>,
    pub fit_max_qn: Option<f64>,
    /// Bootstrap resamples for the fit uncertainties.
    pub bootstrap: u64,
    /// Draw and compare with the paper's curves (default: only for the
    /// sweeps named after the paper's presets, paper-box and paper-channel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<bool>,
}

impl AnalysisConfig {
    /// Whether the report of the sweep `name` compares with the paper.
    pub fn compares_with_paper(&self, name: &str) -> bool {
        self.paper.unwrap_or(name == "paper-box" || name == "paper-channel")
    }

    /// Whether a run at this qN enters the fits.
    pub fn in_fit_range(&self, qn: f64) -> bool {
        self.fit_min_qn.is_none_or(|lo| qn >= lo) && self.fit_max_qn.is_none_or(|hi| qn <= hi)
    }
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        AnalysisConfig { fit_min_qn: None, fit_max_qn: None, bootstrap: 1000, paper: None }
    }
}

/// One run of a sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlannedRun {
    pub index: usize,
    pub name: String,
    /// The varied keys and this run's values, in the sweep's order.
    pub values: Vec<(String, toml::Value)>,
    #[serde(skip)]
    pub config: Config,
}

/// A sweep expanded into runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plan {
    pub version: String,
    pub name: String,
    /// The dotted keys varied, in the sweep's order.
    pub vary: Vec<String>,
    pub analysis: AnalysisConfig,
    pub runs: Vec<PlannedRun>,
}

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{origin}: {message}")]
    File { origin: String, message: String },
    #[error("run {run}: {source}")]
    Config { run: String, source: ConfigError },
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{0}")]
    Conflict(String),
}

impl SweepError {
    fn file(origin: &str, message: impl Into<String>) -> SweepError {
        SweepError::File { origin: origin.to_string(), message: message.into() }
    }

    /// Whether the user's input is at fault (exit 2).
    pub fn is_bad_input(&self) -> bool {
        match self {
            SweepError::Output(e) => e.is_bad_input(),
            _ => true,
        }
    }
}

/// Flattens nested tables into dotted keys, keeping the order of the file.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// A value as it appears in a run's folder name.
fn name_part(v: &toml::Value) -> String {
    let text = match v {
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    };
    text.chars().filter(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_')).collect()
}

fn override_of(key: &str, v: &toml::Value) -> String {
    format!("{key}={v}")
}

impl Plan {
    /// Reads a sweep file and expands it; `overrides` (`--set`) apply to every run.
    pub fn load(path: &Path, overrides: &[String]) -> Result<(Plan, String), SweepError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError::file(&origin, format!("cannot read the sweep file: {e}")))?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into());
        let plan = Plan::from_toml(&text, &origin, &stem, path.parent().unwrap_or(Path::new(".")), overrides)?;
        Ok((plan, text))
    }

    /// Expands sweep-file text; `dir` resolves a relative `base`.
    pub fn from_toml(
        text: &str,
        origin: &str,
        default_name: &str,
        dir: &Path,
        overrides: &[String],
    ) -> Result<Plan, SweepError> {
        let de = toml::Deserializer::parse(text).map_err(|e| SweepError::file(origin, first_line(&e.to_string())))?;
        let file: SweepFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            SweepError::file(origin, format!("`{key}`: {}", first_line(&e.into_inner().to_string())))
        })?;
        let (base_text, base_name) = match &file.base {
            None => (String::new(), String::new()),
            Some(b) => {
                let p = if b.is_absolute() { b.clone() } else { dir.join(b) };
                let t = std::fs::read_to_string(&p)
                    .map_err(|e| SweepError::file(origin, format!("`base`: cannot read {}: {e}", p.display())))?;
                (t, p.display().to_string())
            }
        };
        let mut fixed = Vec::new();
        flatten("", &file.set, &mut fixed);
        let mut vary = Vec::new();
        flatten("", &file.vary, &mut vary);
        // an axis: its keys (one, or several zipped) and, per step, their values
        let mut axes: Vec<(Vec<String>, Vec<Vec<toml::Value>>)> = Vec::new();
        for (key, v) in vary {
            match v {
                toml::Value::Array(values) if !values.is_empty() => {
                    axes.push((vec![key], values.into_iter().map(|v| vec![v]).collect()))
                }
                _ => {
                    return Err(SweepError::file(origin, format!("`vary.{key}`: expected a non-empty list of values")));
                }
            }
        }
        let mut zipped = Vec::new();
        flatten("", &file.zip, &mut zipped);
        if !zipped.is_empty() {
            let mut keys = Vec::new();
            let mut columns: Vec<Vec<toml::Value>> = Vec::new();
            for (key, v) in zipped {
                let toml::Value::Array(values) = v else {
                    return Err(SweepError::file(origin, format!("`zip.{key}`: expected a list of values")));
                };
                if values.is_empty() || columns.first().is_some_and(|c| c.len() != values.len()) {
                    return Err(SweepError::file(
                        origin,
                        format!("`zip.{key}`: the zipped lists must be non-empty and of one length"),
                    ));
                }
                if axes.iter().any(|(k, _)| k.contains(&key)) {
                    return Err(SweepError::file(origin, format!("`zip.{key}`: also in [vary]")));
                }
                keys.push(key);
                columns.push(values);
            }
            let steps = (0..columns[0].len()).map(|k| columns.iter().map(|c| c[k].clone()).collect()).collect();
            axes.push((keys, steps));
        }
        if let Some(seeds) = file.seeds {
            if axes.iter().any(|(k, _)| k.iter().any(|k| k == "run.seed")) {
                return Err(SweepError::file(origin, "`seeds`: give either `seeds` or `vary.\"run.seed\"`, not both"));
            }
            if seeds == 0 {
                return Err(SweepError::file(origin, "`seeds`: must be at least 1"));
            }
            axes.push((vec!["run.seed".into()], (1..=seeds as i64).map(|s| vec![toml::Value::Integer(s)]).collect()));
        }
        for o in overrides {
            let key = o.split('=').next().unwrap_or("").trim();
            if axes.iter().any(|(k, _)| k.iter().any(|k| k == key)) {
                return Err(SweepError::file(&format!("--set {o}"), format!("`{key}` is varied by the sweep")));
            }
        }
        let a = &file.analysis;
        let (lo, hi) = (a.fit_min_qn.unwrap_or(f64::NEG_INFINITY), a.fit_max_qn.unwrap_or(f64::INFINITY));
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(SweepError::file(origin, "`analysis`: fit_min_qn must be below fit_max_qn"));
        }
        if a.bootstrap < 10 {
            return Err(SweepError::file(origin, "`analysis.bootstrap`: use at least 10 resamples"));
        }
        let combos: usize = axes.iter().map(|(_, v)| v.len()).product();
        if combos > 100_000 {
            return Err(SweepError::file(origin, format!("{combos} runs: more than 100,000 combinations")));
        }
        let width = combos.saturating_sub(1).to_string().len().max(4);
        let mut runs = Vec::with_capacity(combos);
        for index in 0..combos {
            // mixed-radix digits of the index, the last axis fastest
            let mut rest = index;
            let mut steps = vec![0; axes.len()];
            for (a, (_, list)) in axes.iter().enumerate().rev() {
                steps[a] = rest % list.len();
                rest /= list.len();
            }
            let values: Vec<(String, toml::Value)> = axes
                .iter()
                .zip(&steps)
                .flat_map(|((keys, list), &step)| keys.iter().cloned().zip(list[step].iter().cloned()))
                .collect();
            let parts: Vec<String> =
                values.iter().map(|(k, v)| format!("{}{}", k.rsplit('.').next().unwrap_or(k), name_part(v))).collect();
            let name = if parts.is_empty() {
                format!("{index:0width$}")
            } else {
                format!("{index:0width$}-{}", parts.join("-"))
            };
            let mut sets: Vec<String> = fixed.iter().map(|(k, v)| override_of(k, v)).collect();
            sets.extend(overrides.iter().cloned());
            sets.extend(values.iter().map(|(k, v)| override_of(k, v)));
            let config = Config::from_toml(&base_text, &base_name, &sets).map_err(|mut source| {
                // name the sweep file's table and key, not a flag the user never typed
                let is = |list: &[(String, toml::Value)]| list.iter().any(|(k, _)| *k == source.key);
                let table = if is(&values) {
                    Some("vary")
                } else if is(&fixed) {
                    Some("set")
                } else {
                    None
                };
                if let Some(table) = table
                    && source.origin.starts_with("--set")
                {
                    source.origin = format!("{origin}, [{table}] \"{}\"", source.key);
                }
                SweepError::Config { run: name.clone(), source }
            })?;
            runs.push(PlannedRun { index, name, values, config });
        }
        Ok(Plan {
            version: env!("CARGO_PKG_VERSION").into(),
            name: file.name.clone().unwrap_or_else(|| default_name.to_string()),
            vary: axes.into_iter().flat_map(|(k, _)| k).collect(),
            analysis: file.analysis,
            runs,
        })
    }

    /// The manifest: a comment header, then `index<TAB>name<TAB>run folder<TAB>config`,
    /// paths relative to the manifest's folder.
    pub fn manifest(&self) -> String {
        let mut s = format!(
            "# granconv {} sweep `{}`: {} runs. Columns: index, name, run folder, config (relative to this file).\n\
             # One run: granconv run --manifest manifest.tsv --index INDEX\n",
            self.version,
            self.name,
            self.runs.len()
        );
        for r in &self.runs {
            s.push_str(&format!("{}\t{}\truns/{}\tconfigs/{}.toml\n", r.index, r.name, r.name, r.name));
        }
        s
    }

    /// Writes the plan into `dir`, or checks that `dir` already holds this
    /// very plan (a sweep started again). With `force`, a folder holding
    /// another sweep is emptied first.
    pub fn write(&self, dir: &Path, sweep_text: &str, force: bool) -> Result<(), SweepError> {
        let manifest = self.manifest();
        if dir.join("manifest.tsv").exists() {
            if let Some(why) = self.differs_from(dir, &manifest) {
                if !force {
                    return Err(SweepError::Conflict(format!(
                        "{} holds another sweep ({why}): choose another --out, or add --force to start it anew",
                        dir.display()
                    )));
                }
                for sub in ["runs", "configs"] {
                    let _ = std::fs::remove_dir_all(dir.join(sub));
                }
            }
        } else {
            crate::io::output::prepare_dir(dir, force)?;
        }
        std::fs::create_dir_all(dir.join("configs"))
            .map_err(|source| OutputError::Create { path: dir.join("configs"), source })?;
        std::fs::create_dir_all(dir.join("runs"))
            .map_err(|source| OutputError::Create { path: dir.join("runs"), source })?;
        for r in &self.runs {
            let path = dir.join("configs").join(format!("{}.toml", r.name));
            write_atomic(&path, r.config.to_toml().as_bytes())?;
        }
        let json = serde_json::to_string_pretty(self).expect("a plan serializes");
        write_atomic(&dir.join("plan.json"), json.as_bytes())?;
        write_atomic(&dir.join("sweep.toml"), sweep_text.as_bytes())?;
        // the manifest last: its presence says the plan is complete
        write_atomic(&dir.join("manifest.tsv"), manifest.as_bytes())?;
        Ok(())
    }

    /// Why the plan already in `dir` is not this one, if it is not.
    fn differs_from(&self, dir: &Path, manifest: &str) -> Option<String> {
        let old = std::fs::read_to_string(dir.join("manifest.tsv")).unwrap_or_default();
        let body = |m: &str| m.lines().filter(|l| !l.starts_with('#')).map(str::to_string).collect::<Vec<_>>();
        if body(&old) != body(manifest) {
            return Some("its runs have other names".into());
        }
        for r in &self.runs {
            let path = dir.join("configs").join(format!("{}.toml", r.name));
            if std::fs::read_to_string(&path).ok().as_deref() != Some(r.config.to_toml().as_str()) {
                return Some(format!("run {} has another config", r.name));
            }
        }
        None
    }

    /// Reads the plan a sweep folder holds, with every run's config.
    pub fn read(dir: &Path) -> Result<Plan, String> {
        let path = dir.join("plan.json");
        if !path.exists() && dir.join("runs").is_dir() {
            return Plan::of_run_folders(dir);
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("{} is not a sweep folder (cannot read plan.json: {e})", dir.display()))?;
        let mut plan: Plan =
            serde_json::from_str(&text).map_err(|e| format!("{}: not a granconv plan: {e}", path.display()))?;
        for r in &mut plan.runs {
            let p = dir.join("configs").join(format!("{}.toml", r.name));
            r.config = Config::load(Some(&p), &[]).map_err(|e| e.to_string())?;
        }
        Ok(plan)
    }
}

impl Plan {
    /// A plan for runs made one by one (e.g. `granconv run --from`) in
    /// DIR/runs/NAME: each run's config.toml, in the order of the names;
    /// the varied keys are the dotted keys whose values differ between the
    /// runs (`run.seed` among them when it does). The sweep's name is the
    /// folder's.
    pub fn of_run_folders(dir: &Path) -> Result<Plan, String> {
        let runs_dir = dir.join("runs");
        let mut names: Vec<String> = std::fs::read_dir(&runs_dir)
            .map_err(|e| format!("cannot read {}: {e}", runs_dir.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().join(crate::run_folder::CONFIG).is_file())
            .filter_map(|e| e.file_name().to_str().map(str::to_string))
            .collect();
        names.sort();
        if names.is_empty() {
            return Err(format!("{} has neither plan.json nor runs with a config.toml under runs/", dir.display()));
        }
        let mut configs = Vec::new();
        let mut flat: Vec<Vec<(String, toml::Value)>> = Vec::new();
        for n in &names {
            let p = runs_dir.join(n).join(crate::run_folder::CONFIG);
            configs.push(Config::load(Some(&p), &[]).map_err(|e| e.to_string())?);
            let text = std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let table: toml::Table = toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            let mut keys = Vec::new();
            flatten_keys(&table, "", &mut keys);
            flat.push(keys);
        }
        // keys whose values differ (or that some runs lack), in the first run's order
        let mut all_keys: Vec<String> = Vec::new();
        for keys in &flat {
            for (k, _) in keys {
                if !all_keys.contains(k) {
                    all_keys.push(k.clone());
                }
            }
        }
        let value = |run: usize, key: &str| flat[run].iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
        let vary: Vec<String> =
            all_keys.into_iter().filter(|k| (1..names.len()).any(|r| value(r, k) != value(0, k))).collect();
        let runs = names
            .iter()
            .zip(configs)
            .enumerate()
            .map(|(index, (name, config))| PlannedRun {
                index,
                name: name.clone(),
                values: vary
                    .iter()
                    .map(|k| (k.clone(), value(index, k).unwrap_or(toml::Value::String("(unset)".into()))))
                    .collect(),
                config,
            })
            .collect();
        let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("runs").to_string();
        Ok(Plan {
            version: env!("CARGO_PKG_VERSION").to_string(),
            name,
            vary,
            analysis: AnalysisConfig::default(),
            runs,
        })
    }
}

/// Dotted keys and values of a TOML table (arrays of tables as one value).
fn flatten_keys(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => flatten_keys(t, &key, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// One line of a manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct ManifestEntry {
    pub index: usize,
    pub name: String,
    pub out: PathBuf,
    pub config: PathBuf,
}

/// Reads line `index` of a manifest; paths come back resolved against the
/// manifest's folder.
pub fn manifest_entry(path: &Path, index: usize) -> Result<ManifestEntry, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("cannot read the manifest {}: {e}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()).collect();
    let Some(line) = lines.get(index) else {
        return Err(format!(
            "--index {index} is out of range: the manifest {} has {} runs (indices 0 to {})",
            path.display(),
            lines.len(),
            lines.len().saturating_sub(1)
        ));
    };
    let fields: Vec<&str> = line.split('\t').collect();
    let bad = || {
        format!("{} line {}: expected index, name, run folder and config separated by tabs", path.display(), index + 1)
    };
    let [i, name, out, config] = fields[..] else { return Err(bad()) };
    if i.parse::<usize>().ok() != Some(index) {
        return Err(format!("{}: line for index {index} says index {i}", path.display()));
    }
    Ok(ManifestEntry { index, name: name.to_string(), out: base.join(out), config: base.join(config) })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Plan {
        Plan::from_toml(text, "test.toml", "test", Path::new("."), &[]).unwrap()
    }

    #[test]
    fn slurm_asks_for_the_largest_runs_memory_with_a_margin() {
        let p = plan("[vary]\n\"system.n\" = [1000, 1000000]\n");
        let mb = slurm::memory_request_mb(&p);
        let largest = crate::memory::estimate(&p.runs[1].config);
        assert!(mb * (1 << 20) >= largest * 5 / 4 && mb * (1 << 20) < largest * 5 / 4 + (1 << 20), "{mb}");
        assert!(mb > 350, "a million disks need about 0.42 GB with the margin: {mb}");
    }

    #[test]
    fn the_cartesian_product_runs_the_last_key_fastest() {
        let p = plan(
            "[vary]\n\"collisions.qn\" = [2, 4.5]\nwalls.sides = [\"elastic\", \"periodic\"]\n\"run.seed\" = [7, 8, 9]\n",
        );
        assert_eq!(p.vary, ["collisions.qn", "walls.sides", "run.seed"]);
        assert_eq!(p.runs.len(), 12);
        assert_eq!(p.runs[0].name, "0000-qn2-sideselastic-seed7");
        assert_eq!(p.runs[5].name, "0005-qn2-sidesperiodic-seed9");
        assert_eq!(p.runs[11].name, "0011-qn4.5-sidesperiodic-seed9");
        for (k, r) in p.runs.iter().enumerate() {
            assert_eq!(r.index, k);
            assert_eq!(r.config.run.seed, [7, 8, 9][k % 3]);
            assert_eq!(r.config.collisions.qn, Some([2.0, 4.5][k / 6]));
        }
        // every combination exactly once
        let mut combos: Vec<String> = p.runs.iter().map(|r| format!("{:?}", r.values)).collect();
        combos.sort();
        combos.dedup();
        assert_eq!(combos.len(), 12);
    }

    #[test]
    fn zipped_keys_vary_together_as_one_axis() {
        let p = plan(
            "seeds = 2\n[set]\n\"walls.bottom\" = \"vibrating\"\n[zip]\n\"walls.amplitude\" = [0.02, 0.2]\n\"walls.frequency\" = [5, 0.5]\n",
        );
        assert_eq!(p.vary, ["walls.amplitude", "walls.frequency", "run.seed"]);
        assert_eq!(p.runs.len(), 4);
        assert_eq!(p.runs[0].name, "0000-amplitude0.02-frequency5-seed1");
        assert_eq!(p.runs[3].name, "0003-amplitude0.2-frequency0.5-seed2");
        let plates: Vec<(f64, f64)> =
            p.runs.iter().map(|r| (r.config.walls.amplitude.unwrap(), r.config.walls.frequency.unwrap())).collect();
        assert_eq!(plates, [(0.02, 5.0), (0.02, 5.0), (0.2, 0.5), (0.2, 0.5)]);
        for bad in ["[zip]\n\"a.b\" = [1, 2]\n\"c.d\" = [1]\n", "[zip]\n\"a.b\" = 3\n"] {
            let e = Plan::from_toml(bad, "test.toml", "test", Path::new("."), &[]).unwrap_err().to_string();
            assert!(e.contains("zip."), "{e}");
        }
    }

    #[test]
    fn seeds_set_keys_and_overrides_reach_every_run() {
        let text = "seeds = 3\n[set]\nsystem.n = 300\n\"run.cycles\" = 7\n[vary]\n\"collisions.qn\" = [1, 2]\n";
        let p = Plan::from_toml(text, "t", "t", Path::new("."), &["run.warmup_cycles=3".into()]).unwrap();
        assert_eq!(p.runs.len(), 6);
        assert_eq!(p.vary, ["collisions.qn", "run.seed"]);
        for r in &p.runs {
            assert_eq!((r.config.system.n, r.config.run.cycles, r.config.run.warmup_cycles), (300, 7, 3));
        }
        assert_eq!(p.runs.iter().map(|r| r.config.run.seed).collect::<Vec<_>>(), [1, 2, 3, 1, 2, 3]);
        // no vary at all: one run
        assert_eq!(plan("").runs.len(), 1);
        assert_eq!(plan("").runs[0].name, "0000");
    }

    #[test]
    fn a_base_config_is_read_relative_to_the_sweep_file() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("base.toml"), "[system]\nn = 400\n[walls]\nsides = \"periodic\"\n").unwrap();
        let sweep = tmp.path().join("s.toml");
        std::fs::write(&sweep, "base = \"base.toml\"\n[vary]\n\"collisions.qn\" = [3]\n").unwrap();
        let (p, _) = Plan::load(&sweep, &[]).unwrap();
        assert_eq!(p.name, "s");
        assert_eq!(p.runs[0].config.system.n, 400);
        assert_eq!(p.runs[0].config.walls.sides, crate::boundary::SideWalls::Periodic);
    }

    #[test]
    fn the_manifest_reads_back_line_by_line() {
        let tmp = tempfile::tempdir().unwrap();
        let p = plan("[vary]\n\"collisions.qn\" = [1, 2, 3]\n");
        p.write(tmp.path(), "", false).unwrap();
        let m = tmp.path().join("manifest.tsv");
        let e = manifest_entry(&m, 2).unwrap();
        assert_eq!(e.name, "0002-qn3");
        assert_eq!(e.out, tmp.path().join("runs/0002-qn3"));
        assert_eq!(Config::load(Some(&e.config), &[]).unwrap(), p.runs[2].config);
        assert!(manifest_entry(&m, 3).unwrap_err().contains("out of range"));
        // the plan reads back with every config
        let back = Plan::read(tmp.path()).unwrap();
        assert_eq!(back.runs[1].config, p.runs[1].config);
        assert_eq!(back.runs[1].values, p.runs[1].values);
    }
}
