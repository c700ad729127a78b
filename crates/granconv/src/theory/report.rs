//! What `granconv theory` computes and writes for a config: the conductive
//! state under both wall conditions, the growth rates of the allowed modes,
//! the onset in the box and in the channel of the same size, and — given a
//! run of the same config — the MD profiles beside the theory's.

use super::conductive::{self, Conductive, ConductiveSummary};
use super::{AllowedMode, Coefficients, Jump, MODES, Onset, Problem, TheoryError, allowed_modes, onset, stability};
use crate::Config;
use crate::io::output::write_atomic;
use crate::plot::{Series, Style, xy_plot};
use plotters::style::RGBColor;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// How to solve.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    pub coefficients: Coefficients,
    /// The wall condition of the headline numbers (both are solved).
    pub jump: Jump,
    /// Chebyshev intervals.
    pub points: usize,
    /// Also find the onset (box and channel): a few seconds each.
    pub onset: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { coefficients: Coefficients::Enskog, jump: Jump::Kinetic, points: 48, onset: true }
    }
}

/// The onset of both geometries of the config's size.
#[derive(Clone, Debug, Serialize)]
pub struct Onsets {
    /// Elastic side walls (modes k = πj/W).
    pub box_walls: Option<Onset>,
    /// Why the box has no onset, when it has none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub box_walls_none: Option<String>,
    /// Periodic sides (modes k = 2πj/W).
    pub channel: Option<Onset>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel_none: Option<String>,
}

/// The theory's numbers for one config (written as theory.json).
#[derive(Clone, Debug, Serialize)]
pub struct TheoryReport {
    pub coefficients: Coefficients,
    pub jump: Jump,
    pub points: usize,
    pub n: f64,
    pub width: f64,
    pub height: f64,
    pub gravity: f64,
    pub qn: f64,
    pub periodic: bool,
    /// The conductive state with the chosen wall condition.
    pub conductive: ConductiveSummary,
    /// The same with the other wall condition.
    pub conductive_other_jump: ConductiveSummary,
    /// The leading allowed modes of the config's geometry at its qN, fastest first.
    pub modes: Vec<AllowedMode>,
    pub onset: Option<Onsets>,
}

/// The report with the solved states behind it.
pub struct Analysis {
    pub report: TheoryReport,
    pub problem: Problem,
    pub state: Conductive,
    pub other: Conductive,
}

/// Solves everything `granconv theory` reports for `config`.
pub fn analyse(config: &Config, options: Options) -> Result<Analysis, TheoryError> {
    if !(8..=256).contains(&options.points) {
        return Err(TheoryError::Unsupported(format!("points = {}: use 8 to 256 Chebyshev intervals", options.points)));
    }
    let mut problem = Problem::from_config(config, options.coefficients, options.jump)?;
    problem.points = options.points;
    let state = conductive::solve(&problem)?;
    let mut other_problem = problem.clone();
    other_problem.jump = options.jump.other();
    let other_state = conductive::solve(&other_problem)?;
    let modes = allowed_modes(&problem, &state, MODES);
    let onsets = if options.onset {
        let mut box_p = problem.clone();
        box_p.periodic = false;
        let mut channel_p = problem.clone();
        channel_p.periodic = true;
        let (b, c) = (onset(&box_p, 1000.0, 1e-4)?, onset(&channel_p, 1000.0, 1e-4)?);
        Some(Onsets {
            box_walls: b.clone().ok(),
            box_walls_none: b.err(),
            channel: c.clone().ok(),
            channel_none: c.err(),
        })
    } else {
        None
    };
    let report = TheoryReport {
        coefficients: problem.coefficients,
        jump: problem.jump,
        points: problem.points,
        n: problem.n_disks,
        width: problem.width,
        height: problem.height,
        gravity: problem.gravity,
        qn: problem.qn,
        periodic: problem.periodic,
        conductive: state.summary(&problem),
        conductive_other_jump: other_state.summary(&other_problem),
        modes,
        onset: onsets,
    };
    Ok(Analysis { report, problem, state, other: other_state })
}

/// A run's measured profiles and scalars, read back from its folder.
#[derive(Clone, Debug, Default)]
pub struct Measured {
    /// (height, area fraction, T) per row of cells.
    pub profile: Vec<(f64, f64, f64)>,
    pub delta: Option<(f64, f64)>,
    pub heat_flux_base: Option<(f64, f64)>,
    pub t_bottom: Option<(f64, f64)>,
    pub t_top: Option<(f64, f64)>,
}

impl Measured {
    /// Reads profiles.csv and summary.json of a run folder.
    pub fn read(dir: &Path) -> Result<Measured, String> {
        let path = dir.join(crate::run_folder::PROFILES_CSV);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |name: &str| {
            header.iter().position(|h| *h == name).ok_or_else(|| format!("{}: no column `{name}`", path.display()))
        };
        let (ch, cphi, ct) = (col("height")?, col("area_fraction")?, col("T")?);
        let mut profile = vec![];
        for line in lines {
            let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
            if f.len() == header.len() {
                profile.push((f[ch], f[cphi], f[ct]));
            }
        }
        let path = dir.join(crate::run_folder::SUMMARY);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        // the measured scalars sit at the top level of summary.json
        let m = &v;
        let pair = |k: &str| Some((m[k].as_f64()?, m[&format!("{k}_err")].as_f64().unwrap_or(f64::NAN)));
        Ok(Measured {
            profile,
            delta: pair("delta"),
            heat_flux_base: pair("heat_flux_base"),
            t_bottom: pair("t_bottom"),
            t_top: pair("t_top"),
        })
    }
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(214, 95, 14);
const BLACK: RGBColor = RGBColor(0, 0, 0);
const GREY: RGBColor = RGBColor(120, 120, 120);

fn jump_label(j: Jump) -> String {
    format!("theory, {}", j.label())
}

/// The profiles on `count` equally spaced heights: (y, n, φ, T, q).
pub fn profile_table(state: &Conductive, count: usize) -> Vec<[f64; 5]> {
    let g = &state.grid;
    (0..count)
        .map(|k| {
            let y = g.a + (g.b - g.a) * k as f64 / (count - 1) as f64;
            let n = g.interpolate(&state.n, y);
            [y, n, std::f64::consts::PI * n / 4.0, g.interpolate(&state.t, y), g.interpolate(&state.q, y)]
        })
        .collect()
}

/// The growth rate of the leading mode against k at a few qN: (qN, k, Re s, Im s);
/// a qN where the conductive state does not exist is left out.
pub fn growth_map(problem: &Problem, qns: &[f64], ks: &[f64]) -> Result<Vec<[f64; 4]>, TheoryError> {
    let mut out = vec![];
    let mut last: Option<Conductive> = None;
    for &qn in qns {
        let p = problem.at_qn(qn);
        // a qN beyond the end of the conductive state has no curve
        let base = match conductive::solve_from(&p, last.as_ref()) {
            Ok(b) => b,
            Err(TheoryError::NoSolution(_)) => continue,
            Err(e) => return Err(e),
        };
        for &k in ks {
            if let Some(m) = stability::mode(&p, &base, k) {
                out.push([qn, k, m.growth_rate, m.frequency]);
            }
        }
        last = Some(base);
    }
    Ok(out)
}

/// Writes theory.json, conductive.csv, growth-rates.csv and the figures
/// (conductive-temperature, conductive-density, growth-rates; PNG and SVG)
/// into `dir`; with a run's measurements, its profiles join the figures.
pub fn write(dir: &Path, analysis: &Analysis, measured: Option<&Measured>) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let r = &analysis.report;
    let json = serde_json::to_string_pretty(r).map_err(|e| e.to_string())?;
    write_atomic(&dir.join("theory.json"), json.as_bytes()).map_err(|e| e.to_string())?;
    let mut csv = format!(
        "# granconv theory: conductive state, qN = {}, {:?} coefficients, {:?} temperature jump\nheight,density,area_fraction,T,heat_flux\n",
        r.qn, r.coefficients, r.jump
    );
    let table = profile_table(&analysis.state, 201);
    for row in &table {
        let _ = writeln!(csv, "{}", row.map(|v| v.to_string()).join(","));
    }
    write_atomic(&dir.join("conductive.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    // growth rates: at the config's qN, and around the onset of its geometry
    let geometry_onset =
        r.onset.as_ref().and_then(|o| if r.periodic { o.channel.clone() } else { o.box_walls.clone() });
    let mut qns = vec![r.qn];
    if let Some(o) = &geometry_onset {
        for f in [0.5, 1.0, 2.0] {
            qns.push(f * o.qn_critical);
        }
    }
    qns.sort_by(f64::total_cmp);
    qns.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * b.abs().max(1.0));
    let unit = if r.periodic { 2.0 } else { 1.0 } * std::f64::consts::PI / r.width;
    let ks: Vec<f64> = (1..=48).map(|i| unit * 0.125 * i as f64).collect();
    let map = growth_map(&analysis.problem, &qns, &ks).map_err(|e| e.to_string())?;
    let mut csv = String::from(
        "# granconv theory: growth rate of the leading mode (s = growth_rate + i frequency)\nqn,k,growth_rate,frequency\n",
    );
    for row in &map {
        let _ = writeln!(csv, "{}", row.map(|v| v.to_string()).join(","));
    }
    write_atomic(&dir.join("growth-rates.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;

    // figures
    let other_table = profile_table(&analysis.other, 201);
    let curve = |t: &[[f64; 5]], c: usize| t.iter().map(|row| (row[0], row[c])).collect::<Vec<_>>();
    let mut t_series = vec![
        Series::new(jump_label(r.jump), curve(&table, 3), Style::Line, BLACK),
        Series::new(jump_label(r.jump.other()), curve(&other_table, 3), Style::Dashed, GREY),
    ];
    let mut n_series = vec![
        Series::new(jump_label(r.jump), curve(&table, 2), Style::Line, BLACK),
        Series::new(jump_label(r.jump.other()), curve(&other_table, 2), Style::Dashed, GREY),
    ];
    if let Some(m) = measured {
        t_series.push(Series::new(
            "MD, row means",
            m.profile.iter().map(|p| (p.0, p.2)).collect(),
            Style::Points,
            BLUE,
        ));
        n_series.push(Series::new(
            "MD, row means",
            m.profile.iter().map(|p| (p.0, p.1)).collect(),
            Style::Points,
            BLUE,
        ));
    }
    let title = format!("Conductive state, N = {}, qN = {}", r.n, r.qn);
    xy_plot(dir, "conductive-temperature", &title, "height y / σ", "temperature T / T_base", &t_series)?;
    xy_plot(dir, "conductive-density", &title, "height y / σ", "area fraction φ", &n_series)?;
    let palette = [BLUE, ORANGE, RGBColor(44, 160, 44), RGBColor(148, 103, 189)];
    let mut series = vec![];
    for (i, qn) in qns.iter().enumerate() {
        let pts: Vec<(f64, f64)> =
            map.iter().filter(|m| m[0] == *qn).map(|m| (m[1] * r.width / std::f64::consts::PI, m[2])).collect();
        series.push(Series::new(format!("qN = {qn:.3}"), pts, Style::Line, palette[i % palette.len()]));
    }
    series.push(Series::new(
        "s = 0",
        vec![(0.0, 0.0), (ks[ks.len() - 1] * r.width / std::f64::consts::PI, 0.0)],
        Style::Dashed,
        GREY,
    ));
    let geometry =
        if r.periodic { "channel: allowed kW/π = 2, 4, 6, …" } else { "box: allowed kW/π = 1, 2, 3, …" };
    xy_plot(
        dir,
        "growth-rates",
        &format!("Growth rate of the leading mode ({geometry})"),
        "wave number k W / π",
        "growth rate Re s (1 / time unit)",
        &series,
    )?;
    Ok(())
}
