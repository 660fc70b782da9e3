//! Supervision of the stages: their statuses, exits, hangs and restarts,
//! refused messages and dead nodes (runtime.md, "Faults").

use std::time::{Duration, Instant};

use shm_schemas::clock::monotonic_ns;
use shm_schemas::transport::Refused;
use shm_schemas::{Message, Rejections, SchemaError, Stage, StageState, Status};

use super::{Core, Progress, Slot};
use crate::children::{describe, EXIT_SCHEMA_MISMATCH};
use crate::cleanup;
use crate::error::SuperviseError;

/// A gap between two housekeeping passes longer than this is time the
/// supervisor itself did not run (SIGSTOP, Ctrl-Z, a starved machine): the
/// stages' hang clocks do not count it, since their answers waited unread.
const ABSENT: Duration = Duration::from_millis(100);
/// How often the node list of the run is scanned for dead nodes.
const NODE_SCAN: Duration = Duration::from_millis(500);

impl Core {
    pub(super) fn slot(&mut self, stage: Stage) -> &mut Slot {
        &mut self.slots[stage as usize]
    }

    /// A message the supervisor refused on `topic`: a foreign schema
    /// version is fatal, the rest is counted by topic.
    pub(super) fn refuse<T: Message>(&mut self, topic: &str, from: &str, r: Refused<T>) -> Result<(), SuperviseError> {
        if let SchemaError::VersionMismatch { .. } = r.error {
            return Err(SuperviseError::SchemaMismatch { who: from.to_string(), error: r.error });
        }
        let tally = self.report.refused.entry(topic.to_string()).or_default();
        tally.count(&r.error);
        match r.error {
            SchemaError::Foreign { .. } if tally.foreign > 1 => {}
            SchemaError::Foreign { .. } => tracing::warn!("supervisor refuses {topic} messages from a process it did not start: {}", r.error),
            _ => tracing::warn!("supervisor refused a {topic} message from {from}: {}", r.error),
        }
        Ok(())
    }

    /// A refused status, named by the stage whose process has the pid the
    /// status gives, if one does (in the cycle and at shutdown alike).
    pub(super) fn refuse_status(&mut self, r: Refused<Status>) -> Result<(), SuperviseError> {
        let pid = r.sample.pid;
        let who = self
            .slots
            .iter()
            .find(|s| s.proc.as_ref().is_some_and(|p| p.pid() == pid))
            .map_or(format!("pid {pid}"), |s| format!("{} (pid {pid})", s.spec.stage.binary()));
        self.refuse("status", &who, r)
    }

    /// Shares the current pids with [`Pipeline::pid_board`].
    pub(super) fn post_pids(&self) {
        let pids = self.slots.iter().filter_map(|s| s.proc.as_ref().map(|p| (s.spec.stage, p.pid()))).collect();
        if let Ok(mut board) = self.pid_board.lock() {
            *board = pids;
        }
    }

    pub(super) fn on_status(&mut self, s: &Status) {
        let Some(stage) = Stage::from_u32(s.stage) else { return };
        let slot = self.slot(stage);
        let current = slot.proc.as_ref().is_some_and(|p| p.pid() == s.pid);
        if !current {
            return; // a previous incarnation's last words
        }
        slot.rejected.insert(s.pid, Rejections { nan: s.rejected_nan, header: s.rejected_header, foreign: s.rejected_foreign });
        match StageState::from_u32(s.state) {
            Some(StageState::Ready) => {
                slot.ready = true;
                slot.segments = s.segments;
                slot.ready_text = shm_schemas::text(&s.text);
                slot.progress = Progress::default();
                tracing::info!(%stage, pid = s.pid, "ready");
                if stage == Stage::Learner && slot.restarts.total() > 0 {
                    self.redelivery.ready_seen_ns = Some(monotonic_ns());
                }
            }
            Some(StageState::Failed) => {
                tracing::error!(%stage, "failed: {}", shm_schemas::text(&s.text));
            }
            Some(StageState::Running) => {
                if let Some(cause) = shm_schemas::text(&s.text).strip_prefix(shm_schemas::SAVE_FAILED) {
                    slot.save_error = Some(cause.to_string());
                }
            }
            _ => {}
        }
    }

    /// Exits, hangs, respawns and dead nodes. Returns the time the
    /// supervisor did not run since the last pass (zero if none), which the
    /// stages' hang clocks skip, and so does a lockstep frame's deadline.
    pub(super) fn housekeeping(&mut self, now: Instant, running: bool) -> Result<Duration, SuperviseError> {
        let policy = self.spec.restart;
        let hang = self.spec.hang_timeout;
        let mut need_cleanup = false;
        let gap = self.last_housekeeping.map(|t| now.saturating_duration_since(t)).filter(|g| *g > ABSENT).unwrap_or_default();
        if !gap.is_zero() {
            tracing::info!(ms = gap.as_millis(), "the supervisor did not run: the stages' hang clocks skip the gap");
            for slot in &mut self.slots {
                if let Some(t) = &mut slot.progress.waiting_since {
                    *t = (*t + gap).min(now);
                }
            }
        }
        self.last_housekeeping = Some(now);
        for slot in &mut self.slots {
            let stage = slot.spec.stage;
            if let Some(p) = &mut slot.proc {
                if let Some(status) = p.exited() {
                    let what = describe(&status);
                    slot.proc = None;
                    slot.ready = false;
                    if status.code() == Some(EXIT_SCHEMA_MISMATCH) {
                        return Err(SuperviseError::RefusedPeer { stage, status });
                    }
                    if !running {
                        return Err(SuperviseError::DiedBeforeReady { stage, status });
                    }
                    tracing::warn!(%stage, "died ({what}); restarting");
                    let delay = slot.restarts.admit(&policy, now).map_err(|b| SuperviseError::RestartBudget {
                        stage,
                        restarts: b.restarts,
                        window_s: policy.window.as_secs(),
                    })?;
                    slot.respawn_at = Some(now + delay);
                    need_cleanup = true;
                } else if running && slot.ready && slot.progress.waiting_since.is_some_and(|t| now.duration_since(t) > hang) {
                    tracing::warn!(%stage, "hung for more than {} ms: killing it", hang.as_millis());
                    slot.hang_kills += 1;
                    p.signal(libc::SIGKILL);
                    slot.progress.waiting_since = None;
                }
            }
        }
        if need_cleanup || now.duration_since(self.last_node_scan) > NODE_SCAN {
            self.last_node_scan = now;
            self.report.cleanup.dead_nodes_cleaned += cleanup::dead_nodes(&self.run);
        }
        for slot in &mut self.slots {
            if slot.proc.is_none() && slot.respawn_at.is_some_and(|t| now >= t) {
                slot.respawn_at = None;
                slot.progress = Progress::default();
                slot.start(&self.run)?;
            }
        }
        self.post_pids();
        Ok(gap)
    }
}
