//! `granconv bench`: pair collisions per CPU second on the paper's case and
//! at larger N (same area fraction, square box, same Froude number), timed
//! after a warm-up that brings the gas to its steady state.

use super::CliError;
use clap::Args;
use granconv::engine::{Simulation, Stop};
use granconv::io::config::Config;
use granconv::run::thread_cpu_seconds;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// System sizes to measure.
    #[arg(long, value_delimiter = ',', default_values_t = vec![2300usize, 10_000, 100_000, 1_000_000])]
    pub n: Vec<usize>,
    /// Collisions per particle of warm-up before timing (default: 5000, the
    /// paper's 20 cycles, up to N = 10⁴, where it reaches the steady state;
    /// 200 above, where a steady state takes days).
    #[arg(long)]
    pub warmup: Option<f64>,
    /// Collisions per particle timed.
    #[arg(long, default_value_t = 200.0)]
    pub measure: f64,
    /// Override a config key for all sizes (e.g. --set engine.shell=0.6).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// A config file as the base of every size (e.g. a mixture's
    /// `[[species]]` or rough disks): its system.n is replaced by --n.
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
    /// Another granconv binary (e.g. an older commit's) to time side by
    /// side: each size is run `--runs` times by each binary in turn (this
    /// one, then the other), as separate processes on the same machine, and
    /// the medians, their ratio and each binary's peak memory per disk are
    /// printed.
    #[arg(long, value_name = "BINARY")]
    pub against: Option<std::path::PathBuf>,
    /// Runs per binary with --against.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// 3: elastic unit spheres in a fully periodic cube at
    /// --volume-fraction (the system of Smallenburg's EDMD benchmark), in
    /// place of the paper's box of disks
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dimensions: u8,
    /// The spheres' volume fraction with --dimensions 3
    #[arg(long, value_name = "PHI")]
    pub volume_fraction: Option<f64>,
    /// Shell half-side in σ with --dimensions 3 (default 0.15: spheres at
    /// φ = 0.25–0.45 have two to three times a disk's neighbours in 2D's
    /// 0.6 shells)
    #[arg(long, value_name = "SIGMA")]
    pub shell: Option<f64>,
}

/// Warm-up collisions per particle for N disks when none is given.
/// The shell half-side of --dimensions 3: at N = 4000, φ = 0.25, 0.6
/// gave 35 neighbours a sphere and 2.8 × 10⁵ coll/s, 0.1 / 0.15 / 0.2 / 0.3
/// gave 4.5 / 5.4 / 5.6 / 5.2 × 10⁵; at φ = 0.45 0.1 / 0.15 / 0.2 gave
/// 7.2 / 7.2 / 6.6 × 10⁵ (one run each: ARCHITECTURE.md, "What was
/// measured").
const SPHERE_SHELL: f64 = 0.15;

/// Collisions per sphere of warm-up with --dimensions 3: the elastic gas
/// is at equilibrium (Maxwellian, the CS pressure) well within 100 from
/// its lattice start (tests/spheres.rs in the engine crate).
const SPHERE_WARMUP: f64 = 100.0;

fn default_warmup(n: usize) -> f64 {
    if n <= 10_000 { 5000.0 } else { 200.0 }
}

/// Times one simulation: warm-up, then `measure` collisions per particle;
/// prints a row.
fn time_one<K: granconv::engine::ParticleKind, D: granconv::engine::Dim>(
    mut sim: Simulation<K, D>,
    n: usize,
    warmup: f64,
    measure: f64,
) -> Result<(), CliError> {
    let per_particle = |c: f64| (c * n as f64 / 2.0).round() as u64;
    sim.run(Stop::PairCollisions(per_particle(warmup)), &mut ()).map_err(|e| CliError::Failure(e.to_string()))?;
    let before = *sim.counters();
    let cpu = thread_cpu_seconds();
    sim.run(Stop::PairCollisions(per_particle(warmup + measure)), &mut ())
        .map_err(|e| CliError::Failure(e.to_string()))?;
    let cpu = thread_cpu_seconds() - cpu;
    let after = sim.counters();
    let pairs = after.pair_collisions - before.pair_collisions;
    let events = after.events - before.events;
    let per_pair = |k: u64| k as f64 / pairs as f64;
    println!(
        "{n:>9} {pairs:>14} {cpu:>14.3} {:>10.3e} {:>9.2} {:>12.2} {:>9.2} {:>9.2}",
        pairs as f64 / cpu,
        per_pair(events),
        sim.mean_neighbors(),
        per_pair(after.shell_rebuilds - before.shell_rebuilds),
        per_pair(after.stale_events - before.stale_events),
    );
    if std::env::var_os("GRANCONV_BENCH_MEMORY").is_some() {
        for (part, bytes) in sim.memory() {
            eprintln!("  {part}: {:.1} bytes/disk", bytes as f64 / n as f64);
        }
    }
    Ok(())
}

/// The periodic cube of elastic unit spheres `bench --dimensions 3` times.
fn sphere_cube(n: usize, phi: f64, shell: f64) -> granconv::engine::Params {
    granconv::engine::Params { shell, ..granconv::engine::Params::periodic_cube(n, phi) }
}

/// The arguments that only make sense with --dimensions 3, checked.
fn sphere_options(args: &BenchArgs) -> Result<Option<(f64, f64)>, CliError> {
    if args.dimensions == 2 {
        if args.volume_fraction.is_some() || args.shell.is_some() {
            return Err(CliError::Input("--volume-fraction and --shell need --dimensions 3".into()));
        }
        return Ok(None);
    }
    if args.config.is_some() || !args.set.is_empty() {
        return Err(CliError::Input(
            "--dimensions 3 times the periodic cube of spheres: time a 3D config (system.dimensions = 3) with --config or --set alone"
                .into(),
        ));
    }
    let phi = args.volume_fraction.unwrap_or(0.25);
    if !(phi > 0.0 && phi <= 0.5) {
        return Err(CliError::Input(format!("--volume-fraction must be in (0, 0.5], not {phi}")));
    }
    let shell = args.shell.unwrap_or(SPHERE_SHELL);
    if !(shell > 0.0 && shell.is_finite()) {
        return Err(CliError::Input(format!("--shell must be positive, not {shell}")));
    }
    Ok(Some((phi, shell)))
}

pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let spheres = sphere_options(&args)?;
    if let Some(other) = &args.against {
        return against(&args, other);
    }
    println!(
        "{:>9} {:>14} {:>14} {:>10} {:>9} {:>12} {:>9} {:>9}",
        "N", "collisions", "cpu_seconds", "coll/s", "events/c", "neighbours", "shells/c", "stale/c"
    );
    for &n in &args.n {
        let warmup = args.warmup.unwrap_or(if spheres.is_some() { SPHERE_WARMUP } else { default_warmup(n) });
        if let Some((phi, shell)) = spheres {
            let sim = Simulation::<_, granconv::engine::Three>::build(
                sphere_cube(n, phi, shell),
                granconv::engine::Monodisperse,
            )
            .map_err(|e| CliError::Input(e.to_string()))?;
            time_one(sim, n, warmup, args.measure)?;
            continue;
        }
        let mut sets = args.set.clone();
        sets.push(format!("system.n={n}"));
        let config = Config::load(args.config.as_deref(), &sets)?;
        let params = config.resolve().params;
        let bad = |e: granconv::engine::InitError| CliError::Input(e.to_string());
        // the same dispatch as a run: one smooth unit species on the
        // zero-sized kind, anything else on the mixture kind; disks or spheres
        use granconv::engine::{Monodisperse, Three};
        let (table, three) = (granconv::species::Table::of(&config), config.system.three_d());
        match (table, three) {
            (None, false) => time_one(Simulation::new(params).map_err(bad)?, n, warmup, args.measure)?,
            (Some(t), false) => {
                time_one(Simulation::with_kind(params, t.mixture()).map_err(bad)?, n, warmup, args.measure)?
            }
            (None, true) => {
                time_one(Simulation::<_, Three>::build(params, Monodisperse).map_err(bad)?, n, warmup, args.measure)?
            }
            (Some(t), true) => {
                time_one(Simulation::<_, Three>::build(params, t.mixture()).map_err(bad)?, n, warmup, args.measure)?
            }
        }
    }
    Ok(())
}

/// One timed run of a benchmark in a child process: its collisions per CPU
/// second (the `coll/s` column of its table) and its peak resident memory
/// in bytes.
#[derive(Clone, Copy, Debug)]
struct ChildRun {
    rate: f64,
    max_rss: u64,
}

/// Runs `binary bench` for one size in a child process and reads its rate
/// from the table it prints (found by the `coll/s` header, so binaries
/// with more or fewer columns can be compared).
fn child_bench(binary: &std::path::Path, args: &BenchArgs, n: usize, warmup: f64) -> Result<ChildRun, CliError> {
    use std::process::{Command, Stdio};
    let mut cmd = Command::new(binary);
    cmd.arg("bench").arg("--n").arg(n.to_string());
    cmd.arg("--warmup").arg(warmup.to_string()).arg("--measure").arg(args.measure.to_string());
    for s in &args.set {
        cmd.arg("--set").arg(s);
    }
    if let Some(c) = &args.config {
        cmd.arg("--config").arg(c);
    }
    if args.dimensions == 3 {
        cmd.arg("--dimensions").arg("3");
        if let Some(phi) = args.volume_fraction {
            cmd.arg("--volume-fraction").arg(phi.to_string());
        }
        if let Some(shell) = args.shell {
            cmd.arg("--shell").arg(shell.to_string());
        }
    }
    let name = binary.display();
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| CliError::Input(format!("--against: cannot run {name}: {e}")))?;
    let (mut out, mut err) = (String::new(), String::new());
    // the child writes a few lines: read stdout to the end, then stderr
    use std::io::Read;
    let (stdout, stderr) = (child.stdout.as_mut().expect("piped"), child.stderr.as_mut().expect("piped"));
    stdout
        .read_to_string(&mut out)
        .and_then(|_| stderr.read_to_string(&mut err))
        .map_err(|e| CliError::Failure(format!("{name}: {e}")))?;
    let (status, max_rss) = reap(child.id() as libc::pid_t).map_err(|e| CliError::Failure(format!("{name}: {e}")))?;
    if !status.success() {
        let line = err.lines().last().unwrap_or("").trim();
        return Err(CliError::Failure(format!("{name} bench --n {n} failed ({status}): {line}")));
    }
    let rate = parse_rate(&out)
        .ok_or_else(|| CliError::Failure(format!("{name} bench --n {n}: no coll/s column in its output")))?;
    Ok(ChildRun { rate, max_rss })
}

/// Waits for the child `pid` and returns its exit status and its own peak
/// resident memory in bytes (wait4's rusage is that child's alone).
fn reap(pid: libc::pid_t) -> std::io::Result<(std::process::ExitStatus, u64)> {
    use std::os::unix::process::ExitStatusExt;
    let mut status = 0;
    // SAFETY: wait4 writes the status and the usage into what we pass.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    if r != pid {
        return Err(std::io::Error::last_os_error());
    }
    Ok((std::process::ExitStatus::from_raw(status), usage.ru_maxrss.max(0) as u64 * 1024))
}

/// The `coll/s` value of the last row of a bench table.
fn parse_rate(text: &str) -> Option<f64> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines.next()?.split_whitespace().collect();
    let col = header.iter().position(|h| *h == "coll/s")?;
    let row = lines.next_back()?;
    row.split_whitespace().nth(col)?.parse().ok()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = v.len();
    if k % 2 == 1 { v[k / 2] } else { 0.5 * (v[k / 2 - 1] + v[k / 2]) }
}

/// `granconv bench --against OTHER`: this binary and the other in turn,
/// `runs` times each per size, medians and their ratio.
fn against(args: &BenchArgs, other: &std::path::Path) -> Result<(), CliError> {
    if !other.is_file() {
        return Err(CliError::Input(format!("--against: {} is not a file", other.display())));
    }
    let this = std::env::current_exe().map_err(|e| CliError::Failure(format!("cannot find this binary: {e}")))?;
    let mut sizes = args.n.clone();
    sizes.sort_unstable();
    println!(
        "{:>9} {:>5} {:>12} {:>12} {:>8} {:>14} {:>14}",
        "N", "runs", "this_coll/s", "other_coll/s", "ratio", "this_bytes/N", "other_bytes/N"
    );
    for n in sizes {
        let warmup = args.warmup.unwrap_or(if args.dimensions == 3 { SPHERE_WARMUP } else { default_warmup(n) });
        let (mut mine, mut theirs) = (Vec::new(), Vec::new());
        let (mut rss_mine, mut rss_theirs) = (0u64, 0u64);
        for k in 0..args.runs {
            let a = child_bench(&this, args, n, warmup)?;
            let b = child_bench(other, args, n, warmup)?;
            eprintln!("  N = {n}, run {}: this {:.4e}, other {:.4e}", k + 1, a.rate, b.rate);
            mine.push(a.rate);
            theirs.push(b.rate);
            rss_mine = rss_mine.max(a.max_rss);
            rss_theirs = rss_theirs.max(b.max_rss);
        }
        let (m, o) = (median(mine), median(theirs));
        println!(
            "{n:>9} {:>5} {m:>12.4e} {o:>12.4e} {:>8.3} {:>14.0} {:>14.0}",
            args.runs,
            m / o,
            rss_mine as f64 / n as f64,
            rss_theirs as f64 / n as f64
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_is_read_by_its_header_whatever_the_other_columns() {
        let old = "        N     collisions    cpu_seconds     coll/s  events/c   neighbours\n     2300        1150000          1.155    9.955e5      2.66         4.53\n";
        assert_eq!(parse_rate(old), Some(9.955e5));
        let new = "N coll/s shells/c\n2300 1.5e6 1.2\n";
        assert_eq!(parse_rate(new), Some(1.5e6));
        assert_eq!(parse_rate("no table here"), None);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
