//! The suite's tables (suite.md, like the thesis' aggregated results) and
//! its figure (completed segments per method, mean and range over variations).

use std::fmt::Write as _;

use lab::experiment::report::Summary;
use lab::plot::{Chart, Style};

use super::{methods, SuiteResults};

pub(super) fn f3(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

pub(super) fn f1(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.1}"))
}

/// Frames-weighted mean of the towns' jumps per 100 frames.
pub(super) fn mean_jumps(s: &Summary) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for t in &s.towns {
        if let Some(j) = t.jumps_per_100 {
            sum += j * t.frames as f64;
            n += t.frames;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

pub(super) fn completed_total(s: &Summary) -> (usize, usize) {
    (s.towns.iter().map(|t| t.completed).sum(), s.towns.iter().map(|t| t.segments).sum())
}

/// The suite's report: provenance, the auto-pilot's reference, per training
/// set a table of completed segments per test town (variation 0), the
/// per-town metrics, and the variations as mean and range.
pub fn markdown(r: &SuiteResults) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# The thesis grid on the {} towns\n", r.split);
    let _ = writeln!(
        md,
        "Commit `{}`, {}, {}. Test towns: {}. Steering in the thesis' units ([-1, 1], docs/sim.md); \
         a jump is a frame-to-frame change of the steering above {} (docs/protocol.md).\n",
        r.provenance.commit,
        r.provenance.date,
        r.provenance.machine(),
        r.towns.join(", "),
        lab::metrics::JUMP
    );
    let _ = writeln!(md, "Model: {}.\n", r.model);
    let done = r.rows.iter().filter(|row| row.summary.is_some()).count();
    let failed: Vec<&str> = r.rows.iter().filter(|row| row.error.is_some()).map(|row| row.name.as_str()).collect();
    let _ = writeln!(md, "{done} of {} experiments finished.", r.rows.len());
    if !failed.is_empty() {
        let _ = writeln!(md, " Failed (rerun on resume): {}.", failed.join(", "));
    }
    let missed: Vec<String> = r
        .rows
        .iter()
        .filter_map(|row| row.summary.as_ref().map(|s| (row, s.train_misses, s.towns.iter().map(|t| t.misses).sum::<u64>())))
        .filter(|&(_, train, test)| train + test > 0)
        .map(|(row, train, test)| format!("{} ({train} in training, {test} in testing)", row.name))
        .collect();
    if !missed.is_empty() {
        let _ = writeln!(
            md,
            " **With deadline misses**, frames the auto-pilot steered, so their results depend on the machine's load \
             (delete their folders and resume to rerun them): {}.",
            missed.join(", ")
        );
    }
    let _ = writeln!(md, "\n## The auto-pilot driving itself\n\n| town | completed | jumps/100 | frames |\n|---|---|---|---|");
    for a in &r.autopilot {
        let _ = writeln!(md, "| {} | {} of {} | {} | {} |", a.town, a.completed, a.segments, f1(a.jumps_per_100), a.frames);
    }
    for set in r.sets.iter().filter(|&set| r.rows.iter().any(|row| &row.set == set)) {
        let _ = writeln!(md, "\n## Trained on {set}: completed segments\n");
        let _ = write!(md, "| method | trained frames | take-overs |");
        for t in &r.towns {
            let _ = write!(md, " {t} |");
        }
        let _ = writeln!(md, " all | jumps/100 |");
        let _ = writeln!(md, "{}|", "|---".repeat(5 + r.towns.len()));
        for row in r.rows.iter().filter(|row| row.variation == 0 && &row.set == set) {
            let Some(s) = &row.summary else {
                let state = if row.error.is_some() {
                    "failed"
                } else if row.running {
                    "running"
                } else {
                    "not run yet"
                };
                let _ = writeln!(md, "| {} | {state} |", row.method.label);
                continue;
            };
            let _ = write!(md, "| {} | {} | {} |", row.method.label, s.trained_frames, s.takeovers);
            for t in &s.towns {
                let _ = write!(md, " {}/{} |", t.completed, t.segments);
            }
            let (c, n) = completed_total(s);
            let _ = writeln!(md, " {c}/{n} | {} |", f1(mean_jumps(s)));
        }
    }
    let _ = writeln!(md, "\n## Metrics per test town (variation 0)\n");
    let _ = writeln!(md, "| method | training set | test town | completed | mu_delta (m) | ASLD | MRDG | lane dev (m) | lane ASLD | jumps/100 |\n|---|---|---|---|---|---|---|---|---|---|");
    for row in r.rows.iter().filter(|row| row.variation == 0) {
        let Some(s) = &row.summary else { continue };
        for t in &s.towns {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {} |",
                row.method.label,
                s.training_set,
                t.town,
                t.completed,
                t.segments,
                f3(t.mu_delta),
                f3(t.asld),
                f3(t.mrdg),
                f3(t.mu_delta_lane),
                f3(t.asld_lane),
                f1(t.jumps_per_100)
            );
        }
    }
    if r.rows.iter().any(|row| row.variation > 0) {
        let _ = writeln!(md, "\n## Variations: completed test segments (all towns), mean and range\n");
        let _ = writeln!(
            md,
            "| method | training set | runs | completed mean | min | max | trained frames mean | jumps/100 mean |\n|---|---|---|---|---|---|---|---|"
        );
        for set in &r.sets {
            for m in methods() {
                let runs: Vec<&Summary> =
                    r.rows.iter().filter(|row| row.method.label == m.label && &row.set == set).filter_map(|row| row.summary.as_ref()).collect();
                if runs.len() < 2 {
                    continue;
                }
                let completed: Vec<usize> = runs.iter().map(|s| completed_total(s).0).collect();
                let n = runs.len() as f64;
                let mean = completed.iter().sum::<usize>() as f64 / n;
                let trained = runs.iter().map(|s| s.trained_frames as f64).sum::<f64>() / n;
                let jumps = runs.iter().filter_map(|s| mean_jumps(s)).sum::<f64>() / n;
                let total = completed_total(runs[0]).1;
                let _ = writeln!(
                    md,
                    "| {} | {set} | {} | {mean:.1}/{total} | {} | {} | {trained:.0} | {jumps:.1} |",
                    m.label,
                    runs.len(),
                    completed.iter().min().unwrap_or(&0),
                    completed.iter().max().unwrap_or(&0)
                );
            }
        }
    }
    md
}

/// Completed test segments (all test towns together) per method, one bar
/// series per training set (variation 0).
pub fn completed_chart(r: &SuiteResults) -> Chart {
    // The methods in the grid's order, each named under its bars.
    let mut labels: Vec<&str> = Vec::new();
    for row in &r.rows {
        if !labels.contains(&row.method.label) {
            labels.push(row.method.label);
        }
    }
    let segments = r.rows.iter().find_map(|row| row.summary.as_ref()).map_or(0, |s| completed_total(s).1);
    let varied = r.rows.iter().any(|row| row.variation > 0 && row.summary.is_some());
    let title = if varied {
        format!("completed test segments of {segments} per method: mean over the variations, whiskers from the least to the most")
    } else {
        format!("completed test segments of {segments} per method")
    };
    let mut chart = Chart::new(&title, "method", "completed");
    let n = r.sets.len().max(1) as f64;
    for (k, set) in r.sets.iter().enumerate() {
        // The training sets side by side around each method's index.
        let dx = (k as f64 - (n - 1.0) / 2.0) * 0.84 / n;
        let (mut pts, mut ranges) = (Vec::new(), Vec::new());
        for (i, label) in labels.iter().enumerate() {
            let done: Vec<f64> = r
                .rows
                .iter()
                .filter(|row| row.method.label == *label && &row.set == set)
                .filter_map(|row| row.summary.as_ref().map(|s| completed_total(s).0 as f64))
                .collect();
            if done.is_empty() {
                continue;
            }
            let mean = done.iter().sum::<f64>() / done.len() as f64;
            pts.push([i as f64 + dx, mean]);
            ranges.push((done.iter().copied().fold(f64::INFINITY, f64::min), done.iter().copied().fold(f64::NEG_INFINITY, f64::max)));
        }
        chart = chart.with_ranges(set, pts, ranges, Style::Bars);
    }
    chart.x_names = labels.iter().map(|l| l.to_string()).collect();
    chart.width = 1200;
    chart.height = 560;
    chart
}
