//! The teach window as a process of the run (docs/teach.md): `viewer-proc`
//! started after the stages are ready, with the run's environment. It is
//! not a stage: nothing waits for it once it has said hello, and it is not
//! restarted; the pipeline only reads its latest wheel.

use std::path::Path;
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use shm_schemas::RunIdentity;

use crate::error::RuntimeError;

/// The binary, beside the stages'.
pub const VIEWER_BINARY: &str = "viewer-proc";

/// The window's nice value.
pub const VIEWER_NICE: libc::c_int = 10;

/// How the window starts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewerSpec {
    /// Who drives first: person, model or autopilot.
    pub driver: String,
    /// Paused on the first frame.
    pub paused: bool,
}

/// A running viewer.
#[derive(Debug)]
pub struct ViewerProc {
    child: Child,
    exited: Option<ExitStatus>,
}

impl ViewerProc {
    pub(crate) fn spawn(bin_dir: &Path, town: &str, spec: &ViewerSpec, run: &RunIdentity) -> Result<Self, RuntimeError> {
        let path = bin_dir.join(VIEWER_BINARY);
        let mut cmd = Command::new(&path);
        cmd.args(["--town", town, "--driver", &spec.driver]);
        if spec.paused {
            cmd.arg("--paused");
        }
        cmd.envs(run.to_env());
        // The window yields the CPU to the pipeline: under SCHED_IDLE it runs
        // only on a core no stage wants (the stages leave most of a core
        // idle at 20 Hz), and at nice 10 where that policy is refused.
        // SAFETY: sched_setscheduler, setpriority and prctl are
        // async-signal-safe system calls on the child alone, between fork
        // and exec; `param` lives through the call.
        unsafe {
            std::os::unix::process::CommandExt::pre_exec(&mut cmd, || {
                let param = libc::sched_param { sched_priority: 0 };
                libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
                libc::setpriority(libc::PRIO_PROCESS, 0, VIEWER_NICE);
                // The window never outlives a supervisor killed by SIGKILL.
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|source| RuntimeError::ViewerSpawn { path, source })?;
        Ok(Self { child, exited: None })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The exit status once the viewer has ended (closed, crashed, killed).
    pub(crate) fn exited(&mut self) -> Option<ExitStatus> {
        if self.exited.is_none() {
            self.exited = self.child.try_wait().ok().flatten();
        }
        self.exited
    }

    /// Waits until `hello` is true (its first wheel sample is in), or fails
    /// when the viewer exits first or says nothing within a minute.
    pub(crate) fn wait_hello(&mut self, mut hello: impl FnMut() -> Result<bool, RuntimeError>) -> Result<(), RuntimeError> {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !hello()? {
            if let Some(status) = self.exited() {
                return Err(RuntimeError::ViewerExited { status: status.to_string() });
            }
            if Instant::now() > deadline {
                return Err(RuntimeError::ViewerSilent { waited_s: 60 });
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }

    /// SIGTERM, then SIGKILL after 5 s.
    pub(crate) fn stop(mut self) {
        if self.exited().is_some() {
            return;
        }
        // SAFETY: kill only sends a signal to our own child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.exited().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
