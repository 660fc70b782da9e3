//! Errors of the runtime.

use std::path::PathBuf;

use shm_schemas::{SchemaError, Stage, TransportError};

#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("cannot find the {stage} binary at {path} (build the workspace binaries: cargo build --workspace --bins)")]
    MissingBinary { stage: Stage, path: PathBuf },
    #[error("cannot start {stage} ({path}): {source}")]
    Spawn { stage: Stage, path: PathBuf, source: std::io::Error },
    #[error("{stage} did not report ready within {waited_ms} ms")]
    NotReady { stage: Stage, waited_ms: u64 },
    #[error("refusing child {who}: {error}")]
    SchemaMismatch { who: String, error: SchemaError },
    #[error("{stage} failed: {reason}")]
    ChildFailed { stage: Stage, reason: String },
    #[error("{stage} exceeded its restart budget ({restarts} restarts within {window_s} s); giving up")]
    RestartBudget { stage: Stage, restarts: usize, window_s: u64 },
    #[error("interrupted by a termination signal")]
    Interrupted,
    #[error("attaching to the supervisor's waitset: {0}")]
    WaitSet(#[from] iceoryx2::waitset::WaitSetAttachmentError),
    #[error("i/o on {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("cannot start {path}: {source} (build the workspace binaries: cargo build --workspace --bins)")]
    ObserverSpawn { path: PathBuf, source: std::io::Error },
    #[error("viewer-proc exited before its window opened ({status}); its error is above")]
    ViewerExited { status: String },
    #[error("viewer-proc sent nothing within {waited_s} s")]
    ViewerSilent { waited_s: u64 },
    #[error("the learner did not save its model to {path}: {cause}")]
    ModelNotSaved { path: PathBuf, cause: String },
}
