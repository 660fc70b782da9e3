//! Running the grid: every unfinished experiment in turn, resumable, the
//! tables rewritten after each.

use std::path::Path;

use lab::experiment::config::ExperimentConfig;
use lab::experiment::reference::autopilot_reference;
use lab::experiment::{run, ExperimentError, Launch};
use lab::progress::Progress;

use super::tables::{completed_chart, markdown};
use lab::experiment::report::Summary;

use super::{grid, Entry, SuiteOptions, SuiteResults, SuiteRow};

pub fn run_suite(base: &ExperimentConfig, root: &Path, launch: &Launch, opts: &SuiteOptions) -> Result<SuiteResults, ExperimentError> {
    let grid = grid(base, opts)?;
    if let Some(t) = opts.task.filter(|&t| t >= grid.len()) {
        return Err(ExperimentError::TaskOutOfRange { task: t, len: grid.len() });
    }
    std::fs::create_dir_all(root).map_err(lab::experiment::io("creating", root))?;
    let towns: Vec<String> = opts.split.towns().iter().map(|t| t.to_string()).collect();
    // One task of an array runs its experiment only; the collect step
    // (`--status`) writes the tables.
    let task_only = opts.task.is_some();
    let autopilot =
        if task_only { Vec::new() } else { towns.iter().map(|t| autopilot_reference(t, opts.segments, base.autopilot)).collect::<Result<Vec<_>, _>>()? };
    // A status report keeps the provenance of the suite that ran the experiments.
    let earlier = std::fs::read_to_string(root.join("suite.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| serde_json::from_value::<lab::provenance::Provenance>(v["provenance"].clone()).ok());
    let provenance = match earlier {
        Some(p) if opts.status_only => p,
        _ => lab::provenance::Provenance::current(),
    };
    let model = model_line(base);
    let sets = opts.training_sets()?.iter().map(ToString::to_string).collect();
    let mut results = SuiteResults { split: opts.split, towns, sets, model, provenance, autopilot, rows: Vec::new() };
    let mut progress = Progress::new("suite", grid.len(), launch.progress);
    // Every row as it stands (finished or not yet), in grid order.
    let load = |e: &Entry| {
        let dir = lab::experiment::run_dir(&e.config, root);
        let summary = Summary::load(&dir.join("summary.json")).ok();
        let error = summary.is_none().then(|| std::fs::read_to_string(dir.join("failed.txt")).ok()).flatten();
        // Another process (a task of an array, a second suite) holds its lock.
        let running =
            summary.is_none() && dir.is_dir() && matches!(lab::folder_lock::FolderLock::acquire(&dir), Err(lab::folder_lock::LockError::InUse { .. }));
        let set = e.config.train.set.to_string();
        SuiteRow { method: e.method, variation: e.variation, name: e.config.name.clone().unwrap_or_default(), set, summary, error, running }
    };
    results.rows = grid.iter().map(load).collect();
    for (i, e) in grid.iter().enumerate() {
        if opts.status_only {
            break;
        }
        if opts.task.is_some_and(|t| t != i) {
            continue;
        }
        // Read again: another process (a task of an array, a second suite
        // on the same folder) may have finished or taken it since.
        results.rows[i] = load(e);
        if results.rows[i].summary.is_some() || results.rows[i].running {
            progress.skip();
            continue;
        }
        progress.log(i, &format!("{} on {} (variation {})", e.method.label, e.config.train.set, e.variation));
        let dir = lab::experiment::run_dir(&e.config, root);
        // The suite reruns only what has no summary: a failed or interrupted experiment's folder.
        match run(&e.config, &dir, &Launch { replace: true, ..launch.clone() }) {
            Ok(report) => {
                results.rows[i].summary = Some(report.summary);
                results.rows[i].error = None;
            }
            // Taken by another process between the check and the lock: it runs there.
            Err(ExperimentError::OutDir(lab::out_dir::OutDirError::Lock(lab::folder_lock::LockError::InUse { .. }))) => {
                results.rows[i].running = true;
                progress.skip();
            }
            // Ctrl-C or SIGTERM stops the suite, not just this experiment
            // (which is rerun by the next resume; nothing marks it failed).
            Err(err) if runtime::error::interrupted(&err) => {
                if task_only {
                    // A cancelled task of an array: the collect step lists it as failed.
                    let _ = std::fs::write(dir.join("failed.txt"), "interrupted by a termination signal (a cancelled task); submit it again");
                } else {
                    write_outputs(&results, root)?;
                }
                return Err(err);
            }
            Err(err) => {
                let text = format!("{err:#}");
                if launch.progress {
                    eprintln!("suite: {} failed: {text}", results.rows[i].name);
                }
                let _ = std::fs::write(dir.join("failed.txt"), &text);
                results.rows[i].error = Some(text);
            }
        }
        if !task_only {
            write_outputs(&results, root)?;
        }
    }
    if !task_only {
        progress.log(grid.len(), "");
        write_outputs(&results, root)?;
    }
    Ok(results)
}

/// The shared model settings, as the tables' header gives them.
pub(super) fn model_line(base: &ExperimentConfig) -> String {
    let m = &base.learner.model;
    let rule = match m.prediction {
        qhebb::PredictionRule::Coherence { kappa } => format!("coherence kappa {kappa}"),
        qhebb::PredictionRule::Plain => "plain C x".into(),
    };
    let defaults = qhebb::ModelParams::default();
    let working = m.k_out == defaults.k_out && m.steer_range == defaults.steer_range && m.gamma == defaults.gamma && m.q == defaults.q;
    let source = if working {
        "the project's working defaults, not values the thesis text gives"
    } else {
        "this suite's configuration; docs/protocol.md says how each choice was made"
    };
    format!(
        "K {} output channels over [{}, {}], {} input channels x {} features, gamma {}, q {}, prediction {rule} ({source}; \
         docs/learning-impl.md, \"Where every value comes from\"); auto-pilot {}",
        m.k_out, m.steer_range[0], m.steer_range[1], m.k_in, m.features, m.gamma, m.q, base.autopilot
    )
}

/// `suite.md`, `suite.json` and `suite-completed.png` from `results`.
pub fn write_outputs(results: &SuiteResults, root: &Path) -> Result<(), ExperimentError> {
    lab::experiment::write_atomic(&root.join("suite.md"), markdown(results).as_bytes())?;
    let json = serde_json::to_string_pretty(results)?;
    lab::experiment::write_atomic(&root.join("suite.json"), json.as_bytes())?;
    let p = root.join("suite-completed.png");
    completed_chart(results).save(&p).map_err(|e| lab::experiment::figures::fig_err(&p, e))
}
