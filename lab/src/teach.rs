//! A person at the wheel (docs/teach.md): the real pipeline runs in real
//! time with the `manual` strategy, the viewer window (`viewer-proc`) is
//! started beside it, and the person's keys move the run: segments, pause,
//! save, quit. The learner is the durable learner of the experiments; the
//! model is saved on S and on exit. The supervisor's `teach` command parses
//! its arguments into a [`TeachSpec`] and prints the [`Taught`].

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use runtime::{Flow, FrameRecord, Mode, Outcome, Pipeline, RunSpec, SaveError, StartError, SuperviseError, ViewerSpec};
use shm_schemas::{action, Stage, Wheel};

use crate::dataset::node::NodeRecording;
use crate::dataset::{DatasetError, RecordingMeta, RECORDING};
use crate::out_dir::{self, OutDirError, RunKind};

/// Who drives first in a teach run.
pub const DRIVERS: [&str; 3] = ["person", "model", "autopilot"];

/// A teach run.
#[derive(Debug, Clone)]
pub struct TeachSpec {
    pub town: String,
    /// Who drives first: one of [`DRIVERS`].
    pub driver: String,
    /// Start paused on the first frame.
    pub paused: bool,
    pub weather: String,
    /// Go on teaching this saved model.
    pub model: Option<PathBuf>,
    /// The run folder (docs/outputs.md).
    pub out: PathBuf,
    /// Replace an earlier teach run in `out`.
    pub force: bool,
    /// Record the run in `out/recording.mcap`.
    pub record: bool,
    /// Stop after this many frames (default: when the person quits).
    pub frames: Option<u64>,
    pub period: Duration,
    pub bin_dir: Option<PathBuf>,
    /// Stream the run live to Foxglove on this address.
    pub foxglove: Option<String>,
}

/// What a finished recording of a taught run holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TeachRecording {
    pub path: std::path::PathBuf,
    pub frames: u64,
    /// Frames left out: no features in time, or the writer behind.
    pub dropped: u64,
}

/// What a teach run did.
#[derive(Debug)]
pub struct Taught {
    pub report: runtime::RunReport,
    /// The saved model.
    pub model: PathBuf,
    pub recorded: Option<TeachRecording>,
    /// The run ended on SIGINT or SIGTERM (the model is saved anyway).
    pub interrupted: bool,
}

/// Why a teach run did not start or did not end well.
#[derive(Debug, thiserror::Error)]
pub enum TeachError {
    #[error("unknown --driver {0:?}; valid: person, model, autopilot")]
    Driver(String),
    #[error(transparent)]
    Weather(#[from] sim::render::UnknownWeather),
    #[error(transparent)]
    Town(#[from] sim::town::TownError),
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    #[error("starting the pipeline: {0}")]
    Start(#[source] StartError),
    #[error("{0}")]
    Drive(#[source] SuperviseError),
    #[error("writing {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
    #[error("the recording: {0}")]
    Record(#[from] DatasetError),
    #[error("saving the model to {path}: {source}")]
    Save { path: PathBuf, source: SaveError },
    #[error("writing the run report: {0}")]
    Report(#[from] serde_json::Error),
}

/// What the person's keys asked since the last look.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Asked {
    save: bool,
    quit: bool,
    pause_toggles: u32,
    /// Segment moves: +1 next, -1 previous, 0 restart.
    segment: Option<i64>,
}

impl Asked {
    /// Adds what was asked later (the segment moves are acted on at once, in the drive).
    fn merge(&mut self, later: Asked) {
        self.save |= later.save;
        self.quit |= later.quit;
        self.pause_toggles += later.pause_toggles;
    }
}

/// The presses seen so far.
#[derive(Debug, Default)]
struct Presses([u32; action::COUNT]);

impl Presses {
    fn take(&mut self, w: &Wheel) -> Asked {
        let new = |i: usize| w.presses[i].saturating_sub(self.0[i]);
        let mut a = Asked { save: new(action::SAVE) > 0, quit: new(action::QUIT) > 0, pause_toggles: new(action::PAUSE), segment: None };
        let moves = i64::from(new(action::NEXT)) - i64::from(new(action::PREVIOUS));
        if moves != 0 {
            a.segment = Some(moves);
        } else if new(action::RESTART) > 0 || new(action::NEXT) > 0 {
            a.segment = Some(0);
        }
        self.0 = w.presses;
        a
    }
}

const JOURNAL_HEADER: &str = "frame,segment,driver,person,touched,autopilot,predicted,applied,label,trained,missed,x,y,heading,speed,weather";

fn journal_row(r: &FrameRecord) -> Option<String> {
    let info = r.info?;
    let (predicted, applied, label, trained, missed) = match r.outcome {
        Outcome::Controlled(c) => {
            let p = if c.has_prediction != 0 { c.predicted.to_string() } else { String::new() };
            (p, c.applied, c.label, c.trained, 0)
        }
        Outcome::Missed { .. } => (String::new(), info.autopilot, info.autopilot, 0, 1),
    };
    let driver = shm_schemas::driver::name(info.hands.driver);
    let s = info.state;
    Some(format!(
        "{},{},{driver},{},{},{},{predicted},{applied},{label},{trained},{missed},{},{},{},{},{}",
        r.frame_id, info.segment, info.hands.steer, info.hands.touched, info.autopilot, s.x, s.y, s.heading, s.speed, info.weather
    ))
}

/// Runs a teach session; the model is saved however the run ended, but for
/// a dead learner.
pub fn teach(a: &TeachSpec) -> Result<Taught, TeachError> {
    if !DRIVERS.contains(&a.driver.as_str()) {
        return Err(TeachError::Driver(a.driver.clone()));
    }
    // Bad names are refused here, with the valid ones, before any process starts.
    a.weather.parse::<sim::render::Weather>()?;
    sim::town::Town::from_spec(&a.town)?;
    let model = a.out.join("model.qhebb");
    let _claim = out_dir::claim(&a.out, RunKind::Teach, a.force)?;
    let state = a.out.join("learner-state");
    // What an earlier run left that this one might not write again.
    let _ = std::fs::remove_dir_all(&state);
    for f in ["report.json", RECORDING] {
        let _ = std::fs::remove_file(a.out.join(f));
    }
    let mut spec = RunSpec {
        mode: Mode::Realtime,
        town: a.town.clone(),
        strategy: "manual".into(),
        period: a.period,
        bin_dir: a.bin_dir.clone(),
        viewer: Some(ViewerSpec { driver: a.driver.clone(), paused: a.paused }),
        foxglove: a.foxglove.clone(),
        ..RunSpec::default()
    };
    spec.child_args.entry(Stage::Sim).or_default().push(format!("--weather={}", a.weather));
    let learner = spec.child_args.entry(Stage::Learner).or_default();
    learner.push(format!("--state-dir={}", state.display()));
    if let Some(m) = &a.model {
        learner.push(format!("--model={}", m.display()));
    }
    // The run's record node: every controlled frame, with the person at the
    // wheel; a frame its writer cannot take in time is dropped and counted.
    let recorder = a.record.then(|| NodeRecording {
        out: a.out.join(RECORDING),
        town: a.town.clone(),
        weathers: vec![a.weather.clone()],
        pass: 0,
        first_index: 0,
        stride: 1,
        first_segment: None,
        person: true,
        start_unix_ns: RecordingMeta::now_unix_ns(),
        zstd: false,
    });
    spec.recorder = recorder.as_ref().map(NodeRecording::spec);
    let mut pipeline = Pipeline::start(spec).map_err(TeachError::Start)?;
    let run = pipeline.run();
    eprintln!("supervisor: teach run {:x}; iox2: {}", run.run_id, run.iox2_command());
    eprintln!("supervisor: viewer-proc pid {}", pipeline.viewer_pid().unwrap_or(0));
    let journal_path = a.out.join("frames.csv");
    let write_err = |source| TeachError::Write { path: journal_path.clone(), source };
    let mut journal = std::io::BufWriter::new(std::fs::File::create(&journal_path).map_err(write_err)?);
    writeln!(journal, "{JOURNAL_HEADER}").map_err(write_err)?;
    let outcome = teach_loop(&mut pipeline, a, &model, &mut journal, &journal_path);
    let flushed = journal.flush().map_err(write_err);
    if let Err(e) = &outcome {
        eprintln!("supervisor: {}", shm_schemas::logging::chain(e));
    }
    let saved = pipeline.save_model(&model, Duration::from_secs(10));
    // Finishing the run finishes the record node's file.
    let report = pipeline.finish();
    let recorded = recorder.map(|r| r.report().map(|n| TeachRecording { path: r.out.clone(), frames: n.frames, dropped: n.skipped + n.dropped }));
    let report_path = a.out.join("report.json");
    let text = crate::provenance::stamped_json(&report)?;
    std::fs::write(&report_path, text).map_err(|source| TeachError::Write { path: report_path.clone(), source })?;
    let recorded = recorded.transpose()?;
    saved.map_err(|source| TeachError::Save { path: model.clone(), source })?;
    flushed?;
    let interrupted = match outcome {
        Ok(()) => false,
        Err(TeachError::Drive(SuperviseError::Interrupted)) => true,
        Err(e) => return Err(e),
    };
    Ok(Taught { report, model, recorded, interrupted })
}

/// Drives until the person quits (or `--frames`), pausing, saving and moving between segments as asked.
fn teach_loop(pipeline: &mut Pipeline, a: &TeachSpec, model: &Path, journal: &mut impl Write, journal_path: &Path) -> Result<(), TeachError> {
    let mut presses = Presses::default();
    let mut paused = a.paused;
    let limit = a.frames.unwrap_or(u64::MAX / 4);
    let segments = i64::from(pipeline.segments().max(1));
    let mut done = 0u64;
    // Paused from the start: the first frame is shown, then the car waits.
    let mut first = a.paused;
    // What the keys asked during the last drive, handled with what they ask now.
    let mut asked = Asked::default();
    loop {
        if pipeline.viewer_pid().is_none() {
            eprintln!("supervisor: the window is gone; saving and stopping");
            return Ok(());
        }
        if let Some(w) = pipeline.poll_wheel().map_err(TeachError::Drive)? {
            asked.merge(presses.take(&w));
        }
        paused ^= asked.pause_toggles % 2 == 1;
        // Quitting saves the model anyway (teach, after the loop).
        if asked.quit {
            return Ok(());
        }
        if asked.save {
            pipeline.save_model(model, Duration::from_secs(10)).map_err(|source| TeachError::Save { path: model.to_path_buf(), source })?;
            eprintln!("supervisor: saved {}", model.display());
        }
        asked = Asked::default();
        if done >= limit {
            return Ok(());
        }
        if paused && !first {
            std::thread::sleep(Duration::from_millis(20));
            continue;
        }
        let mut journal_error = None;
        let frames = if first { 1 } else { limit - done };
        first = false;
        pipeline
            .drive_on(frames, &mut |r: &FrameRecord| {
                done += 1;
                if let Some(row) = journal_row(r) {
                    if let Err(e) = writeln!(journal, "{row}") {
                        journal_error.get_or_insert(e);
                    }
                }
                // The window is gone: nobody is at the wheel.
                let Some(w) = &r.wheel else { return Flow::Stop };
                let now = presses.take(w);
                asked.merge(now);
                if asked.quit || asked.save || asked.pause_toggles > 0 {
                    return Flow::Stop;
                }
                match now.segment {
                    Some(m) => Flow::StartSegment((i64::from(r.segment) + m).rem_euclid(segments) as u32),
                    None => Flow::Continue,
                }
            })
            .map_err(TeachError::Drive)?;
        if let Some(source) = journal_error {
            return Err(TeachError::Write { path: journal_path.to_path_buf(), source });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presses_are_taken_once() {
        let mut p = Presses::default();
        let mut w = Wheel::new(1, 1);
        assert_eq!(p.take(&w), Asked::default());
        w.presses[action::NEXT] = 2;
        w.presses[action::SAVE] = 1;
        assert_eq!(p.take(&w), Asked { save: true, segment: Some(2), ..Asked::default() });
        assert_eq!(p.take(&w), Asked::default(), "the same counts again ask nothing");
        w.presses[action::RESTART] = 1;
        w.presses[action::PAUSE] = 3;
        assert_eq!(p.take(&w), Asked { pause_toggles: 3, segment: Some(0), ..Asked::default() });
    }
}
