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

/// (qN, mean, stderr) over seeds at each qN.
fn means(members: &[&RunRow], column: &str) -> Vec<(f64, f64, f64)> {
    groups(members.iter().copied(), &["run.seed"])
        .iter()
        .map(|(_, m)| {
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

        // Fig. 2: Δ and rescaled Q(0)
        let delta = means(members, "delta");
        let heat = means(members, "heat_flux_base");
        let dmax = delta.iter().map(|d| d.1).fold(f64::NEG_INFINITY, f64::max);
        let qmax = heat.iter().map(|d| d.1).fold(f64::NEG_INFINITY, f64::max);
        let scale = round_2(dmax / qmax);
        let scaled: Vec<(f64, f64, f64)> = heat.iter().map(|d| (d.0, d.1 * scale, d.2 * scale)).collect();
        let name = format!("{prefix}fig2-delta-heat-flux");
        xy_plot(
            dir,
            &name,
            &format!("Δ = T(0) - T(L) and Q(0) ({title_sides})"),
            "qN",
            "Δ, Q(0) rescaled",
            &[mean_series("Δ (mean over seeds)", &delta, BLUE), mean_series(&format!("Q(0) × {scale}"), &scaled, RED)],
        )?;
        names.push(name.clone());
        let peak = delta.iter().filter(|d| d.1.is_finite()).max_by(|a, b| a.1.total_cmp(&b.1));
        let _ = writeln!(md, "![Δ and Q(0)]({name}.png)\n");
        if let Some(p) = peak {
            let paper = if periodic { "" } else { "; the paper's Δ (box) peaks near qN ≈ 4" };
            let _ = writeln!(
                md,
                "Δ is largest at qN = {} (Δ = {}) on this grid of qN{paper}. Q(0) is rescaled onto Δ's axis by the \
                 factor in the legend; in every run it equals the dissipation rate (summary.json).\n",
                p.0,
                pm(p.1, p.2)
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
            let paper = |x: f64| PAPER_BOX.1 * (x - PAPER_BOX.0).max(0.0).sqrt();
            plot.push(Series::new("±0.04 sqrt(qN - 3.8) (paper)", curve(paper, x1), Style::Line, GREY));
            plot.push(Series::new("", curve(|x| -paper(x), x1), Style::Line, GREY));
            let name = format!("{prefix}fig3-circulation");
            xy_plot(dir, &name, "Circulation Φ (box)", "qN", "Φ", &plot)?;
            names.push(name.clone());
            let _ = writeln!(md, "![Φ against qN]({name}.png)\n");
            let _ = writeln!(md, "| box | measured | paper |\n|---|---|---|");
            match fit {
                Some(f) => {
                    let _ = writeln!(md, "| onset qN_c of \\|Φ\\| | {} | {} |", pm(f.onset, f.onset_err), PAPER_BOX.0);
                    let _ = writeln!(md, "| amplitude A | {} | {} |", pm(f.amplitude, f.amplitude_err), PAPER_BOX.1);
                    let _ = writeln!(md, "| rms residual of the fit | {:.4} | |", f.rms_residual);
                }
                None => {
                    let _ = writeln!(md, "| onset | too few runs to fit | {} |", PAPER_BOX.0);
                }
            }
            if let Some(p) = peak {
                let _ = writeln!(md, "| qN of the largest Δ | {} | ≈ 4 |", p.0);
            }
            let _ = writeln!(md);
            let range = c.plan.analysis.fit_max_qn.map_or(String::new(), |h| format!(" up to qN = {h}"));
            let _ = writeln!(
                md,
                "Fit: {} runs{range}, |Φ| = A sqrt(qN - qN_c) above qN_c and 0 below, least squares; errors from {} \
                 bootstrap resamples over seeds (each value also moved by its own block error). Φ's sign is the roll's \
                 sense and is random from run to run, so the fit uses |Φ| and the figure shows the signed values.\n",
                fit.map_or(0, |f| f.points),
                fit.map_or(0, |f| f.resamples)
            );
            if let Some(f) = fit {
                md.push_str(&compare(f, PAPER_BOX, "Φ"));
            }
            md.push_str(&range_table(members, "circulation", f64::abs, false, c.plan.analysis.bootstrap));
            md.push_str(&hydrodynamics(dir, &prefix, c, members, fit, &mut names)?);
            md.push_str(&two_rolls(dir, members, fit));
        } else {
            let fit = fit_of(fits, &series, "c_tot");
            let fit_t = fit_of(fits, &series, "c_tot_over_t");
            for (column, label, f, name) in [
                ("c_tot", "C_tot", fit, format!("{prefix}fig5-c-tot")),
                ("c_tot_over_t", "C_tot / T", fit_t, format!("{prefix}c-tot-over-t")),
            ] {
                let (points, errors) = runs_of(members, column);
                let mut plot = vec![
                    Series::new(format!("{label}, each run"), points, Style::Points, BLUE).with_errors(errors),
                    mean_series("mean over seeds", &means(members, column), BLACK),
                ];
                if let Some(f) = f {
                    let label = format!("{:.5} + {:.5} sqrt(qN - {:.2}) (fit)", f.baseline, f.amplitude, f.onset);
                    plot.push(Series::new(label, curve(|x| model(f, x), x1), Style::Dashed, RED));
                }
                if column == "c_tot" {
                    let paper = |x: f64| PAPER_CHANNEL.1 * (x - PAPER_CHANNEL.0).max(0.0).sqrt();
                    plot.push(Series::new("0.0013 sqrt(qN - 18) (paper)", curve(paper, x1), Style::Line, GREY));
                }
                xy_plot(dir, &name, &format!("{label} (periodic channel)"), "qN", label, &plot)?;
                names.push(name.clone());
                let _ = writeln!(md, "![{label} against qN]({name}.png)\n");
            }
            let speed = means(members, "roll_speed");
            let name = format!("{prefix}roll-speed");
            let (points, errors) = runs_of(members, "roll_speed");
            xy_plot(
                dir,
                &name,
                "Travel speed of the rolls (periodic channel)",
                "qN",
                "speed / (σ per unit time)",
                &[
                    Series::new("each run", points, Style::Points, GREEN).with_errors(errors),
                    mean_series("mean over seeds", &speed, BLACK),
                ],
            )?;
            names.push(name.clone());
            let _ = writeln!(md, "| channel | measured | paper |\n|---|---|---|");
            for (label, f) in [("C_tot", fit), ("C_tot / T", fit_t)] {
                match f {
                    Some(f) => {
                        let paper = if label == "C_tot" { PAPER_CHANNEL } else { (f64::NAN, f64::NAN) };
                        let show = |v: f64| if v.is_finite() { format!("{v}") } else { "not reported".into() };
                        let _ = writeln!(
                            md,
                            "| onset qN_c of {label} | {} | {} |",
                            pm(f.onset, f.onset_err),
                            show(paper.0)
                        );
                        let _ = writeln!(
                            md,
                            "| amplitude A of {label} | {} | {} |",
                            pm(f.amplitude, f.amplitude_err),
                            show(paper.1)
                        );
                        let _ = writeln!(
                            md,
                            "| baseline b of {label} | {} | none fitted |",
                            pm(f.baseline, f.baseline_err)
                        );
                    }
                    None => {
                        let _ = writeln!(md, "| onset of {label} | too few runs to fit | |");
                    }
                }
            }
            let _ = writeln!(md);
            let _ = writeln!(
                md,
                "Fit: C_tot = b + A sqrt(qN - qN_c) above qN_c and b below, least squares over every run; the baseline b \
                 is the positive floor that fluctuations give C_tot within a window (docs/MODEL.md), fitted, not assumed. \
                 Errors from bootstrap resamples over seeds.\n"
            );
            if let Some(f) = fit {
                md.push_str(&compare(f, PAPER_CHANNEL, "C_tot"));
            }
            md.push_str(&range_table(members, "c_tot", super::identity, true, c.plan.analysis.bootstrap));
            md.push_str(&range_table(members, "c_tot_over_t", super::identity, true, c.plan.analysis.bootstrap));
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
    baseline: bool,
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
        if let Some(f) = super::fit_runs(members, observable, transform, baseline, |q| q <= top, bootstrap) {
            onsets.push((f.onset, f.onset_err));
            s.push_str(&format!(
                "| {top} | {} | {} | {} |\n",
                pm(f.onset, f.onset_err),
                pm(f.amplitude, f.amplitude_err),
                if baseline { pm(f.baseline, f.baseline_err) } else { "0 (none)".into() }
            ));
        }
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

/// C_tot for windows 1, 2, 4 and 8 times the run's, from each run's fields.npz.
fn window_table(dir: &Path, c: &Collected, members: &[&RunRow]) -> String {
    const LENGTHS: [usize; 4] = [1, 2, 4, 8];
    let mut by_qn: Vec<(f64, Vec<Vec<f64>>)> = Vec::new();
    let mut window_cycles = 1;
    for r in members {
        let Some(planned) = c.plan.runs.iter().find(|p| p.index == r.index) else { continue };
        let m = &planned.config.measure;
        window_cycles = m.window_cycles;
        let main = crate::io::config::MeasureConfig::grid_cells(m.grid);
        let corr = crate::io::config::MeasureConfig::grid_cells(m.correlation_grid);
        let path = dir.join("runs").join(&r.name).join(crate::run_folder::FIELDS_NPZ);
        let Ok(stored) = crate::io::npz::read_fields(&path, r.get("width"), r.get("height")) else { continue };
        let values: Vec<f64> = LENGTHS
            .iter()
            .map(|&k| {
                super::windows::c_tot_merged(
                    main,
                    corr,
                    r.periodic,
                    &stored.window_ux,
                    &stored.window_uy,
                    &stored.window_density,
                    k,
                )
                .unwrap_or(f64::NAN)
            })
            .collect();
        let qn = r.get("qn");
        match by_qn.iter_mut().find(|(q, _)| *q == qn) {
            Some((_, v)) => v.push(values),
            None => by_qn.push((qn, vec![values])),
        }
    }
    if by_qn.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "C_tot against the averaging window (windows of fields.npz merged, mass-weighted, on the correlation grid; \
         mean over seeds). A floor from fluctuations shrinks as the window grows; a pattern that outlives the \
         window keeps its C_tot:\n\n| qN \\ window (cycles) |",
    );
    for k in LENGTHS {
        s.push_str(&format!(" {} |", k as i64 * window_cycles));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(LENGTHS.len()));
    s.push('\n');
    for (qn, runs) in &by_qn {
        s.push_str(&format!("| {qn} |"));
        for k in 0..LENGTHS.len() {
            let v: Vec<f64> = runs.iter().map(|r| r[k]).filter(|v| v.is_finite()).collect();
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            s.push_str(&format!(" {mean:.5} |"));
        }
        s.push('\n');
    }
    // the first qN whose longest-window C_tot stands well above the lowest qN's
    let longest = |runs: &Vec<Vec<f64>>| {
        let v: Vec<f64> = runs.iter().map(|r| r[LENGTHS.len() - 1]).filter(|v| v.is_finite()).collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    by_qn.sort_by(|a, b| a.0.total_cmp(&b.0));
    let floor = longest(&by_qn[0].1);
    if let Some((qn, runs)) = by_qn.iter().find(|(_, runs)| longest(runs) > 3.0 * floor) {
        s.push_str(&format!(
            "\nWith windows of {} cycles, C_tot first stands above three times its value at qN = {} ({floor:.5}) at \
             qN = {qn} ({:.5}): there the correlation outlives the windows, which the fluctuation floor does not.\n",
            LENGTHS[LENGTHS.len() - 1] as i64 * window_cycles,
            by_qn[0].0,
            longest(runs)
        ));
    }
    s.push('\n');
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
    for (_, runs) in groups(members.iter().copied(), &["run.seed"]) {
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
