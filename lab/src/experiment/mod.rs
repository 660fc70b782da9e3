//! Online-learning experiments (thesis 4.3 to 4.5): train a model online
//! with a strategy through the full pipeline in lockstep, freeze it, test it
//! on unseen towns, compute the metrics and write the report.

pub mod config;
pub mod drive;
pub mod figures;
pub mod protocol;
pub mod reference;
pub mod report;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;
use shm_schemas::Stage;

use crate::metrics::{town_metrics, TownMetrics};
use config::ExperimentConfig;
use drive::{drive_segments, Sample, TownDrive};
use runtime::config::{Mode, RunSpec};
use runtime::pipeline::Pipeline;
use runtime::{SaveError, StartError, SuperviseError};

/// Frames a segment may take before the experiment gives up on it (the sim's
/// own time-out normally ends it first).
pub const MAX_FRAMES_PER_SEGMENT: u64 = 4000;

/// Why an experiment failed.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Config(#[from] config::ConfigError),
    #[error("starting the pipeline: {0}")]
    Start(#[from] StartError),
    #[error("driving: {0}")]
    Drive(#[from] SuperviseError),
    #[error("saving the model: {0}")]
    Save(#[from] SaveError),
    #[error("{what} {path}: {source}")]
    Io { what: &'static str, path: String, source: std::io::Error },
    #[error("model file {path}: {message}")]
    Model { path: String, message: String },
    #[error(transparent)]
    OutDir(#[from] crate::out_dir::OutDirError),
    #[error("the auto-pilot's reference drive on {town}: {source}")]
    Autopilot { town: String, source: sim::world::SimError },
    #[error("no method or family `{0}` in the grid (suite.md lists the labels)")]
    UnknownMethod(String),
    #[error("`{name}` is not a training set of a suite ({valid})")]
    UnknownSet { name: String, valid: String },
    #[error("training set `{0}` is named twice")]
    DuplicateSet(String),
    #[error("task {task} is outside the grid's {len} experiments (0..={})", len.saturating_sub(1))]
    TaskOutOfRange { task: usize, len: usize },
    #[error(transparent)]
    Protocol(#[from] protocol::ProtocolError),
    #[error("writing JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("reading {path}: {source}")]
    BadJson { path: String, source: serde_json::Error },
    #[error("writing the learner configuration: {0}")]
    Toml(#[from] toml::ser::Error),
    #[error("figure {path}: {source}")]
    Figure { path: String, source: Box<dyn std::error::Error + Send + Sync> },
}

pub fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> ExperimentError + 'a {
    move |source| ExperimentError::Io { what, path: path.display().to_string(), source }
}

/// Where the child binaries are, whether to print progress, whether to replace a run.
#[derive(Debug, Clone, Default)]
pub struct Launch {
    pub bin_dir: Option<PathBuf>,
    /// Print progress on stderr.
    pub progress: bool,
    /// Replace an earlier run in the run folder (`--force`; a suite
    /// decides itself what to rerun). Without it such a folder is refused.
    pub replace: bool,
}

/// The training half's result.
#[derive(Debug, Clone, Serialize)]
pub struct TrainResult {
    pub towns: Vec<TownDrive>,
    pub frames: u64,
    pub trained: u64,
    pub takeovers: u64,
    pub misses: u64,
    pub wall_s: f64,
    pub model: PathBuf,
}

/// One test town's result.
#[derive(Debug, Clone, Serialize)]
pub struct TestTown {
    pub drive: TownDrive,
    pub metrics: Option<TownMetrics>,
}

/// The test half's result.
#[derive(Debug, Clone, Serialize)]
pub struct TestResult {
    pub towns: Vec<TestTown>,
    pub wall_s: f64,
}

/// Where a pipeline drives: town, weather, start-pose jitter seed and bounds.
struct Drive<'a> {
    town: &'a str,
    weather: &'a str,
    start_jitter: u64,
    start_offset: sim::world::StartOffset,
}

/// How long an experiment's lockstep frame may take before the fallback (the
/// auto-pilot) steers it, and how long a stage may sit on its input before
/// it is killed as hung. An experiment's result must not depend on the
/// machine's load: a pipeline takes tens of milliseconds a frame alone, but
/// seconds when it is starved (niced beside three other pipelines on two
/// cores), and with the runtime's defaults (1 s, 2 s) such a run gave the
/// auto-pilot hundreds of its frames. Any miss that remains is in the summary
/// and in suite.md.
pub const LOCKSTEP_DEADLINE: Duration = Duration::from_secs(30);
/// See [`LOCKSTEP_DEADLINE`].
pub const HANG_TIMEOUT: Duration = Duration::from_secs(20);

fn run_spec(cfg: &ExperimentConfig, drive: Drive<'_>, learner_config: &Path, launch: &Launch, learner_args: Vec<String>) -> RunSpec {
    let mut spec = RunSpec {
        mode: Mode::Lockstep,
        lockstep_deadline: LOCKSTEP_DEADLINE,
        hang_timeout: HANG_TIMEOUT,
        town: drive.town.to_string(),
        // Only a label here: learner-proc reads the strategy from `learner_config`.
        strategy: cfg.learner.strategy.to_string(),
        learner_config: Some(learner_config.to_path_buf()),
        bin_dir: launch.bin_dir.clone(),
        ..RunSpec::default()
    };
    let mut sim = vec![format!("--weather={}", drive.weather), format!("--autopilot={}", cfg.autopilot)];
    if drive.start_jitter != 0 {
        sim.push(format!("--start-jitter={}", drive.start_jitter));
        if drive.start_offset != sim::world::StartOffset::default() {
            sim.push(format!("--start-offset-m={}", drive.start_offset.lateral_m));
            sim.push(format!("--start-offset-deg={}", drive.start_offset.yaw_deg));
        }
    }
    spec.child_args.insert(Stage::Sim, sim);
    spec.child_args.insert(Stage::Learner, learner_args);
    spec
}

/// Writes the learner's configuration where learner-proc reads it.
fn write_learner_config(cfg: &ExperimentConfig, dir: &Path) -> Result<PathBuf, ExperimentError> {
    let path = dir.join("learner.toml");
    let text = config::to_toml(&cfg.learner)?;
    std::fs::write(&path, text).map_err(io("writing", &path))?;
    Ok(path)
}

fn progress_printer(enabled: bool, label: String) -> impl FnMut(&Sample) {
    let mut n = 0u64;
    let mut trained = 0u64;
    move |s: &Sample| {
        n += 1;
        trained += u64::from(s.trained);
        if enabled && n.is_multiple_of(200) {
            eprintln!("  {label}: {n} frames, {trained} trained");
        }
    }
}

/// Trains online over the configured training set; the model ends in
/// `dir/model.qhebb`. Consecutive passes over one town share one pipeline;
/// the model is carried from town to town through its file.
pub fn train(cfg: &ExperimentConfig, dir: &Path, launch: &Launch) -> Result<TrainResult, ExperimentError> {
    let t0 = Instant::now();
    let learner_toml = write_learner_config(cfg, dir)?;
    let model = dir.join("model.qhebb");
    let _ = std::fs::remove_file(&model);
    // Between towns the model lives under another name, so a training
    // killed in its second town leaves no `model.qhebb` that looks trained.
    let partial = dir.join("model.partial.qhebb");
    let _ = std::fs::remove_file(&partial);
    let mut towns = Vec::new();
    for (i, pass) in cfg.train.set.0.iter().enumerate() {
        let mut args = Vec::new();
        if partial.exists() {
            args.push(format!("--model={}", partial.display()));
        }
        // A learner restarted mid-training recovers every acknowledged
        // update from its write-ahead log (docs/durability.md); one state
        // folder per pipeline, as a folder belongs to one run.
        let state = dir.join("learner-state").join(format!("{i}-{}", pass.town.replace(':', "-")));
        let _ = std::fs::remove_dir_all(&state);
        args.push(format!("--state-dir={}", state.display()));
        let drive = Drive { town: &pass.town, weather: &cfg.train.weather, start_jitter: cfg.train.start_jitter, start_offset: cfg.train.start_offset };
        let spec = run_spec(cfg, drive, &learner_toml, launch, args);
        let mut pipeline = Pipeline::start(spec)?;
        let mut segments = pass.segment_list(pipeline.segments() as usize);
        segments.truncate(cfg.train.segments.unwrap_or(usize::MAX));
        if launch.progress {
            eprintln!("training on {} ({} segments x {})", pass.town, segments.len(), pass.repeats);
        }
        let mut progress = progress_printer(launch.progress, format!("train {}", pass.town));
        let drives = drive_segments(&mut pipeline, &pass.town, &segments, pass.repeats, MAX_FRAMES_PER_SEGMENT, &mut progress)?;
        pipeline.save_model(&partial, Duration::from_secs(30))?;
        let run = pipeline.finish();
        towns.push(TownDrive { town: pass.town.clone(), segments: drives, run });
    }
    std::fs::rename(&partial, &model).map_err(io("renaming the trained model to", &model))?;
    let samples = || towns.iter().flat_map(|t| t.segments.iter()).flat_map(|s| s.samples.iter());
    Ok(TrainResult {
        frames: samples().count() as u64,
        trained: samples().filter(|s| s.trained).count() as u64,
        takeovers: towns.iter().flat_map(|t| t.segments.iter()).map(|s| s.takeovers() as u64).sum(),
        misses: towns.iter().map(|t| t.run.misses).sum(),
        wall_s: t0.elapsed().as_secs_f64(),
        model,
        towns,
    })
}

/// Tests the frozen model in `model` on every segment of each test town.
pub fn test(cfg: &ExperimentConfig, model: &Path, dir: &Path, launch: &Launch) -> Result<TestResult, ExperimentError> {
    let t0 = Instant::now();
    if !model.exists() {
        return Err(ExperimentError::Model { path: model.display().to_string(), message: "no such file".into() });
    }
    qhebb::QHebbModel::load(model).map_err(|e| ExperimentError::Model { path: model.display().to_string(), message: e.to_string() })?;
    let learner_toml = write_learner_config(cfg, dir)?;
    let mut towns = Vec::new();
    for town in &cfg.test.towns {
        let args = vec![format!("--model={}", model.display()), "--frozen".to_string()];
        let spec = run_spec(cfg, Drive { town, weather: &cfg.test.weather, start_jitter: 0, start_offset: Default::default() }, &learner_toml, launch, args);
        let mut pipeline = Pipeline::start(spec)?;
        let count = pipeline.segments() as usize;
        let segments: Vec<usize> = (0..cfg.test.segments.map_or(count, |n| n.min(count))).collect();
        if launch.progress {
            eprintln!("testing on {town} ({} segments)", segments.len());
        }
        let mut progress = progress_printer(launch.progress, format!("test {town}"));
        let drives = drive_segments(&mut pipeline, town, &segments, 1, MAX_FRAMES_PER_SEGMENT, &mut progress)?;
        let run = pipeline.finish();
        let t = sim::town::Town::from_spec(town).map_err(|e| config::ConfigError::Town { spec: town.clone(), message: e.to_string() })?;
        let t = std::sync::Arc::new(t);
        let world = cfg.autopilot.world();
        let mut traces = Vec::with_capacity(drives.len());
        for d in &drives {
            // The thesis' reference: the auto-pilot's own driven positions on the same segment.
            let mut driven = Vec::new();
            sim::drive::drive_segment(std::sync::Arc::clone(&t), d.segment, &world, |o| driven.push([o.state.pose.x, o.state.pose.y]))
                .map_err(|source| ExperimentError::Autopilot { town: town.clone(), source })?;
            traces.push(d.trace(&t.segments[d.segment].route, driven));
        }
        towns.push(TestTown { metrics: town_metrics(&traces), drive: TownDrive { town: town.clone(), segments: drives, run } });
    }
    Ok(TestResult { towns, wall_s: t0.elapsed().as_secs_f64() })
}

/// The run folder for `cfg` under `root`.
pub fn run_dir(cfg: &ExperimentConfig, root: &Path) -> PathBuf {
    root.join(cfg.name.clone().unwrap_or_else(|| cfg.default_name()))
}

/// Files a finished run leaves; a new run over the folder removes them
/// first, so nothing of an earlier run looks like this run's result.
pub const RESULT_FILES: [&str; 3] = ["summary.json", "report.md", "report.json"];

/// Creates the run folder, takes its lock (held until the returned guard
/// drops), removes an earlier run's results and writes the configuration.
pub fn prepare_dir(cfg: &ExperimentConfig, dir: &Path, replace: bool) -> Result<crate::folder_lock::FolderLock, ExperimentError> {
    let guard = crate::out_dir::claim_locked(dir, crate::out_dir::RunKind::Experiment, replace)?;
    // The marker of a finished run goes first.
    for f in RESULT_FILES.iter().chain(["failed.txt"].iter()) {
        let p = dir.join(f);
        match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io("removing", &p)(e)),
            _ => {}
        }
    }
    let path = dir.join("run.toml");
    write_atomic(&path, cfg.to_toml().as_bytes())?;
    Ok(guard)
}

/// Writes `path` through a temporary file and a rename, so a reader (or a
/// kill) sees the old file or the whole new one, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    // One temporary name per process: two writers (tasks of one suite)
    // never write into each other's file.
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let tmp = path.with_extension(format!("{ext}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io("writing", &tmp))?;
    std::fs::rename(&tmp, path).map_err(io("renaming into", path))
}

/// Trains, tests, and writes the report into `dir`.
pub fn run(cfg: &ExperimentConfig, dir: &Path, launch: &Launch) -> Result<report::Report, ExperimentError> {
    let _lock = prepare_dir(cfg, dir, launch.replace)?;
    let train = train(cfg, dir, launch)?;
    let test = test(cfg, &train.model, dir, launch)?;
    write_report(cfg, Some(train), test, dir)
}

/// Builds the report of a finished experiment and writes it, with its
/// figures, into `dir`.
pub fn write_report(cfg: &ExperimentConfig, train: Option<TrainResult>, test: TestResult, dir: &Path) -> Result<report::Report, ExperimentError> {
    let report = report::Report::new(cfg, train, test);
    // Figures first: `summary.json`, the marker of a finished run, is last.
    figures::write_all(&report, cfg, dir)?;
    report.write(dir)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rerun over a finished folder removes the old results before it
    /// starts, so an interrupted rerun never looks finished.
    #[test]
    fn a_new_run_removes_the_old_results_first() {
        let dir = tempfile::tempdir().unwrap();
        for f in RESULT_FILES.iter().chain(["failed.txt", "keep.png"].iter()) {
            std::fs::write(dir.path().join(f), "old").unwrap();
        }
        let cfg = ExperimentConfig::default();
        // An earlier run's folder is refused unless replacing is asked for.
        std::fs::write(dir.path().join("run.toml"), "old").unwrap();
        assert!(matches!(prepare_dir(&cfg, dir.path(), false), Err(ExperimentError::OutDir(crate::out_dir::OutDirError::Earlier { .. }))));
        assert!(dir.path().join("summary.json").exists(), "a refused run removes nothing");
        let lock = prepare_dir(&cfg, dir.path(), true).unwrap();
        for f in RESULT_FILES.iter().chain(["failed.txt"].iter()) {
            assert!(!dir.path().join(f).exists(), "{f} survived");
        }
        let written = ExperimentConfig::load(&dir.path().join("run.toml")).unwrap();
        assert_eq!(written, cfg);
        assert!(matches!(
            prepare_dir(&cfg, dir.path(), true),
            Err(ExperimentError::OutDir(crate::out_dir::OutDirError::Lock(crate::folder_lock::LockError::InUse { .. })))
        ));
        drop(lock);
        let fresh = tempfile::tempdir().unwrap();
        drop(prepare_dir(&cfg, &fresh.path().join("new"), false).unwrap());
    }
}
