//! `granconv._core`: the Rust side of the Python package. Thin: every run,
//! sweep and collection goes through the same library functions as the
//! `granconv` command (`granconv::run_folder::run_job`,
//! `granconv::sweep::local::run_local`, `granconv::analysis::analyse`), so
//! results are bit for bit those of the command. Long calls release the
//! GIL; their progress callbacks take it back briefly, call the Python
//! progress function and check for signals, so Ctrl-C stops a run the way
//! SIGINT stops the command (a checkpoint, then KeyboardInterrupt).

use granconv::engine::{Monodisperse, Simulation as EngineOf, Stop, Three};
use granconv::io::config::{Config, MeasureConfig};
use granconv::observe::fields::FieldSampler;
use granconv::run_folder::{Job, resumable_state, run_job};
use granconv::sweep::Plan;
use granconv::sweep::local::{SweepEvent, default_jobs, run_local};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The library's error as a Python exception: bad input → ValueError,
/// interrupted → KeyboardInterrupt, anything else → RuntimeError.
fn to_py(e: granconv::Error) -> PyErr {
    match e {
        granconv::Error::Interrupted(_) => PyKeyboardInterrupt::new_err(e.to_string()),
        e if e.is_bad_input() => PyValueError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

fn config_from(text: &str, name: &str, overrides: &[String]) -> PyResult<Config> {
    Config::from_toml(text, name, overrides).map_err(|e| to_py(e.into()))
}

/// Checks a config (TOML text plus `key=value` overrides, values as TOML)
/// and returns it as the TOML a run folder's config.toml holds.
#[pyfunction]
#[pyo3(signature = (text, name, overrides))]
fn check_config(text: &str, name: &str, overrides: Vec<String>) -> PyResult<String> {
    Ok(config_from(text, name, &overrides)?.to_toml())
}

/// The config as JSON (nested objects).
#[pyfunction]
fn config_json(text: &str) -> PyResult<String> {
    let config = config_from(text, "config", &[])?;
    serde_json::to_string(&config).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The next free `BASE/run-NNNN`.
#[pyfunction]
fn next_run_dir(base: &str) -> String {
    granconv::io::output::next_run_dir(Path::new(base)).display().to_string()
}

/// Calls the Python progress function (if any) and checks for signals; a
/// pending KeyboardInterrupt sets the interrupt flag, so the run stops at
/// its next chunk with a checkpoint.
fn report(progress: &Option<Py<PyAny>>, interrupt: &AtomicBool, done: f64, total: f64) {
    Python::attach(|py| {
        if py.check_signals().is_err() {
            interrupt.store(true, Ordering::SeqCst);
            return;
        }
        if let Some(f) = progress
            && let Err(e) = f.call1(py, (done, total))
        {
            // a failing progress function stops the run rather than being lost
            e.restore(py);
            interrupt.store(true, Ordering::SeqCst);
        }
    });
}

fn do_job(py: Python<'_>, job: Job, progress: Option<Py<PyAny>>) -> PyResult<String> {
    let interrupt = AtomicBool::new(false);
    let outcome =
        py.detach(|| run_job(job, &interrupt, &mut |p| report(&progress, &interrupt, p.cycles_done, p.cycles_total)));
    if let Some(err) = PyErr::take(py) {
        return Err(err);
    }
    let summary = outcome.map_err(to_py)?;
    serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Runs a config into the folder `out`, as `granconv run`; returns
/// summary.json's content.
#[pyfunction]
#[pyo3(signature = (config, out, force, no_plots, progress=None, start_from=None))]
fn run(
    py: Python<'_>,
    config: &str,
    out: &str,
    force: bool,
    no_plots: bool,
    progress: Option<Py<PyAny>>,
    start_from: Option<&str>,
) -> PyResult<String> {
    let config = config_from(config, "config", &[])?;
    let initial = match start_from {
        Some(dir) => {
            let dir = Path::new(dir);
            let (source, states) = granconv::run_folder::start_from(dir).map_err(to_py)?;
            granconv::run_folder::check_same_system(&config, &source, dir).map_err(to_py)?;
            Some(states)
        }
        None => None,
    };
    do_job(py, Job { config, out: PathBuf::from(out), resume: None, initial, force, no_plots }, progress)
}

/// Continues the interrupted run in `out` from its checkpoint; with
/// `cycles`, makes the run (a finished one too) one of that many measured
/// cycles in all.
#[pyfunction]
#[pyo3(signature = (out, no_plots, progress=None, cycles=None))]
fn resume(
    py: Python<'_>,
    out: &str,
    no_plots: bool,
    progress: Option<Py<PyAny>>,
    cycles: Option<u64>,
) -> PyResult<String> {
    let state = match cycles {
        Some(c) => granconv::run_folder::extend(Path::new(out), c),
        None => resumable_state(Path::new(out)),
    }
    .map_err(to_py)?;
    let job = Job {
        config: state.config.clone(),
        out: PathBuf::from(out),
        resume: Some(state),
        initial: None,
        force: true,
        no_plots,
    };
    do_job(py, job, progress)
}

/// Runs a sweep (its TOML text; `base` is the folder relative paths in it
/// start from) in `out` on `jobs` cores (0: all), then collects it.
#[pyfunction]
#[pyo3(signature = (text, name, base, out, jobs, force, no_plots, progress=None))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    text: &str,
    name: &str,
    base: &str,
    out: &str,
    jobs: usize,
    force: bool,
    no_plots: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<()> {
    let sweep_err = |e: granconv::sweep::SweepError| {
        if e.is_bad_input() { PyValueError::new_err(e.to_string()) } else { PyRuntimeError::new_err(e.to_string()) }
    };
    let plan = Plan::from_toml(text, name, name, Path::new(base), &[]).map_err(sweep_err)?;
    let dir = PathBuf::from(out);
    plan.write(&dir, text, force).map_err(sweep_err)?;
    let interrupt = AtomicBool::new(false);
    let jobs = if jobs == 0 { default_jobs() } else { jobs };
    let outcome = py.detach(|| {
        let events = |e: SweepEvent| {
            if let SweepEvent::Progress { cycles_done, cycles_total } = e {
                report(&progress, &interrupt, cycles_done, cycles_total);
            }
        };
        run_local(&plan, &dir, jobs, no_plots, &interrupt, &events)
    });
    if let Some(err) = PyErr::take(py) {
        return Err(err);
    }
    let outcome = outcome.map_err(|e| {
        if interrupt.load(Ordering::SeqCst) { PyKeyboardInterrupt::new_err(e.to_string()) } else { to_py(e) }
    })?;
    granconv::analysis::analyse(&dir).map_err(to_py)?;
    if !outcome.failures.is_empty() {
        return Err(PyRuntimeError::new_err(format!(
            "{} runs failed (the others are collected): {}",
            outcome.failures.len(),
            outcome.failures.join("; ")
        )));
    }
    Ok(())
}

/// runs.csv, aggregated.csv, fits.json, figures and report.md of a sweep folder.
#[pyfunction]
fn collect(py: Python<'_>, path: &str) -> PyResult<()> {
    py.detach(|| granconv::analysis::analyse(Path::new(path)).map(|_| ())).map_err(to_py)
}

/// GIF animations of a finished run (`granconv movie`): returns the written
/// files' paths and frame counts.
#[pyfunction]
#[pyo3(signature = (path, fps=8, max_frames=240, width=720, disks=false))]
fn movie(
    py: Python<'_>,
    path: &str,
    fps: u32,
    max_frames: usize,
    width: u32,
    disks: bool,
) -> PyResult<Vec<(String, usize)>> {
    let options = granconv::plot::movie::MovieOptions { fps, max_frames, width, disks };
    let movies = py.detach(|| granconv::plot::movie::write_movies(Path::new(path), &options)).map_err(to_py)?;
    Ok(movies.into_iter().map(|m| (m.path.display().to_string(), m.frames)).collect())
}

/// The granular-hydrodynamics prediction for a config (`granconv theory`):
/// returns theory.json's text and the conductive profile as five arrays
/// (height, density, area_fraction, T, heat_flux) on 201 heights; with
/// `out`, also writes the command's files and figures there.
#[pyfunction]
#[pyo3(signature = (text, coefficients, jump, points, onset, out=None))]
#[allow(clippy::type_complexity)]
fn theory<'py>(
    py: Python<'py>,
    text: &str,
    coefficients: &str,
    jump: &str,
    points: usize,
    onset: bool,
    out: Option<String>,
) -> PyResult<(String, Vec<Bound<'py, PyArray1<f64>>>)> {
    use granconv::theory::report::{Options, analyse, profile_table, write};
    let config = config_from(text, "config", &[])?;
    let coefficients = coefficients.parse().map_err(PyValueError::new_err)?;
    let jump = jump.parse().map_err(PyValueError::new_err)?;
    let options = Options { coefficients, jump, points, onset };
    let analysis = py.detach(|| analyse(&config, options)).map_err(|e| to_py(e.into()))?;
    if let Some(dir) = out {
        py.detach(|| write(Path::new(&dir), &analysis, None)).map_err(PyRuntimeError::new_err)?;
    }
    let json = serde_json::to_string(&analysis.report).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let table = profile_table(&analysis.state, 201);
    let columns = (0..5).map(|c| PyArray1::from_vec(py, table.iter().map(|r| r[c]).collect())).collect();
    Ok((json, columns))
}

/// The engine of a step-by-step simulation: unit disks or unit spheres.
enum Engine {
    Disks(EngineOf<Monodisperse>),
    Spheres(EngineOf<Monodisperse, Three>),
}

/// `$body` with `$e` bound to the engine, whichever dimension it has.
macro_rules! on {
    ($engine:expr, $e:ident => $body:expr) => {
        match $engine {
            Engine::Disks($e) => $body,
            Engine::Spheres($e) => $body,
        }
    };
}

/// A simulation under step-by-step control (granconv.Simulation wraps it).
#[pyclass(module = "granconv._core")]
struct Simulation {
    engine: Engine,
    config: Config,
    sampler: Option<FieldSampler>,
}

/// Pair collisions per chunk between two signal checks.
const CHUNK_PER_DISK: u64 = 20;

impl Simulation {
    /// Each particle's position (`velocity` false) or velocity at the
    /// current time: N×2 for disks, N×3 for spheres.
    fn per_disk<'py>(&self, py: Python<'py>, velocity: bool) -> Bound<'py, PyArray2<f64>> {
        let three = matches!(self.engine, Engine::Spheres(_));
        let rows: Vec<Vec<f64>> = on!(&self.engine, e => {
            let t = e.time();
            (0..e.n())
                .map(|i| {
                    let s = e.state_at(i, t);
                    let (z, vz) = e.depth_at(i, t);
                    match (velocity, three) {
                        (false, false) => vec![s.x, s.y],
                        (true, false) => vec![s.vx, s.vy],
                        (false, true) => vec![s.x, s.y, z],
                        (true, true) => vec![s.vx, s.vy, vz],
                    }
                })
                .collect()
        });
        PyArray2::from_vec2(py, &rows).expect("rows of one length")
    }

    /// The time and pair collisions so far.
    fn clock(&self) -> (f64, u64) {
        on!(&self.engine, e => (e.time(), e.counters().pair_collisions))
    }

    /// Advances to `stop` in chunks (each ends where `chunk` says), checking
    /// for Ctrl-C between chunks with the GIL released inside them.
    fn advance_in_chunks(&mut self, py: Python<'_>, stop_at: impl Fn(f64, u64) -> Option<Stop>) -> PyResult<()> {
        loop {
            let (t, pairs) = self.clock();
            let Some(stop) = stop_at(t, pairs) else { return Ok(()) };
            let sampler = &mut self.sampler;
            let result = on!(&mut self.engine, e => py.detach(|| e.run(stop, sampler)));
            result.map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            py.check_signals()?;
        }
    }
}

#[pymethods]
impl Simulation {
    #[new]
    fn new(config: &str) -> PyResult<Self> {
        let config = config_from(config, "config", &[])?;
        if granconv::species::Table::of(&config).is_some() {
            let key = if config.species.is_empty() { "collisions.tangential" } else { "species" };
            return Err(PyValueError::new_err(format!(
                "`{key}`: granconv.Simulation (step by step) runs one species of smooth disks; run mixtures and rough disks with granconv.run"
            )));
        }
        let params = config.resolve().params;
        let bad = |e: granconv::engine::InitError| PyValueError::new_err(e.to_string());
        let mut engine = if config.system.three_d() {
            Engine::Spheres(EngineOf::<Monodisperse, Three>::build(params, Monodisperse).map_err(bad)?)
        } else {
            Engine::Disks(EngineOf::new(params).map_err(bad)?)
        };
        on!(&mut engine, e => e.set_sample_interval(config.measure.sample_interval));
        Ok(Simulation { engine, config, sampler: None })
    }

    /// Advances by `n` pair collisions.
    fn advance_collisions(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let target = self.clock().1 + n;
        let chunk = CHUNK_PER_DISK * self.n() as u64;
        self.advance_in_chunks(py, |_, now| (now < target).then(|| Stop::PairCollisions(target.min(now + chunk))))
    }

    /// Advances by `dt` time units.
    fn advance_time(&mut self, py: Python<'_>, dt: f64) -> PyResult<()> {
        let target = self.clock().0 + dt;
        // a chunk of time in which about CHUNK_PER_DISK collisions per disk happen
        let chunk = (CHUNK_PER_DISK as f64 / 2.0).max(1.0);
        self.advance_in_chunks(py, |t, _| (t < target).then(|| Stop::Time(target.min(t + chunk))))
    }

    /// 2 (disks) or 3 (spheres).
    #[getter]
    fn dimensions(&self) -> usize {
        match self.engine {
            Engine::Disks(_) => 2,
            Engine::Spheres(_) => 3,
        }
    }
    #[getter]
    fn n(&self) -> usize {
        on!(&self.engine, e => e.n())
    }
    #[getter]
    fn time(&self) -> f64 {
        self.clock().0
    }
    #[getter]
    fn pair_collisions(&self) -> u64 {
        self.clock().1
    }
    #[getter]
    fn wall_collisions(&self) -> u64 {
        on!(&self.engine, e => e.counters().wall_collisions)
    }
    #[getter]
    fn temperature(&self) -> f64 {
        on!(&self.engine, e => e.kinetic_temperature())
    }
    #[getter]
    fn momentum_x(&self) -> f64 {
        on!(&self.engine, e => e.momentum_x())
    }
    #[getter]
    fn restitution(&self) -> f64 {
        on!(&self.engine, e => e.params().restitution)
    }
    #[getter]
    fn wall_temperature(&self) -> f64 {
        on!(&self.engine, e => e.params().wall_temperature)
    }

    fn set_restitution(&mut self, r: f64) -> PyResult<()> {
        on!(&mut self.engine, e => e.set_restitution(r)).map_err(PyValueError::new_err)
    }
    fn set_wall_temperature(&mut self, t: f64) -> PyResult<()> {
        on!(&mut self.engine, e => e.set_wall_temperature(t)).map_err(PyValueError::new_err)
    }

    /// Positions at the current time: N×2 (disks) or N×3 (spheres).
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.per_disk(py, false)
    }

    /// Velocities at the current time: N×2 (disks) or N×3 (spheres).
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.per_disk(py, true)
    }

    /// Each row's disk number in the initial state.
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let ids: Vec<u32> = on!(&self.engine, e => (0..e.n()).map(|i| e.disk_id(i)).collect());
        PyArray1::from_vec(py, ids)
    }

    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let (total, initial, injected, dissipated, ledger) = on!(&self.engine, e => {
            let c = e.counters();
            (e.total_energy(), e.initial_energy(), c.injected(), c.dissipated.value(), e.ledger_error())
        });
        d.set_item("total", total)?;
        d.set_item("initial", initial)?;
        d.set_item("injected", injected)?;
        d.set_item("dissipated", dissipated)?;
        d.set_item("ledger_error", ledger)?;
        Ok(d)
    }

    fn attach_measurements(&mut self) {
        let m = &self.config.measure;
        let cells = |g| MeasureConfig::grid_cells(g);
        self.sampler = Some(on!(&self.engine, e => FieldSampler::new(
            e,
            cells(m.grid),
            cells(m.circulation_grid),
            cells(m.correlation_grid),
            false,
        )));
    }

    fn end_window(&mut self) -> PyResult<()> {
        let s = self.sampler.as_mut().ok_or_else(|| PyValueError::new_err("call attach_measurements() first"))?;
        on!(&self.engine, e => s.end_window(e));
        Ok(())
    }

    fn window_fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.sampler.as_ref().ok_or_else(|| PyValueError::new_err("call attach_measurements() first"))?;
        let m = s.finish();
        let (Some(w), Some(ux), Some(uy), Some(density)) =
            (m.windows.last(), m.window_ux.last(), m.window_uy.last(), m.window_density.last())
        else {
            return Err(PyValueError::new_err("no window has been closed yet: call end_window()"));
        };
        let g = m.fields.grid;
        let d = PyDict::new(py);
        let grid = |v: &[f64]| PyArray1::from_slice(py, v).reshape([g.ny, g.nx]);
        d.set_item("ux", grid(ux)?)?;
        d.set_item("uy", grid(uy)?)?;
        d.set_item("density", grid(density)?)?;
        for (k, v) in [
            ("time", w.time),
            ("delta", w.delta),
            ("heat_flux_base", w.heat_flux_base),
            ("dissipation_rate", w.dissipation_rate),
            ("circulation", w.circulation),
            ("c_tot", w.c_tot),
            ("temperature", w.temperature),
        ] {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.sampler.as_ref().ok_or_else(|| PyValueError::new_err("call attach_measurements() first"))?;
        let f = s.finish().fields;
        let g = f.grid;
        let d = PyDict::new(py);
        let grid = |v: &[f64]| PyArray1::from_slice(py, v).reshape([g.ny, g.nx]);
        d.set_item("density", grid(&f.number_density)?)?;
        // the packing fraction: of the area (disks) or the volume (spheres)
        let packing = if f.temperature_z.is_empty() { "area_fraction" } else { "volume_fraction" };
        d.set_item(packing, grid(&f.area_fraction)?)?;
        d.set_item("ux", grid(&f.ux)?)?;
        d.set_item("uy", grid(&f.uy)?)?;
        d.set_item("temperature", grid(&f.temperature)?)?;
        if !f.temperature_z.is_empty() {
            // spheres: the fields are averages over the depth
            d.set_item("temperature_z", grid(&f.temperature_z)?)?;
        }
        let (x, y) = g.centres();
        d.set_item("x", PyArray1::from_vec(py, x))?;
        d.set_item("y", PyArray1::from_vec(py, y))?;
        Ok(d)
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(check_config, m)?)?;
    m.add_function(wrap_pyfunction!(config_json, m)?)?;
    m.add_function(wrap_pyfunction!(next_run_dir, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(collect, m)?)?;
    m.add_function(wrap_pyfunction!(movie, m)?)?;
    m.add_function(wrap_pyfunction!(theory, m)?)?;
    m.add_class::<Simulation>()?;
    Ok(())
}
