//! The paper's figures from a collected sweep, and report.md beside them.
//!
//! - fig2-delta-heat-flux: Δ and Q(0) (rescaled onto Δ's axis) against qN;
//! - fig3-circulation: the signed Φ of every run with ±A sqrt(qN - qN_c)
//!   dashed (box series);
//! - fig5-c-tot and c-tot-over-t: C_tot and C_tot / T with their fits
//!   (channel series); roll-speed: how fast the channel's rolls travel.
//!
//! The paper's published curves are drawn beside ours, never fitted to.

use super::fit::{OnsetFit, model};
use super::{Collected, RunRow, SeriesFit, groups, mean_stderr};
use crate::plot::{Series, Style, xy_plot};
use plotters::style::{BLACK, BLUE, RED, RGBColor};
use std::fmt::Write as _;
use std::path::Path;

const GREY: RGBColor = RGBColor(120, 120, 120);
const GREEN: RGBColor = RGBColor(0, 140, 70);

/// The paper's fits (PRL 85, 1230): box Φ = ±0.04 sqrt(qN - 3.8), channel
/// C_tot = 0.0013 sqrt(qN - 18).
pub const PAPER_BOX: (f64, f64) = (3.8, 0.04);
pub const PAPER_CHANNEL: (f64, f64) = (18.0, 0.0013);

fn curve(f: impl Fn(f64) -> f64, x1: f64) -> Vec<(f64, f64)> {
    (0..=400).map(|k| x1 * k as f64 / 400.0).map(|x| (x, f(x))).collect()
}

fn runs_of(members: &[&RunRow], column: &str) -> (Vec<(f64, f64)>, Vec<f64>) {
    let points = members.iter().map(|r| (r.get("qn"), r.get(column))).collect();
    let errors = members.iter().map(|r| r.get(&format!("{column}_err"))).collect();
    (points, errors)
}

/// The runs grouped by everything but the seed, in order of qN.
fn by_qn<'a>(members: &[&'a RunRow]) -> Vec<Vec<&'a RunRow>> {
    let mut out: Vec<Vec<&RunRow>> = groups(members.iter().copied(), &["run.seed"]).into_iter().map(|g| g.1).collect();
    out.sort_by(|a, b| a[0].get("qn").total_cmp(&b[0].get("qn")));
    out
}

/// (qN, mean, stderr) over seeds at each qN.
fn means(members: &[&RunRow], column: &str) -> Vec<(f64, f64, f64)> {
    by_qn(members)
        .iter()
        .map(|m| {
            let (mean, err) = mean_stderr(m, column);
            (m[0].get("qn"), mean, err)
        })
        .collect()
}

fn mean_series(label: &str, data: &[(f64, f64, f64)], colour: RGBColor) -> Series {
    Series::new(label, data.iter().map(|d| (d.0, d.1)).collect(), Style::Points, colour)
        .with_errors(data.iter().map(|d| d.2).collect())
}

fn pm(v: f64, e: f64) -> String {
    if e.is_finite() && e > 0.0 {
        let digits = (2 - e.log10().floor() as i32).clamp(1, 8) as usize;
        format!("{v:.digits$} ± {e:.digits$}")
    } else {
        format!("{v:.4}")
    }
}

/// A value with its error for a table, "n/a" where there is none.
fn pm_or_na(v: f64, e: f64) -> String {
    if v.is_finite() { pm(v, e) } else { "n/a".into() }
}

/// Whether a box run spent most windows in the two-roll state.
fn two_roll(r: &RunRow) -> bool {
    r.get("two_roll_fraction") > 0.5
}

/// Why a series has no fit: too few distinct qN for the model's parameters.
fn no_fit_sentence(members: &[&RunRow], observable: &str, baseline: bool) -> String {
    let mut qns: Vec<f64> = members.iter().map(|r| r.get("qn")).collect();
    qns.sort_by(f64::total_cmp);
    qns.dedup();
    let needed = super::fit::min_distinct_x(baseline);
    format!(
        "No onset fit of `{observable}`: the model has {} parameters and needs runs at {needed} or more distinct qN          in the fit range with a spread over seeds or block errors; this series has {} ({}).\n\n",
        needed - 1,
        qns.len(),
        qns.iter().map(|q| q.to_string()).collect::<Vec<_>>().join(", ")
    )
}

/// The fitted onset for a table: "below the lowest qN" when the fit put it
/// at the edge of its search.
fn onset_text(f: &OnsetFit) -> String {
    if f.at_edge { "none in range (rises from the lowest qN)".into() } else { pm(f.onset, f.onset_err) }
}

/// A small positive or negative value with three significant digits, fixed
/// point (C_tot tables).
fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let decimals = (2 - v.abs().log10().floor() as i64).clamp(0, 12) as usize;
    format!("{v:.decimals$}")
}

fn fit_of<'a>(fits: &'a [SeriesFit], series: &[(String, String)], observable: &str) -> Option<&'a OnsetFit> {
    fits.iter().find(|f| f.series == series && f.observable == observable).and_then(|f| f.fit.as_ref())
}

/// Draws the figures of every series and writes report.md; returns the
/// figure names.
pub fn write(dir: &Path, c: &Collected, fits: &[SeriesFit]) -> Result<Vec<String>, String> {
    let mut md = String::new();
    let _ = writeln!(md, "# Sweep `{}`\n", c.plan.name);
    let _ = writeln!(
        md,
        "granconv {}; {} of {} runs finished; varied: {}. Tables: `runs.csv` (one row per run), \
         `aggregated.csv` (mean over seeds, standard error, count), `fits.json`. \
         Each run's folder under `runs/` has its fields (`fields.npz`, `fields.vti`) and pictures.\n",
        env!("CARGO_PKG_VERSION"),
        c.rows.len(),
        c.plan.runs.len(),
        c.plan.vary.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
    );
    if !c.missing.is_empty() {
        let _ = writeln!(md, "Not finished (left out of everything below): {}.\n", c.missing.join(", "));
    }
    let paper = c.plan.analysis.compares_with_paper(&c.plan.name);
    if !paper {
        let _ = writeln!(
            md,
            "This report is about this sweep alone; the paper's curves are drawn only for its presets (or with \
             `[analysis] paper = true`).\n"
        );
    }
    let all = groups(&c.rows, &super::WITHIN_SERIES);
    let mut names = Vec::new();
    for (k, (key, members)) in all.iter().enumerate() {
        let series: Vec<(String, String)> = key.iter().map(|(k, v)| (k.clone(), super::value_text(v))).collect();
        let prefix = if all.len() == 1 { String::new() } else { format!("series{k}-") };
        if all.len() > 1 {
            let what: Vec<String> = series.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            let _ = writeln!(md, "## Series {k}: {}\n", what.join(", "));
        }
        let periodic = members[0].periodic;
        let x1 = members.iter().map(|r| r.get("qn")).fold(0.0, f64::max);
        let title_sides = if periodic { "periodic channel" } else { "box" };

        // Fig. 2: Δ and rescaled Q(0); in a box, runs that spent most
        // windows in the two-roll state are drawn apart, not averaged in
        let (one_roll, two_rolls_runs): (Vec<&RunRow>, Vec<&RunRow>) =
            members.iter().copied().partition(|r| periodic || !two_roll(r));
        let delta = means(&one_roll, "delta");
        let heat = means(&one_roll, "heat_flux_base");
        let dmax = delta.iter().map(|d| d.1).fold(f64::NEG_INFINITY, f64::max);
        let qmax = heat.iter().map(|d| d.1).fold(f64::NEG_INFINITY, f64::max);
        let scale = round_2(dmax / qmax);
        let scaled: Vec<(f64, f64, f64)> = heat.iter().map(|d| (d.0, d.1 * scale, d.2 * scale)).collect();
        let name = format!("{prefix}fig2-delta-heat-flux");
        let mean_label = if two_rolls_runs.is_empty() { "mean over seeds" } else { "mean over one-roll runs" };
        let mut fig2 = vec![
            mean_series(&format!("Δ ({mean_label})"), &delta, BLUE),
            mean_series(&format!("Q(0) × {scale}"), &scaled, RED),
        ];
        if !two_rolls_runs.is_empty() {
            let (points, errors) = runs_of(&two_rolls_runs, "delta");
            fig2.push(
                Series::new("Δ, two-roll runs (not in the means)", points, Style::Points, GREEN).with_errors(errors),
            );
            let (points, errors) = runs_of(&two_rolls_runs, "heat_flux_base");
            fig2.push(
                Series::new(
                    format!("Q(0) × {scale}, two-roll runs"),
                    points.iter().map(|p| (p.0, p.1 * scale)).collect(),
                    Style::Points,
                    GREY,
                )
                .with_errors(errors.iter().map(|e| e * scale).collect()),
            );
        }
        xy_plot(
            dir,
            &name,
            &format!("Δ = T(0) - T(L) and Q(0) ({title_sides})"),
            "qN",
            "Δ / T_base;  Q(0) × factor, Q in T_base^(3/2) m^(-1/2) σ^(-2)",
            &fig2,
        )?;
        names.push(name.clone());
        let peak = delta.iter().filter(|d| d.1.is_finite()).max_by(|a, b| a.1.total_cmp(&b.1));
        let _ = writeln!(md, "![Δ and Q(0)]({name}.png)\n");
        if let Some(p) = peak {
            let paper_peak = if periodic || !paper { "" } else { "; the paper's Δ (box) peaks near qN ≈ 4" };
            let _ = writeln!(
                md,
                "Δ is largest at qN = {} (Δ = {}) on this grid of qN{paper_peak}. Q(0) is rescaled onto Δ's axis by the \
                 factor in the legend; in every run it equals the dissipation rate (summary.json). Error bars: one \
                 standard error (the spread of the seeds, or one run's block error).\n",
                p.0,
                pm(p.1, p.2)
            );
        }
        if !two_rolls_runs.is_empty() {
            let list: Vec<String> =
                two_rolls_runs.iter().map(|r| format!("{} (qN = {})", r.name, r.get("qn"))).collect();
            let _ = writeln!(
                md,
                "Runs that spent most of their windows in the two-roll state (`two_roll_fraction` > 1/2 in runs.csv) \
                 are drawn apart and left out of the means: {}.\n",
                list.join(", ")
            );
        }

        if !periodic {
            // Fig. 3: signed Φ with ±fit dashed
            let (points, errors) = runs_of(members, "circulation");
            let mut plot = vec![Series::new("Φ, each run", points, Style::Points, BLUE).with_errors(errors)];
            let fit = fit_of(fits, &series, "circulation");
            if let Some(f) = fit {
                let label = format!("±{:.4} sqrt(qN - {:.2}) (fit)", f.amplitude, f.onset);
                plot.push(Series::new(label, curve(|x| model(f, x), x1), Style::Dashed, RED));
                plot.push(Series::new("", curve(|x| -model(f, x), x1), Style::Dashed, RED));
            }
            if paper {
                let paper = |x: f64| PAPER_BOX.1 * (x - PAPER_BOX.0).max(0.0).sqrt();
                plot.push(Series::new("±0.04 sqrt(qN - 3.8) (paper)", curve(paper, x1), Style::Line, GREY));
                plot.push(Series::new("", curve(|x| -paper(x), x1), Style::Line, GREY));
            }
            let name = format!("{prefix}fig3-circulation");
            xy_plot(dir, &name, "Circulation Φ (box)", "qN", "Φ / √(T_base/m)", &plot)?;
            names.push(name.clone());
            let _ = writeln!(md, "![Φ against qN]({name}.png)\n");
            match fit {
                Some(f) => {
                    if paper {
                        let _ = writeln!(md, "| box | measured | paper |\n|---|---|---|");
                        let _ =
                            writeln!(md, "| onset qN_c of \\|Φ\\| | {} | {} |", pm(f.onset, f.onset_err), PAPER_BOX.0);
                        let _ =
                            writeln!(md, "| amplitude A | {} | {} |", pm(f.amplitude, f.amplitude_err), PAPER_BOX.1);
                        let _ = writeln!(md, "| rms residual of the fit | {:.4} | |", f.rms_residual);
                        if let Some(p) = peak {
                            let _ = writeln!(md, "| qN of the largest Δ | {} | ≈ 4 |", p.0);
                        }
                    } else {
                        let _ = writeln!(md, "| box | measured |\n|---|---|");
                        let _ = writeln!(md, "| onset qN_c of \\|Φ\\| | {} |", pm(f.onset, f.onset_err));
                        let _ = writeln!(md, "| amplitude A | {} |", pm(f.amplitude, f.amplitude_err));
                        let _ = writeln!(md, "| rms residual of the fit | {:.4} |", f.rms_residual);
                        if let Some(p) = peak {
                            let _ = writeln!(md, "| qN of the largest Δ | {} |", p.0);
                        }
                    }
                    let _ = writeln!(md);
                    let range = c.plan.analysis.fit_max_qn.map_or(String::new(), |h| format!(" up to qN = {h}"));
                    let _ = writeln!(
                        md,
                        "Fit: {} runs{range}, |Φ| = A sqrt(qN - qN_c) above qN_c and 0 below, least squares; errors from {} \
                         bootstrap resamples over seeds (each value also moved by its own block error). Φ's sign is the roll's \
                         sense and is random from run to run, so the fit uses |Φ| and the figure shows the signed values.\n",
                        f.points, f.resamples
                    );
                    if paper {
                        md.push_str(&compare(f, PAPER_BOX, "Φ"));
                    }
                }
                None => md.push_str(&no_fit_sentence(members, "circulation", false)),
            }
            match fit_of(fits, &series, "mean_abs_circulation") {
                Some(f) => {
                    let _ = writeln!(
                        md,
                        "The mean over windows of |Φ|, ⟨|Φ|⟩ = b + A sqrt(qN - qN_c) above qN_c and b below (b: the noise \
                         of one window's Φ), gives qN_c = {}, A = {}, b = {} ({} runs). It counts a roll that reverses \
                         within a run, which |⟨Φ⟩| does not (the pattern table below).\n",
                        onset_text(f),
                        pm(f.amplitude, f.amplitude_err),
                        pm(f.baseline, f.baseline_err),
                        f.points
                    );
                }
                None => md.push_str(&no_fit_sentence(members, "mean_abs_circulation", true)),
            }
            md.push_str(&range_table(members, "circulation", f64::abs, None, c.plan.analysis.bootstrap));
            md.push_str(&hydrodynamics(dir, &prefix, c, members, fit, &mut names)?);
            md.push_str(&two_rolls(dir, members, fit));
            md.push_str(&pattern_table(members));
        } else {
            let fit = fit_of(fits, &series, "c_tot");
            let fit_t = fit_of(fits, &series, "c_tot_over_t");
            let fit_fine = fit_of(fits, &series, "c_tot_main_grid");
            let temperature = means(members, "temperature");
            let corr_cells = c.plan.runs[members[0].index].config.measure.correlation_grid;
            let main_cells = c.plan.runs[members[0].index].config.measure.grid;
            let cells = |g: &[i64; 2]| {
                let [nx, ny] = crate::io::config::MeasureConfig::grid_cells(*g);
                format!("{nx}×{ny}")
            };
            let (corr_text, main_text) = (cells(&corr_cells), cells(&main_cells));
            for (column, label, f, name, scaled) in [
                ("c_tot", format!("C_tot ({corr_text} cells)"), fit, format!("{prefix}fig5-c-tot"), true),
                (
                    "c_tot_over_t",
                    format!("C_tot / T ({corr_text} cells)"),
                    fit_t,
                    format!("{prefix}c-tot-over-t"),
                    false,
                ),
            ] {
                let (points, errors) = runs_of(members, column);
                let mut plot = vec![
                    Series::new(format!("{label}, each run"), points, Style::Points, BLUE).with_errors(errors),
                    mean_series("mean over seeds", &means(members, column), BLACK),
                ];
                if let Some(f) = f {
                    if scaled {
                        // the baseline follows T: the fit at each qN's mean T
                        let fitted: Vec<(f64, f64)> =
                            temperature.iter().map(|d| (d.0, super::fit::model_scaled(f, d.0, d.1))).collect();
                        let label = format!("{:.4} T + {:.5} sqrt(qN - {:.2}) (fit)", f.baseline, f.amplitude, f.onset);
                        plot.push(Series::new(label, fitted, Style::Dashed, RED));
                    } else {
                        let label = format!("{:.4} + {:.4} sqrt(qN - {:.2}) (fit)", f.baseline, f.amplitude, f.onset);
                        plot.push(Series::new(label, curve(|x| model(f, x), x1), Style::Dashed, RED));
                    }
                }
                if column == "c_tot" && paper {
                    let paper = |x: f64| PAPER_CHANNEL.1 * (x - PAPER_CHANNEL.0).max(0.0).sqrt();
                    plot.push(Series::new("0.0013 sqrt(qN - 18) (paper)", curve(paper, x1), Style::Line, GREY));
                }
                let unit = if scaled { " / (T_base/m)" } else { " (dimensionless)" };
                xy_plot(dir, &name, &format!("{label} (periodic channel)"), "qN", &format!("{label}{unit}"), &plot)?;
                names.push(name.clone());
                let _ = writeln!(md, "![{label} against qN]({name}.png)\n");
            }
            // |v| per run: the direction of travel is random, so a mean of signed speeds says nothing
            let name = format!("{prefix}roll-speed");
            let abs_points: Vec<(f64, f64)> =
                members.iter().map(|r| (r.get("qn"), r.get("roll_speed").abs())).collect();
            let abs_errors: Vec<f64> = members.iter().map(|r| r.get("roll_speed_err")).collect();
            let mut abs_means = Vec::new();
            for runs in by_qn(members) {
                let v: Vec<f64> = runs.iter().map(|r| r.get("roll_speed").abs()).filter(|v| v.is_finite()).collect();
                if v.is_empty() {
                    continue;
                }
                let n = v.len() as f64;
                let mean = v.iter().sum::<f64>() / n;
                let err = if v.len() > 1 {
                    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
                } else {
                    runs[0].get("roll_speed_err")
                };
                abs_means.push((runs[0].get("qn"), mean, err));
            }
            xy_plot(
                dir,
                &name,
                "Travel speed |v| of the rolls (periodic channel)",
                "qN",
                "|v| / √(T_base/m)",
                &[
                    Series::new("|v|, each run", abs_points, Style::Points, GREEN).with_errors(abs_errors),
                    mean_series("mean of |v| over seeds", &abs_means, BLACK),
                ],
            )?;
            names.push(name.clone());
            let _ = writeln!(
                md,
                "| channel | measured |{}\n|---|---|{}",
                if paper { " paper |" } else { "" },
                if paper { "---|" } else { "" }
            );
            for (label, f, paper_value) in [
                (format!("C_tot ({corr_text} cells, baseline ∝ T)"), fit, Some(PAPER_CHANNEL)),
                (format!("C_tot / T ({corr_text} cells)"), fit_t, None),
                (format!("C_tot ({main_text} cells, baseline ∝ T)"), fit_fine, None),
            ] {
                let show = |v: Option<f64>| match (paper, v) {
                    (false, _) => String::new(),
                    (true, Some(v)) => format!(" {v} |"),
                    (true, None) => " not reported |".into(),
                };
                match f {
                    Some(f) => {
                        let _ = writeln!(
                            md,
                            "| onset qN_c of {label} | {} |{}",
                            onset_text(f),
                            show(paper_value.map(|p| p.0))
                        );
                        let _ = writeln!(
                            md,
                            "| amplitude A of {label} | {} |{}",
                            pm(f.amplitude, f.amplitude_err),
                            show(paper_value.map(|p| p.1))
                        );
                        let _ = writeln!(
                            md,
                            "| baseline b of {label} | {} |{}",
                            pm(f.baseline, f.baseline_err),
                            if paper { " none fitted |" } else { "" }
                        );
                    }
                    None => {
                        let _ = writeln!(md, "| onset of {label} | no fit (below) |{}", if paper { " |" } else { "" });
                    }
                }
            }
            let _ = writeln!(md);
            let _ = writeln!(
                md,
                "Fits: C_tot = b T + A sqrt(qN - qN_c) above qN_c and b T below, least squares over every run, T the \
                 run's mean granular temperature: the floor that fluctuations give C_tot within a window is ∝ T \
                 (docs/MODEL.md), so a constant baseline would read the cooling of the gas with qN as an onset; \
                 C_tot / T has a constant floor, b. Errors from bootstrap resamples over seeds. C_tot depends on the \
                 size of the cells it correlates (neighbouring small cells share more noise and resolve the roll \
                 better), so it is given on both grids: the headline is the {corr_text} correlation grid \
                 (`measure.correlation_grid`, cells of {:.1} σ, the cells Φ uses in the box; the paper does not give \
                 its cell size), the {main_text} main grid beside it (`c_tot_main_grid` in runs.csv, from each \
                 window's stored fields).\n",
                c.rows.first().map_or(f64::NAN, |r| r.get("width"))
                    / crate::io::config::MeasureConfig::grid_cells(corr_cells)[0] as f64
            );
            for (f, column) in [(fit, "c_tot"), (fit_t, "c_tot_over_t"), (fit_fine, "c_tot_main_grid")] {
                if f.is_none() {
                    md.push_str(&no_fit_sentence(members, column, true));
                }
            }
            if let (Some(f), true) = (fit, paper) {
                md.push_str(&compare(f, PAPER_CHANNEL, "C_tot"));
            }
            md.push_str(&range_table(
                members,
                "c_tot",
                super::identity,
                Some(Some("temperature")),
                c.plan.analysis.bootstrap,
            ));
            md.push_str(&range_table(members, "c_tot_over_t", super::identity, Some(None), c.plan.analysis.bootstrap));
            md.push_str(&hydrodynamics(dir, &prefix, c, members, fit, &mut names)?);
            md.push_str(&window_table(dir, c, members));
            let _ = writeln!(md, "![roll speed]({name}.png)\n");
            md.push_str(&travel_table(members));
            md.push_str(&space_time_links(members, fit.map(|f| f.onset)));
        }
    }
    crate::io::output::write_atomic(&dir.join("report.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    Ok(names)
}

/// What granular hydrodynamics (crate::theory) predicts for this series:
/// the onset for its geometry under both wall conditions, beside the fitted
/// one, and the conductive Δ and Q(0) beside the runs below the onset.
fn hydrodynamics(
    dir: &Path,
    prefix: &str,
    c: &Collected,
    members: &[&RunRow],
    fit: Option<&OnsetFit>,
    names: &mut Vec<String>,
) -> Result<String, String> {
    use crate::theory::report::{Measured, profile_table};
    use crate::theory::{Coefficients, Jump, Problem, conductive, onset};
    let mut md = String::from("### Granular hydrodynamics\n\n");
    let config = &c.plan.runs[members[0].index].config;
    let problem = |jump| Problem::from_config(config, Coefficients::Enskog, jump);
    let (kinetic, none) = match (problem(Jump::Kinetic), problem(Jump::None)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            let _ = writeln!(md, "No prediction: {e}.\n");
            return Ok(md);
        }
    };
    let predicted = |p: &Problem| match onset(p, 1000.0, 1e-4) {
        Ok(Ok(o)) => (
            format!("{:.2} (mode j = {}, wavelength {:.0} σ)", o.qn_critical, o.mode_number, o.wavelength),
            Some(o.qn_critical),
        ),
        Ok(Err(why)) => (format!("none ({why})"), None),
        Err(e) => (format!("not found ({e})"), None),
    };
    let (text_k, qc_k) = predicted(&kinetic);
    let (text_n, _) = predicted(&none);
    let geometry = if kinetic.periodic { "channel (modes k = 2πj/W)" } else { "box (modes k = πj/W)" };
    let _ = writeln!(
        md,
        "The linear stability of the conductive state (`granconv theory`: Navier–Stokes with Enskog's coefficients \
         of inelastic disks, docs/MODEL.md) puts the onset of this {geometry} at qN_c = {text_k} with the kinetic \
         temperature jump at the base, and at {text_n} with T = T_base there.{}\n",
        fit.map_or(String::new(), |f| format!(" The MD's fitted onset is {}.", pm(f.onset, f.onset_err)))
    );
    // the conductive state beside the runs below the predicted onset
    let below: Vec<f64> = {
        let mut q: Vec<f64> =
            members.iter().map(|r| r.get("qn")).filter(|&q| q > 0.0 && qc_k.is_none_or(|c| q < c)).collect();
        q.sort_by(f64::total_cmp);
        q.dedup();
        q
    };
    if !below.is_empty() {
        let _ = writeln!(
            md,
            "| qN | Δ, MD | Δ, theory (kinetic jump) | Δ, theory (no jump) | Q(0), MD | Q(0), theory (kinetic jump) | Q(0), theory (no jump) |\n|---|---|---|---|---|---|---|"
        );
        let data = means(members, "delta");
        let heat = means(members, "heat_flux_base");
        let between = |v: f64, a: f64, b: f64| v >= a.min(b) && v <= a.max(b);
        let (mut rows, mut delta_between, mut heat_between) = (0, 0, 0);
        let mut profiles = vec![];
        let palette = [BLUE, RED, GREEN, BLACK];
        for qn in below {
            let solved = |p: &Problem| {
                let p = p.at_qn(qn);
                conductive::solve(&p).map(|s| (s.summary(&p), s))
            };
            let (Ok((a, state_a)), Ok((b, state_b))) = (solved(&kinetic), solved(&none)) else { continue };
            // the first run at this qN: its measured T(y) beside the theory's
            let colour = palette[profiles.len() / 3 % palette.len()];
            let curve = |s: &conductive::Conductive| profile_table(s, 101).iter().map(|r| (r[0], r[3])).collect();
            if let Some(run) = members.iter().find(|r| r.get("qn") == qn)
                && let Ok(m) = Measured::read(&dir.join("runs").join(&run.name))
            {
                let md_points = m.profile.iter().map(|p| (p.0, p.2)).collect();
                profiles.push(Series::new(format!("qN = {qn}: MD ({})", run.name), md_points, Style::Points, colour));
                profiles.push(Series::new(
                    format!("qN = {qn}: theory, kinetic jump"),
                    curve(&state_a),
                    Style::Line,
                    colour,
                ));
                profiles.push(Series::new(
                    format!("qN = {qn}: theory, T = T_base"),
                    curve(&state_b),
                    Style::Dashed,
                    colour,
                ));
            }
            let d = data.iter().find(|d| d.0 == qn);
            let h = heat.iter().find(|d| d.0 == qn);
            rows += 1;
            delta_between += usize::from(d.is_some_and(|d| between(d.1, a.delta, b.delta)));
            heat_between += usize::from(h.is_some_and(|h| between(h.1, a.heat_flux_base, b.heat_flux_base)));
            let show = |m: Option<&(f64, f64, f64)>| m.map_or("n/a".into(), |m| pm(m.1, m.2));
            let _ = writeln!(
                md,
                "| {qn} | {} | {:.4} | {:.4} | {} | {:.5} | {:.5} |",
                show(d),
                a.delta,
                b.delta,
                show(h),
                a.heat_flux_base,
                b.heat_flux_base
            );
        }
        let _ = writeln!(
            md,
            "\nThe MD's Δ lies between the two predictions at {delta_between} of these {rows} qN, its Q(0) at \
             {heat_between}. Navier–Stokes hydrodynamics is first order in the Knudsen number, and the two \
             conditions at the base differ at that order (docs/theory/README.md compares them with the MD at \
             four system sizes).\n"
        );
        if !profiles.is_empty() {
            let name = format!("{prefix}hydrodynamics-profiles");
            xy_plot(
                dir,
                &name,
                "T(y) below the onset: MD and granular hydrodynamics",
                "height y / σ",
                "temperature T / T_base",
                &profiles,
            )?;
            let _ = writeln!(md, "![T(y) of the MD and the theory below onset]({name}.png)\n");
            names.push(name);
        }
    }
    Ok(md)
}

fn round_2(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(v.log10().floor() - 1.0);
    (v / p).round() * p
}

/// A sentence comparing a fitted onset with the paper's.
fn compare(f: &OnsetFit, paper: (f64, f64), what: &str) -> String {
    let z_onset = (f.onset - paper.0) / f.onset_err;
    let z_amp = (f.amplitude - paper.1) / f.amplitude_err;
    let verdict = |z: f64| {
        if !z.is_finite() {
            "cannot be weighed (no error) against"
        } else if z.abs() <= 2.0 {
            "agrees with"
        } else {
            "disagrees with"
        }
    };
    format!(
        "The fitted onset of {what} {} the paper's qN_c = {} ({:+.1} standard errors); the amplitude {} the paper's {} \
         ({:+.1} standard errors). The paper's curve is drawn for comparison only; nothing here is tuned to it.\n\n",
        verdict(z_onset),
        paper.0,
        z_onset,
        verdict(z_amp),
        paper.1,
        z_amp
    )
}

/// The onset fitted to runs up to several largest qN: how much the result
/// depends on the range a single square-root law is asked to cover.
fn range_table(
    members: &[&RunRow],
    observable: &str,
    transform: fn(f64) -> f64,
    baseline: Option<Option<&str>>,
    bootstrap: u64,
) -> String {
    let mut qns: Vec<f64> = members.iter().map(|r| r.get("qn")).collect();
    qns.sort_by(f64::total_cmp);
    qns.dedup();
    let mut s = format!(
        "How the fit of `{observable}` depends on its range (runs with qN up to the value given):\n\n\
         | fitted up to qN | qN_c | A | baseline |\n|---|---|---|---|\n"
    );
    // at least four qN values above the lowest, so the onset and amplitude are both determined
    let mut onsets = Vec::new();
    for &top in qns.iter().skip(4) {
        if let Some(f) = super::fit_runs_scaled(members, observable, transform, baseline, |q| q <= top, bootstrap) {
            onsets.push((f.onset, f.onset_err));
            s.push_str(&format!(
                "| {top} | {} | {} | {} |\n",
                onset_text(&f),
                pm(f.amplitude, f.amplitude_err),
                match baseline {
                    Some(Some(c)) => format!("{} × {c}", pm(f.baseline, f.baseline_err)),
                    Some(None) => pm(f.baseline, f.baseline_err),
                    None => "0 (none)".into(),
                }
            ));
        }
    }
    if onsets.is_empty() {
        return String::new();
    }
    let lo = onsets.iter().map(|o| o.0).fold(f64::INFINITY, f64::min);
    let hi = onsets.iter().map(|o| o.0).fold(f64::NEG_INFINITY, f64::max);
    let typical = onsets.iter().map(|o| o.1).fold(0.0, f64::max);
    if hi - lo > 2.0 * typical {
        s.push_str(&format!(
            "\nThe onset moves from {lo:.2} to {hi:.2} with the range: the square-root law is a law near onset, and \
             this spread, a systematic error of the model, is larger than the bootstrap errors (which count only the \
             scatter of the seeds).\n"
        ));
    }
    s.push('\n');
    s
}

/// Runs at qN ≥ 34 whose |Φ| is far below the fit: two-roll candidates.
fn two_rolls(dir: &Path, members: &[&RunRow], fit: Option<&OnsetFit>) -> String {
    let Some(f) = fit else { return String::new() };
    let weak: Vec<&&RunRow> = members
        .iter()
        .filter(|r| r.get("qn") >= 34.0 && r.get("abs_circulation") < 0.5 * model(f, r.get("qn")))
        .collect();
    let high = members.iter().filter(|r| r.get("qn") >= 34.0).count();
    if high == 0 {
        return String::new();
    }
    let mut s = format!(
        "At qN ≥ 34 (where the paper sees one- and two-roll states coexist), {} of {high} runs have |Φ| below half the \
         fitted curve: two symmetric rolls, or motion dying in a dense gas, give such values. ",
        weak.len()
    );
    if weak.is_empty() {
        s.push_str("None here: every run there holds one roll.\n\n");
    } else {
        let links: Vec<String> = weak
            .iter()
            .map(|r| {
                let path = dir.join("runs").join(&r.name).join(crate::run_folder::FIELDS_NPZ);
                let shape = match crate::io::npz::read_fields(&path, r.get("width"), r.get("height")) {
                    Ok(stored) => roll_shape(&stored.field),
                    Err(_) => "fields not readable",
                };
                format!("[{}](runs/{}/velocity-density.png) ({shape})", r.name, r.name)
            })
            .collect();
        s.push_str(&format!("Their velocity fields: {}.\n\n", links.join(", ")));
    }
    s
}

/// The box's pattern qN by qN, from each run's stored windows
/// (analysis::patterns): the mean of |Φ| over windows beside |mean Φ| (a
/// roll that reverses has the first but not the second), Φ on the finer
/// main grid and on circles, the fraction of windows in the two-roll state,
/// and the reversals of the roll's sense per 10⁴ time units.
fn pattern_table(members: &[&RunRow]) -> String {
    if members.iter().all(|r| !r.get("two_roll_fraction").is_finite()) {
        return String::new();
    }
    let mut s = String::from(
        "The pattern qN by qN (means over seeds; from each run's windows in fields.npz and windows.csv): \
         ⟨|Φ|⟩ is the mean over windows of |Φ|, |⟨Φ⟩| the modulus of the run's mean Φ (they part when the roll \
         reverses within a run); |Φ| on the main grid and on circles around the centre (eight radii up to 0.45 W, \
         the field interpolated) test the measure; two-roll windows are those whose column flux J(x) projects \
         more on cos(2πx/W) than on cos(πx/W), that mode holding at least half of J's variance over x (noise \
         spreads over every mode and counts as neither); a reversal is Φ crossing from beyond +½⟨|Φ|⟩ to beyond −½⟨|Φ|⟩ or \
         back.\n\n\
         | qN | runs | ⟨\\|Φ\\|⟩ | \\|⟨Φ⟩\\| | \\|Φ\\| main grid | \\|Φ\\| circles | two-roll windows | reversals per 10⁴ time units | measured time per run |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for runs in by_qn(members) {
        let abs_of = |column: &str| -> (f64, f64) {
            let v: Vec<f64> = runs.iter().map(|r| r.get(column).abs()).filter(|v| v.is_finite()).collect();
            let n = v.len() as f64;
            if v.is_empty() {
                return (f64::NAN, f64::NAN);
            }
            let m = v.iter().sum::<f64>() / n;
            let e = if v.len() > 1 {
                (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
            } else {
                runs[0].get(&format!("{column}_err"))
            };
            (m, e)
        };
        let (ma, mae) = abs_of("mean_abs_circulation");
        let (am, ame) = abs_of("circulation");
        let (fine, fine_e) = abs_of("circulation_main_grid");
        let (circ, circ_e) = abs_of("circulation_circles");
        let (two, two_e) = mean_stderr(&runs, "two_roll_fraction");
        let reversals: f64 = runs.iter().map(|r| r.get("reversals")).filter(|v| v.is_finite()).sum();
        let time: f64 = runs.iter().map(|r| r.get("measured_time")).filter(|v| v.is_finite()).sum();
        let rate =
            if time > 0.0 { format!("{:.2} ({reversals} in all)", 1e4 * reversals / time) } else { "n/a".into() };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {rate} | {} |\n",
            runs[0].get("qn"),
            runs.len(),
            pm_or_na(ma, mae),
            pm_or_na(am, ame),
            pm_or_na(fine, fine_e),
            pm_or_na(circ, circ_e),
            pm_or_na(two, two_e),
            if time > 0.0 { format!("{:.3e}", time / runs.len() as f64) } else { "n/a".into() }
        ));
    }
    s.push('\n');
    s
}

/// C_tot against the window length and the cell size, from each run's
/// fields.npz (windows merged, mass-weighted), with the floor extrapolated
/// to infinitely long windows (analysis::patterns::extrapolate_floor).
fn window_table(dir: &Path, c: &Collected, members: &[&RunRow]) -> String {
    use super::patterns::{WINDOW_LENGTHS, extrapolate_floor};
    let Some(first) = c.plan.runs.iter().find(|p| p.index == members[0].index) else { return String::new() };
    let m = &first.config.measure;
    let window_cycles = m.window_cycles;
    let main = crate::io::config::MeasureConfig::grid_cells(m.grid);
    let corr = crate::io::config::MeasureConfig::grid_cells(m.correlation_grid);
    // the grids: the correlation grid, the main grid, and one with cells twice the correlation grid's
    let mut grids = vec![corr, main];
    let coarse = [corr[0] / 2, corr[1] / 2];
    if coarse[0] >= 2 && coarse[1] >= 2 && main[0].is_multiple_of(coarse[0]) && main[1].is_multiple_of(coarse[1]) {
        grids.push(coarse);
    }
    grids.dedup();
    // [grid][qN] → per run the values per length
    let mut tables: Vec<Vec<(f64, Vec<Vec<f64>>)>> = vec![Vec::new(); grids.len()];
    for r in members {
        let path = dir.join("runs").join(&r.name).join(crate::run_folder::FIELDS_NPZ);
        let Ok(stored) = crate::io::npz::read_fields(&path, r.get("width"), r.get("height")) else { continue };
        for (g, cells) in grids.iter().enumerate() {
            let values: Vec<f64> = WINDOW_LENGTHS
                .iter()
                .map(|&k| {
                    super::windows::c_tot_merged(
                        main,
                        *cells,
                        r.periodic,
                        &stored.window_ux,
                        &stored.window_uy,
                        &stored.window_density,
                        k,
                    )
                    // a mean over fewer than two blocks says nothing of the floor
                    .filter(|_| 2 * k <= stored.window_ux.len())
                    .unwrap_or(f64::NAN)
                })
                .collect();
            let qn = r.get("qn");
            match tables[g].iter_mut().find(|(q, _)| *q == qn) {
                Some((_, v)) => v.push(values),
                None => tables[g].push((qn, vec![values])),
            }
        }
    }
    if tables.iter().all(Vec::is_empty) {
        return String::new();
    }
    let mut s = String::from(
        "C_tot against the averaging window and the cell size (windows of fields.npz merged, mass-weighted; mean \
         over seeds; n/a where a run has fewer than two merged windows). Within a window the fluctuations give C_tot \
         a floor that falls as 1/(window length); a pattern that outlives the window keeps its C_tot. The last \
         column extrapolates C(k) = C_∞ + a/k over the lengths shown: C_∞ is the part of C_tot that no window length \
         removes.\n\n",
    );
    let mean_of = |runs: &Vec<Vec<f64>>, k: usize| -> f64 {
        let v: Vec<f64> = runs.iter().map(|r| r[k]).filter(|v| v.is_finite()).collect();
        if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
    };
    let show = sig3;
    for (g, cells) in grids.iter().enumerate() {
        let mut rows = tables[g].clone();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        s.push_str(&format!("Cells {}×{}:\n\n| qN \\ window (cycles) |", cells[0], cells[1]));
        for k in WINDOW_LENGTHS {
            s.push_str(&format!(" {} |", k as i64 * window_cycles));
        }
        s.push_str(" ∞ (extrapolated) |\n|---|");
        s.push_str(&"---|".repeat(WINDOW_LENGTHS.len() + 1));
        s.push('\n');
        for (qn, runs) in &rows {
            let means: Vec<f64> = (0..WINDOW_LENGTHS.len()).map(|k| mean_of(runs, k)).collect();
            s.push_str(&format!("| {qn} |"));
            for v in &means {
                s.push_str(&format!(" {} |", show(*v)));
            }
            let inf = extrapolate_floor(&WINDOW_LENGTHS, &means).map_or(f64::NAN, |f| f.0);
            s.push_str(&format!(" {} |\n", show(inf)));
        }
        s.push('\n');
    }
    s
}

/// Where the mass goes up: the mean vertical mass flux of the middle third
/// of the columns against the outer thirds.
fn roll_shape(field: &crate::observe::fields::Field) -> &'static str {
    let g = field.grid;
    let (mut middle, mut outer) = (0.0, 0.0);
    for c in 0..g.cells() {
        let i = c % g.nx;
        let flux = field.number_density[c] * field.uy[c];
        if !flux.is_finite() {
            continue;
        }
        if 3 * i >= g.nx && 3 * i < 2 * g.nx {
            middle += flux;
        } else {
            outer += flux;
        }
    }
    match (middle > 0.0, outer > 0.0) {
        (true, false) => "up in the middle, down along the walls",
        (false, true) => "down in the middle, up along the walls",
        _ => "no clear up and down",
    }
}

fn travel_table(members: &[&RunRow]) -> String {
    let mut s = String::from(
        "Roll travel: the phase of the first horizontal Fourier mode of the column-integrated vertical mass flux, \
         step by step over blocks of 20 samples, independent of the window (summary.json `roll_speed`, σ per unit \
         time; + is to the right), and that mode's \
         strength in the windows (`roll_mode_amplitude`, whose floor comes from fluctuations). The direction is the pattern's \
         choice, so it is listed run by run; a run whose speed is more than 3 errors from 0 travels.\n\n\
         | qN | roll speed of each seed | travelling runs | first-mode amplitude (mean over seeds) |\n|---|---|---|---|\n",
    );
    for runs in by_qn(members) {
        let speeds: Vec<String> = runs.iter().map(|r| pm(r.get("roll_speed"), r.get("roll_speed_err"))).collect();
        let moving = runs.iter().filter(|r| r.get("roll_speed").abs() > 3.0 * r.get("roll_speed_err")).count();
        let (amp, amp_err) = mean_stderr(&runs, "roll_mode_amplitude");
        s.push_str(&format!(
            "| {} | {} | {moving} of {} | {} |\n",
            runs[0].get("qn"),
            speeds.join(", "),
            runs.len(),
            pm(amp, amp_err)
        ));
    }
    s.push('\n');
    s
}

/// Space-time pictures of runs at the lowest qN, the first above the fitted
/// onset, the middle and the highest qN.
fn space_time_links(members: &[&RunRow], onset: Option<f64>) -> String {
    let mut qns: Vec<f64> = members.iter().map(|r| r.get("qn")).collect();
    qns.sort_by(f64::total_cmp);
    qns.dedup();
    if qns.is_empty() {
        return String::new();
    }
    let above = onset.and_then(|o| qns.iter().copied().find(|&q| q > o)).unwrap_or(qns[0]);
    let picks = [qns[0], above, qns[qns.len() / 2], qns[qns.len() - 1]];
    let mut s = String::from(
        "The pattern in space and time (column-integrated vertical mass flux J(x) per window; rolls that travel draw \
         slanted stripes):\n\n",
    );
    let mut seen = Vec::new();
    for q in picks {
        if seen.contains(&q) {
            continue;
        }
        seen.push(q);
        if let Some(r) = members.iter().find(|r| r.get("qn") == q) {
            s.push_str(&format!(
                "![qN = {q}](runs/{0}/space-time.png) [velocity field of {0}](runs/{0}/velocity-density.png), \
                 [four windows of its mass flux (the paper's Fig. 4)](runs/{0}/windows-mass-flux.png)\n\n",
                r.name
            ));
        }
    }
    s.push('\n');
    s
}
