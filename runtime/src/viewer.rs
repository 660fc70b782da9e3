//! Observers of the run: the teach window (`viewer-proc`, docs/teach.md),
//! the live Foxglove bridge (`foxglove-bridge`, docs/datasets.md) and the
//! record node ([`crate::recorder`]),
//! started after the stages are ready, with the run's environment. They are
//! not stages: nothing waits for them (the window once it has said hello),
//! they are not restarted, and the pipeline only reads the window's wheel
//! (and, in lockstep, waits for the recorder).

use std::path::Path;
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use shm_schemas::RunIdentity;

use crate::error::{StartError, SuperviseError};

/// The binaries, beside the stages'.
pub const VIEWER_BINARY: &str = "viewer-proc";
pub const BRIDGE_BINARY: &str = "foxglove-bridge";

/// The observers' nice value, where SCHED_IDLE is refused.
pub const OBSERVER_NICE: libc::c_int = 10;

/// How the window starts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewerSpec {
    /// Who drives first: person, model or autopilot.
    pub driver: String,
    /// Paused on the first frame.
    pub paused: bool,
}

/// A running observer (the window or the bridge).
#[derive(Debug)]
pub struct ObserverProc {
    child: Child,
    exited: Option<ExitStatus>,
}

impl ObserverProc {
    pub(crate) fn spawn(bin_dir: &Path, town: &str, spec: &ViewerSpec, run: &RunIdentity) -> Result<Self, StartError> {
        let mut args = vec!["--town".to_string(), town.to_string(), "--driver".into(), spec.driver.clone()];
        if spec.paused {
            args.push("--paused".into());
        }
        Self::spawn_observer(&bin_dir.join(VIEWER_BINARY), &args, run)
    }

    /// The Foxglove bridge, serving on `addr` (HOST:PORT).
    pub(crate) fn spawn_bridge(bin_dir: &Path, addr: &str, town: &str, run: &RunIdentity) -> Result<Self, StartError> {
        Self::spawn_observer(&bin_dir.join(BRIDGE_BINARY), &["--addr".to_string(), addr.to_string(), "--town".into(), town.to_string()], run)
    }

    /// The record node, with `args`. In lockstep it runs at the stages'
    /// priority, because the cycle waits for it; in real time (`yields`)
    /// nothing waits for it, and it yields the CPU as the window and the
    /// bridge do (it drops the frames it cannot take).
    pub(crate) fn spawn_recorder(bin_dir: &Path, args: &[String], run: &RunIdentity, yields: bool) -> Result<Self, StartError> {
        Self::spawn_with(&bin_dir.join(crate::recorder::RECORD_BINARY), args, run, yields)
    }

    fn spawn_observer(path: &Path, args: &[String], run: &RunIdentity) -> Result<Self, StartError> {
        Self::spawn_with(path, args, run, true)
    }

    fn spawn_with(path: &Path, args: &[String], run: &RunIdentity, yields: bool) -> Result<Self, StartError> {
        let path = path.to_path_buf();
        let mut cmd = Command::new(&path);
        cmd.args(args);
        let _key = run.hand_down(&mut cmd)?;
        // An observer yields the CPU to the pipeline: under SCHED_IDLE it runs
        // only on a core no stage wants (the stages leave most of a core
        // idle at 20 Hz), and at nice 10 where that policy is refused.
        // SAFETY: sched_setscheduler, setpriority and prctl are
        // async-signal-safe system calls on the child alone, between fork
        // and exec; `param` lives through the call.
        unsafe {
            std::os::unix::process::CommandExt::pre_exec(&mut cmd, move || {
                if yields {
                    let param = libc::sched_param { sched_priority: 0 };
                    libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
                    libc::setpriority(libc::PRIO_PROCESS, 0, OBSERVER_NICE);
                }
                // An observer never outlives a supervisor killed by SIGKILL.
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|source| StartError::ObserverSpawn { path, source })?;
        Ok(Self { child, exited: None })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The exit status once the observer has ended (closed, crashed, killed).
    pub(crate) fn exited(&mut self) -> Option<ExitStatus> {
        if self.exited.is_none() {
            self.exited = self.child.try_wait().ok().flatten();
        }
        self.exited
    }

    /// Waits until `hello` is true (its first wheel sample is in), or fails
    /// when the viewer exits first or says nothing within a minute.
    pub(crate) fn wait_hello(&mut self, mut hello: impl FnMut() -> Result<bool, SuperviseError>) -> Result<(), StartError> {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !hello()? {
            if let Some(status) = self.exited() {
                return Err(StartError::ViewerExited { status });
            }
            if Instant::now() > deadline {
                return Err(StartError::ViewerSilent { waited_s: 60 });
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }

    /// SIGTERM, then SIGKILL after 5 s.
    pub(crate) fn stop(self) {
        self.stop_within(Duration::from_secs(5));
    }

    /// SIGTERM, then SIGKILL after `grace`; the exit status, unless it had
    /// to be killed.
    pub(crate) fn stop_within(mut self, grace: Duration) -> Option<ExitStatus> {
        if let Some(status) = self.exited() {
            return Some(status);
        }
        // SAFETY: kill only sends a signal to our own child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let deadline = Instant::now() + grace;
        while self.exited().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        if self.exited.is_some() {
            return self.exited;
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        None
    }
}
