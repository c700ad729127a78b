//! One simulation run from a config: warm-up, measured cycles, and the
//! report that becomes `summary.json`.
//!
//! The run's clock is collisions per particle, c = 2 · pair collisions / N
//! (MODEL.md); with pair collisions switched off it counts wall collisions
//! per particle instead. The run is cut into chunks only to report progress:
//! stopping and resuming the event loop does not change the trajectory.

use crate::engine::{Counters, InitError, RunError, Simulation, Stop};
use crate::io::config::MeasureConfig;
use crate::io::config::{Config, Resolved};
use crate::observe::fields::{FieldSampler, Measurements};
use serde::Serialize;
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
}

/// Receives particle snapshots during the measured cycles.
pub trait SnapshotSink {
    fn frame(&mut self, sim: &Simulation) -> std::io::Result<()>;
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
    pub windows: usize,
    pub samples: u64,
}

impl MeasuredScalars {
    fn of(m: &Measurements) -> Self {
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
    pub gravity: f64,
    pub restitution: f64,
    pub pair_collisions: u64,
    pub wall_collisions: u64,
    pub events: u64,
    pub stale_events: u64,
    pub shell_rebuilds: u64,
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
fn clock(sim: &Simulation, pairs: bool) -> f64 {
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

/// Runs the whole job; `progress` is called a few hundred times.
pub fn execute(
    config: &Config,
    progress: &mut dyn FnMut(Progress),
    mut snapshots: Option<&mut dyn SnapshotSink>,
) -> Result<RunResult, JobError> {
    let Resolved { params, q, qn } = config.resolve();
    let wall_start = Instant::now();
    let mut sim = Simulation::new(params.clone())?;
    sim.set_sample_interval(config.measure.sample_interval);
    let cpu_start = thread_cpu_seconds();
    let cycle = config.run.cycle;
    let warmup = config.run.warmup_cycles as f64;
    let total = warmup + config.run.cycles as f64;
    let pairs = config.collisions.pairs;
    let chunk = (total / 400.0).clamp(0.01, 0.25) * cycle;
    // advances to `until` collisions per particle in progress-sized chunks
    let mut step =
        |sim: &mut Simulation, until: f64, phase: Phase, obs: Option<&mut FieldSampler>| -> Result<(), JobError> {
            let mut at = clock(sim, pairs);
            let mut obs = obs;
            while at < until - 1e-9 * cycle {
                let next = (at + chunk).min(until);
                match obs.as_deref_mut() {
                    None => sim.run(stop_at(config, next), &mut ())?,
                    Some(o) => sim.run(stop_at(config, next), o)?,
                }
                at = next;
                progress(Progress {
                    phase,
                    cycles_done: at / cycle,
                    cycles_total: total,
                    pair_collisions: sim.counters().pair_collisions,
                });
            }
            Ok(())
        };
    step(&mut sim, warmup * cycle, Phase::Warmup, None)?;
    let m = &config.measure;
    let mut sampler = FieldSampler::new(
        &sim,
        MeasureConfig::grid_cells(m.grid),
        MeasureConfig::grid_cells(m.circulation_grid),
        MeasureConfig::grid_cells(m.correlation_grid),
    );
    for k in 1..=config.run.cycles {
        step(&mut sim, (warmup + k as f64) * cycle, Phase::Measure, Some(&mut sampler))?;
        if k % m.window_cycles as u64 == 0 {
            sampler.end_window(&sim);
        }
        if m.snapshot_every > 0
            && k % m.snapshot_every as u64 == 0
            && let Some(sink) = snapshots.as_deref_mut()
        {
            sink.frame(&sim).map_err(JobError::Snapshot)?;
        }
    }
    let measurements = sampler.finish();
    let cpu_seconds = thread_cpu_seconds() - cpu_start;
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
        gravity: params.gravity,
        restitution: params.restitution,
        pair_collisions: c.pair_collisions,
        wall_collisions: c.wall_collisions,
        events: c.events,
        stale_events: c.stale_events,
        shell_rebuilds: c.shell_rebuilds,
        collisions_per_particle: 2.0 * c.pair_collisions as f64 / params.n as f64,
        warmup_cycles: config.run.warmup_cycles,
        measured_cycles: config.run.cycles,
        sim_time: sim.time(),
        cpu_seconds,
        wall_seconds: wall_start.elapsed().as_secs_f64(),
        collisions_per_second: c.pair_collisions as f64 / cpu_seconds.max(1e-9),
        energy: EnergyReport {
            initial: sim.initial_energy(),
            final_: final_energy,
            injected: c.injected(),
            dissipated: c.dissipated,
            ledger_error: sim.ledger_error(),
        },
        momentum_x: sim.momentum_x(),
        min_distance: sim.min_distance(),
        temperature: measurements.kinetic_temperature,
        measured: MeasuredScalars::of(&measurements),
        config: config.clone(),
    };
    Ok(RunResult { summary, measurements })
}
