//! The thesis grid: every strategy on every training set, tested on town2
//! and town7, with one combined table, a plot, progress with ETA and resume
//! (a finished experiment leaves `summary.json`; it is not run again).

use std::fmt::Write as _;
use std::path::Path;

use learner_proc::strategy::{NoiseKind, SiphonLearning, StrategyConfig};

use super::config::{ExperimentConfig, TrainingSet};
use super::report::Summary;
use super::{run, ExperimentError, Launch};
use crate::plot::{Chart, Style};
use crate::progress::Progress;

/// A strategy of the grid with its training threshold.
#[derive(Debug, Clone, Copy)]
pub struct Method {
    pub label: &'static str,
    pub strategy: StrategyConfig,
    pub tau: f32,
}

/// The methods of the thesis comparison (learning.md strategies table).
pub fn methods() -> Vec<Method> {
    use StrategyConfig::*;
    let noisy = |noise| Noisy { noise, hold: 1 };
    let siphon = StrategyConfig::siphon;
    let corrections = |t_low, t_high| Siphon { t_low, t_high, learning: SiphonLearning::Corrections };
    vec![
        Method { label: "autopilot tau 0.1", strategy: Autopilot, tau: 0.1 },
        Method { label: "autopilot tau 0.01", strategy: Autopilot, tau: 0.01 },
        Method { label: "noisy U(-0.1,0.1)", strategy: noisy(NoiseKind::Uniform { r: 0.1 }), tau: 0.1 },
        Method { label: "noisy U(-0.25,0.25)", strategy: noisy(NoiseKind::Uniform { r: 0.25 }), tau: 0.1 },
        Method { label: "noisy N(0,0.251^2)", strategy: noisy(NoiseKind::Gaussian { sigma: 0.251 }), tau: 0.1 },
        Method { label: "guided equal", strategy: GuidedEqual, tau: 0.1 },
        Method { label: "guided logistic", strategy: GuidedLogistic { k: 20.0, e0: 0.2 }, tau: 0.1 },
        Method { label: "siphon 0.01/0.15", strategy: siphon(0.01, 0.15), tau: 0.01 },
        Method { label: "siphon 0.01/0.40", strategy: siphon(0.01, 0.40), tau: 0.01 },
        Method { label: "siphon 0.05/0.15", strategy: siphon(0.05, 0.15), tau: 0.05 },
        Method { label: "siphon 0.05/0.40", strategy: siphon(0.05, 0.40), tau: 0.05 },
        // Beyond the thesis: siphon that learns only from the take-overs.
        Method { label: "siphon-corrections 0.01/0.15", strategy: corrections(0.01, 0.15), tau: 0.01 },
        Method { label: "siphon-corrections 0.05/0.15", strategy: corrections(0.05, 0.15), tau: 0.05 },
    ]
}

/// The training sets of the thesis.
pub const TRAINING_SETS: [&str; 3] = ["town1", "4xtown1", "town4"];

/// One experiment configuration per (method, training set), from `base`.
pub fn grid(base: &ExperimentConfig) -> Result<Vec<(Method, ExperimentConfig)>, ExperimentError> {
    let mut out = Vec::new();
    for set in TRAINING_SETS {
        for m in methods() {
            let mut cfg = base.clone();
            cfg.train.set = set.parse::<TrainingSet>()?;
            cfg.learner.strategy = m.strategy;
            cfg.learner.model.tau = m.tau;
            cfg.name = None;
            cfg.name = Some(cfg.default_name());
            out.push((m, cfg));
        }
    }
    Ok(out)
}

/// Runs the grid under `root`, skipping finished experiments; writes
/// `suite.md` and `suite-completed.png` and returns the summaries.
pub fn run_suite(base: &ExperimentConfig, root: &Path, launch: &Launch) -> Result<Vec<(Method, Summary)>, ExperimentError> {
    let grid = grid(base)?;
    std::fs::create_dir_all(root).map_err(super::io("creating", root))?;
    let mut progress = Progress::new("suite", grid.len(), launch.progress);
    let mut results = Vec::new();
    for (i, (method, cfg)) in grid.into_iter().enumerate() {
        let dir = super::run_dir(&cfg, root);
        let summary_path = dir.join("summary.json");
        let summary = match Summary::load(&summary_path) {
            Ok(s) => {
                progress.skip();
                s
            }
            Err(_) => {
                progress.log(i, &format!("{} on {}", method.label, cfg.train.set));
                run(&cfg, &dir, launch)?.summary
            }
        };
        results.push((method, summary));
    }
    progress.log(results.len(), "");
    let md = table(&results);
    let p = root.join("suite.md");
    std::fs::write(&p, &md).map_err(super::io("writing", &p))?;
    let p = root.join("suite-completed.png");
    completed_chart(&results).save(&p).map_err(|e| ExperimentError::Report(format!("{}: {e}", p.display())))?;
    Ok(results)
}

/// The combined table: one row per (method, training set).
pub fn table(results: &[(Method, Summary)]) -> String {
    let mut md = String::from("| method | training set | trained frames | take-overs |");
    let towns: Vec<String> = results.first().map(|(_, s)| s.towns.iter().map(|t| t.town.clone()).collect()).unwrap_or_default();
    for t in &towns {
        let _ = write!(md, " {t} completed | {t} mu_delta | {t} ASLD | {t} MRDG |");
    }
    md.push('\n');
    md.push_str(&"|---".repeat(4 + 4 * towns.len()));
    md.push_str("|\n");
    for (m, s) in results {
        let _ = write!(md, "| {} | {} | {} | {} |", m.label, s.training_set, s.trained_frames, s.takeovers);
        for t in &s.towns {
            let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.3}"));
            let _ = write!(md, " {}/{} | {} | {} | {} |", t.completed, t.segments, f(t.mu_delta), f(t.asld), f(t.mrdg));
        }
        md.push('\n');
    }
    md
}

/// Completed test segments (all test towns together) per experiment.
pub fn completed_chart(results: &[(Method, Summary)]) -> Chart {
    let mut chart = Chart::new("completed test segments per method (x: experiment index, see suite.md)", "experiment", "completed");
    for set in TRAINING_SETS {
        let pts: Vec<[f64; 2]> = results
            .iter()
            .enumerate()
            .filter(|(_, (_, s))| s.training_set == set)
            .map(|(i, (_, s))| [i as f64, s.towns.iter().map(|t| t.completed).sum::<usize>() as f64])
            .collect();
        chart = chart.with(set, pts, Style::Bars);
    }
    chart.width = 1100;
    chart
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::report::TownRow;
    use std::collections::HashSet;

    #[test]
    fn the_grid_gives_every_experiment_its_own_folder() {
        let grid = grid(&ExperimentConfig::default()).unwrap();
        assert_eq!(grid.len(), methods().len() * TRAINING_SETS.len());
        let names: HashSet<_> = grid.iter().map(|(_, c)| c.name.clone().unwrap()).collect();
        assert_eq!(names.len(), grid.len(), "two experiments share a run folder");
    }

    /// Every experiment already has its summary (an interrupted suite that
    /// had in fact finished): nothing is launched (the binaries' directory
    /// does not exist), and the table and plot are written from the summaries.
    #[test]
    fn a_resumed_suite_runs_nothing_that_finished() {
        let root = tempfile::tempdir().unwrap();
        let base = ExperimentConfig::default();
        let grid = grid(&base).unwrap();
        for (i, (m, cfg)) in grid.iter().enumerate() {
            let dir = crate::experiment::run_dir(cfg, root.path());
            std::fs::create_dir_all(&dir).unwrap();
            let town = |t: &str| TownRow {
                town: t.into(),
                completed: i % 11,
                segments: 10,
                mu_delta: Some(0.3),
                asld: Some(0.5),
                mrdg: Some(0.1),
                frames: 100,
                misses: 0,
                outcomes: vec!["completed".into(); 10],
            };
            let s = Summary {
                name: cfg.name.clone().unwrap(),
                strategy: m.label.into(),
                training_set: cfg.train.set.to_string(),
                train_frames: 1000,
                trained_frames: i as u64,
                takeovers: 0,
                train_misses: 0,
                towns: vec![town("town2"), town("town7")],
                wall_s: 1.0,
                render_adapters: Vec::new(),
            };
            std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        }
        let launch = Launch { bin_dir: Some(root.path().join("no-binaries-here")), progress: false };
        let results = run_suite(&base, root.path(), &launch).unwrap();
        assert_eq!(results.len(), grid.len());
        let md = std::fs::read_to_string(root.path().join("suite.md")).unwrap();
        assert_eq!(md.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| method")).count(), grid.len());
        assert!(md.contains("siphon-corrections 0.05/0.15"), "{md}");
        assert!(root.path().join("suite-completed.png").metadata().unwrap().len() > 0);
    }
}
