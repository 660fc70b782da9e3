//! The thesis grid: every strategy on every training set, tested on one
//! split of the protocol (validation or test towns), with variations by
//! chance, the tables the thesis reports, a figure, progress with ETA and
//! resume (a finished experiment leaves `summary.json`; it is not run again).

use qhebb::strategy::{NoiseKind, SiphonLearning, StrategyConfig};
use serde::Serialize;

use lab::experiment::config::{ExperimentConfig, TrainingSet};
use lab::experiment::protocol::{refuse_test_towns, Split};
use lab::experiment::reference::AutopilotRow;
use lab::experiment::report::Summary;
use lab::experiment::ExperimentError;

mod run;
mod tables;

pub use run::{run_suite, write_outputs};
pub use tables::{completed_chart, markdown};

/// A strategy of the grid with its training threshold.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Method {
    pub label: &'static str,
    /// The family the method belongs to (auto-pilot, noisy, guided, siphon,
    /// siphon-corrections), for "the best row of each family".
    pub family: &'static str,
    #[serde(skip)]
    pub strategy: StrategyConfig,
    pub tau: f32,
}

impl Method {
    /// Whether the strategy draws random numbers (its variations differ by
    /// learner seed; the others by start-pose jitter).
    pub fn is_random(&self) -> bool {
        matches!(self.strategy, StrategyConfig::Noisy { .. })
    }
}

/// The methods of the thesis comparison (docs/learning-impl.md strategies table), the
/// thesis' own values, in its units.
pub fn methods() -> Vec<Method> {
    use StrategyConfig::*;
    let noisy = |noise| Noisy { noise, hold: 1 };
    let siphon = StrategyConfig::siphon;
    let corrections = |t_low, t_high| Siphon { t_low, t_high, learning: SiphonLearning::Corrections };
    let m = |label, family, strategy, tau| Method { label, family, strategy, tau };
    vec![
        m("autopilot tau 0.1", "autopilot", Autopilot, 0.1),
        m("autopilot tau 0.01", "autopilot", Autopilot, 0.01),
        m("noisy U(-0.1,0.1)", "noisy", noisy(NoiseKind::Uniform { r: 0.1 }), 0.1),
        m("noisy U(-0.25,0.25)", "noisy", noisy(NoiseKind::Uniform { r: 0.25 }), 0.1),
        m("noisy N(0,0.251^2)", "noisy", noisy(NoiseKind::Gaussian { sigma: 0.251 }), 0.1),
        m("guided equal", "guided", GuidedEqual, 0.1),
        m("guided logistic", "guided", GuidedLogistic { k: 20.0, e0: 0.2 }, 0.1),
        m("siphon 0.01/0.15", "siphon", siphon(0.01, 0.15), 0.01),
        m("siphon 0.01/0.40", "siphon", siphon(0.01, 0.40), 0.01),
        m("siphon 0.05/0.15", "siphon", siphon(0.05, 0.15), 0.05),
        m("siphon 0.05/0.40", "siphon", siphon(0.05, 0.40), 0.05),
        // Beyond the thesis: siphon that learns only from the take-overs.
        m("siphon-corrections 0.01/0.15", "siphon-corrections", corrections(0.01, 0.15), 0.01),
        m("siphon-corrections 0.05/0.15", "siphon-corrections", corrections(0.05, 0.15), 0.05),
    ]
}

/// The training sets of the thesis: the grid's sets unless a suite names
/// others (`SuiteOptions::sets`).
pub const TRAINING_SETS: [&str; 3] = ["town1", "4xtown1", "town4"];

/// What a suite runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SuiteOptions {
    /// Whose towns the frozen models drive.
    pub split: Split,
    /// Runs per (method, training set); variation 0 is the plain run.
    pub variations: u32,
    /// Run nothing: rewrite the tables and figure from the experiments
    /// that finished (another suite may still be running them).
    pub status_only: bool,
    /// Run only the grid's experiment of this index (0-based, in grid
    /// order), for one task of a scheduler's array; `--status` collects.
    pub task: Option<usize>,
    /// The methods that get variations v > 0, by family (`siphon`,
    /// `noisy`, ...) or label; `None`: all of them.
    pub vary: Option<Vec<String>>,
    /// Only these methods (families or labels); `None`: the whole grid.
    /// A part of the grid, e.g. the siphon rows of a chosen configuration.
    pub methods: Option<Vec<String>>,
    /// Only these training sets, in this order; `None`: all of
    /// `TRAINING_SETS`. Any training set may be named (`town1,town4`: a
    /// set chosen on validation that is not one of the thesis' three).
    pub sets: Option<Vec<String>>,
    /// Only the first N segments of every training and test town (a
    /// smoke-size grid, e.g. to try a cluster); `None`: all.
    pub segments: Option<usize>,
}

/// Whether `x` names `m`, by family or label.
fn named(x: &str, m: &Method) -> bool {
    x == m.family || x == m.label
}

/// Whether `m` is named in `list` (`None` names all).
fn names(list: &Option<Vec<String>>, m: &Method) -> bool {
    list.as_ref().is_none_or(|v| v.iter().any(|x| named(x, m)))
}

impl SuiteOptions {
    /// Whether `m` is run in variations beyond the plain run.
    fn varies(&self, m: &Method) -> bool {
        names(&self.vary, m)
    }

    /// Names in `--methods`/`--vary` that match no method: a typo would
    /// run nothing (`training_sets` checks the sets).
    fn check_methods(&self) -> Result<(), ExperimentError> {
        let all = methods();
        for x in self.methods.iter().chain(&self.vary).flatten() {
            if !all.iter().any(|m| named(x, m)) {
                return Err(ExperimentError::UnknownMethod(x.to_string()));
            }
        }
        Ok(())
    }

    /// The suite's training sets in order, each as it reads (`town1,town4`);
    /// a name that is no training set, one with a test town, or one named
    /// twice is an error.
    pub fn training_sets(&self) -> Result<Vec<TrainingSet>, ExperimentError> {
        let names: Vec<&str> = match &self.sets {
            Some(v) => v.iter().map(String::as_str).collect(),
            None => TRAINING_SETS.to_vec(),
        };
        let mut out: Vec<TrainingSet> = Vec::new();
        for x in names {
            let set = x.parse::<TrainingSet>().map_err(|_| ExperimentError::UnknownSet {
                name: x.to_string(),
                valid: format!("{}, or any training set such as town1,town4", TRAINING_SETS.join(", ")),
            })?;
            // The grid's own training towns: a test town trains nothing.
            refuse_test_towns("a suite's training set", set.passes())?;
            if out.iter().any(|s| s.to_string() == set.to_string()) {
                return Err(ExperimentError::DuplicateSet(set.to_string()));
            }
            out.push(set);
        }
        Ok(out)
    }
}

impl Default for SuiteOptions {
    fn default() -> Self {
        Self { split: Split::Test, variations: 1, status_only: false, task: None, vary: None, methods: None, sets: None, segments: None }
    }
}

/// One experiment of the grid.
#[derive(Debug, Clone)]
pub struct Entry {
    pub method: Method,
    pub variation: u32,
    pub config: ExperimentConfig,
}

/// The default folder of a split's suite: runs/suite, runs/suite-validation.
pub fn suite_dir(split: Split) -> std::path::PathBuf {
    match split {
        Split::Test => lab::out_dir::default_dir("suite"),
        _ => lab::out_dir::default_dir(&format!("suite-{split}")),
    }
}

/// One experiment configuration per (variation, training set, method), from
/// `base`, tested on the split's towns. Variation v > 0 changes the learner
/// seed of a random strategy and the start-pose jitter of the others.
pub fn grid(base: &ExperimentConfig, opts: &SuiteOptions) -> Result<Vec<Entry>, ExperimentError> {
    opts.check_methods()?;
    let sets = opts.training_sets()?;
    let mut out = Vec::new();
    for variation in 0..opts.variations.max(1) {
        for set in &sets {
            for method in methods().into_iter().filter(|m| names(&opts.methods, m)) {
                if variation > 0 && !opts.varies(&method) {
                    continue;
                }
                let mut cfg = base.clone();
                cfg.train.set = set.clone();
                cfg.test.towns = opts.split.towns().iter().map(|t| t.to_string()).collect();
                cfg.train.segments = opts.segments;
                cfg.test.segments = opts.segments;
                cfg.learner.strategy = method.strategy;
                cfg.learner.model.tau = method.tau;
                if variation > 0 {
                    if method.is_random() {
                        cfg.learner.seed = base.learner.seed + u64::from(variation);
                    } else {
                        // Past the configuration's own seed, which may be
                        // set to start every variation off the path.
                        cfg.train.start_jitter = base.train.start_jitter + u64::from(variation);
                    }
                }
                cfg.name = None;
                let name = cfg.default_name();
                cfg.name = Some(if variation == 0 { name } else { format!("{name}_v{variation}") });
                if opts.split == Split::Validation {
                    let train: Vec<String> = cfg.train.set.passes().map(String::from).collect();
                    let towns = train.iter().chain(&cfg.test.towns).map(String::as_str);
                    refuse_test_towns("a validation suite", towns)?;
                }
                out.push(Entry { method, variation, config: cfg });
            }
        }
    }
    Ok(out)
}

/// One experiment's place in the suite's results.
#[derive(Debug, Clone, Serialize)]
pub struct SuiteRow {
    pub method: Method,
    pub variation: u32,
    pub name: String,
    /// The training set, as it reads (`4xtown1`, `town1,town4`).
    pub set: String,
    /// `None`: the experiment failed (its error is in `error`) or has not run.
    pub summary: Option<Summary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Unfinished and its folder locked by a live run (a task of an array).
    #[serde(skip)]
    pub running: bool,
}

/// How many of a suite's experiments are done, running, failed, not started.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub done: usize,
    pub running: usize,
    pub failed: usize,
    pub pending: usize,
}

impl SuiteResults {
    pub fn counts(&self) -> Counts {
        let mut c = Counts::default();
        for r in &self.rows {
            match (&r.summary, r.running, &r.error) {
                (Some(_), _, _) => c.done += 1,
                (None, true, _) => c.running += 1,
                (None, false, Some(_)) => c.failed += 1,
                (None, false, None) => c.pending += 1,
            }
        }
        c
    }

    /// The grid indices of the experiments without a result (to submit).
    pub fn unfinished(&self) -> Vec<usize> {
        self.rows.iter().enumerate().filter(|(_, r)| r.summary.is_none() && !r.running).map(|(i, _)| i).collect()
    }
}

/// Everything a suite writes to `suite.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SuiteResults {
    pub split: Split,
    pub towns: Vec<String>,
    /// The training sets, in the grid's order.
    pub sets: Vec<String>,
    /// The model every row shares (output coding, learning rate, decoder).
    pub model: String,
    pub provenance: lab::provenance::Provenance,
    pub autopilot: Vec<AutopilotRow>,
    pub rows: Vec<SuiteRow>,
}

/// Runs the grid under `root`, skipping finished experiments and going on
/// past a failed one (it is listed as failed and rerun by the next resume);
/// rewrites `suite.md`, `suite.json` and `suite-completed.png` after every
/// experiment, so a suite that runs for days has its tables as it goes.
#[cfg(test)]
mod tests {
    use super::*;
    use lab::experiment::report::TownRow;
    use lab::experiment::Launch;
    use std::collections::HashSet;

    #[test]
    fn the_grid_gives_every_experiment_its_own_folder() {
        let opts = SuiteOptions { split: Split::Test, variations: 3, ..SuiteOptions::default() };
        let grid = grid(&ExperimentConfig::default(), &opts).unwrap();
        assert_eq!(grid.len(), 3 * methods().len() * TRAINING_SETS.len());
        let names: HashSet<_> = grid.iter().map(|e| e.config.name.clone().unwrap()).collect();
        assert_eq!(names.len(), grid.len(), "two experiments share a run folder");
        // Variations differ by seed (random strategies) or start-pose jitter.
        let v1: Vec<&Entry> = grid.iter().filter(|e| e.variation == 1).collect();
        assert!(v1.iter().all(|e| e.config.learner.seed != 1 || e.config.train.start_jitter != 0));
        assert!(grid.iter().all(|e| e.config.test.towns.len() == Split::Test.towns().len()));
        // Variations for some methods only: the plain grid, then those.
        let some = SuiteOptions { vary: Some(vec!["siphon".into(), "guided equal".into()]), ..opts };
        let grid = super::grid(&ExperimentConfig::default(), &some).unwrap();
        let varied = |e: &&Entry| e.variation > 0;
        assert_eq!(grid.iter().filter(varied).count(), 2 * 3 * 5, "four siphon methods and guided equal, 3 sets, 2 variations");
        assert!(grid.iter().filter(varied).all(|e| e.method.family == "siphon" || e.method.label == "guided equal"));
    }

    #[test]
    fn variations_count_on_from_the_configurations_own_start_jitter() {
        let mut base = ExperimentConfig::default();
        base.train.start_jitter = 100;
        base.train.start_offset.lateral_m = 1.5;
        base.train.start_offset.yaw_deg = 10.0;
        let opts = SuiteOptions {
            split: Split::Test,
            variations: 3,
            methods: Some(vec!["siphon 0.05/0.15".into(), "noisy".into()]),
            sets: Some(vec!["town1".into()]),
            ..SuiteOptions::default()
        };
        let grid = grid(&base, &opts).unwrap();
        for e in &grid {
            let c = &e.config;
            let jitter = if e.method.is_random() { 100 } else { 100 + u64::from(e.variation) };
            assert_eq!(c.train.start_jitter, jitter, "{} v{}", e.method.label, e.variation);
            assert_eq!(c.train.start_offset, base.train.start_offset, "every variation keeps the bounds");
        }
        assert!(grid.iter().any(|e| e.variation == 2 && !e.method.is_random()));
    }

    #[test]
    fn a_part_of_the_grid_runs_only_the_named_methods_and_sets() {
        let opts = SuiteOptions {
            methods: Some(vec!["siphon".into(), "guided equal".into()]),
            sets: Some(vec!["town1".into()]),
            variations: 3,
            vary: Some(vec!["siphon 0.05/0.40".into()]),
            ..SuiteOptions::default()
        };
        let grid = grid(&ExperimentConfig::default(), &opts).unwrap();
        assert_eq!(grid.len(), 5 + 2, "four siphon methods and guided equal on town1, then two variations of one");
        assert!(grid.iter().all(|e| e.config.train.set.to_string() == "town1"));
        assert!(grid.iter().all(|e| e.method.family == "siphon" || e.method.label == "guided equal"));
        // A misspelt name or set is refused, not silently an empty grid.
        for bad in [
            SuiteOptions { methods: Some(vec!["siphn".into()]), ..SuiteOptions::default() },
            SuiteOptions { vary: Some(vec!["siphon 0.5/0.4".into()]), ..SuiteOptions::default() },
            SuiteOptions { sets: Some(vec!["town2".into()]), ..SuiteOptions::default() },
            SuiteOptions { sets: Some(vec!["town1,urban:301".into()]), ..SuiteOptions::default() },
            SuiteOptions { sets: Some(vec!["town9x".into()]), ..SuiteOptions::default() },
            SuiteOptions { sets: Some(vec!["town1".into(), "1xtown1".into()]), ..SuiteOptions::default() },
        ] {
            assert!(super::grid(&ExperimentConfig::default(), &bad).is_err(), "{bad:?}");
        }
    }

    /// A set beyond the thesis' three (one chosen on validation) runs like
    /// theirs, in the order given, with a folder and a table of its own.
    #[test]
    fn a_suite_runs_a_training_set_beyond_the_thesis() {
        let opts =
            SuiteOptions { methods: Some(vec!["siphon 0.05/0.15".into()]), sets: Some(vec!["town1,town4".into(), "town1".into()]), ..SuiteOptions::default() };
        let grid = grid(&ExperimentConfig::default(), &opts).unwrap();
        let names: Vec<&str> = grid.iter().map(|e| e.config.name.as_deref().unwrap()).collect();
        assert_eq!(names, ["siphon-0.05-0.15_town1+town4", "siphon-0.05-0.15_town1"]);
        assert_eq!(grid[0].config.train.set.passes().collect::<Vec<_>>(), ["town1", "town4"]);
        let root = tempfile::tempdir().unwrap();
        for (i, e) in grid.iter().enumerate() {
            let dir = lab::experiment::run_dir(&e.config, root.path());
            std::fs::create_dir_all(&dir).unwrap();
            let s = summary(e.config.name.as_deref().unwrap(), &e.config.train.set.to_string(), 4 + i, Split::Test.towns());
            std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        }
        let launch = Launch { bin_dir: Some(root.path().join("no-binaries-here")), progress: false, replace: false };
        let results = run_suite(&ExperimentConfig::default(), root.path(), &launch, &opts).unwrap();
        assert_eq!(results.sets, ["town1,town4", "town1"]);
        let md = std::fs::read_to_string(root.path().join("suite.md")).unwrap();
        let mixed = md.find("## Trained on town1,town4: completed segments").expect(&md);
        let alone = md.find("## Trained on town1: completed segments").expect(&md);
        assert!(mixed < alone, "{md}");
        assert!(md[mixed..alone].contains("| siphon 0.05/0.15 | 7 | 0 | 4/10 |"), "{md}");
    }

    #[test]
    fn a_validation_suite_never_sees_a_test_town() {
        let grid = grid(&ExperimentConfig::default(), &SuiteOptions { split: Split::Validation, ..SuiteOptions::default() }).unwrap();
        for e in &grid {
            for t in &e.config.test.towns {
                assert_eq!(lab::experiment::protocol::split_of(t), Some(Split::Validation), "{t}");
            }
        }
    }

    /// A summary (3 of 10 completed per town) for every experiment of `grid` but the first.
    fn finish_all_but_the_first(grid: &[Entry], root: &std::path::Path) {
        for e in &grid[1..] {
            let dir = lab::experiment::run_dir(&e.config, root);
            std::fs::create_dir_all(&dir).unwrap();
            let s = summary(e.config.name.as_deref().unwrap(), &e.config.train.set.to_string(), 3, Split::Test.towns());
            std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        }
    }

    fn summary(name: &str, set: &str, completed: usize, towns: &[&str]) -> Summary {
        let town = |t: &str| TownRow {
            town: t.into(),
            completed,
            segments: 10,
            mu_delta: Some(0.3),
            asld: Some(0.5),
            mrdg: Some(0.1),
            mu_delta_lane: Some(0.3),
            asld_lane: Some(0.5),
            frames: 100,
            misses: 0,
            outcomes: vec!["completed".into(); 10],
            jumps_per_100: Some(2.0),
            autopilot_jumps_per_100: Some(1.0),
        };
        Summary {
            name: name.into(),
            strategy: "x".into(),
            training_set: set.into(),
            train_frames: 1000,
            trained_frames: 7,
            takeovers: 0,
            train_misses: 0,
            towns: towns.iter().map(|t| town(t)).collect(),
            wall_s: 1.0,
            render_adapters: Vec::new(),
            provenance: None,
        }
    }

    /// Every experiment already has its summary (an interrupted suite that
    /// had in fact finished): nothing is launched (the binaries' directory
    /// does not exist), and the tables and figure are written from the summaries.
    #[test]
    fn a_resumed_suite_runs_nothing_that_finished() {
        let root = tempfile::tempdir().unwrap();
        let base = ExperimentConfig::default();
        let opts = SuiteOptions { split: Split::Test, variations: 2, ..SuiteOptions::default() };
        let grid = grid(&base, &opts).unwrap();
        for (i, e) in grid.iter().enumerate() {
            let dir = lab::experiment::run_dir(&e.config, root.path());
            std::fs::create_dir_all(&dir).unwrap();
            let mut s = summary(e.config.name.as_deref().unwrap(), &e.config.train.set.to_string(), i % 11, Split::Test.towns());
            // One experiment whose frames the fallback steered: named as load-dependent.
            if i == 2 {
                (s.train_misses, s.towns[1].misses) = (4, 3);
            }
            std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        }
        let launch = Launch { bin_dir: Some(root.path().join("no-binaries-here")), progress: false, replace: false };
        let results = run_suite(&base, root.path(), &launch, &opts).unwrap();
        assert_eq!(results.rows.len(), grid.len());
        assert!(results.rows.iter().all(|r| r.summary.is_some() && r.error.is_none()));
        let md = std::fs::read_to_string(root.path().join("suite.md")).unwrap();
        let missed = format!("**With deadline misses**, frames the auto-pilot steered, so their results depend on the machine's load (delete their folders and resume to rerun them): {} (4 in training, 3 in testing).", results.rows[2].name);
        assert!(md.contains(&missed), "{md}");
        // One completed-segments row per method and training set, for variation 0.
        let rows = md.lines().filter(|l| l.starts_with("| ") && l.ends_with("|") && l.contains(" | 7 | 0 |")).count();
        assert_eq!(rows, methods().len() * TRAINING_SETS.len(), "{md}");
        assert!(md.contains("siphon-corrections 0.05/0.15"), "{md}");
        assert!(md.contains("## Variations"), "{md}");
        assert!(md.contains("## The auto-pilot driving itself"), "{md}");
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(root.path().join("suite.json")).unwrap()).unwrap();
        assert_eq!(json["rows"].as_array().unwrap().len(), grid.len());
        assert_eq!(json["autopilot"].as_array().unwrap().len(), Split::Test.towns().len());
        assert!(root.path().join("suite-completed.png").metadata().unwrap().len() > 0);
    }

    /// A second process on the same grid (a task of an array, a second
    /// suite) holds an unfinished experiment's folder: the suite leaves it
    /// to that process, lists it as running, and marks nothing failed.
    #[test]
    fn a_suite_leaves_an_experiment_another_process_runs_alone() {
        let root = tempfile::tempdir().unwrap();
        let base = ExperimentConfig::default();
        let opts = SuiteOptions { methods: Some(vec!["siphon".into()]), sets: Some(vec!["town1".into()]), ..SuiteOptions::default() };
        let grid = grid(&base, &opts).unwrap();
        finish_all_but_the_first(&grid, root.path());
        let first = lab::experiment::run_dir(&grid[0].config, root.path());
        std::fs::create_dir_all(&first).unwrap();
        let held = lab::folder_lock::FolderLock::acquire(&first).unwrap();
        let launch = Launch { bin_dir: Some(root.path().join("no-binaries-here")), progress: false, replace: false };
        for o in [opts.clone(), SuiteOptions { task: Some(0), ..opts.clone() }] {
            let r = run_suite(&base, root.path(), &launch, &o).unwrap();
            assert!(r.rows[0].running && r.rows[0].summary.is_none() && r.rows[0].error.is_none(), "{:?}", r.rows[0]);
            assert!(!first.join("failed.txt").exists());
        }
        drop(held);
        let r = run_suite(&base, root.path(), &launch, &opts).unwrap();
        assert!(!r.rows[0].running && r.rows[0].error.is_some(), "once free, the suite runs it (and here fails: no binaries)");
    }

    /// An experiment that cannot start (no binaries) is listed as failed,
    /// the suite goes on, and the tables say so; nothing is marked done.
    #[test]
    fn a_failed_experiment_is_listed_not_counted() {
        let root = tempfile::tempdir().unwrap();
        let base = ExperimentConfig::default();
        let opts = SuiteOptions::default();
        let grid = grid(&base, &opts).unwrap();
        finish_all_but_the_first(&grid, root.path());
        let launch = Launch { bin_dir: Some(root.path().join("no-binaries-here")), progress: false, replace: false };
        let results = run_suite(&base, root.path(), &launch, &opts).unwrap();
        assert!(results.rows[0].summary.is_none() && results.rows[0].error.is_some());
        let first = lab::experiment::run_dir(&grid[0].config, root.path());
        assert!(first.join("failed.txt").exists() && !first.join("summary.json").exists());
        let md = std::fs::read_to_string(root.path().join("suite.md")).unwrap();
        assert!(md.contains(&format!("{} of {} experiments finished", grid.len() - 1, grid.len())), "{md}");
        assert!(md.contains("| autopilot tau 0.1 | failed |"), "{md}");
        // One task of an array runs its own experiment only; past the grid, an error.
        let task = SuiteOptions { task: Some(1), ..opts.clone() };
        let r = run_suite(&base, root.path(), &launch, &task).unwrap();
        assert!(r.rows[0].summary.is_none() && r.rows[0].error.is_some() && r.rows[1].summary.is_some());
        let past = SuiteOptions { task: Some(grid.len()), ..opts.clone() };
        assert!(run_suite(&base, root.path(), &launch, &past).unwrap_err().to_string().contains("outside the grid"));
        // A status report runs nothing and lists the failure from its folder.
        let status = run_suite(&base, root.path(), &launch, &SuiteOptions { status_only: true, ..opts.clone() }).unwrap();
        assert!(status.rows[0].summary.is_none() && status.rows[0].error.is_some());
        std::fs::remove_file(first.join("failed.txt")).unwrap();
        let status = run_suite(&base, root.path(), &launch, &SuiteOptions { status_only: true, ..opts.clone() }).unwrap();
        assert!(status.rows[0].error.is_none() && !first.join("failed.txt").exists());
        let md = std::fs::read_to_string(root.path().join("suite.md")).unwrap();
        assert!(md.contains("| autopilot tau 0.1 | not run yet |"), "{md}");
    }
}
