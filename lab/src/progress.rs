//! The progress bar of the long commands (tune, suite): an `indicatif` bar
//! on a terminal (hidden otherwise), with the time left; the per-step log
//! lines go to stderr either way, so a log file keeps them without a single
//! carriage return or escape code.

use std::io::IsTerminal as _;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Progress {
    label: String,
    total: usize,
    enabled: bool,
    started: Instant,
    last: Option<usize>,
    /// Steps found done already (a resumed run): counted, but not in the rate.
    skipped: usize,
    /// Drawn only on a terminal.
    bar: ProgressBar,
}

impl Progress {
    pub fn new(label: &str, total: usize, enabled: bool) -> Self {
        let bar = if enabled && std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} ({elapsed} elapsed, ETA {msg})")
                .map(|s| s.progress_chars("#>-"))
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(label.to_string());
            bar
        } else {
            ProgressBar::hidden()
        };
        Self { label: label.into(), total, enabled, started: Instant::now(), last: None, skipped: 0, bar }
    }

    /// The time left after `done` steps in `elapsed_s` seconds, from the
    /// steps timed in this run (`?` before the first).
    fn eta(&self, done: usize, elapsed_s: f64) -> String {
        let timed = done.saturating_sub(self.skipped);
        if timed == 0 {
            return "?".to_string();
        }
        let s = elapsed_s / timed as f64 * self.total.saturating_sub(done) as f64;
        if s >= 120.0 {
            format!("{:.0} min", s / 60.0)
        } else {
            format!("{s:.0} s")
        }
    }

    /// One more step that was already done (its time is not in the rate).
    pub fn skip(&mut self) {
        self.skipped += 1;
    }

    /// The bar's text for `done` of `total` after `elapsed_s` seconds.
    pub fn line(&self, done: usize, elapsed_s: f64) -> String {
        const WIDTH: usize = 30;
        let filled = (done * WIDTH).checked_div(self.total).map_or(WIDTH, |f| f.min(WIDTH));
        let left = self.eta(done, elapsed_s);
        format!("{} [{}{}] {done}/{} ({:.0} s elapsed, ETA {left})", self.label, "#".repeat(filled), "-".repeat(WIDTH - filled), self.total, elapsed_s)
    }

    /// The bar's text now.
    fn now(&self, done: usize) -> String {
        self.line(done, self.started.elapsed().as_secs_f64())
    }

    /// Prints the bar's text, then `what`, as a line of its own (for steps
    /// long enough to log each one), above the bar on a terminal.
    pub fn log(&self, done: usize, what: &str) {
        if self.enabled {
            let line = format!("{}{}{what}", self.now(done), if what.is_empty() { "" } else { ": " });
            if self.bar.is_hidden() {
                eprintln!("{line}");
            } else {
                self.bar.println(line);
            }
        }
    }

    /// Moves the bar to `done`; off a terminal, a line per whole 5 %.
    pub fn show(&mut self, done: usize) {
        if !self.enabled || self.last == Some(done) {
            return;
        }
        self.last = Some(done);
        if !self.bar.is_hidden() {
            self.bar.set_position(done as u64);
            self.bar.set_message(self.eta(done, self.started.elapsed().as_secs_f64()));
        } else if (done * 20).checked_div(self.total) != (done.saturating_sub(1) * 20).checked_div(self.total) || done == self.total {
            eprintln!("{}", self.now(done));
        }
    }

    /// Draws the final state and leaves the bar on screen.
    pub fn finish(&mut self, done: usize) {
        self.last = None;
        self.show(done);
        self.bar.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_fills_and_estimates() {
        let p = Progress::new("t", 10, false);
        assert!(p.line(0, 0.0).contains("ETA ?"));
        let l = p.line(5, 10.0);
        assert!(l.contains("5/10") && l.contains("ETA 10 s"), "{l}");
        assert!(p.line(10, 20.0).contains(&"#".repeat(30)));
    }

    #[test]
    fn skipped_steps_count_but_do_not_set_the_rate() {
        let mut p = Progress::new("t", 10, false);
        for _ in 0..4 {
            p.skip();
        }
        assert!(p.line(4, 0.0).contains("ETA ?"));
        // One step timed in 10 s, five left.
        let l = p.line(5, 10.0);
        assert!(l.contains("5/10") && l.contains("ETA 50 s"), "{l}");
    }
}
