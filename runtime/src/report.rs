//! The summary of a run: accounting of every frame, misses, restarts,
//! rejections, latency; printed at the end and written as JSON.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};
use shm_schemas::{Header, Rejections};

use crate::config::Mode;
use crate::latency::SpanSummary;

/// A missed deadline.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MissEvent {
    pub frame_id: u64,
    /// The first stage that had not produced the frame by the deadline.
    pub stage: String,
    /// CLOCK_MONOTONIC ns of the deadline and of its detection.
    pub deadline_ns: u64,
    pub detected_ns: u64,
    /// The set spans (microseconds) of the frame's control when it came in
    /// after all (counted as late and discarded): where the missed frame's
    /// time went. Absent if it never came.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_spans_us: Option<BTreeMap<String, f64>>,
    /// That control's header, for the trace of a profile (not in the JSON).
    #[serde(skip)]
    pub late_control: Option<Header>,
}

/// What cleanup found and removed.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct CleanupReport {
    /// Dead nodes whose stale resources were removed during and after the run.
    pub dead_nodes_cleaned: u64,
    /// Files of the run's prefix still in /dev/shm after the nodes were gone (removed).
    pub shm_files_swept: usize,
    /// Files of the run's prefix in /dev/shm after cleanup (must be 0).
    pub shm_files_left: usize,
    /// Whether the run's iceoryx2 root is gone.
    pub root_removed: bool,
    /// Children that had to be killed at shutdown.
    pub killed_at_stop: Vec<String>,
}

/// The report of one run (`--json`); the end-to-end tests read it back as
/// this type, so a renamed or missing field fails them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunReport {
    pub run_id: String,
    pub mode: Mode,
    pub town: String,
    pub strategy: String,
    pub frames_requested: u64,
    /// Frames whose outcome (control in time or miss) is known.
    pub frames_accounted: u64,
    pub controlled: u64,
    /// Missed deadlines; each applied the fallback control.
    pub misses: u64,
    pub misses_by_stage: BTreeMap<String, u64>,
    /// Controls that arrived after their deadline (discarded).
    pub late_controls: u64,
    /// Features re-delivered to a restarted learner (durability.md).
    pub redelivered: u64,
    pub restarts: BTreeMap<String, usize>,
    /// Children killed because they were hung.
    pub hang_kills: BTreeMap<String, u64>,
    /// Messages the children refused (NaN / foreign header), by the stage
    /// that refused them, summed over its incarnations.
    pub rejected: BTreeMap<String, Rejections>,
    /// Messages the supervisor itself refused, by topic (`status`, `frame`,
    /// `features`, `control`): a refused message names no trustworthy sender.
    pub refused: BTreeMap<String, Rejections>,
    pub trained_frames: u64,
    pub segments_started: u64,
    /// The adapter sim-proc rendered with, as it reported it (frames, and
    /// so learning results, depend on it).
    pub render_adapter: String,
    pub wall_s: f64,
    pub frames_per_s: f64,
    pub latency_us: BTreeMap<String, SpanSummary>,
    pub miss_events: Vec<MissEvent>,
    /// One char per frame id: `c` control in time, `m` miss (fallback).
    pub outcomes: String,
    pub interrupted: bool,
    pub cleanup: CleanupReport,
}

impl fmt::Display for RunReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "run {} ({:?}, town {}, strategy {})", self.run_id, self.mode, self.town, self.strategy)?;
        writeln!(
            f,
            "frames {}/{} accounted: {} controlled, {} missed (fallback), {} late; {:.1} frames/s over {:.1} s",
            self.frames_accounted, self.frames_requested, self.controlled, self.misses, self.late_controls, self.frames_per_s, self.wall_s
        )?;
        writeln!(f, "misses by stage {:?}; restarts {:?}; hang kills {:?}", self.misses_by_stage, self.restarts, self.hang_kills)?;
        for (topic, r) in self.refused.iter().filter(|(_, r)| r.foreign > 0) {
            writeln!(f, "{} {topic} messages refused: not from a process this supervisor started (docs/runtime.md, \"Trust\")", r.foreign)?;
        }
        for (stage, r) in self.rejected.iter().filter(|(_, r)| r.foreign > 0) {
            writeln!(f, "{} messages refused by {stage}: not from a process this supervisor started", r.foreign)?;
        }
        writeln!(
            f,
            "rejected {:?}; refused by the supervisor {:?}; trained {} frames; segments started {}",
            self.rejected, self.refused, self.trained_frames, self.segments_started
        )?;
        writeln!(f, "render adapter: {}", self.render_adapter)?;
        writeln!(f, "{:<18}{:>8}{:>10}{:>10}{:>10}{:>10}{:>10}", "latency (us)", "count", "mean", "p50", "p90", "p99", "max")?;
        for (name, s) in &self.latency_us {
            writeln!(f, "{:<18}{:>8}{:>10.1}{:>10.1}{:>10.1}{:>10.1}{:>10.1}", name, s.count, s.mean_us, s.p50_us, s.p90_us, s.p99_us, s.max_us)?;
        }
        write!(
            f,
            "cleanup: {} dead nodes cleaned, {} shm files swept, {} left, root removed: {}",
            self.cleanup.dead_nodes_cleaned, self.cleanup.shm_files_swept, self.cleanup.shm_files_left, self.cleanup.root_removed
        )
    }
}
