//! `supervisor record`: drives the auto-pilot through the real pipeline in
//! lockstep, once per weather, and writes every n-th frame to a recording.
//! The frames and features are taken from shared memory by [`Tap`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use shm_schemas::Stage;

use super::tap::Tap;
use super::{DatasetError, RecordedFrame, RecordingMeta, RecordingWriter, SIM_HZ};
use crate::experiment::drive::{drive_segments, Sample};
use crate::experiment::MAX_FRAMES_PER_SEGMENT;
use runtime::config::{Mode, RunSpec};
use runtime::pipeline::Pipeline;

/// What to record.
#[derive(Debug, Clone)]
pub struct RecordSpec {
    pub town: String,
    /// One pass over the segments per weather.
    pub weathers: Vec<String>,
    /// Recorded frames per simulated second (a divisor of 20).
    pub hz: f64,
    pub out: PathBuf,
    /// Segments to drive (default: all of the town's).
    pub segments: Option<Vec<usize>>,
    /// Simulated frames after which a segment is cut short.
    pub max_frames_per_segment: u64,
    pub bin_dir: Option<PathBuf>,
    pub progress: bool,
    /// zstd-compressed chunks.
    pub zstd: bool,
}

impl RecordSpec {
    pub fn new(town: &str, weathers: Vec<String>, hz: f64, out: &Path) -> Self {
        Self {
            town: town.into(),
            weathers,
            hz,
            out: out.into(),
            segments: None,
            max_frames_per_segment: MAX_FRAMES_PER_SEGMENT,
            bin_dir: None,
            progress: false,
            zstd: false,
        }
    }

    /// Simulated frames per recorded frame: `20 / hz`, which must be whole.
    pub fn stride(&self) -> Result<u32, DatasetError> {
        let s = f64::from(SIM_HZ) / self.hz;
        if !(s.is_finite() && s >= 1.0 && (s - s.round()).abs() < 1e-9) {
            return Err(DatasetError::Rate { hz: self.hz });
        }
        Ok(s.round() as u32)
    }
}

/// One pass of a recording.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PassSummary {
    pub weather: String,
    pub simulated_frames: u64,
    pub recorded_frames: u64,
    /// Frames due for recording that had no features (missed deadlines).
    pub skipped_frames: u64,
    pub wall_s: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct RecordSummary {
    pub path: PathBuf,
    pub passes: Vec<PassSummary>,
    pub frames: u64,
    pub bytes: u64,
    pub wall_s: f64,
}

/// Records `spec` into `spec.out`.
pub fn record(spec: &RecordSpec) -> Result<RecordSummary, DatasetError> {
    let stride = spec.stride()?;
    if spec.weathers.is_empty() {
        return Err(DatasetError::NoWeather);
    }
    for w in &spec.weathers {
        w.parse::<sim::render::Weather>()?;
    }
    sim::town::Town::from_spec(&spec.town)?;
    let meta = RecordingMeta {
        town: spec.town.clone(),
        weathers: spec.weathers.clone(),
        stride,
        schema_version: shm_schemas::SCHEMA_VERSION,
        start_unix_ns: RecordingMeta::now_unix_ns(),
    };
    let t0 = Instant::now();
    let writer = RecordingWriter::with_options(&spec.out, &meta, super::writer::CHUNK_BYTES, spec.zstd)?;
    // PNG encoding and writing run beside the pipeline.
    let (tx, rx) = crossbeam::channel::bounded::<RecordedFrame>(8);
    let (passes, written) = std::thread::scope(|scope| {
        let handle = scope.spawn(move || -> Result<u64, DatasetError> {
            let mut writer = writer;
            for f in rx {
                writer.write(&f, None)?;
            }
            Ok(writer.finish()?)
        });
        let passes = drive_passes(spec, stride, &tx);
        drop(tx);
        let written = handle.join().unwrap_or(Err(DatasetError::WriterPanicked));
        (passes, written)
    });
    let passes = passes?;
    let frames = written?;
    let bytes = std::fs::metadata(&spec.out).map(|m| m.len()).unwrap_or(0);
    Ok(RecordSummary { path: spec.out.clone(), passes, frames, bytes, wall_s: t0.elapsed().as_secs_f64() })
}

fn drive_passes(spec: &RecordSpec, stride: u32, tx: &crossbeam::channel::Sender<RecordedFrame>) -> Result<Vec<PassSummary>, DatasetError> {
    let mut passes = Vec::new();
    let mut index = 0u64;
    for (pass, weather) in spec.weathers.iter().enumerate() {
        let t0 = Instant::now();
        let mut run =
            RunSpec { mode: Mode::Lockstep, town: spec.town.clone(), strategy: "autopilot".into(), bin_dir: spec.bin_dir.clone(), ..RunSpec::default() };
        run.child_args.insert(Stage::Sim, vec![format!("--weather={weather}")]);
        let mut pipeline = Pipeline::start(run)?;
        let tap = Tap::open(pipeline.run())?;
        let segments = spec.segments.clone().unwrap_or_else(|| (0..pipeline.segments() as usize).collect());
        if spec.progress {
            eprintln!("recording {} in {weather} weather ({} segments, every {stride}. frame)", spec.town, segments.len());
        }
        let (mut simulated, mut recorded, mut skipped) = (0u64, 0u64, 0u64);
        let mut failure: Option<DatasetError> = None;
        let mut on_frame = |s: &Sample| {
            let n = simulated;
            simulated += 1;
            let taken = match tap.take(s.frame_id) {
                Ok(t) => t,
                Err(e) => {
                    failure.get_or_insert(e);
                    None
                }
            };
            if n % u64::from(stride) != 0 || failure.is_some() {
                return;
            }
            let Some((frame, gist)) = taken else {
                // A missed deadline (or a restarting stage): the frame has no
                // features in time, so it is left out of the recording.
                tracing::warn!("frame {} has no features (deadline missed): not recorded", s.frame_id);
                skipped += 1;
                return;
            };
            let f = super::from_tap(index, pass as u32, weather, frame, gist);
            if tx.send(f).is_err() {
                failure.get_or_insert(DatasetError::WriterStopped);
                return;
            }
            index += 1;
            recorded += 1;
            if spec.progress && recorded % 200 == 0 {
                eprintln!("  {weather}: {recorded} frames recorded ({simulated} simulated)");
            }
        };
        drive_segments(&mut pipeline, &spec.town, &segments, 1, spec.max_frames_per_segment, &mut on_frame)?;
        drop(tap);
        pipeline.finish();
        if let Some(e) = failure {
            return Err(e);
        }
        passes.push(PassSummary {
            weather: weather.clone(),
            simulated_frames: simulated,
            recorded_frames: recorded,
            skipped_frames: skipped,
            wall_s: t0.elapsed().as_secs_f64(),
        });
    }
    Ok(passes)
}
