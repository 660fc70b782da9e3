//! The JSON report of a soak (`soak.json`): the faults injected and their
//! recovery, the resource samples and the growth verdicts, around the run's
//! own [`RunReport`]. The lab's soak driver writes it; the end-to-end tests
//! read it back as these types.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use shm_schemas::Stage;

use runtime::RunReport;

/// How a child was faulted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultKind {
    /// SIGKILL.
    Kill,
    /// SIGSTOP, then SIGCONT after `paused_ms`.
    Stop,
}

impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FaultKind::Kill => "kill",
            FaultKind::Stop => "stop",
        })
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Fault {
    /// Seconds since the soak started.
    pub at_s: f64,
    pub stage: Stage,
    pub kind: FaultKind,
    pub pid: u32,
    pub paused_ms: Option<f64>,
    /// Fault to the arrival of the first control of a frame stepped after it.
    pub recovery_ms: Option<f64>,
    /// CLOCK_MONOTONIC ns of the fault (not in the JSON).
    #[serde(skip)]
    pub at_ns: u64,
}

/// A node binary started beside the run with the run's id and root, as a
/// careless neighbour would (docs/runtime.md, "Trust"): without the key, or
/// with a key of its own.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Impostor {
    /// Seconds since the soak started.
    pub at_s: f64,
    /// The kind of node it is (its binary).
    pub stage: Stage,
    pub pid: u32,
    /// Given a key of its own (it joins, inert); without one it must
    /// refuse to join.
    pub keyed: bool,
    /// How it ended: its exit status (the keyless ones exit by themselves;
    /// a keyed one is killed at the next fault).
    pub ended: Option<String>,
}

/// One sample of the resources.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sample {
    pub t_s: f64,
    /// Resident memory (KiB) per process: the stages and `supervisor`.
    pub rss_kib: BTreeMap<String, u64>,
    /// Files of the run's prefix in /dev/shm.
    pub shm_files: usize,
}

/// The verdict of the growth rule on one series.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Growth {
    pub series: String,
    pub first_quarter_median: f64,
    pub last_quarter_median: f64,
    pub limit: f64,
    pub ok: bool,
}

/// Percentiles of the recovery times (ms).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RecoverySummary {
    pub count: usize,
    pub p50_ms: f64,
    pub max_ms: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SoakReport {
    pub duration_s: f64,
    pub chaos_seed: Option<u64>,
    pub frames: u64,
    pub faults: Vec<Fault>,
    /// Impostors started among the faults (`--impostors`).
    #[serde(default)]
    pub impostors: Vec<Impostor>,
    pub recovery: RecoverySummary,
    pub samples: Vec<Sample>,
    pub growth: Vec<Growth>,
    /// Why the soak failed (empty: passed).
    pub failures: Vec<String>,
    pub run: RunReport,
}

impl SoakReport {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// The short text summary.
    pub fn summary(&self) -> String {
        let r = &self.run;
        let kills = self.faults.iter().filter(|f| f.kind == FaultKind::Kill).count();
        let mut s = format!(
            "soak {:.0} s, chaos {}: {} frames ({} controlled, {} missed, {} late), {} faults ({} kills, {} stops), \
             restarts {:?}, hang kills {:?}, re-delivered {}\n",
            self.duration_s,
            self.chaos_seed.map_or("off".to_string(), |s| format!("seed {s}")),
            self.frames,
            r.controlled,
            r.misses,
            r.late_controls,
            self.faults.len(),
            kills,
            self.faults.len() - kills,
            r.restarts,
            r.hang_kills,
            r.redelivered,
        );
        s += &format!(
            "recovery (fault to next good frame): {} recovered, p50 {:.0} ms, max {:.0} ms\n",
            self.recovery.count, self.recovery.p50_ms, self.recovery.max_ms
        );
        if !self.impostors.is_empty() {
            let keyed = self.impostors.iter().filter(|i| i.keyed).count();
            let refused: u64 = r.refused.values().map(|t| t.foreign).sum();
            s += &format!(
                "impostors: {} started ({} with a key of their own, {} without: refused to join), {} of their messages refused\n",
                self.impostors.len(),
                keyed,
                self.impostors.len() - keyed,
                refused
            );
        }
        for g in &self.growth {
            s += &format!(
                "  {:<22} first quarter {:>9.0}  last quarter {:>9.0}  limit {:>9.0}  {}\n",
                g.series,
                g.first_quarter_median,
                g.last_quarter_median,
                g.limit,
                if g.ok { "ok" } else { "GROWS" }
            );
        }
        s += &format!("shm files left after the run: {}\n", r.cleanup.shm_files_left);
        if self.passed() {
            s += "PASSED\n";
        } else {
            s += "FAILED:\n";
            for f in &self.failures {
                s += &format!("  - {f}\n");
            }
        }
        s
    }
}
