//! How much memory a run needs, and whether this machine (or this process's
//! limits) has it: a run that cannot fit is refused before anything is
//! allocated or written, with the estimate in the message, instead of
//! aborting half-way and leaving a folder behind.
//!
//! The estimate is measured, not derived: the maximum resident size of
//! `granconv run` (`/usr/bin/time -f %M granconv run --set system.n=N --set
//! run.cycles=1 --set run.warmup_cycles=0 --set run.cycle=2 --no-plots`) is
//! 27.3 MiB at N = 10⁵, 92.0 MiB at 4 × 10⁵ (226 bytes a disk between
//! them), 223 bytes a disk at N = 10⁶ and 210 at N = 10⁷ (2.05 GB; 080acad)
//! since the engine's memory was cut and checkpoints are streamed into their
//! file (1f2d634; 349 and 343 before), on top of about 5 MB: the engine holds
//! about 190 bytes a disk, the rest is the measurements' per-disk work
//! and the allocator's slack. It is rounded up to 300 bytes per disk (a
//! mixture's per-disk grains, the spins of rough disks and the TC model's
//! collision times add up to 40) and 32 MB, plus the per-window fields
//! kept for the outputs.

use crate::error::Error;
use crate::io::config::Config;

/// Bytes per disk (measured 223 at N = 10⁶, 210 at 10⁷; rounded up).
pub const BYTES_PER_DISK: u64 = 300;
/// Bytes per sphere of a 3D run: the maximum resident size of `granconv
/// run --set system.dimensions=3 --set system.depth_ratio=1 --set
/// system.n=N --set run.cycles=1 --set run.warmup_cycles=0 --set
/// run.cycle=2 --no-plots` is 118 MB at N = 4 × 10⁵ and 281 MB at 10⁶
/// (272 bytes a sphere between them; the engine alone 239 MB at 10⁶,
/// docs/spheres.md: the 96-byte record holds z, v_z and the shell's z, the
/// rows 15 neighbours; the end-of-run distance audit 24 bytes), rounded up
/// as for disks. N = 10⁷ needs about 2.7 GB (the estimate: 4 GB).
/// Rough spheres add their 3-vector spin (24 bytes) and a
/// mixture's grain, within the rounding.
pub const BYTES_PER_SPHERE: u64 = 400;
/// Bytes that do not grow with N (measured about 5 MB, rounded up).
pub const FIXED_BYTES: u64 = 32 << 20;

/// The memory a run of `config` needs, in bytes.
pub fn estimate(config: &Config) -> u64 {
    let m = &config.measure;
    let cells = (m.grid[0] * m.grid[1]).max(0) as u64;
    let windows = config.run.cycles / (m.window_cycles.max(1) as u64);
    // three per-window fields of the main grid, and the run's sums
    let fields = 8 * cells * (3 * windows + 16);
    let per_particle = if config.system.three_d() { BYTES_PER_SPHERE } else { BYTES_PER_DISK };
    config.system.n.max(0) as u64 * per_particle + FIXED_BYTES + fields
}

/// The memory this process can still have, in bytes, and what limits it:
/// the smallest of the machine's available memory, the address-space limit
/// (`ulimit -v`) less what the process already maps, and the cgroup's
/// limit less its use. None when none of them can be read.
pub fn available() -> Option<(u64, &'static str)> {
    let mut best: Option<(u64, &'static str)> = None;
    let mut consider = |bytes: Option<u64>, what: &'static str| {
        if let Some(b) = bytes
            && best.is_none_or(|(x, _)| b < x)
        {
            best = Some((b, what));
        }
    };
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    consider(meminfo.as_deref().and_then(|t| kib_field(t, "MemAvailable:")), "the machine's available memory");
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes into the struct we own.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0 && limit.rlim_cur != libc::RLIM_INFINITY {
        let status = std::fs::read_to_string("/proc/self/status").ok();
        let mapped = status.as_deref().and_then(|t| kib_field(t, "VmSize:")).unwrap_or(0);
        consider(Some(limit.rlim_cur.saturating_sub(mapped)), "the address-space limit (ulimit -v)");
    }
    let cgroup = |name: &str| std::fs::read_to_string(format!("/sys/fs/cgroup/{name}")).ok();
    if let Some(max) = cgroup("memory.max").and_then(|t| t.trim().parse::<u64>().ok()) {
        let used = cgroup("memory.current").and_then(|t| t.trim().parse::<u64>().ok()).unwrap_or(0);
        // the page cache counts as used but is given back on demand
        let cache = cgroup("memory.stat")
            .and_then(|t| {
                t.lines().find_map(|l| l.strip_prefix("inactive_file ").and_then(|v| v.trim().parse::<u64>().ok()))
            })
            .unwrap_or(0);
        consider(Some(max.saturating_sub(used.saturating_sub(cache))), "the cgroup's memory limit");
    }
    best
}

fn kib_field(text: &str, field: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(field))?;
    line[field.len()..].trim().trim_end_matches("kB").trim().parse::<u64>().ok().map(|k| k * 1024)
}

fn gib(bytes: u64) -> String {
    format!("{:.2} GiB", bytes as f64 / (1u64 << 30) as f64)
}

/// Refuses a run that does not fit (bad input: exit 2, `ValueError`).
pub fn check(config: &Config) -> Result<(), Error> {
    let need = estimate(config);
    match available() {
        Some((have, what)) if need > have => Err(Error::Input(format!(
            "`system.n` = {} needs about {} of memory ({} bytes per {}), more than the {} left by {what}: lower system.n",
            config.system.n,
            gib(need),
            if config.system.three_d() { BYTES_PER_SPHERE } else { BYTES_PER_DISK },
            if config.system.three_d() { "sphere" } else { "disk" },
            gib(have)
        ))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_grows_with_n_as_measured() {
        let c = |n: i64| Config::from_toml("", "t", &[format!("system.n={n}")]).unwrap();
        let (a, b) = (estimate(&c(100_000)), estimate(&c(400_000)));
        assert_eq!(b - a, 300_000 * BYTES_PER_DISK);
        // above the measured resident sizes (27.3 MiB and 92.0 MiB)
        assert!(a > 28 << 20 && b > 93 << 20, "{a} {b}");
        assert!(available().is_some(), "/proc/meminfo is readable on Linux");
        assert!(check(&c(2300)).is_ok());
    }

    #[test]
    fn a_3d_run_is_estimated_per_sphere() {
        let c = |n: i64| {
            let sets = ["system.dimensions=3".to_string(), "system.depth=5".into(), format!("system.n={n}")];
            Config::from_toml("", "t", &sets).unwrap()
        };
        assert_eq!(estimate(&c(400_000)) - estimate(&c(100_000)), 300_000 * BYTES_PER_SPHERE);
        // N = 10⁷ spheres fit in 24 GiB
        assert!(estimate(&c(10_000_000)) < 24 << 30);
    }

    #[test]
    fn kib_fields_are_read() {
        assert_eq!(kib_field("MemTotal: 10 kB\nMemAvailable:    2048 kB\n", "MemAvailable:"), Some(2048 * 1024));
        assert_eq!(kib_field("VmSize:\t  100 kB\n", "VmSize:"), Some(102_400));
    }
}
