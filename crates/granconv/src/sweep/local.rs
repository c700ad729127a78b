//! Running a sweep's runs on this machine: worker threads, one run per
//! core, each run locked, inspected and done through
//! [`crate::run_folder::run_job`]. The caller sees what happens through
//! [`SweepEvent`]s (the command draws a progress bar from them, Python a
//! tqdm bar) and stops the sweep with the interrupt flag: every run in
//! flight then writes a checkpoint, and starting again continues them.

use super::{Plan, PlannedRun};
use crate::error::Error;
use crate::run::Progress;
use crate::run::Summary;
use crate::run_folder::{Job, RunLock, Slot, inspect, peek, run_job};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// What a sweep tells its caller while it runs.
pub enum SweepEvent<'a> {
    /// Before the first run: how many runs there are in all, are finished
    /// already, will be continued from checkpoints, and run at once.
    Start { runs: usize, finished: usize, resuming: usize, jobs: usize },
    /// Cycles done over the cycles of every run still to do (both count
    /// warm-up cycles).
    Progress { cycles_done: f64, cycles_total: f64 },
    /// A run finished: its name, how many runs are finished now, and seconds.
    Finished { name: &'a str, finished: usize, seconds: f64, summary: &'a Summary },
    /// A run failed, and why.
    Failed { name: &'a str, why: &'a str },
    /// A run was skipped (another process holds it, or it cannot be locked), and why.
    Skipped { name: &'a str, why: &'a str },
}

/// How the sweep ended.
pub struct SweepOutcome {
    pub finished: usize,
    pub runs: usize,
    /// `name: why` of each run that failed or was skipped.
    pub failures: Vec<String>,
    pub seconds: f64,
}

/// The number of cores, the default number of runs at once.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs every unfinished run of `plan` in `dir` (written by [`Plan::write`])
/// on `jobs` worker threads. Returns [`Error::Interrupted`]-like failure
/// when `interrupt` was set (the runs in flight wrote checkpoints).
pub fn run_local(
    plan: &Plan,
    dir: &Path,
    jobs: usize,
    no_plots: bool,
    interrupt: &AtomicBool,
    events: &(dyn Fn(SweepEvent) + Sync),
) -> Result<SweepOutcome, Error> {
    if jobs == 0 {
        return Err(Error::Input("jobs must be at least 1".into()));
    }
    // a first look, to report; each worker looks again under the run's lock
    let mut todo: Vec<&PlannedRun> = Vec::new();
    let (mut finished, mut resuming) = (0, 0);
    for r in &plan.runs {
        match peek(&dir.join("runs").join(&r.name), &r.config) {
            Slot::Finished => finished += 1,
            Slot::Resume(_) => {
                resuming += 1;
                todo.push(r);
            }
            Slot::Fresh => todo.push(r),
        }
    }
    let jobs = jobs.min(todo.len().max(1));
    events(SweepEvent::Start { runs: plan.runs.len(), finished, resuming, jobs });
    let cycles = |r: &PlannedRun| (r.config.run.warmup_cycles + r.config.run.cycles) as f64;
    let total: f64 = todo.iter().map(|r| cycles(r)).sum();
    // cycles of the runs done, and of each worker's current run
    let progress = Mutex::new((0.0, vec![0.0; jobs]));
    let report = |p: &(f64, Vec<f64>)| {
        events(SweepEvent::Progress { cycles_done: p.0 + p.1.iter().sum::<f64>(), cycles_total: total })
    };
    let next = AtomicUsize::new(0);
    let completed = AtomicUsize::new(finished);
    let failures = Mutex::new(Vec::<String>::new());
    let start = Instant::now();
    let fail = |name: &str, why: &str, skipped: bool| {
        events(if skipped { SweepEvent::Skipped { name, why } } else { SweepEvent::Failed { name, why } });
        failures.lock().expect("no panics").push(format!("{name}: {why}"));
    };
    std::thread::scope(|scope| {
        for worker in 0..jobs {
            let (progress, next, completed, todo, report, fail) = (&progress, &next, &completed, &todo, &report, &fail);
            scope.spawn(move || {
                loop {
                    if interrupt.load(Ordering::Relaxed) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = todo.get(k) else { break };
                    let out = dir.join("runs").join(&run.name);
                    let lock = match RunLock::try_acquire(&out) {
                        Ok(Some(lock)) => lock,
                        Ok(None) => {
                            fail(&run.name, "another process is running it right now", true);
                            continue;
                        }
                        Err(e) => {
                            fail(&run.name, &format!("cannot lock it: {e}"), true);
                            continue;
                        }
                    };
                    let resume = match inspect(&out, &run.config, &lock) {
                        Slot::Finished => continue,
                        Slot::Resume(state) => Some(*state),
                        Slot::Fresh => None,
                    };
                    let job = Job { config: run.config.clone(), out, resume, initial: None, force: false, no_plots };
                    let t0 = Instant::now();
                    let mut on_progress = |p: Progress| {
                        let mut s = progress.lock().expect("no panics");
                        s.1[worker] = p.cycles_done;
                        report(&s);
                    };
                    let outcome = run_job(job, interrupt, &mut on_progress);
                    {
                        let mut s = progress.lock().expect("no panics");
                        s.1[worker] = 0.0;
                        s.0 += cycles(run);
                        report(&s);
                    }
                    match outcome {
                        Ok(summary) => {
                            let n = completed.fetch_add(1, Ordering::Relaxed) + 1;
                            let seconds = t0.elapsed().as_secs_f64();
                            events(SweepEvent::Finished { name: &run.name, finished: n, seconds, summary: &summary });
                        }
                        Err(_) if interrupt.load(Ordering::Relaxed) => {}
                        Err(e) => fail(&run.name, &e.to_string(), false),
                    }
                }
            });
        }
    });
    let finished = completed.load(Ordering::Relaxed);
    let runs = plan.runs.len();
    if interrupt.load(Ordering::Relaxed) {
        return Err(Error::Failure(format!(
            "interrupted: the runs in flight wrote checkpoints; run the same sweep again to continue ({finished} of {runs} runs finished)"
        )));
    }
    let failures = failures.into_inner().expect("no panics");
    Ok(SweepOutcome { finished, runs, failures, seconds: start.elapsed().as_secs_f64() })
}
