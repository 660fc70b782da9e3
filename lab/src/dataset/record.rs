//! `supervisor record`: drives the auto-pilot through the real pipeline in
//! lockstep, once per weather, and writes every n-th frame to a recording.
//! The run's record node (`record-node`) takes the frames and features
//! from shared memory and writes them ([`super::node`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use shm_schemas::Stage;

use super::node::{part_path, NodeRecording};
use super::{DatasetError, RecordingMeta, SIM_HZ};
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

/// Records `spec` into `spec.out`: one pipeline per weather, each with a
/// record node; several passes are written apart and joined.
pub fn record(spec: &RecordSpec) -> Result<RecordSummary, DatasetError> {
    let stride = spec.stride()?;
    if spec.weathers.is_empty() {
        return Err(DatasetError::NoWeather);
    }
    for w in &spec.weathers {
        w.parse::<sim::render::Weather>()?;
    }
    let town = sim::town::Town::from_spec(&spec.town)?;
    let segments = spec.segments.clone().unwrap_or_else(|| (0..town.segments.len()).collect());
    let meta = RecordingMeta {
        town: spec.town.clone(),
        weathers: spec.weathers.clone(),
        stride,
        schema_version: shm_schemas::SCHEMA_VERSION,
        start_unix_ns: RecordingMeta::now_unix_ns(),
    };
    let t0 = Instant::now();
    let parts: Vec<PathBuf> =
        if spec.weathers.len() == 1 { vec![spec.out.clone()] } else { (0..spec.weathers.len()).map(|p| part_path(&spec.out, p)).collect() };
    let passes = drive_passes(spec, &meta, &segments, &parts);
    let joined = if parts.len() > 1 {
        let joined = passes.is_ok().then(|| super::concatenate(&parts, &spec.out, &meta, spec.zstd));
        for part in &parts {
            let _ = std::fs::remove_file(part);
        }
        joined
    } else {
        None
    };
    let passes = passes?;
    let frames = match joined {
        Some(frames) => frames?,
        None => passes.iter().map(|p| p.recorded_frames).sum(),
    };
    let bytes = std::fs::metadata(&spec.out).map(|m| m.len()).unwrap_or(0);
    Ok(RecordSummary { path: spec.out.clone(), passes, frames, bytes, wall_s: t0.elapsed().as_secs_f64() })
}

fn drive_passes(spec: &RecordSpec, meta: &RecordingMeta, segments: &[usize], parts: &[PathBuf]) -> Result<Vec<PassSummary>, DatasetError> {
    let mut passes = Vec::new();
    let mut index = 0u64;
    for ((pass, weather), part) in spec.weathers.iter().enumerate().zip(parts) {
        let t0 = Instant::now();
        let mut run =
            RunSpec { mode: Mode::Lockstep, town: spec.town.clone(), strategy: "autopilot".into(), bin_dir: spec.bin_dir.clone(), ..RunSpec::default() };
        run.child_args.insert(Stage::Sim, vec![format!("--weather={weather}")]);
        let node = NodeRecording {
            out: part.clone(),
            town: spec.town.clone(),
            weathers: meta.weathers.clone(),
            pass: pass as u32,
            first_index: index,
            stride: meta.stride,
            first_segment: segments.first().map(|&s| s as u32),
            person: false,
            start_unix_ns: meta.start_unix_ns,
            zstd: spec.zstd,
        };
        run.recorder = Some(node.spec());
        let mut pipeline = Pipeline::start(run)?;
        if spec.progress {
            eprintln!("recording {} in {weather} weather ({} segments, every {}. frame)", spec.town, segments.len(), meta.stride);
        }
        let mut simulated = 0u64;
        let mut on_frame = |_: &Sample| {
            simulated += 1;
            if spec.progress && simulated.is_multiple_of(1000) {
                eprintln!("  {weather}: {simulated} frames simulated");
            }
        };
        let driven = drive_segments(&mut pipeline, &spec.town, segments, 1, spec.max_frames_per_segment, &mut on_frame);
        pipeline.finish();
        driven?;
        let written = node.report()?;
        index = written.next_index;
        passes.push(PassSummary {
            weather: weather.clone(),
            simulated_frames: simulated,
            recorded_frames: written.frames,
            skipped_frames: written.skipped,
            wall_s: t0.elapsed().as_secs_f64(),
        });
    }
    Ok(passes)
}
