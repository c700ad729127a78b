//! One simulation run from a config: warm-up, measured cycles, and the
//! report that becomes `summary.json`.
//!
//! The run's clock is collisions per particle, c = 2 · pair collisions / N
//! (docs/MODEL.md); with pair collisions switched off it counts wall collisions
//! per particle instead. The run is cut into chunks only to report progress:
//! stopping and resuming the event loop does not change the trajectory.

use crate::engine::{
    Counters, Dim, DiskState, EngineState, InitError, Mixture, Monodisperse, Observer, ParticleKind, RunError,
    Simulation, Stop, Three, Two,
};
use crate::io::config::MeasureConfig;
use crate::io::config::{Config, Resolved};
use crate::io::frame::Frame;
use crate::observe::fields::{FieldSampler, Measurements};
use serde::Serialize;
use std::borrow::Cow;
use std::time::Instant;

/// Where a run is, for progress displays.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub phase: Phase,
    /// Cycles done and in all, warm-up included.
    pub cycles_done: f64,
    pub cycles_total: f64,
    pub pair_collisions: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Warmup,
    Measure,
}

#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error(transparent)]
    Init(#[from] InitError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error("cannot write a snapshot: {0}")]
    Snapshot(std::io::Error),
    #[error("cannot write a checkpoint: {0}")]
    Checkpoint(std::io::Error),
    #[error("the checkpoint does not fit this run: {0}")]
    BadCheckpoint(String),
    /// A start this kind of run cannot take (named in the message).
    #[error("{0}")]
    Unsupported(String),
    #[error("interrupted")]
    Interrupted,
    /// The run does not fit in the memory this process can have.
    #[error("{0}")]
    Memory(String),
    #[error(
        "inelastic collapse at t = {time:.6} (cycle {cycle:.2}): {rate:.3e} collisions per particle per unit time, over {COLLAPSE_FACTOR} times the initial Enskog rate {reference:.4}; set collisions.tc (e.g. --set collisions.tc=1e-4) to use the TC model, or lower collisions.qn"
    )]
    Collapse { time: f64, rate: f64, reference: f64, cycle: f64 },
}

/// Receives particle snapshots during the measured cycles.
pub trait SnapshotSink {
    fn frame(&mut self, frame: &Frame) -> std::io::Result<()>;
}

/// The scalar measurements of a run, each with its standard error.
#[derive(Clone, Debug, Serialize)]
pub struct MeasuredScalars {
    pub delta: f64,
    pub delta_err: f64,
    pub t_bottom: f64,
    pub t_bottom_err: f64,
    pub t_top: f64,
    pub t_top_err: f64,
    pub heat_flux_base: f64,
    pub heat_flux_base_err: f64,
    pub dissipation_rate: f64,
    pub dissipation_rate_err: f64,
    pub circulation: f64,
    pub circulation_err: f64,
    pub circulation_of_mean_field: f64,
    pub c_tot: f64,
    pub c_tot_err: f64,
    pub c_tot_over_t: f64,
    pub c_tot_over_t_err: f64,
    /// Granular temperature of the whole box, with window-averaged cell velocities.
    pub granular_temperature: f64,
    pub granular_temperature_err: f64,
    /// Channel only: mean travel speed of the rolls along x (observe::rolls).
    pub roll_speed: Option<f64>,
    pub roll_speed_err: Option<f64>,
    /// Channel only: strength of the first horizontal mode of the column-integrated vertical flux.
    pub roll_mode_amplitude: Option<f64>,
    pub windows: usize,
    pub samples: u64,
}

impl MeasuredScalars {
    fn of(m: &Measurements, periodic: bool) -> Self {
        let rolls = periodic.then(|| {
            crate::observe::rolls::roll_travel(
                &m.fields.grid,
                &m.roll_times,
                &m.roll_modes,
                &m.window_uy,
                &m.window_density,
            )
        });
        MeasuredScalars {
            delta: m.delta.mean,
            delta_err: m.delta.err,
            t_bottom: m.t_bottom.mean,
            t_bottom_err: m.t_bottom.err,
            t_top: m.t_top.mean,
            t_top_err: m.t_top.err,
            heat_flux_base: m.heat_flux_base.mean,
            heat_flux_base_err: m.heat_flux_base.err,
            dissipation_rate: m.dissipation_rate.mean,
            dissipation_rate_err: m.dissipation_rate.err,
            circulation: m.circulation.mean,
            circulation_err: m.circulation.err,
            circulation_of_mean_field: m.circulation_of_mean_field,
            c_tot: m.c_tot.mean,
            c_tot_err: m.c_tot.err,
            c_tot_over_t: m.c_tot_over_t.mean,
            c_tot_over_t_err: m.c_tot_over_t.err,
            granular_temperature: m.temperature.mean,
            granular_temperature_err: m.temperature.err,
            roll_speed: rolls.map(|r| r.speed),
            roll_speed_err: rolls.map(|r| r.speed_err),
            roll_mode_amplitude: rolls.map(|r| r.mode_amplitude),
            windows: m.windows.len(),
            samples: m.samples,
        }
    }
}

/// A finished run: the summary and the measured fields.
pub struct RunResult {
    pub summary: Summary,
    pub measurements: Measurements,
}

#[derive(Clone, Debug, Serialize)]
pub struct EnergyReport {
    pub initial: f64,
    #[serde(rename = "final")]
    pub final_: f64,
    pub injected: f64,
    pub dissipated: f64,
    pub ledger_error: f64,
}

/// What summary.json says of a vibrating base (docs/MODEL.md, "The
/// vibrating base").
#[derive(Clone, Debug, Serialize)]
pub struct PlateReport {
    pub waveform: String,
    pub amplitude: f64,
    pub frequency: f64,
    /// Γ = Aω²/g.
    pub gamma: f64,
    /// S = A²ω²/(gσ).
    pub shaking_strength: f64,
    /// ⟨V²⟩ of the plate over a period.
    pub mean_square_velocity: f64,
    /// Energy the plate gave the disks, per unit length and time, over
    /// the measured cycles (the same number as heat_flux_base).
    pub power_per_length: f64,
    pub power_per_length_err: f64,
}

/// One species of a mixture in summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct SpeciesReport {
    pub name: String,
    pub count: usize,
    pub fraction: f64,
    /// Mean, smallest and largest diameter.
    pub diameter: f64,
    pub diameter_min: f64,
    pub diameter_max: f64,
    /// Mean mass.
    pub mass: f64,
    /// Σ m v² / 2N_s over the box, window means with block errors.
    pub temperature: f64,
    pub temperature_err: f64,
    /// Σ I ω² / N_s (rough disks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotational_temperature: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotational_temperature_err: Option<f64>,
    pub mean_height: f64,
    pub mean_height_err: f64,
}

/// What summary.json says of a mixture or of rough disks.
#[derive(Clone, Debug, Serialize)]
pub struct MixtureReport {
    /// Σ m v² / 2N and (rough disks) Σ I ω² / N, window means.
    pub translational_temperature: f64,
    pub translational_temperature_err: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotational_temperature: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotational_temperature_err: Option<f64>,
    /// Rotational energy Σ I ω² / 2 at the end.
    pub rotational_energy: f64,
    pub species: Vec<SpeciesReport>,
}

impl MixtureReport {
    fn of(
        table: &crate::species::Table,
        m: &crate::observe::species::SpeciesMeasurements,
        rotational_energy: f64,
    ) -> Self {
        let rough = table.roughness.is_some();
        MixtureReport {
            translational_temperature: m.gas_translational_temperature.mean,
            translational_temperature_err: m.gas_translational_temperature.err,
            rotational_temperature: rough.then_some(m.gas_rotational_temperature.mean),
            rotational_temperature_err: rough.then_some(m.gas_rotational_temperature.err),
            rotational_energy,
            species: table
                .species
                .iter()
                .enumerate()
                .map(|(k, s)| SpeciesReport {
                    name: s.name.clone(),
                    count: s.count,
                    fraction: s.fraction,
                    diameter: s.mean_diameter(),
                    diameter_min: s.diameter[0],
                    diameter_max: s.diameter[1],
                    mass: s.mean_mass(),
                    temperature: m.translational_temperature[k].mean,
                    temperature_err: m.translational_temperature[k].err,
                    rotational_temperature: rough.then_some(m.rotational_temperature_of[k].mean),
                    rotational_temperature_err: rough.then_some(m.rotational_temperature_of[k].err),
                    mean_height: m.mean_height[k].mean,
                    mean_height_err: m.mean_height[k].err,
                })
                .collect(),
        }
    }
}

/// Everything a run reports (summary.json).
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub version: String,
    pub seed: u64,
    pub n: usize,
    pub q: f64,
    pub qn: f64,
    pub width: f64,
    pub height: f64,
    /// 3D: the box's depth D (absent in 2D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    pub gravity: f64,
    pub restitution: f64,
    pub pair_collisions: u64,
    pub wall_collisions: u64,
    pub events: u64,
    pub stale_events: u64,
    pub shell_rebuilds: u64,
    /// Collisions the TC model made elastic (0 when collisions.tc = 0).
    pub tc_elastic_collisions: u64,
    pub collisions_per_particle: f64,
    pub warmup_cycles: u64,
    pub measured_cycles: u64,
    pub sim_time: f64,
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
    /// Pair collisions per CPU second of the event loop.
    pub collisions_per_second: f64,
    pub energy: EnergyReport,
    pub momentum_x: f64,
    pub min_distance: f64,
    /// Mean kinetic temperature over the measured cycles, at uniform times.
    pub temperature: f64,
    /// The vibrating base's numbers (absent for other bases).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate: Option<PlateReport>,
    /// Species and spins (absent for one species of unit smooth disks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mixture: Option<MixtureReport>,
    #[serde(flatten)]
    pub measured: MeasuredScalars,
    /// The resolved config the run used.
    pub config: Config,
}

/// CPU time of the calling thread, in seconds.
pub fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The clock of the run: collisions per particle so far.
fn clock<K: ParticleKind, D: Dim>(sim: &Simulation<K, D>, pairs: bool) -> f64 {
    let c = sim.counters();
    if pairs { 2.0 * c.pair_collisions as f64 / sim.n() as f64 } else { c.wall_collisions as f64 / sim.n() as f64 }
}

/// The engine stop at which the clock reads `per_particle` collisions per particle.
fn stop_at(config: &Config, per_particle: f64) -> Stop {
    let n = config.system.n as f64;
    if config.collisions.pairs {
        Stop::PairCollisions((per_particle * n / 2.0).round() as u64)
    } else {
        Stop::WallCollisions((per_particle * n).round() as u64)
    }
}

/// Where a run continues from: a checkpoint's content. A state being saved
/// borrows the engine's ground state (no copy of the disks is made to write
/// a checkpoint); one read back owns it (`RunState<'static>`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunState<'a> {
    /// Stored as its TOML text (the config skips absent keys, which binary
    /// formats cannot).
    #[serde(with = "config_as_toml")]
    pub config: Config,
    pub engine: SavedEngine<'a>,
    /// The measurements so far (None during the warm-up).
    pub sampler: Option<FieldSampler>,
    /// The next cycle to complete, counting warm-up cycles from 1.
    pub next_cycle: u64,
    /// CPU and wall seconds spent before this state was saved.
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
    /// Enskog's collisions per particle per unit time at the start: the
    /// yardstick of the inelastic-collapse guard.
    pub reference_rate: Option<f64>,
}

impl RunState<'_> {
    /// A copy that owns everything (of a state being saved, which borrows
    /// the engine's).
    pub fn to_owned_state(&self) -> RunState<'static> {
        RunState {
            config: self.config.clone(),
            engine: self.engine.to_owned_engine(),
            sampler: self.sampler.clone(),
            next_cycle: self.next_cycle,
            cpu_seconds: self.cpu_seconds,
            wall_seconds: self.wall_seconds,
            reference_rate: self.reference_rate,
        }
    }
}

/// The engine's ground state, of whichever particle kind the config asks
/// for (borrowed while being saved, owned when read back).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum SavedEngine<'a> {
    /// One species of unit smooth disks.
    Monodisperse(Cow<'a, EngineState<Monodisperse>>),
    /// Species, sizes, masses, spins.
    Mixture(Cow<'a, EngineState<Mixture>>),
    /// One species of unit smooth spheres (3D).
    Spheres(Cow<'a, EngineState<Monodisperse, Three>>),
    /// Species, sizes and masses of spheres (3D).
    SphereMixture(Cow<'a, EngineState<Mixture, Three>>),
}

/// The particle kinds a run can have in dimension `D`, and their saved
/// states.
pub trait RunKind<D: Dim = Two>: ParticleKind {
    /// What a checkpoint of this kind holds, in words.
    const HOLDS: &'static str;
    fn save(state: &EngineState<Self, D>) -> SavedEngine<'_>;
    /// The state, or None when the checkpoint holds another kind.
    fn take(saved: SavedEngine<'_>) -> Option<EngineState<Self, D>>;
    fn restore(saved: SavedEngine<'_>) -> Result<EngineState<Self, D>, String> {
        let holds = saved.holds();
        Self::take(saved).ok_or_else(|| format!("the checkpoint holds {holds}, the config {}", Self::HOLDS))
    }
}

macro_rules! run_kind {
    ($kind:ty, $dim:ty, $variant:ident, $holds:expr) => {
        impl RunKind<$dim> for $kind {
            const HOLDS: &'static str = $holds;
            fn save(state: &EngineState<Self, $dim>) -> SavedEngine<'_> {
                SavedEngine::$variant(Cow::Borrowed(state))
            }
            fn take(saved: SavedEngine<'_>) -> Option<EngineState<Self, $dim>> {
                match saved {
                    SavedEngine::$variant(s) => Some(s.into_owned()),
                    _ => None,
                }
            }
        }
    };
}

run_kind!(Monodisperse, Two, Monodisperse, "one species of unit disks (2D)");
run_kind!(Mixture, Two, Mixture, "a mixture or rough disks (2D)");
run_kind!(Monodisperse, Three, Spheres, "one species of unit spheres (3D)");
run_kind!(Mixture, Three, SphereMixture, "a mixture of spheres (3D)");

/// Given positions and velocities of every particle, in the order of
/// their ids: another run's state, a file.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialState {
    /// x, y, v_x, v_y.
    pub disks: Vec<DiskState>,
    /// (z, v_z) of each particle: a 3D run's depth; all zero (or empty)
    /// for disks.
    pub depth: Vec<(f64, f64)>,
    /// The spins the source gives (None: it gives none, and a rough run
    /// draws thermal ones).
    pub spins: Option<GivenSpins>,
}

/// Spins of an initial state, in the order of the ids.
#[derive(Clone, Debug, PartialEq)]
pub struct GivenSpins {
    /// ω of each particle as a 3-vector.
    pub omega: Vec<[f64; 3]>,
    /// The source gave the z component alone (a LAMMPS dump's `omegaz`
    /// without `omegax omegay`): a disk's scalar spin, not a sphere's.
    pub scalar: bool,
}

impl InitialState {
    /// Disks: no depth, no spins.
    pub fn disks(disks: Vec<DiskState>) -> Self {
        InitialState { disks, depth: Vec::new(), spins: None }
    }

    /// The spins a run of particles of this dimension and roughness starts
    /// with: None to draw them (the state gives none, or gives only zeros
    /// to smooth particles); refused, with the reason, when spins are given
    /// to smooth particles or as scalars to spheres.
    fn spins_for(&self, three: bool, rough: bool) -> Result<Option<&[[f64; 3]]>, String> {
        let Some(g) = &self.spins else { return Ok(None) };
        if !rough {
            return match g.omega.iter().position(|w| w.iter().any(|&c| c != 0.0)) {
                None => Ok(None),
                Some(k) => Err(format!(
                    "particle {k} of the initial state spins (ω = ({}, {}, {})) but this run's particles are smooth: set collisions.roughness to keep the spins, or start from a state without them",
                    g.omega[k][0], g.omega[k][1], g.omega[k][2]
                )),
            };
        }
        if three && g.scalar {
            return Err("spins given as scalars in 3D: the initial state has `omegaz` without `omegax omegay`, and a sphere's spin is a 3-vector: give all three columns".into());
        }
        Ok(Some(&g.omega))
    }
}

/// An observer of every kind of run: both particle kinds in both
/// dimensions (what `impl<K: ParticleKind, D: Dim> Observer<K, D>` gives).
pub trait RunObserver:
    Observer<Monodisperse> + Observer<Mixture> + Observer<Monodisperse, Three> + Observer<Mixture, Three>
{
}

impl<O> RunObserver for O where
    O: Observer<Monodisperse> + Observer<Mixture> + Observer<Monodisperse, Three> + Observer<Mixture, Three>
{
}

impl SavedEngine<'_> {
    /// A copy that owns the ground state.
    pub fn to_owned_engine(&self) -> SavedEngine<'static> {
        match self {
            SavedEngine::Monodisperse(s) => SavedEngine::Monodisperse(Cow::Owned(s.as_ref().clone())),
            SavedEngine::Mixture(s) => SavedEngine::Mixture(Cow::Owned(s.as_ref().clone())),
            SavedEngine::Spheres(s) => SavedEngine::Spheres(Cow::Owned(s.as_ref().clone())),
            SavedEngine::SphereMixture(s) => SavedEngine::SphereMixture(Cow::Owned(s.as_ref().clone())),
        }
    }
    /// What the checkpoint holds, in words.
    pub fn holds(&self) -> &'static str {
        match self {
            SavedEngine::Monodisperse(_) => <Monodisperse as RunKind<Two>>::HOLDS,
            SavedEngine::Mixture(_) => <Mixture as RunKind<Two>>::HOLDS,
            SavedEngine::Spheres(_) => <Monodisperse as RunKind<Three>>::HOLDS,
            SavedEngine::SphereMixture(_) => <Mixture as RunKind<Three>>::HOLDS,
        }
    }
    /// The counters at the time the state was saved.
    pub fn counters(&self) -> &Counters {
        match self {
            SavedEngine::Monodisperse(s) => s.counters(),
            SavedEngine::Mixture(s) => s.counters(),
            SavedEngine::Spheres(s) => s.counters(),
            SavedEngine::SphereMixture(s) => s.counters(),
        }
    }
    /// Every particle's position and velocity, in the order of their ids.
    pub fn initial_state(self, config: &Config) -> Result<InitialState, String> {
        let params = config.resolve().params;
        macro_rules! of {
            ($s:expr) => {{
                let sim = Simulation::from_state(params, $s.into_owned())?;
                let spins = sim.spin_states();
                let spins = (!spins.is_empty()).then_some(GivenSpins { omega: spins, scalar: false });
                InitialState { disks: sim.disk_states(), depth: sim.depth_states(), spins }
            }};
        }
        Ok(match self {
            SavedEngine::Monodisperse(s) => of!(s),
            SavedEngine::Mixture(s) => of!(s),
            SavedEngine::Spheres(s) => of!(s),
            SavedEngine::SphereMixture(s) => of!(s),
        })
    }
}

mod config_as_toml {
    use super::Config;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(config: &Config, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&config.to_toml())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Config, D::Error> {
        let text = String::deserialize(d)?;
        Config::from_toml(&text, "checkpoint", &[]).map_err(serde::de::Error::custom)
    }
}

/// Saves a run state somewhere (a checkpoint file).
pub type SaveState<'a> = dyn FnMut(&RunState<'_>) -> std::io::Result<()> + 'a;

/// What the driver needs from its caller besides the config.
pub struct Hooks<'a> {
    pub progress: &'a mut dyn FnMut(Progress),
    pub snapshots: Option<&'a mut dyn SnapshotSink>,
    /// Called with the state every `run.checkpoint_every` cycles, at the end,
    /// and when interrupted.
    pub checkpoint: Option<&'a mut SaveState<'a>>,
    /// Set (by a signal handler) to stop the run at the next chunk.
    pub interrupt: Option<&'a std::sync::atomic::AtomicBool>,
}

impl Hooks<'_> {
    fn save(&mut self, state: &RunState<'_>) -> Result<(), JobError> {
        match self.checkpoint.as_deref_mut() {
            Some(save) => save(state).map_err(JobError::Checkpoint),
            None => Ok(()),
        }
    }
    fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst))
    }
}

/// Collisions per particle per unit time this many times the first chunk's
/// is inelastic collapse: events pile up in vanishing time.
const COLLAPSE_FACTOR: f64 = 1000.0;

/// Runs the whole job from its start; `progress` is called a few hundred times.
pub fn execute<'a>(
    config: &Config,
    progress: &'a mut dyn FnMut(Progress),
    snapshots: Option<&'a mut dyn SnapshotSink>,
) -> Result<RunResult, JobError> {
    execute_with(config, None, Hooks { progress, snapshots, checkpoint: None, interrupt: None })
}

/// Runs a job from its start, or from `resume`, with checkpoints and interrupts.
pub fn execute_with(config: &Config, resume: Option<RunState<'static>>, hooks: Hooks) -> Result<RunResult, JobError> {
    execute_observed(config, resume, hooks, &mut ())
}

/// [`execute_with`], with a caller's observer beside the built-in
/// measurements: it is told of every sample and wall hit of the measured
/// cycles and of the end of every window, as the built-in [`FieldSampler`]
/// is, and cannot change the run (the same config gives the same results
/// with or without it). Several observers go in as a tuple. After a
/// resume it sees only what happens after the checkpoint.
pub fn execute_observed<O: RunObserver>(
    config: &Config,
    resume: Option<RunState<'static>>,
    hooks: Hooks,
    observer: &mut O,
) -> Result<RunResult, JobError> {
    let start = match resume {
        Some(r) => Start::Resume(Box::new(r)),
        None => Start::Fresh,
    };
    execute_start(config, start, hooks, observer)
}

/// Where a run starts.
pub enum Start {
    /// The config's initial state (random positions, Maxwellian velocities).
    Fresh,
    /// A checkpoint of this very run.
    Resume(Box<RunState<'static>>),
    /// Given positions and velocities (particle k is element k), e.g.
    /// another run's final state or a file: the run starts at time 0 from
    /// them.
    From(InitialState),
}

/// [`execute_observed`] from any [`Start`]. The particle kind follows
/// from the config: one species of unit smooth disks runs on the
/// zero-sized [`Monodisperse`], species or rough disks on [`Mixture`];
/// the dimension (`system.dimensions`) on [`Two`] or [`Three`].
pub fn execute_start<O: RunObserver>(
    config: &Config,
    start: Start,
    hooks: Hooks,
    observer: &mut O,
) -> Result<RunResult, JobError> {
    crate::memory::check(config).map_err(|e| JobError::Memory(e.to_string()))?;
    let table = crate::species::Table::of(config);
    match (&table, config.system.three_d()) {
        (None, false) => drive::<_, Two, _>(config, Monodisperse, None, start, hooks, observer),
        (Some(t), false) => drive::<_, Two, _>(config, t.mixture(), Some(t), start, hooks, observer),
        (None, true) => drive::<_, Three, _>(config, Monodisperse, None, start, hooks, observer),
        (Some(t), true) => drive::<_, Three, _>(config, t.mixture(), Some(t), start, hooks, observer),
    }
}

/// The run on particle kind `K` in dimension `D`.
fn drive<K: RunKind<D>, D: Dim, O: Observer<K, D>>(
    config: &Config,
    kind: K,
    table: Option<&crate::species::Table>,
    start: Start,
    mut hooks: Hooks,
    observer: &mut O,
) -> Result<RunResult, JobError> {
    let Resolved { params, q, qn } = config.resolve();
    let names = table.map(|t| t.names());
    let wall_start = Instant::now();
    let fresh = |mut sim: Simulation<K, D>| {
        sim.set_sample_interval(config.measure.sample_interval);
        // the yardstick of the collapse guard: Enskog's collision rate
        // of the initial state
        let density = params.n as f64 / params.volume();
        let omega = if D::THREE {
            crate::validate::theory::enskog_frequency_3d(density, params.wall_temperature)
        } else {
            crate::validate::theory::enskog_frequency(density, params.wall_temperature)
        };
        (sim, None, 1, 0.0, 0.0, Some(omega))
    };
    let (mut sim, mut sampler, first_cycle, cpu_before, wall_before, reference_rate) = match start {
        Start::Fresh => fresh(Simulation::<K, D>::build(params.clone(), kind)?),
        Start::From(init) => {
            let depth: &[(f64, f64)] = if D::THREE { &init.depth } else { &[] };
            if !D::THREE
                && let Some(k) = init.depth.iter().position(|&(z, vz)| z != 0.0 || vz != 0.0)
            {
                return Err(JobError::Unsupported(format!(
                    "particle {k} of the initial state has z = {} and v_z = {}: a 2D run takes disks (z = v_z = 0); set system.dimensions = 3 for spheres",
                    init.depth[k].0, init.depth[k].1
                )));
            }
            let spins = init.spins_for(D::THREE, kind.roughness().is_some()).map_err(JobError::Unsupported)?;
            fresh(Simulation::<K, D>::from_states_with_spins(params.clone(), kind, &init.disks, depth, spins)?)
        }
        Start::Resume(r) => {
            let r = *r;
            let engine = K::restore(r.engine).map_err(JobError::BadCheckpoint)?;
            let sim = Simulation::from_state(params.clone(), engine).map_err(JobError::BadCheckpoint)?;
            (sim, r.sampler, r.next_cycle, r.cpu_seconds, r.wall_seconds, r.reference_rate)
        }
    };
    let cpu_start = thread_cpu_seconds();
    let cycle = config.run.cycle;
    let warmup = config.run.warmup_cycles;
    let total = warmup + config.run.cycles;
    let pairs = config.collisions.pairs;
    let chunk = (total as f64 / 400.0).clamp(0.01, 0.25) * cycle;
    let m = &config.measure;
    // the state to save, borrowing the engine's ground state
    macro_rules! state_of {
        ($next_cycle:expr) => {
            RunState {
                config: config.clone(),
                engine: K::save(sim.ground_state()),
                sampler: sampler.clone(),
                next_cycle: $next_cycle,
                cpu_seconds: cpu_before + thread_cpu_seconds() - cpu_start,
                wall_seconds: wall_before + wall_start.elapsed().as_secs_f64(),
                reference_rate,
            }
        };
    }
    for k in first_cycle..=total {
        if k == warmup + 1 && sampler.is_none() {
            sampler = Some(FieldSampler::new(
                &sim,
                MeasureConfig::grid_cells(m.grid),
                MeasureConfig::grid_cells(m.circulation_grid),
                MeasureConfig::grid_cells(m.correlation_grid),
                table.is_some(),
            ));
        }
        let phase = if k <= warmup { Phase::Warmup } else { Phase::Measure };
        let until = k as f64 * cycle;
        let mut at = clock(&sim, pairs);
        while at < until - 1e-9 * cycle {
            if hooks.interrupted() {
                hooks.save(&state_of!(k))?;
                return Err(JobError::Interrupted);
            }
            let next = (at + chunk).min(until);
            let t0 = sim.time();
            let collisions_before = sim.counters().pair_collisions;
            match sampler.as_mut() {
                None => sim.run(stop_at(config, next), &mut ())?,
                Some(o) => sim.run(stop_at(config, next), &mut (o, &mut *observer))?,
            }
            // the inelastic-collapse guard (a chunk of tiny cycles may need no
            // new collision at all, and take no time: nothing to judge then)
            let elapsed = sim.time() - t0;
            let rate = if elapsed > 0.0 { (next - at) / elapsed } else { f64::INFINITY };
            if let Some(r0) = reference_rate
                && pairs
                && sim.counters().pair_collisions > collisions_before
                && rate > COLLAPSE_FACTOR * r0
            {
                return Err(JobError::Collapse { time: sim.time(), rate, reference: r0, cycle: at / cycle });
            }
            at = next;
            (hooks.progress)(Progress {
                phase,
                cycles_done: at / cycle,
                cycles_total: total as f64,
                pair_collisions: sim.counters().pair_collisions,
            });
        }
        if k > warmup {
            let measured = k - warmup;
            let s = sampler.as_mut().expect("measuring");
            if measured.is_multiple_of(m.window_cycles as u64) {
                (s, &mut *observer).end_window(&sim);
            }
            if m.snapshot_every > 0
                && measured.is_multiple_of(m.snapshot_every as u64)
                && let Some(sink) = hooks.snapshots.as_deref_mut()
            {
                sink.frame(&Frame::of(&sim, names.as_deref())).map_err(JobError::Snapshot)?;
            }
        }
        let every = config.run.checkpoint_every;
        if (every > 0 && k.is_multiple_of(every)) || k == total {
            hooks.save(&state_of!(k + 1))?;
        }
    }
    // run.cycles ≥ 1 (validated): the sampler was made at the first measured
    // cycle, or came with a checkpoint taken after it
    let sampler = sampler.expect("at least one measured cycle");
    let measurements = sampler.finish();
    let cpu_seconds = cpu_before + thread_cpu_seconds() - cpu_start;
    let wall_seconds = wall_before + wall_start.elapsed().as_secs_f64();
    let c: Counters = *sim.counters();
    let final_energy = sim.total_energy();
    let summary = Summary {
        version: env!("CARGO_PKG_VERSION").to_string(),
        seed: config.run.seed,
        n: params.n,
        q,
        qn,
        width: params.width,
        height: params.height,
        depth: params.depth.map(|d| d.length),
        gravity: params.gravity,
        restitution: params.restitution,
        pair_collisions: c.pair_collisions,
        wall_collisions: c.wall_collisions,
        events: c.events,
        stale_events: c.stale_events,
        shell_rebuilds: c.shell_rebuilds,
        tc_elastic_collisions: c.tc_elastic_collisions,
        collisions_per_particle: 2.0 * c.pair_collisions as f64 / params.n as f64,
        warmup_cycles: config.run.warmup_cycles,
        measured_cycles: config.run.cycles,
        sim_time: sim.time(),
        cpu_seconds,
        wall_seconds,
        collisions_per_second: c.pair_collisions as f64 / cpu_seconds.max(1e-9),
        energy: EnergyReport {
            initial: sim.initial_energy(),
            final_: final_energy,
            injected: c.injected(),
            dissipated: c.dissipated.value(),
            ledger_error: sim.ledger_error(),
        },
        momentum_x: sim.momentum_x(),
        min_distance: sim.min_distance(),
        temperature: measurements.kinetic_temperature,
        plate: config.walls.plate().map(|p| PlateReport {
            waveform: p.waveform.to_string(),
            amplitude: p.amplitude,
            frequency: p.frequency,
            gamma: p.gamma(params.gravity),
            shaking_strength: p.shaking_strength(params.gravity),
            mean_square_velocity: p.mean_square_velocity(),
            power_per_length: measurements.heat_flux_base.mean,
            power_per_length_err: measurements.heat_flux_base.err,
        }),
        mixture: table
            .zip(measurements.species.as_ref())
            .map(|(t, m)| MixtureReport::of(t, m, sim.rotational_energy())),
        measured: MeasuredScalars::of(&measurements, config.walls.sides == crate::boundary::SideWalls::Periodic),
        config: config.clone(),
    };
    Ok(RunResult { summary, measurements })
}
