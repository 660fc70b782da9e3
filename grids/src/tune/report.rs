//! The tuning report: `tune.json` (every configuration), `tune.md` (the top
//! configurations per order like thesis tables 5.3 and 5.4, the best per
//! prediction rule, the feature-range comparison) and plots of predicted
//! against auto-pilot steering (fig. 5.1).

use std::fmt::Write as _;
use std::path::Path;

use qhebb::offline::ErrorStats;
use serde::Serialize;

use super::grid::{rule_name, Grid, OrderKind};
use super::range::{RangeChoice, RangeComparison};
use super::{ranked, TuneError, TuneResult};
use lab::plot::{Chart, Style};

#[derive(Debug, Clone, Serialize)]
pub struct TuneReport {
    pub train_data: Vec<String>,
    pub test_data: Vec<String>,
    pub split: String,
    pub train_frames: usize,
    pub test_frames: usize,
    pub tau: f32,
    pub steer_range: [f32; 2],
    pub seed: u64,
    pub threads: usize,
    pub grid: Grid,
    /// Test error of predicting 0 for every frame (the reference).
    pub zero_baseline: ErrorStats,
    pub range: RangeChoice,
    /// The best configuration's error with each candidate range.
    pub range_comparison: Vec<RangeComparison>,
    /// Where the chosen range was written, if it was.
    pub range_written: Option<String>,
    pub wall_s: f64,
    pub results: Vec<TuneResult>,
    /// Plot files, relative to the report's folder.
    pub plots: Vec<String>,
}

fn f(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.4}"))
}

fn row(md: &mut String, rank: usize, r: &TuneResult) {
    let g = &r.config.group;
    let e = &r.errors;
    let _ = writeln!(
        md,
        "| {rank} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        g.gamma,
        g.q,
        g.k,
        r.config.epochs,
        rule_name(&g.rule),
        f(e.mae),
        f(e.mae_left),
        f(e.mae_right),
        f(e.mae_straight),
        r.trained
    );
}

const HEAD: &str =
    "| rank | gamma | q | K | epochs | prediction | MAE | MAE left | MAE right | MAE straight | trained |\n|---|---|---|---|---|---|---|---|---|---|---|\n";

impl TuneReport {
    /// The Markdown report with the `top` best configurations per order.
    pub fn markdown(&self, top: usize) -> String {
        let mut md = String::from("# Offline tuning\n\n");
        let _ = writeln!(md, "- training data: {}", self.train_data.join(", "));
        if !self.test_data.is_empty() {
            let _ = writeln!(md, "- test data: {}", self.test_data.join(", "));
        }
        let _ = writeln!(md, "- split: {}", self.split);
        let z = &self.zero_baseline;
        let _ =
            writeln!(md, "- test frames: {} ({} left turns, {} right turns, {} straights; |a| <= 0.05 is straight)", z.n, z.n_left, z.n_right, z.n_straight);
        let _ = writeln!(md, "- predicting 0 everywhere: MAE {} (left {}, right {}, straight {})", f(z.mae), f(z.mae_left), f(z.mae_right), f(z.mae_straight));
        let _ = writeln!(
            md,
            "- {} configurations ({} of the thesis' grid x {} prediction rules x {} orders), tau {}, steering coded over [{}, {}], seed {}, {} threads, {:.0} s",
            self.results.len(),
            self.grid.thesis_configurations(),
            self.grid.rules.len(),
            self.grid.orders.len(),
            self.tau,
            self.steer_range[0],
            self.steer_range[1],
            self.seed,
            self.threads,
            self.wall_s
        );
        let _ = writeln!(
            md,
            "- feature range (pooled 1st..99th percentile of {} training frames): [{:.4}, {:.4}]\n",
            self.range.frames, self.range.shared[0], self.range.shared[1]
        );
        for order in &self.grid.orders {
            let table = match order {
                OrderKind::Random => "5.3",
                OrderKind::Chronological => "5.4",
            };
            let _ = writeln!(md, "## Top {} tuning configurations (thesis table {table})\n", order.name());
            md.push_str(HEAD);
            for (i, r) in ranked(&self.results, *order).into_iter().take(top).enumerate() {
                row(&mut md, i + 1, r);
            }
            md.push('\n');
        }
        let first = self.grid.orders.first().copied().unwrap_or(OrderKind::Random);
        let _ = writeln!(md, "## Best configuration per prediction rule ({} order)\n", first.name());
        md.push_str(HEAD);
        let best = ranked(&self.results, first);
        for rule in &self.grid.rules {
            if let Some(r) = best.iter().find(|r| r.config.group.rule == *rule) {
                row(&mut md, 1 + best.iter().position(|x| std::ptr::eq(*x, *r)).unwrap_or(0), r);
            }
        }
        md.push_str("\n## Feature coding range (thesis 4.2.1)\n\n");
        let _ = writeln!(md, "The best {}-order configuration, trained with each range:\n", first.name());
        md.push_str("| range | value | MAE | MAE left | MAE right | MAE straight |\n|---|---|---|---|---|---|\n");
        for c in &self.range_comparison {
            let e = &c.errors;
            let _ = writeln!(md, "| {} | {} | {} | {} | {} | {} |", c.label, c.range, f(e.mae), f(e.mae_left), f(e.mae_right), f(e.mae_straight));
        }
        if let Some(p) = &self.range_written {
            let _ = writeln!(md, "\nThe shared range was written to `{p}` (online runs default to `{}`).", lab::feature_range::REPO_PATH);
        }
        if !self.plots.is_empty() {
            md.push_str("\n## Predicted against auto-pilot steering (thesis fig. 5.1)\n\n");
            for p in &self.plots {
                let _ = writeln!(md, "![{p}]({p})");
            }
        }
        md
    }

    /// Writes `tune.json` and `tune.md` into `dir`.
    pub fn write(&self, dir: &Path, top: usize) -> Result<(), TuneError> {
        let io = |what, p: &Path| {
            let path = p.display().to_string();
            move |source| TuneError::Io { what, path, source }
        };
        std::fs::create_dir_all(dir).map_err(io("creating", dir))?;
        let p = dir.join("tune.json");
        let json = serde_json::to_string_pretty(self)?;
        std::fs::write(&p, json).map_err(io("writing", &p))?;
        let p = dir.join("tune.md");
        std::fs::write(&p, self.markdown(top)).map_err(io("writing", &p))
    }
}

/// Predicted against auto-pilot steering over the test frames.
pub fn steering_chart(title: &str, labels: &[f32], predictions: &[Option<f32>]) -> Chart {
    let pts = |v: &mut dyn Iterator<Item = f32>| v.enumerate().map(|(i, y)| [i as f64, f64::from(y)]).collect::<Vec<_>>();
    let mut chart = Chart::new(title, "test frame", "steering").with("auto-pilot", pts(&mut labels.iter().copied()), Style::Line).with(
        "model",
        pts(&mut predictions.iter().map(|p| p.unwrap_or(0.0))),
        Style::Line,
    );
    chart.width = 1100;
    chart
}
