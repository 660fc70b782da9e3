//! The child processes: found next to the supervisor's executable, started
//! in their own process group (a terminal's Ctrl-C reaches only the
//! supervisor, which stops them in order) with a parent-death signal (they
//! never outlive a supervisor killed by SIGKILL).

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Instant;

use shm_schemas::{RunIdentity, Stage};

use crate::error::{SpawnError, StartError};

/// Exit code of a child that refused a peer's schema version.
pub const EXIT_SCHEMA_MISMATCH: i32 = 3;

/// How to start one stage.
#[derive(Debug, Clone)]
pub struct ChildSpec {
    pub stage: Stage,
    pub program: PathBuf,
    pub args: Vec<String>,
}

impl ChildSpec {
    /// `<bin_dir>/<binary> serve <args>`; fails early when the binary is missing.
    pub fn locate(stage: Stage, bin_dir: &Path, binary: &str, args: Vec<String>) -> Result<Self, StartError> {
        let program = bin_dir.join(binary);
        if !program.is_file() {
            return Err(StartError::MissingBinary { stage, path: program });
        }
        Ok(Self { stage, program, args })
    }
}

/// A running child.
#[derive(Debug)]
pub struct ChildProc {
    pub stage: Stage,
    pub child: Child,
    pub started: Instant,
}

impl ChildProc {
    pub fn spawn(spec: &ChildSpec, run: &RunIdentity) -> Result<Self, SpawnError> {
        let mut cmd = Command::new(&spec.program);
        cmd.arg("serve").args(&spec.args).stdin(Stdio::null()).process_group(0);
        let _key = run.hand_down(&mut cmd).map_err(|source| SpawnError::Key { stage: spec.stage, source })?;
        // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|source| SpawnError::Exec { stage: spec.stage, path: spec.program.clone(), source })?;
        tracing::info!(stage = %spec.stage, pid = child.id(), "started");
        Ok(Self { stage: spec.stage, child, started: Instant::now() })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Non-blocking waitpid.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Sends `sig` to the child (no-op if it is already reaped).
    pub fn signal(&self, sig: i32) {
        // SAFETY: plain kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as i32, sig) };
    }

    /// SIGKILL and reap.
    pub fn kill(&mut self) -> Option<ExitStatus> {
        let _ = self.child.kill();
        self.child.wait().ok()
    }
}

/// Human-readable exit status.
pub fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("killed by signal {s}"),
        _ => "unknown exit".into(),
    }
}
