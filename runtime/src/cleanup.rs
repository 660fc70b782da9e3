//! Removal of a run's iceoryx2 resources: stale resources of dead nodes
//! (`Node::list` + cleanup), the files of the run's prefix in /dev/shm, and
//! the run's root directory. Also sweeps runs left by crashed supervisors.

use std::path::{Path, PathBuf};
use std::time::Duration;

use iceoryx2::prelude::*;
use shm_schemas::RunIdentity;

use crate::error::StartError;
use crate::report::CleanupReport;

/// Where POSIX shared memory lives on Linux.
pub const SHM_DIR: &str = "/dev/shm";
const ROOT_PREFIX: &str = "qhebb-iox2-";

/// Alive and dead nodes of a run.
pub fn node_counts(run: &RunIdentity) -> (usize, usize) {
    let Ok(config) = run.iceoryx_config() else { return (0, 0) };
    let (mut alive, mut dead) = (0, 0);
    let _ = Node::<ipc::Service>::list(&config, |state| {
        match state {
            NodeState::Alive(_) => alive += 1,
            NodeState::Dead(_) => dead += 1,
            _ => {}
        }
        CallbackProgression::Continue
    });
    (alive, dead)
}

/// Removes the stale resources of the run's dead nodes; returns how many.
pub fn dead_nodes(run: &RunIdentity) -> u64 {
    let Ok(config) = run.iceoryx_config() else { return 0 };
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    let mut cleaned = 0;
    for view in dead {
        match view.try_remove_stale_resources() {
            Ok(()) => cleaned += 1,
            Err(e) => tracing::warn!("cleanup of a dead node failed: {e:?}"),
        }
    }
    cleaned
}

/// After the run's nodes are gone: removes what is left of its prefix in
/// /dev/shm and its root directory.
pub fn remove_run(run: &RunIdentity) -> CleanupReport {
    let mut report = CleanupReport { dead_nodes_cleaned: dead_nodes(run), ..Default::default() };
    let mut unexpected = Vec::new();
    for f in run.files_in(Path::new(SHM_DIR)) {
        if std::fs::remove_file(&f).is_ok() {
            report.shm_files_swept += 1;
            if !is_registry(&f) {
                unexpected.push(f);
            }
        }
    }
    // iceoryx2 keeps its per-prefix node registry after the last node is
    // gone: removing it is routine; anything else is a leak worth a warning.
    if unexpected.is_empty() {
        tracing::debug!(files = report.shm_files_swept, "removed the run's iceoryx2 node registry");
    } else {
        tracing::warn!(files = ?unexpected, "swept leftover shared-memory files of the run");
    }
    let _ = std::fs::remove_dir_all(&run.root);
    report.root_removed = !run.root.exists();
    report.shm_files_left = run.files_in(Path::new(SHM_DIR)).len();
    report
}

/// iceoryx2's node registry segment (`..._node.<version>.global_mgmt`).
fn is_registry(f: &Path) -> bool {
    f.extension().is_some_and(|e| e == "global_mgmt")
}

/// Roots of runs under the temp dir.
fn run_roots() -> Vec<(u64, PathBuf)> {
    std::fs::read_dir(std::env::temp_dir())
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let id = u64::from_str_radix(name.strip_prefix(ROOT_PREFIX)?, 16).ok()?;
            Some((id, e.path()))
        })
        .collect()
}

/// The file in a run's root naming the supervisor that owns it.
const OWNER: &str = "supervisor.pid";

/// Creates `run`'s root 0700 (the umask cannot narrow what iceoryx2
/// chmods itself).
pub fn make_private_root(run: &RunIdentity) -> Result<(), StartError> {
    use std::os::unix::fs::DirBuilderExt;
    std::fs::DirBuilder::new().mode(0o700).recursive(false).create(&run.root).map_err(|source| StartError::RunFolder { path: run.root.clone(), source })
}

/// Marks `run` as this process's (see [`sweep_stale_runs`]) and narrows
/// what iceoryx2 leaves open to other users: the root to 0700 and the node
/// registry (which iceoryx2 always creates 0666) to 0600. Called once the
/// supervisor's own node exists, before any child starts; the children run
/// as the same user and open both as before.
pub fn claim(run: &RunIdentity) {
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::create_dir_all(&run.root);
    let private = |path: &Path, mode: u32| {
        if let Err(e) = std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)) {
            tracing::warn!("cannot restrict {} to {mode:o}: {e}", path.display());
        }
    };
    private(&run.root, 0o700);
    for f in run.files_in(Path::new(SHM_DIR)).iter().filter(|f| is_registry(f)) {
        private(f, 0o600);
    }
    if let Err(e) = std::fs::write(run.root.join(OWNER), std::process::id().to_string()) {
        tracing::warn!("cannot write {}: {e}", run.root.join(OWNER).display());
    }
    // For the `iox2` tools (docs/runtime.md, "Looking in with iox2").
    if let Err(e) = run.write_iceoryx_config() {
        tracing::warn!("{e}");
    }
}

/// Whether the supervisor that claimed `root` is known to be gone.
fn owner_gone(root: &Path) -> bool {
    let Some(pid) = std::fs::read_to_string(root.join(OWNER)).ok().and_then(|t| t.trim().parse::<i32>().ok()) else {
        return false;
    };
    // SAFETY: kill(pid, 0) only probes; ESRCH means no such process.
    let probe = unsafe { libc::kill(pid, 0) };
    probe != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
}

/// Removes runs whose nodes are all dead (a supervisor killed with SIGKILL),
/// node-less runs whose supervisor is gone, and node-less roots older than
/// a minute (a run that is starting has its owner alive and, within the
/// minute, its nodes). A run with a live node is never touched. Returns
/// the number of runs removed.
pub fn sweep_stale_runs() -> usize {
    let mut removed = 0;
    for (id, root) in run_roots() {
        let mut run = RunIdentity::with_id(id);
        run.root = root.clone();
        let (alive, dead) = node_counts(&run);
        let old = std::fs::metadata(&root).and_then(|m| m.modified()).ok().and_then(|t| t.elapsed().ok()).is_some_and(|age| age > Duration::from_secs(60));
        if alive == 0 && (dead > 0 || old || owner_gone(&root)) {
            tracing::info!(run = format!("{id:x}"), dead, "removing a stale run");
            remove_run(&run);
            removed += 1;
        }
    }
    removed
}
