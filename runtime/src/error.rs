//! Errors of the runtime, one enum per operation (as iceoryx2 has one per
//! port operation): starting a pipeline ([`StartError`]), a stage's process
//! ([`SpawnError`]), the faults of a run while the supervisor watches its
//! stages ([`SuperviseError`], what driving fails with; starting and saving
//! keep supervising, so they can fail with it too) and saving the model
//! ([`SaveError`]). [`RuntimeError`] is any of them, for callers that run a
//! pipeline whole.

use std::path::PathBuf;
use std::process::ExitStatus;

use shm_schemas::{SchemaError, Stage, TransportError};

use crate::children::describe;

/// Why a stage's process could not be started (at the start of a run, or
/// to restart it).
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    #[error("cannot hand {stage} the run's key: {source}")]
    Key { stage: Stage, source: TransportError },
    #[error("cannot start {stage} ({path}): {source}")]
    Exec { stage: Stage, path: PathBuf, source: std::io::Error },
}

/// A fault of the run while the supervisor watches its stages.
#[derive(Debug, thiserror::Error)]
pub enum SuperviseError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("attaching to the supervisor's waitset: {0}")]
    WaitSet(#[from] iceoryx2::waitset::WaitSetAttachmentError),
    #[error("refusing child {who}: {error}")]
    SchemaMismatch { who: String, error: SchemaError },
    #[error("{stage} failed: {}: it refused a peer's schema version (see its log)", describe(status))]
    RefusedPeer { stage: Stage, status: ExitStatus },
    #[error("{stage} failed: {} before it was ready", describe(status))]
    DiedBeforeReady { stage: Stage, status: ExitStatus },
    #[error("{stage} exceeded its restart budget ({restarts} restarts within {window_s} s); giving up")]
    RestartBudget { stage: Stage, restarts: usize, window_s: u64 },
    #[error("restarting a stage: {0}")]
    Restart(#[from] SpawnError),
    #[error("interrupted by a termination signal")]
    Interrupted,
    #[error("record-node failed: {}; the recording is incomplete (its error is above)", describe(status))]
    RecorderExited { status: ExitStatus },
    #[error("record-node was not done with frame {frame_id} within {waited_s} s")]
    RecorderStalled { frame_id: u64, waited_s: u64 },
}

/// Why a pipeline did not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error("cannot find the {stage} binary at {path} (build the workspace binaries: cargo build --workspace --bins)")]
    MissingBinary { stage: Stage, path: PathBuf },
    #[error("cannot find the folder of the running binary (/proc/self/exe): {0}")]
    BinDir(#[source] std::io::Error),
    #[error("creating the run's folder {path}: {source}")]
    RunFolder { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    #[error("{stage} did not report ready within {waited_ms} ms")]
    NotReady { stage: Stage, waited_ms: u64 },
    #[error("cannot start {path}: {source} (build the workspace binaries: cargo build --workspace --bins)")]
    ObserverSpawn { path: PathBuf, source: std::io::Error },
    #[error("viewer-proc exited before its window opened ({}); its error is above", describe(status))]
    ViewerExited { status: ExitStatus },
    #[error("viewer-proc sent nothing within {waited_s} s")]
    ViewerSilent { waited_s: u64 },
    #[error("record-node exited before it subscribed ({}); its error is above", describe(status))]
    RecorderExited { status: ExitStatus },
    #[error("record-node said nothing within {waited_s} s")]
    RecorderSilent { waited_s: u64 },
    #[error("{0}")]
    Supervise(#[from] SuperviseError),
}

impl From<TransportError> for StartError {
    fn from(e: TransportError) -> Self {
        StartError::Supervise(e.into())
    }
}

/// Why the learner's model was not saved.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    #[error("the model's path {path}: {source}")]
    Path { path: PathBuf, source: std::io::Error },
    /// The learner said why (its message, as it sent it).
    #[error("the learner did not save its model to {path}: {cause}")]
    Refused { path: PathBuf, cause: String },
    #[error("the learner did not save its model to {path}: no file and no answer within {waited_s} s")]
    TimedOut { path: PathBuf, waited_s: u64 },
    #[error("{0}")]
    Supervise(#[from] SuperviseError),
}

impl From<TransportError> for SaveError {
    fn from(e: TransportError) -> Self {
        SaveError::Supervise(e.into())
    }
}

/// Any operation's error.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("{0}")]
    Start(#[from] StartError),
    #[error("{0}")]
    Supervise(#[from] SuperviseError),
    #[error("{0}")]
    Save(#[from] SaveError),
}

impl From<TransportError> for RuntimeError {
    fn from(e: TransportError) -> Self {
        RuntimeError::Supervise(e.into())
    }
}

/// The run's fault behind `e`, whichever operation met it and whatever
/// wraps it (an interruption, a schema mismatch, a dead stage): every
/// wrapper here gives its cause as its source, so the fault is on the chain.
pub fn fault_of<'a>(e: &'a (dyn std::error::Error + 'static)) -> Option<&'a SuperviseError> {
    let mut next = Some(e);
    while let Some(e) = next {
        if let Some(f) = e.downcast_ref::<SuperviseError>() {
            return Some(f);
        }
        next = e.source();
    }
    None
}

/// Whether a termination signal ended the operation behind `e`.
pub fn interrupted(e: &(dyn std::error::Error + 'static)) -> bool {
    matches!(fault_of(e), Some(SuperviseError::Interrupted))
}
