//! Errors of message validation and of the transport.

use crate::messages::MessageKind;

/// A received message that must not be used.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SchemaError {
    #[error(
        "schema version mismatch: received a {kind:?} message with schema version {got}, \
         this process speaks version {expected}; refusing it (rebuild both sides from the same shm-schemas)"
    )]
    VersionMismatch { kind: MessageKind, got: u32, expected: u32 },
    #[error("a {got:?} message arrived on the {expected:?} service")]
    WrongKind { got: u32, expected: MessageKind },
    #[error("a {kind:?} message of run {got:#x} arrived in run {expected:#x}")]
    WrongRun { kind: MessageKind, got: u64, expected: u64 },
    #[error("{kind:?} frame {frame_id}: field `{field}` is not finite (NaN or infinite); message rejected")]
    NonFinite { kind: MessageKind, frame_id: u64, field: &'static str },
    #[error("{kind:?} frame {frame_id}: field `{field}` = {value} is out of range")]
    OutOfRange { kind: MessageKind, frame_id: u64, field: &'static str, value: u64 },
    #[error("a {kind:?} message without the run key's tag: not from a process this run's supervisor started; refused")]
    Foreign { kind: MessageKind },
}

/// Failure of an iceoryx2 operation, with what was being done.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("iceoryx2: {what}: {detail}")]
    Iceoryx { what: String, detail: String },
    #[error("run {run_id:x} has no key: a process of it could neither tag nor verify a message, nor hand the key down")]
    NoKey { run_id: u64 },
    #[error("{var} is not set (start me through the supervisor)")]
    NotInRun { var: &'static str },
    #[error("{var}={value:?} is not a hex run id: {source}")]
    BadRunId { var: &'static str, value: String, source: std::num::ParseIntError },
    #[error("the run's iceoryx2 {what} {value:?} is refused by iceoryx2")]
    BadName { what: &'static str, value: String },
    #[error("the run's iceoryx2 configuration as TOML: {0}")]
    ConfigToml(#[from] toml::ser::Error),
    #[error("cannot write {path}: {source}")]
    WriteConfig { path: std::path::PathBuf, source: std::io::Error },
    #[error(transparent)]
    Key(#[from] crate::key::KeyError),
}

impl TransportError {
    pub(crate) fn iox(what: impl Into<String>, e: impl core::fmt::Debug) -> Self {
        Self::Iceoryx { what: what.into(), detail: format!("{e:?}") }
    }
}
