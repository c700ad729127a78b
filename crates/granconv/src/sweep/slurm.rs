//! The Slurm job-array script for a sweep's manifest: one array task per
//! manifest line, each calling `granconv run --manifest FILE --index I`.
//! Slurm does the scheduling; a task whose run has finished exits at once,
//! so resubmitting the script redoes only what is missing.

use super::Plan;
use std::path::Path;

/// Options of the emitted script.
pub struct SlurmOptions<'a> {
    /// At most this many tasks at once (`--array=0-K%M`).
    pub max_parallel: usize,
    /// The granconv binary the tasks call (absolute).
    pub binary: &'a Path,
    /// Extra `#SBATCH` lines, e.g. `--partition=short`.
    pub extra: &'a [String],
    /// The time limit per task, as Slurm reads it (HH:MM:SS).
    pub time_limit: String,
}

/// A generous time limit for one run: its pair collisions at 2e5 per second
/// (a slow core), at least ten minutes.
pub fn time_limit(plan: &Plan) -> String {
    let pairs = plan
        .runs
        .iter()
        .map(|r| {
            let c = &r.config;
            (c.run.warmup_cycles + c.run.cycles) as f64 * c.run.cycle * c.system.n as f64 / 2.0
        })
        .fold(0.0, f64::max);
    let seconds = (pairs / 2e5).max(600.0).ceil() as u64;
    format!("{:02}:{:02}:{:02}", seconds / 3600, seconds / 60 % 60, seconds % 60)
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// The sbatch script for the sweep in `dir` (absolute).
/// The memory one task asks for: the largest run's estimate
/// ([`crate::memory::estimate`]) with a quarter more for the allocator and
/// the pictures, in MiB, at least 256.
pub fn memory_request_mb(plan: &Plan) -> u64 {
    let largest = plan.runs.iter().map(|r| crate::memory::estimate(&r.config)).max().unwrap_or(0);
    (largest * 5 / 4).div_ceil(1 << 20).max(256)
}

pub fn script(plan: &Plan, dir: &Path, options: &SlurmOptions) -> String {
    let last = plan.runs.len().saturating_sub(1);
    let mut s = String::from("#!/usr/bin/env bash\n");
    s.push_str(&format!(
        "# granconv {} sweep `{}`: {} runs, one array task each.\n\
         # Submit: sbatch {}\n\
         # Then:   granconv collect {}\n",
        plan.version,
        plan.name,
        plan.runs.len(),
        quote(&dir.join("sweep.sbatch")),
        quote(dir)
    ));
    s.push_str(&format!("#SBATCH --job-name=granconv-{}\n", plan.name));
    s.push_str(&format!("#SBATCH --array=0-{last}%{}\n", options.max_parallel.max(1)));
    s.push_str("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n");
    s.push_str(&format!("#SBATCH --time={}\n", options.time_limit));
    s.push_str(&format!("#SBATCH --mem={}M\n", memory_request_mb(plan)));
    s.push_str(&format!("#SBATCH --output={}/logs/%A_%a.log\n", dir.display()));
    // SIGTERM a while before the limit: the run writes its checkpoint, and a
    // resubmission continues it
    s.push_str("#SBATCH --signal=B:TERM@120\n");
    for line in options.extra {
        s.push_str(&format!("#SBATCH {line}\n"));
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("GRANCONV=\"${{GRANCONV:-{}}}\"\n", options.binary.display()));
    s.push_str(&format!(
        "exec \"$GRANCONV\" run --manifest {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        quote(&dir.join("manifest.tsv"))
    ));
    s
}
