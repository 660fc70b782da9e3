//! The progress bar of the long commands (tune, suite): redrawn in place
//! on stderr, or printed as a line per step, with the time left.

use std::io::{IsTerminal as _, Write as _};
use std::time::Instant;

pub struct Progress {
    label: String,
    total: usize,
    enabled: bool,
    started: Instant,
    last: Option<usize>,
    /// Steps found done already (a resumed run): counted, but not in the rate.
    skipped: usize,
}

impl Progress {
    pub fn new(label: &str, total: usize, enabled: bool) -> Self {
        Self { label: label.into(), total, enabled, started: Instant::now(), last: None, skipped: 0 }
    }

    /// One more step that was already done (its time is not in the rate).
    pub fn skip(&mut self) {
        self.skipped += 1;
    }

    /// The bar's text for `done` of `total` after `elapsed_s` seconds.
    pub fn line(&self, done: usize, elapsed_s: f64) -> String {
        const WIDTH: usize = 30;
        let filled = (done * WIDTH).checked_div(self.total).map_or(WIDTH, |f| f.min(WIDTH));
        let timed = done.saturating_sub(self.skipped);
        let left = if timed == 0 {
            "?".to_string()
        } else {
            let s = elapsed_s / timed as f64 * self.total.saturating_sub(done) as f64;
            if s >= 120.0 { format!("{:.0} min", s / 60.0) } else { format!("{s:.0} s") }
        };
        format!(
            "{} [{}{}] {done}/{} ({:.0} s elapsed, ETA {left})",
            self.label,
            "#".repeat(filled),
            "-".repeat(WIDTH - filled),
            self.total,
            elapsed_s
        )
    }

    /// The bar's text now.
    fn now(&self, done: usize) -> String {
        self.line(done, self.started.elapsed().as_secs_f64())
    }

    /// Prints the bar, then `what`, as a line of its own (for steps long
    /// enough to log each one).
    pub fn log(&self, done: usize, what: &str) {
        if self.enabled {
            eprintln!("{}{}{what}", self.now(done), if what.is_empty() { "" } else { ": " });
        }
    }

    /// Redraws the bar when `done` changed.
    pub fn show(&mut self, done: usize) {
        if !self.enabled || self.last == Some(done) {
            return;
        }
        self.last = Some(done);
        let mut err = std::io::stderr().lock();
        // Redrawn in place on a terminal; into a file or pipe, a line per
        // whole 5 % (no carriage returns in logs).
        if err.is_terminal() {
            let _ = write!(err, "\r{}", self.now(done));
        } else if (done * 20).checked_div(self.total) != (done.saturating_sub(1) * 20).checked_div(self.total) || done == self.total {
            let _ = writeln!(err, "{}", self.now(done));
        }
        let _ = err.flush();
    }

    /// Draws the final state and ends the line.
    pub fn finish(&mut self, done: usize) {
        self.last = None;
        self.show(done);
        if self.enabled && std::io::stderr().is_terminal() {
            eprintln!();
        }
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
