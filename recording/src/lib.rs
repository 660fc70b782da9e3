//! The recording format (docs/datasets.md): what the pipeline saw, frame by
//! frame (camera image, GIST features, the auto-pilot's steering, the
//! vehicle state and pose, a person's wheel), in MCAP with one schema per
//! channel so that Foxglove and the official readers open it; written in
//! CRC-checked chunks and read back record by record, so that a truncated
//! or corrupt file gives an error that says where and keeps the frames
//! before it. The camera, the car's pose, the town and the trail are in
//! Foxglove's own protobuf schemas, the ones the live bridge serves
//! ([`foxglove`]). No pipeline, no IPC: the lab's record and replay drive it.

pub mod foxglove;
pub mod lengths;
pub mod proto;
pub mod reader;
pub mod schema;
pub mod writer;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use shm_schemas::{FrameInfo, VehicleState};

pub use reader::{read, Damage, FrameStream, Recording};
pub use writer::{concatenate, RecordingWriter};

use schema::{StateMsg, SteeringMsg};

/// The recording's file in a run folder (`record --out DIR`, `teach --record`).
pub const RECORDING: &str = "recording.mcap";

/// A recording named by its file or by the run folder that holds it.
pub fn recording_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join(RECORDING)
    } else {
        p.to_path_buf()
    }
}

/// Simulated frame rate of the pipeline (one step = 50 ms).
pub const SIM_HZ: u32 = 20;

/// What a recording holds, stored in its `qhebb.recording` metadata record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingMeta {
    pub town: String,
    /// One pass per weather, in this order.
    pub weathers: Vec<String>,
    /// Every `stride`-th simulated frame is recorded: `SIM_HZ / stride` Hz.
    pub stride: u32,
    pub schema_version: u32,
    /// Wall-clock time of the first recorded frame (ns since the Unix
    /// epoch): the log times are real times, so that tools show when a drive
    /// was recorded. 0 in recordings made before it was stored.
    pub start_unix_ns: u64,
}

impl RecordingMeta {
    /// Recorded frames per simulated second.
    pub fn hz(&self) -> f64 {
        f64::from(SIM_HZ) / f64::from(self.stride.max(1))
    }

    /// Log time of recorded frame `index` (ns): recorded frames are
    /// `stride` simulated steps apart.
    pub fn log_time_ns(&self, index: u64) -> u64 {
        self.start_unix_ns + index * u64::from(self.stride.max(1)) * 1_000_000_000 / u64::from(SIM_HZ)
    }

    /// Now, in ns since the Unix epoch (for [`RecordingMeta::start_unix_ns`]).
    pub fn now_unix_ns() -> u64 {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
    }

    pub(crate) fn to_map(&self) -> std::collections::BTreeMap<String, String> {
        [
            ("town", self.town.clone()),
            ("weathers", self.weathers.join(",")),
            ("stride", self.stride.to_string()),
            ("hz", format!("{}", self.hz())),
            ("sim_hz", SIM_HZ.to_string()),
            ("schema_version", self.schema_version.to_string()),
            ("start_unix_ns", self.start_unix_ns.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    pub(crate) fn from_map(m: &std::collections::BTreeMap<String, String>) -> Option<Self> {
        Some(Self {
            town: m.get("town")?.clone(),
            weathers: m.get("weathers")?.split(',').filter(|s| !s.is_empty()).map(String::from).collect(),
            stride: m.get("stride")?.parse().ok()?,
            schema_version: m.get("schema_version")?.parse().ok()?,
            start_unix_ns: m.get("start_unix_ns").map_or(Some(0), |v| v.parse().ok())?,
        })
    }
}

/// One recorded frame, complete (all four channels).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedFrame {
    pub state: StateMsg,
    pub steering: SteeringMsg,
    pub gist: Vec<f32>,
    /// RGB pixels, row-major (`FRAME_BYTES`); `None` when read without images.
    pub image: Option<Vec<u8>>,
}

impl RecordedFrame {
    /// Frame `index` of pass `pass` (in `weather`), as the simulator
    /// published it: the label is the auto-pilot's steering of the frame.
    pub fn new(index: u64, pass: u32, weather: &str, sim_time_ns: u64, info: &FrameInfo, pixels: Vec<u8>, gist: Vec<f32>) -> Self {
        Self {
            state: StateMsg::new(index, pass, weather, sim_time_ns, info),
            steering: SteeringMsg { frame: index, autopilot: info.autopilot, applied: info.applied, applied_source: info.applied_source },
            gist,
            image: Some(pixels),
        }
    }

    /// Recorded frame index (0-based over the whole recording).
    pub fn index(&self) -> u64 {
        self.state.frame
    }

    /// The frame's information as the simulator published it; `weather` is
    /// the index of [`RecordedFrame::weather`] in the simulator's list
    /// (the format knows the names only).
    pub fn info(&self, weather: u32) -> FrameInfo {
        let s = &self.state;
        FrameInfo {
            state: VehicleState { x: s.x, y: s.y, heading: s.heading, speed: s.speed, lateral_offset: s.lateral_offset, progress: s.progress },
            autopilot: self.steering.autopilot,
            applied: self.steering.applied,
            applied_source: self.steering.applied_source,
            segment: s.segment,
            events: s.events,
            weather,
            // Recordings are auto-pilot drives: nobody at the wheel.
            hands: Default::default(),
        }
    }

    /// The weather the frame was recorded in, by name.
    pub fn weather(&self) -> &str {
        &self.state.weather
    }
}

/// What the record node wrote (its `--summary`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NodeReport {
    /// Frames in the file.
    pub frames: u64,
    /// Frames due that had no features (or, taught, no frame) in time.
    pub skipped: u64,
    /// Frames the writer could not take in time (`--lossy`).
    pub dropped: u64,
    /// The recorded index a next pass starts at.
    pub next_index: u64,
}

/// Why a recording cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not an MCAP file (no MCAP magic at byte 0)")]
    NotMcap { path: PathBuf },
    #[error("{path}: no `{}` metadata record before the first frame: not a qhebb recording", schema::METADATA_NAME)]
    NoMetadata { path: PathBuf },
    #[error("{path}: {damage}; nothing usable before it")]
    Unusable { path: PathBuf, damage: Damage },
    #[error("{path}: {damage}")]
    Damaged { path: PathBuf, damage: Damage },
    #[error("{path}: no complete frame")]
    Empty { path: PathBuf },
    #[error("writing {path}: {source}")]
    Write { path: PathBuf, source: mcap::McapError },
    #[error("writing {path}: encoding a message: {source}")]
    Encode { path: PathBuf, source: serde_json::Error },
    #[error("frame {0} has no image to write")]
    NoImage(u64),
    #[error("more than 2^32 frames in one recording")]
    TooManyFrames,
    #[error("a frame image of {got} bytes, a frame has {}", shm_schemas::FRAME_BYTES)]
    FrameSize { got: usize },
    #[error("encoding a frame image: {0}")]
    Image(#[from] image::ImageError),
    #[error("the recording's town: {0}")]
    Town(#[from] sim::town::TownError),
}
