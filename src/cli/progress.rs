//! Progress: a bar with rate and ETA on a terminal, plain log lines (every
//! 10% and at least every minute) when stderr is a file, as under Slurm.

use granconv::run::{Phase, Progress};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct Reporter {
    bar: Option<ProgressBar>,
    start: Instant,
    last_log: Instant,
    last_fraction: f64,
    quiet: bool,
    /// Pair collisions done before this process started (a resumed run's).
    collisions_before: u64,
}

impl Reporter {
    pub fn new(label: &str, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new(1000);
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:40.cyan/blue}] {percent:>3}% {msg} ETA {eta}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar
        });
        let now = Instant::now();
        Reporter { bar, start: now, last_log: now, last_fraction: 0.0, quiet, collisions_before: 0 }
    }

    /// The run continues from a checkpoint holding this many pair collisions.
    pub fn resumed_from(mut self, pair_collisions: u64) -> Self {
        self.collisions_before = pair_collisions;
        self
    }

    /// Pair collisions per second of this process: a resumed run's earlier
    /// collisions do not count.
    fn rate(&self, pair_collisions: u64, elapsed: f64) -> f64 {
        pair_collisions.saturating_sub(self.collisions_before) as f64 / elapsed
    }

    pub fn update(&mut self, p: Progress) {
        let fraction = p.cycles_done / p.cycles_total.max(1e-12);
        let elapsed = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = self.rate(p.pair_collisions, elapsed);
        let phase = match p.phase {
            Phase::Warmup => "warm-up",
            Phase::Measure => "measuring",
        };
        if let Some(bar) = &self.bar {
            bar.set_position((fraction * 1000.0) as u64);
            bar.set_message(format!("{phase}, cycle {:.1}/{:.0}, {:.2e} coll/s", p.cycles_done, p.cycles_total, rate));
        } else if !self.quiet
            && (fraction - self.last_fraction >= 0.1
                || self.last_log.elapsed() > Duration::from_secs(60)
                || fraction >= 1.0)
        {
            eprintln!(
                "progress: {:5.1}% ({phase}, cycle {:.1} of {:.0}, {:.2e} collisions/s, {:.0} s elapsed)",
                100.0 * fraction,
                p.cycles_done,
                p.cycles_total,
                rate,
                elapsed
            );
            self.last_log = Instant::now();
            self.last_fraction = fraction;
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resumed_run_reports_the_speed_of_this_process_only() {
        let r = Reporter::new("run", true).resumed_from(8_000_000);
        assert_eq!(r.rate(8_000_000 + 500_000, 0.5), 1e6);
        assert_eq!(Reporter::new("run", true).rate(500_000, 0.5), 1e6);
    }
}
