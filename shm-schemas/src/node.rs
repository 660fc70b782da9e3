//! What every child process shares: its endpoint in the run, the command
//! subscription, the status publication (ready, counters, fatal errors) and
//! the handling of refused messages. Each process's `node.rs` adds its data
//! ports and its work.

use core::cell::Cell;
use core::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSetGuard, WaitSetRunResult};

use crate::error::{SchemaError, TransportError};
use crate::messages::{set_text, Command, CommandKind, Header, Message, MessageKind, Rejections, Stage, StageState, Status};
use crate::run::{RunIdentity, Services};
use crate::transport::{Endpoint, Receiver, Refused, Sender};

/// Exit code of a child that refused a peer's schema version.
pub const EXIT_SCHEMA_MISMATCH: i32 = 3;

/// Why a node stops with an error.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("{stage}: {error}")]
    SchemaMismatch { stage: Stage, error: SchemaError },
    #[error("{stage}: {source}")]
    Stage {
        stage: Stage,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl NodeError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            NodeError::SchemaMismatch { .. } => EXIT_SCHEMA_MISMATCH,
            _ => 1,
        }
    }

    pub fn stage(stage: Stage, e: impl std::error::Error + Send + Sync + 'static) -> Self {
        NodeError::Stage { stage, source: Box::new(e) }
    }
}

/// Makes SIGHUP (a closed terminal) what SIGTERM is: the process stops the
/// way it stops on SIGTERM, with its cleanup, instead of dying at once.
/// Every endpoint calls it; the supervisor calls it first thing.
pub fn hangup_as_termination() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    extern "C" fn on_hangup(_: libc::c_int) {
        // SAFETY: raise() is async-signal-safe; SIGTERM's handler (iceoryx2's
        // termination flag, or the default action) does the rest.
        unsafe { libc::raise(libc::SIGTERM) };
    }
    ONCE.call_once(|| {
        // SAFETY: a zeroed sigaction is a valid empty one; the handler above
        // only calls an async-signal-safe function.
        unsafe {
            let mut action: libc::sigaction = core::mem::zeroed();
            action.sa_sigaction = on_hangup as extern "C" fn(libc::c_int) as usize;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(libc::SIGHUP, &action, core::ptr::null_mut());
        }
    });
}

/// Makes every file and folder this process creates from now on private
/// to its user (umask 077): a run's shared memory, its iceoryx2 root and
/// its run folder are never open to group or others, not even while
/// iceoryx2 creates them. The supervisor calls it first thing; every
/// endpoint calls it before its first iceoryx2 object.
pub fn private_files() {
    // SAFETY: umask(2) only sets the process's file-mode mask.
    unsafe { libc::umask(0o077) };
}

/// Result of waiting for work.
#[derive(Debug, PartialEq, Eq)]
pub enum Wake {
    /// Something may have arrived (or the timeout passed).
    Work,
    /// SIGINT/SIGTERM.
    Terminate,
}

/// The control plane of a child.
pub struct NodeLink {
    pub stage: Stage,
    pub commands: Receiver<Command>,
    status: Sender<Status>,
    /// Tallies; cells because the WaitSet holds a borrow of the ports.
    pub rejections: Cell<Rejections>,
    pub processed: Cell<u64>,
    pub segments: u32,
    // Last: ports before their node.
    pub endpoint: Endpoint,
}

impl NodeLink {
    /// Joins the run given by the supervisor's environment.
    pub fn join(stage: Stage, version: Option<u32>) -> Result<Self, NodeError> {
        let run = RunIdentity::from_env()?;
        let version = version.unwrap_or(crate::SCHEMA_VERSION);
        let endpoint = Endpoint::new(&run, &format!("{}-{}", stage.binary(), std::process::id()), version)?;
        Ok(Self {
            stage,
            commands: endpoint.receiver(&Services::COMMAND)?,
            status: endpoint.sender(&Services::STATUS)?,
            rejections: Cell::new(Rejections::default()),
            processed: Cell::new(0),
            segments: 0,
            endpoint,
        })
    }

    /// Attaches `listener` to the node's WaitSet; a failure is this stage's error.
    pub fn attach<'w, 'a>(&self, ws: &'w WaitSet<ipc::Service>, listener: &'a Listener<ipc::Service>) -> Result<WaitSetGuard<'w, 'a, ipc::Service>, NodeError> {
        ws.attach_notification(listener).map_err(|e| NodeError::stage(self.stage, std::io::Error::other(format!("waitset attach: {e:?}"))))
    }

    /// Publishes a status.
    pub fn report(&self, state: StageState, text: &str) -> Result<(), NodeError> {
        let e = &self.endpoint;
        let mut s = Status::new(e.version(), e.run().run_id, self.stage, state);
        s.segments = self.segments;
        s.processed = self.processed.get();
        s.rejected_nan = self.rejections.get().nan;
        s.rejected_header = self.rejections.get().header;
        s.rejected_foreign = self.rejections.get().foreign;
        set_text(&mut s.text, text);
        self.status.send_value(s)?;
        Ok(())
    }

    /// A refused message: a foreign schema version is fatal (reported, then
    /// the process exits with [`EXIT_SCHEMA_MISMATCH`]); NaN and the rest
    /// are logged and counted, and the message is dropped. Messages without
    /// the run key's tag are logged once (a foreign process may send many).
    pub fn refused<T: Message>(&self, from: &str, r: Refused<T>) -> Result<(), NodeError> {
        let mut tally = self.rejections.get();
        tally.count(&r.error);
        self.rejections.set(tally);
        if let SchemaError::Foreign { .. } = r.error {
            if tally.foreign == 1 {
                tracing::warn!("{} refuses messages in {from}'s place from a process this run's supervisor did not start: {}", self.stage.binary(), r.error);
            }
            return Ok(());
        }
        if let SchemaError::VersionMismatch { .. } = r.error {
            let text = format!("{} refused a message from {from}: {}", self.stage.binary(), r.error);
            tracing::error!("{text}");
            let _ = self.report(StageState::Failed, &text);
            return Err(NodeError::SchemaMismatch { stage: self.stage, error: r.error });
        }
        tracing::warn!("{} rejected a message from {from}: {}", self.stage.binary(), r.error);
        Ok(())
    }

    /// The next command for this stage (`None` when there is none).
    pub fn next_command(&self) -> Result<Option<Command>, NodeError> {
        while let Some(c) = self.commands.receive()? {
            match c {
                Ok(c) if c.is_for(self.stage) => return Ok(Some(*c.payload())),
                Ok(_) => {}
                Err(r) => self.refused("supervisor", r)?,
            }
        }
        Ok(None)
    }

    /// The header of this node's `kind` message answering `upstream`: its
    /// frame id, simulated time and stage stamps, this node's version and run.
    pub fn header_after(&self, kind: MessageKind, upstream: &Header) -> Header {
        let mut h = Header::new(self.endpoint.version(), kind, self.endpoint.run().run_id, upstream.frame_id);
        h.sim_time_ns = upstream.sim_time_ns;
        h.stamps = upstream.stamps;
        h
    }

    /// Counts one processed message.
    pub fn count_processed(&self) {
        self.processed.set(self.processed.get() + 1);
    }

    /// Whether `c` asks this node to exit.
    pub fn is_stop(c: &Command) -> bool {
        c.kind == CommandKind::Stop as u32
    }

    /// One turn of a node's loop: waits in `ws` (at most a second), then
    /// hands every pending command but `Stop` to `on_command`, in order.
    /// Returns `false` when the node must exit (a stop command, or
    /// SIGINT/SIGTERM; the caller reports `Stopping`); the caller processes
    /// its inputs only when this returned `true`.
    pub fn next_turn(&self, ws: &WaitSet<ipc::Service>, mut on_command: impl FnMut(&Command) -> Result<(), NodeError>) -> Result<bool, NodeError> {
        if wait(ws, Duration::from_secs(1))? == Wake::Terminate {
            return Ok(false);
        }
        self.commands.drain_events();
        while let Some(cmd) = self.next_command()? {
            if Self::is_stop(&cmd) {
                return Ok(false);
            }
            on_command(&cmd)?;
        }
        Ok(true)
    }
}

/// Sleeps in `ws` until an attachment fires or `timeout` passes.
///
/// `Interrupt` is any EINTR of the wait (e.g. SIGCONT after a SIGSTOP), not a
/// stop request: a real SIGINT/SIGTERM is reported by the next wait as
/// `TerminationRequest`, so it is treated as a plain wake-up.
pub fn wait(ws: &WaitSet<ipc::Service>, timeout: Duration) -> Result<Wake, TransportError> {
    match ws.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout) {
        Ok(WaitSetRunResult::TerminationRequest) => Ok(Wake::Terminate),
        Ok(_) => Ok(Wake::Work),
        Err(e) => Err(TransportError::Iceoryx { what: "waitset".into(), detail: format!("{e:?}") }),
    }
}
