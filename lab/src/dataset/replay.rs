//! `supervisor replay`: a recording fed back through the real vision and
//! learner processes. The `replay-source` node (its own crate,
//! `replay-source/`, over the recording library) takes sim-proc's place in
//! the pipeline (`RunSpec::binaries`): on each step command it publishes the
//! next recorded camera frame with its recorded state and auto-pilot
//! steering. The supervisor drives as many frames as the recording holds,
//! scores the learner's predictions against the auto-pilot's steering, and
//! a record node records the replay (`replayed.mcap` in its folder), whose
//! GIST features are compared with the recorded ones.

use std::path::{Path, PathBuf};
use std::time::Instant;

use qhebb::learner::LearnerConfig;
use qhebb::offline::{score, ErrorStats, EvalOptions};
use serde::Serialize;
use shm_schemas::Stage;

use super::node::NodeRecording;
use super::{read, DatasetError, RecordedFrame, RecordingMeta};
use runtime::config::{Mode, RunSpec};
use runtime::pipeline::{Flow, FrameRecord, Outcome, Pipeline};

/// The node that stands in for sim-proc.
pub const SOURCE_BINARY: &str = "replay-source";

/// The replay's own recording, in its folder.
pub const REPLAYED: &str = "replayed.mcap";

/// How the learner is set up for a replay.
#[derive(Debug, Clone)]
pub struct ReplaySpec {
    pub data: PathBuf,
    /// Learner configuration; its strategy trains online while the recording plays.
    pub learner: LearnerConfig,
    /// Start from this model, frozen (nothing is trained): scores a saved model.
    pub model: Option<PathBuf>,
    pub bin_dir: Option<PathBuf>,
    /// The replay's run folder: the learner's configuration for learner-proc goes here.
    pub out: PathBuf,
}

/// What a replay measured.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayResult {
    pub frames: u64,
    pub controlled: u64,
    pub misses: u64,
    pub trained: u64,
    /// The learner's prediction for each frame (before it trained on the
    /// frame) against the recorded auto-pilot steering.
    pub errors: ErrorStats,
    /// Frames whose replayed GIST features were compared with the recorded ones.
    pub gist_compared: u64,
    /// Largest absolute difference between replayed and recorded features.
    pub gist_max_abs_diff: f64,
    pub wall_s: f64,
    pub frames_per_s: f64,
    /// Damage of the recording, when only the frames before it were replayed.
    pub damage: Option<String>,
}

/// Replays `spec.data` through vision and learner.
pub fn replay(spec: &ReplaySpec) -> Result<ReplayResult, DatasetError> {
    let rec = read(&spec.data, false)?;
    // A model learner-proc cannot load is refused here, before anything is written.
    if let Some(m) = &spec.model {
        qhebb::QHebbModel::load(m).map_err(DatasetError::Model)?;
    }
    let data = std::path::absolute(&spec.data).map_err(|source| DatasetError::Io { path: spec.data.clone(), source })?;
    std::fs::create_dir_all(&spec.out).map_err(|source| DatasetError::Io { path: spec.out.clone(), source })?;
    let learner_toml = spec.out.join("learner.toml");
    let text = toml::to_string_pretty(&spec.learner)?;
    std::fs::write(&learner_toml, text).map_err(|source| DatasetError::Io { path: learner_toml.clone(), source })?;
    let mut run = RunSpec {
        mode: Mode::Lockstep,
        town: rec.meta.town.clone(),
        strategy: spec.learner.strategy.to_string(),
        learner_config: Some(learner_toml),
        bin_dir: spec.bin_dir.clone(),
        ..RunSpec::default()
    };
    run.binaries.insert(Stage::Sim, SOURCE_BINARY.into());
    run.child_args.insert(Stage::Sim, vec![format!("--data={}", data.display())]);
    if let Some(m) = &spec.model {
        run.child_args.insert(Stage::Learner, vec![format!("--model={}", m.display()), "--frozen".into()]);
    }
    let node = NodeRecording {
        out: spec.out.join(REPLAYED),
        town: rec.meta.town.clone(),
        weathers: rec.meta.weathers.clone(),
        pass: 0,
        first_index: 0,
        stride: 1,
        first_segment: None,
        person: false,
        start_unix_ns: RecordingMeta::now_unix_ns(),
        zstd: false,
    };
    run.recorder = Some(node.spec());
    let t0 = Instant::now();
    let mut pipeline = Pipeline::start(run)?;
    let n = rec.frames.len();
    let (mut predictions, mut labels) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut observer = |r: &FrameRecord| -> Flow {
        if let Outcome::Controlled(c) = r.outcome {
            predictions.push((c.has_prediction != 0).then_some(c.predicted));
            labels.push(c.label);
        }
        Flow::Continue
    };
    let driven = pipeline.drive(n as u64, &mut observer);
    let report = pipeline.finish();
    driven?;
    node.report()?;
    let wall_s = t0.elapsed().as_secs_f64();
    let (compared, max_diff) = gist_difference(&rec.frames, &read(&node.out, false)?.frames);
    Ok(ReplayResult {
        frames: n as u64,
        controlled: report.controlled,
        misses: report.misses,
        trained: report.trained_frames,
        errors: score(&predictions, &labels, EvalOptions::default().straight_band),
        gist_compared: compared,
        gist_max_abs_diff: max_diff,
        wall_s,
        frames_per_s: report.frames_per_s,
        damage: rec.damage.map(|d| d.to_string()),
    })
}

/// Frames compared, and the largest absolute difference between the
/// replayed frames' features and the recorded ones. A replayed frame is
/// the next recorded one with its segment, time and position (a frame the
/// replay's recorder skipped is not compared).
fn gist_difference(recorded: &[RecordedFrame], replayed: &[RecordedFrame]) -> (u64, f64) {
    let (mut compared, mut max_diff, mut cursor) = (0u64, 0.0f64, 0usize);
    for f in replayed {
        let (a, rest) = (&f.state, &recorded[cursor..]);
        let Some(at) = rest.iter().position(|r| (r.state.segment, r.state.sim_time_ns, r.state.x, r.state.y) == (a.segment, a.sim_time_ns, a.x, a.y)) else {
            continue;
        };
        let d = f.gist.iter().zip(&rest[at].gist).map(|(a, b)| f64::from((a - b).abs())).fold(0.0, f64::max);
        max_diff = max_diff.max(d);
        compared += 1;
        cursor += at + 1;
    }
    (compared, max_diff)
}

/// The default folder of a replay of `data` (a recording, or the run
/// folder that holds it): runs/replay-NAME.
pub fn default_dir(data: &Path) -> PathBuf {
    let name = if data.is_dir() { data.file_name() } else { data.file_stem() };
    let name = name.map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    crate::out_dir::default_dir(&format!("replay-{name}"))
}
