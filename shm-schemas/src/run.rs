//! One place for the names of the services and the per-run iceoryx2
//! configuration: every run gets its own `global.prefix` and root path, so
//! two runs on one machine never see each other's services or nodes.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path, SemanticString};

use crate::error::TransportError;
use crate::key::{RunKey, ENV_KEY_FD, KEY_FD};

/// Environment variable carrying the run id to the children.
pub const ENV_RUN_ID: &str = "QHEBB_RUN_ID";
/// Environment variable carrying the iceoryx2 root path to the children.
pub const ENV_IOX_ROOT: &str = "QHEBB_IOX_ROOT";

/// A publish-subscribe topic and its wake-up event.
#[derive(Debug, Clone, Copy)]
pub struct Topic {
    /// Service of the messages.
    pub data: &'static str,
    /// Event service the publisher notifies after each send.
    pub event: &'static str,
    /// Samples a subscriber buffers (oldest overwritten beyond: safe overflow).
    pub buffer: usize,
    /// Publishers allowed at once (a restarted child's dead publisher
    /// lingers until its node is cleaned up).
    pub publishers: usize,
}

/// The services of the pipeline.
pub struct Services;

impl Services {
    pub const FRAME: Topic = Topic { data: "qhebb/sim/frame", event: "qhebb/sim/frame/ev", buffer: 2, publishers: 3 };
    /// Publishers: vision, a restarted vision's leftover, and the supervisor,
    /// which re-delivers a frame's features to a restarted learner (durability.md).
    pub const FEATURES: Topic = Topic { data: "qhebb/vision/features", event: "qhebb/vision/features/ev", buffer: 2, publishers: 4 };
    pub const CONTROL: Topic = Topic { data: "qhebb/learner/control", event: "qhebb/learner/control/ev", buffer: 4, publishers: 3 };
    pub const COMMAND: Topic = Topic { data: "qhebb/supervisor/command", event: "qhebb/supervisor/command/ev", buffer: 16, publishers: 1 };
    pub const STATUS: Topic = Topic { data: "qhebb/status", event: "qhebb/status/ev", buffer: 32, publishers: 10 };
    /// The viewer's wheel and keys (`supervisor teach`); read by the supervisor.
    pub const WHEEL: Topic = Topic { data: "qhebb/viewer/wheel", event: "qhebb/viewer/wheel/ev", buffer: 8, publishers: 2 };
    /// The record node's acknowledgements ([`crate::Recorded`]); read by the supervisor.
    pub const RECORDED: Topic = Topic { data: "qhebb/record/done", event: "qhebb/record/done/ev", buffer: 16, publishers: 2 };
    /// Subscribers per topic (the consumer, the supervisor, a restarted consumer's leftover).
    pub const MAX_SUBSCRIBERS: usize = 4;
    /// Nodes per service.
    pub const MAX_NODES: usize = 16;
}

/// Identity of a run: its id, where its iceoryx2 resources live, and its
/// key (crate::key).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunIdentity {
    pub run_id: u64,
    /// iceoryx2 root path (node and service directories); removed after the run.
    pub root: PathBuf,
    /// The run's key: the supervisor's, or the one handed down to a child.
    /// `None` names a run only (to clean up after it): its endpoints can
    /// neither send nor verify a message.
    pub key: Option<RunKey>,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

impl RunIdentity {
    /// A new run: an id unique on this machine (pid, monotonic time and a
    /// counter) and a fresh key.
    pub fn fresh() -> Result<Self, TransportError> {
        let pid = std::process::id() as u64;
        let t = crate::clock::monotonic_ns();
        let c = COUNTER.fetch_add(1, Ordering::Relaxed);
        let run_id = (pid << 40) ^ (t & 0xff_ffff_ffff) ^ (c << 36);
        Ok(Self { key: Some(RunKey::fresh()?), ..Self::with_id(run_id) })
    }

    /// The name of run `run_id`, with its default root under the temp dir
    /// and no key (for cleaning up after it).
    pub fn with_id(run_id: u64) -> Self {
        let root = std::env::temp_dir().join(format!("qhebb-iox2-{run_id:x}"));
        Self { run_id, root, key: None }
    }

    /// Sets up `cmd` as a process of this run: the run's id and root in its
    /// environment, and its key on descriptor [`KEY_FD`] through a pipe (not
    /// the environment). Keep the returned descriptor until `cmd` has been
    /// spawned.
    pub fn hand_down(&self, cmd: &mut std::process::Command) -> Result<std::os::fd::OwnedFd, TransportError> {
        let key = self.key.as_ref().ok_or(TransportError::NoKey { run_id: self.run_id })?;
        let read = key.pipe()?;
        let fd = std::os::fd::AsRawFd::as_raw_fd(&read);
        cmd.envs(self.to_env()).env(ENV_KEY_FD, KEY_FD.to_string());
        // SAFETY: the closure only calls dup2/fcntl (async-signal-safe) on a
        // descriptor the parent keeps open until the spawn returns.
        unsafe {
            std::os::unix::process::CommandExt::pre_exec(cmd, move || RunKey::inherit_in_child(fd));
        }
        Ok(read)
    }

    /// The `global.prefix` of the run: every file iceoryx2 creates (in
    /// /dev/shm and under the root) starts with it.
    pub fn prefix(&self) -> String {
        format!("qh{:x}_", self.run_id)
    }

    /// Environment for a child of this run.
    pub fn to_env(&self) -> Vec<(&'static str, String)> {
        vec![(ENV_RUN_ID, format!("{:x}", self.run_id)), (ENV_IOX_ROOT, self.root.display().to_string())]
    }

    /// The identity handed down by the supervisor through the environment.
    pub fn from_env() -> Result<Self, TransportError> {
        let id = std::env::var(ENV_RUN_ID).map_err(|_| TransportError::NotInRun { var: ENV_RUN_ID })?;
        let run_id = u64::from_str_radix(&id, 16).map_err(|source| TransportError::BadRunId { var: ENV_RUN_ID, value: id.clone(), source })?;
        let mut run = Self { key: Some(RunKey::handed_down()?), ..Self::with_id(run_id) };
        if let Ok(root) = std::env::var(ENV_IOX_ROOT) {
            run.root = PathBuf::from(root);
        }
        Ok(run)
    }

    /// The iceoryx2 configuration of the run: the global defaults with this
    /// run's prefix and root path.
    pub fn iceoryx_config(&self) -> Result<Config, TransportError> {
        let mut config = Config::default();
        let prefix = self.prefix();
        config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|_| TransportError::BadName { what: "prefix", value: prefix.clone() })?;
        let mut root = self.root.display().to_string();
        if !root.ends_with('/') {
            root.push('/');
        }
        let path = Path::new(root.as_bytes()).map_err(|_| TransportError::BadName { what: "root path", value: root.clone() })?;
        config.global.set_root_path(&path);
        Ok(config)
    }

    /// Writes the run's iceoryx2 configuration where the `iox2` tools look
    /// first, `ROOT/config/iceoryx2.toml` (they read `config/iceoryx2.toml`
    /// under their working directory), so that `cd ROOT && iox2 service
    /// list` lists this run's services. Returns the file.
    pub fn write_iceoryx_config(&self) -> Result<PathBuf, TransportError> {
        let text = toml::to_string(&self.iceoryx_config()?)?;
        let dir = self.root.join("config");
        let path = dir.join("iceoryx2.toml");
        std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(&path, text))
            .map_err(|source| TransportError::WriteConfig { path: path.clone(), source })?;
        Ok(path)
    }

    /// The command that lists this run's services with the `iox2` tools.
    pub fn iox2_command(&self) -> String {
        format!("cd {} && iox2 service list", self.root.display())
    }

    /// Paths in `dir` (normally /dev/shm) whose name starts with this run's prefix.
    pub fn files_in(&self, dir: &std::path::Path) -> Vec<PathBuf> {
        let prefix = self.prefix();
        std::fs::read_dir(dir).into_iter().flatten().flatten().filter(|e| e.file_name().to_string_lossy().starts_with(&prefix)).map(|e| e.path()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_ids_differ_and_round_trip_through_env() {
        let a = RunIdentity::fresh().unwrap();
        let b = RunIdentity::fresh().unwrap();
        assert_ne!(a.run_id, b.run_id);
        assert_ne!(a.prefix(), b.prefix());
        let env = a.to_env();
        assert_eq!(env[0].1, format!("{:x}", a.run_id));
        assert!(a.iceoryx_config().is_ok());
    }

    #[test]
    fn the_written_config_reads_back_as_the_run_s() {
        let dir = tempfile::tempdir().unwrap();
        let mut run = RunIdentity::fresh().unwrap();
        run.root = dir.path().join("root");
        let path = run.write_iceoryx_config().unwrap();
        assert_eq!(path, run.root.join("config/iceoryx2.toml"));
        let back: Config = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(back, run.iceoryx_config().unwrap());
        assert!(run.iox2_command().ends_with("iox2 service list"));
    }
}
