//! Granular hydrodynamics beside the simulation: what the Navier–Stokes
//! equations of a granular gas (with Enskog's transport coefficients of
//! inelastic disks) predict for a configured system.
//!
//! - [`conductive`]: the static state n(y), T(y) between the thermal base
//!   and the elastic lid, with Δ, Q(0) and the profiles;
//! - [`stability`]: its linear stability, the growth rate of each mode the
//!   side walls allow, and [`onset`]: the critical qN and the mode that
//!   goes unstable first;
//! - [`rayleigh_benard`]: the classic Boussinesq problem, solved by the same
//!   machinery, as its check.
//!
//! The equations, coefficients and boundary conditions are written out in
//! docs/MODEL.md ("Granular hydrodynamics").

pub mod cheb;
pub mod conductive;
pub mod rayleigh_benard;
pub mod report;
pub mod stability;
pub mod transport;

use crate::boundary::SideWalls;
use crate::io::config::{Config, WallKind};
use serde::Serialize;
pub use transport::Coefficients;

/// The temperature condition at the thermal base.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Jump {
    /// The gas touching the base is at T_base.
    None,
    /// The gas may differ from T_base: the heat flux equals what the wall
    /// hands over per hit (T_base - T in the normal degree of freedom) times
    /// the hit rate n_c √(T/2πm), n_c = p/T the contact density.
    Kinetic,
}

impl std::str::FromStr for Jump {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(Jump::None),
            "kinetic" => Ok(Jump::Kinetic),
            _ => Err(format!("unknown temperature jump `{s}` (expected `none` or `kinetic`)")),
        }
    }
}

impl Jump {
    /// How figures and the command name the condition.
    pub fn label(self) -> &'static str {
        match self {
            Jump::None => "T = T_base at the base",
            Jump::Kinetic => "kinetic temperature jump",
        }
    }

    /// The other wall condition.
    pub fn other(self) -> Jump {
        match self {
            Jump::None => Jump::Kinetic,
            Jump::Kinetic => Jump::None,
        }
    }
}

/// Why the theory gave no answer.
#[derive(Debug, thiserror::Error)]
pub enum TheoryError {
    /// The config asks for a system the theory does not describe (input).
    #[error("the theory does not cover this config: {0}")]
    Unsupported(String),
    /// The solver failed on a covered system.
    #[error("the hydrodynamic solver failed: {0}")]
    NoSolution(String),
}

impl From<TheoryError> for crate::Error {
    fn from(e: TheoryError) -> Self {
        match e {
            TheoryError::Unsupported(_) => crate::Error::Input(e.to_string()),
            TheoryError::NoSolution(_) => crate::Error::Failure(e.to_string()),
        }
    }
}

/// The system the equations are solved for, from a config.
#[derive(Clone, Debug, Serialize)]
pub struct Problem {
    pub n_disks: f64,
    pub width: f64,
    pub height: f64,
    pub gravity: f64,
    pub t_base: f64,
    pub q: f64,
    pub qn: f64,
    pub periodic: bool,
    /// Rows of the run's grid (for Δ, which compares the end rows).
    pub rows: usize,
    pub coefficients: Coefficients,
    pub jump: Jump,
    /// Chebyshev intervals (the grid has `points` + 1 nodes).
    pub points: usize,
}

impl Problem {
    /// The hydrodynamic problem of a config: a thermal base, an elastic lid,
    /// inelastic disk collisions. Anything else is refused with the key.
    pub fn from_config(config: &Config, coefficients: Coefficients, jump: Jump) -> Result<Problem, TheoryError> {
        let w = &config.walls;
        if config.system.three_d() {
            return Err(TheoryError::Unsupported(
                "system.dimensions = 3: the hydrodynamics here is of disks (the transport coefficients of spheres are not built yet)".into(),
            ));
        }
        if w.bottom != WallKind::Thermal {
            return Err(TheoryError::Unsupported(format!(
                "walls.bottom = \"{}\": the conductive state is solved over a thermal base only",
                w.bottom
            )));
        }
        if w.top != WallKind::Elastic {
            return Err(TheoryError::Unsupported(format!(
                "walls.top = \"{}\": the lid must be elastic (no heat flux)",
                w.top
            )));
        }
        if !config.collisions.pairs {
            return Err(TheoryError::Unsupported(
                "collisions.pairs = false: an ideal gas has no collisional transport".into(),
            ));
        }
        if config.collisions.tc > 0.0 {
            return Err(TheoryError::Unsupported(
                "collisions.tc > 0: the TC model's elastic collisions are not in the kinetic theory".into(),
            ));
        }
        if config.system.froude <= 0.0 {
            return Err(TheoryError::Unsupported(
                "system.froude = 0: without gravity there is no buoyancy and no hydrostatic state".into(),
            ));
        }
        if !config.species.is_empty() {
            return Err(TheoryError::Unsupported(
                "species: the hydrodynamics here is of one species of unit disks (a mixture needs the mixture's transport coefficients and a diffusion equation)".into(),
            ));
        }
        if config.collisions.rough() {
            return Err(TheoryError::Unsupported(
                "collisions.tangential > -1: the coefficients are of smooth disks (rough disks carry a rotational temperature)".into(),
            ));
        }
        let r = config.resolve();
        Ok(Problem {
            n_disks: config.system.n as f64,
            width: r.params.width,
            height: r.params.height,
            gravity: r.params.gravity,
            t_base: config.walls.temperature,
            q: r.q,
            qn: r.qn,
            periodic: matches!(config.walls.sides, SideWalls::Periodic),
            rows: crate::io::config::MeasureConfig::grid_cells(config.measure.grid)[1],
            coefficients,
            jump,
            points: 48,
        })
    }

    /// The same system at another qN.
    pub fn at_qn(&self, qn: f64) -> Problem {
        Problem { q: qn / self.n_disks, qn, ..self.clone() }
    }

    /// The horizontal wave numbers the side walls allow, mode numbers
    /// 1..=count: k = 2πj/W in the periodic channel, k = πj/W between
    /// elastic (free-slip, adiabatic) side walls, where the modes are
    /// u_x ∝ sin kx and the rest ∝ cos kx.
    pub fn wavenumbers(&self, count: usize) -> Vec<(usize, f64)> {
        let base = if self.periodic { 2.0 } else { 1.0 } * std::f64::consts::PI / self.width;
        (1..=count).map(|j| (j, base * j as f64)).collect()
    }
}

/// The minimum of a unimodal f on [a, b] by golden-section search: (x, f(x)).
pub fn golden_minimum(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (a, b);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while (b - a).abs() > tol {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

/// The mode the side walls allow that grows fastest in a state.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AllowedMode {
    /// j: the mode's number (rolls: j in the box, 2j in the channel).
    pub number: usize,
    pub wavelength: f64,
    #[serde(flatten)]
    pub mode: stability::Mode,
}

/// The allowed modes of a state (the first `count`), fastest first.
pub fn allowed_modes(problem: &Problem, base: &conductive::Conductive, count: usize) -> Vec<AllowedMode> {
    let mut out: Vec<AllowedMode> = problem
        .wavenumbers(count)
        .into_iter()
        .filter_map(|(j, k)| {
            stability::mode(problem, base, k).map(|mode| AllowedMode {
                number: j,
                wavelength: 2.0 * std::f64::consts::PI / k,
                mode,
            })
        })
        .collect();
    out.sort_by(|a, b| b.mode.growth_rate.total_cmp(&a.mode.growth_rate));
    out
}

/// Where the static state first goes unstable as qN grows.
#[derive(Clone, Debug, Serialize)]
pub struct Onset {
    pub qn_critical: f64,
    /// The mode that goes unstable there.
    pub mode_number: usize,
    pub k: f64,
    pub wavelength: f64,
    /// Im s at onset (0: stationary rolls; otherwise oscillatory).
    pub frequency: f64,
    /// Relative width of the final bracket in qN.
    pub tolerance: f64,
}

/// Number of allowed modes searched for the onset.
pub const MODES: usize = 6;

/// The critical qN of `problem`'s geometry: the smallest qN at which an
/// allowed mode grows, or `None` below `qn_max`. A geometric ladder from
/// qN = 0.25 (factor 1.25) brackets it with all [`MODES`] modes; then the
/// growth rate of each mode that grows at the top of the bracket is solved
/// for its zero by the Illinois variant of regula falsi (superlinear; the
/// bracket is kept), to relative width `tolerance` in qN.
///
/// `Ok(Err(why))` when no allowed mode grows where the search could go:
/// below `qn_max`, or below the qN where the conductive state itself ends
/// (the gas under the lid grows too dense for the fluid equations).
pub fn onset(problem: &Problem, qn_max: f64, tolerance: f64) -> Result<Result<Onset, String>, TheoryError> {
    let solve_at = |qn: f64, start: Option<&conductive::Conductive>| conductive::solve_from(&problem.at_qn(qn), start);
    let (mut lo, mut hi) = (0.0, 0.25);
    let mut base_lo: Option<conductive::Conductive> = None;
    let (base_hi, modes_hi) = loop {
        let base = match solve_at(hi, base_lo.as_ref()) {
            Ok(b) => b,
            Err(TheoryError::NoSolution(e)) => {
                return Ok(Err(format!("every allowed mode is stable up to qN = {lo:.3}, beyond which {e}")));
            }
            Err(e) => return Err(e),
        };
        let modes = allowed_modes(&problem.at_qn(hi), &base, MODES);
        if modes.first().is_some_and(|m| m.mode.growth_rate > 0.0) {
            break (base, modes);
        }
        lo = hi;
        base_lo = Some(base);
        hi *= 1.25;
        if hi > qn_max {
            return Ok(Err(format!("every allowed mode is stable up to qN = {qn_max}")));
        }
    };
    let mut best: Option<Onset> = None;
    for candidate in modes_hi.iter().filter(|m| m.mode.growth_rate > 0.0) {
        let k = candidate.mode.k;
        let mut last = base_hi.clone();
        let mut growth = |qn: f64| -> Result<(f64, f64), TheoryError> {
            let base = solve_at(qn, Some(&last))?;
            let m = stability::mode(&problem.at_qn(qn), &base, k)
                .ok_or_else(|| TheoryError::NoSolution(format!("no eigenvalue at qN = {qn}")))?;
            last = base;
            Ok((m.growth_rate, m.frequency))
        };
        let (mut a, mut b) = (lo, hi);
        // the conductive state can end inside the bracket (a fold where the
        // gas under the lid grows too dense): then the onset is not resolved
        let unresolved = |at: f64, e: String| {
            Ok(Err(format!(
                "an allowed mode grows at qN = {hi:.3} but every one is stable at qN = {lo:.3}, and the conductive \
                 state between them ends near qN = {at:.3} ({e})"
            )))
        };
        let start = if lo > 0.0 { lo } else { 1e-6 * hi };
        let fa0 = match growth(start) {
            Ok(g) => g.0,
            Err(TheoryError::NoSolution(e)) => return unresolved(start, e),
            Err(e) => return Err(e),
        };
        let (mut fa, mut fb) = (fa0, candidate.mode.growth_rate);
        let mut frequency = candidate.mode.frequency;
        let mut side = 0;
        for _ in 0..100 {
            if b - a <= tolerance * b {
                break;
            }
            let c = (a * fb - b * fa) / (fb - fa);
            let c = if c.is_finite() && c > a && c < b { c } else { 0.5 * (a + b) };
            let (fc, freq) = match growth(c) {
                Ok(g) => g,
                Err(TheoryError::NoSolution(e)) => return unresolved(c, e),
                Err(e) => return Err(e),
            };
            if fc > 0.0 {
                b = c;
                fb = fc;
                frequency = freq;
                if side == 1 {
                    fa /= 2.0;
                }
                side = 1;
            } else {
                a = c;
                fa = fc;
                if side == -1 {
                    fb /= 2.0;
                }
                side = -1;
            }
            // a step that lands within the tolerance of an end closes the bracket there
            if (b - a) > tolerance * b && (fa.abs() < 1e-14 || fb.abs() < 1e-14) {
                break;
            }
        }
        let qn = if fa.abs() < fb.abs() { a } else { b };
        if best.as_ref().is_none_or(|o| qn < o.qn_critical) {
            best = Some(Onset {
                qn_critical: qn,
                mode_number: candidate.number,
                k,
                wavelength: candidate.wavelength,
                frequency,
                tolerance,
            });
        }
    }
    best.map(Ok).ok_or_else(|| TheoryError::NoSolution("the onset's bracket holds no root".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(sets: &[&str], points: usize) -> Problem {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let c = Config::from_toml("", "test", &sets).unwrap();
        let mut p = Problem::from_config(&c, Coefficients::Enskog, Jump::Kinetic).unwrap();
        p.points = points;
        p
    }

    #[test]
    fn every_mode_of_the_elastic_gas_decays() {
        // q = 0: the gas at rest is in equilibrium; nothing may grow
        let p = problem(&["collisions.q=0"], 32);
        let base = conductive::solve(&p).unwrap();
        for (_, k) in p.wavenumbers(8) {
            let m = stability::mode(&p, &base, k).unwrap();
            assert!(m.growth_rate < 0.0, "k = {k}: {m:?}");
        }
    }

    #[test]
    fn the_critical_qn_converges_with_the_grid_and_the_box_goes_first() {
        let at = |points, sides: &str| {
            let p = problem(&[&format!("walls.sides={sides}")], points);
            onset(&p, 100.0, 1e-7).unwrap().expect("an onset below qN = 100")
        };
        let (a, b, c) = (at(32, "elastic"), at(40, "elastic"), at(56, "elastic"));
        let (e1, e2) = ((a.qn_critical - c.qn_critical).abs(), (b.qn_critical - c.qn_critical).abs());
        assert!(e2 < 1e-4 * c.qn_critical && e2 <= e1, "{} {} {}", a.qn_critical, b.qn_critical, c.qn_critical);
        // one roll across the box; the channel needs a whole wavelength
        // in its width (k = 2π/W), which costs more driving
        assert_eq!((c.mode_number, c.frequency), (1, 0.0));
        let channel = at(32, "periodic");
        assert_eq!(channel.mode_number, 1);
        assert!(channel.qn_critical > 1.5 * b.qn_critical, "{channel:?}");
        // and the state just below the onset is stable, just above unstable
        let p = problem(&["walls.sides=elastic"], 32);
        for (f, sign) in [(0.98, -1.0), (1.02, 1.0)] {
            let q = p.at_qn(f * b.qn_critical);
            let modes = allowed_modes(&q, &conductive::solve(&q).unwrap(), MODES);
            assert_eq!(modes[0].mode.growth_rate.signum(), sign, "{f}: {:?}", modes[0]);
        }
    }

    #[test]
    fn configs_the_theory_does_not_cover_are_refused_by_key() {
        let refuse = |sets: &[&str], key: &str| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let c = Config::from_toml("", "test", &sets).unwrap();
            let e = Problem::from_config(&c, Coefficients::Enskog, Jump::Kinetic).unwrap_err();
            assert!(matches!(e, TheoryError::Unsupported(_)));
            assert!(e.to_string().contains(key), "{e}");
            assert!(crate::Error::from(e).is_bad_input());
        };
        refuse(&["walls.bottom=vibrating", "walls.amplitude=0.5", "walls.frequency=0.05"], "walls.bottom");
        refuse(&["walls.top=thermal"], "walls.top");
        refuse(&["collisions.pairs=false"], "collisions.pairs");
        refuse(&["collisions.tc=1e-4"], "collisions.tc");
        refuse(&["system.froude=0"], "system.froude");
        refuse(&["collisions.tangential=0"], "collisions.tangential");
        let sets = vec!["species=[{name = \"a\"}, {name = \"b\", diameter = 2.0}]".to_string()];
        let c = Config::from_toml("", "test", &sets).unwrap();
        let e = Problem::from_config(&c, Coefficients::Enskog, Jump::Kinetic).unwrap_err();
        assert!(e.to_string().contains("species: "), "{e}");
    }
}
