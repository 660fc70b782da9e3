//! The record node of a run (`record-node`, docs/datasets.md): an observer
//! that the lockstep cycle waits for. It reads the frames, features and
//! controls any subscriber reads and says which frames it is done with
//! ([`Recorded`]); in lockstep the next step goes out only once it is done
//! with the last controlled frame, so that a recording holds every frame it
//! is due. In real time nothing waits for it (it drops what it cannot take).

use std::process::ExitStatus;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use shm_schemas::Recorded;

use crate::error::{StartError, SuperviseError};
use crate::viewer::ObserverProc;

/// The binary, beside the stages'.
pub const RECORD_BINARY: &str = "record-node";

/// How long the recorder may take to be done with one frame in lockstep
/// (a PNG encoding queued behind a full writer) before the run fails.
pub const RECORD_TIMEOUT: Duration = Duration::from_secs(30);

/// How long the recorder may take to subscribe.
pub const HELLO_TIMEOUT: Duration = Duration::from_secs(60);

/// How long the recorder gets to finish its file after the run.
pub const FINISH_TIMEOUT: Duration = Duration::from_secs(120);

/// How the record node starts: its arguments (the recording's path, stride,
/// pass; the node's `--help`). The runtime passes them on unread.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderSpec {
    pub args: Vec<String>,
}

/// The running record node and where it stands.
#[derive(Debug)]
pub(crate) struct Recorder {
    proc: ObserverProc,
    hello: bool,
    /// The latest frame it is done with.
    done: Option<u64>,
    /// The frame the next step waits for, and since when.
    awaiting: Option<(u64, Instant)>,
}

impl Recorder {
    pub(crate) fn new(proc: ObserverProc) -> Self {
        Self { proc, hello: false, done: None, awaiting: None }
    }

    pub(crate) fn pid(&self) -> u32 {
        self.proc.pid()
    }

    /// One acknowledgement: the recorder is done with `frame_id`.
    pub(crate) fn ack(&mut self, frame_id: u64) {
        if frame_id == Recorded::HELLO {
            self.hello = true;
            return;
        }
        self.done = self.done.max(Some(frame_id));
        if self.awaiting.is_some_and(|(id, _)| id <= frame_id) {
            self.awaiting = None;
        }
    }

    /// The next step waits until the recorder is done with `frame_id`.
    pub(crate) fn await_frame(&mut self, frame_id: u64) {
        if self.done.is_none_or(|d| d < frame_id) {
            self.awaiting = Some((frame_id, Instant::now()));
        }
    }

    /// Whether the next step must wait for the recorder; a recorder that
    /// died or stalled fails the run (its recording would miss frames).
    pub(crate) fn holds(&mut self, now: Instant) -> Result<bool, SuperviseError> {
        let Some((frame_id, since)) = self.awaiting else { return Ok(false) };
        if let Some(status) = self.proc.exited() {
            return Err(SuperviseError::RecorderExited { status });
        }
        if now.duration_since(since) > RECORD_TIMEOUT {
            return Err(SuperviseError::RecorderStalled { frame_id, waited_s: RECORD_TIMEOUT.as_secs() });
        }
        Ok(true)
    }

    /// Whether the recorder is subscribed (its hello is in); a recorder
    /// that exited or stayed silent since `since` fails the start.
    pub(crate) fn ready(&mut self, since: Instant) -> Result<bool, StartError> {
        if self.hello {
            return Ok(true);
        }
        if let Some(status) = self.proc.exited() {
            return Err(StartError::RecorderExited { status });
        }
        if since.elapsed() > HELLO_TIMEOUT {
            return Err(StartError::RecorderSilent { waited_s: HELLO_TIMEOUT.as_secs() });
        }
        Ok(false)
    }

    /// Asks the recorder to finish its file (SIGTERM) and waits for it; its
    /// exit status.
    pub(crate) fn finish(self) -> Option<ExitStatus> {
        self.proc.stop_within(FINISH_TIMEOUT)
    }
}
