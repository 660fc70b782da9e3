//! The run folder: `--out DIR` of every command is the folder of that
//! run's own outputs, never their parent (docs/outputs.md has each
//! command's layout). A folder that holds an earlier run of the same
//! command is refused unless the caller replaces it, and a folder that
//! holds other runs' folders is refused always: it is somebody's `runs/`,
//! given where one run's folder was meant. A folder that holds anything
//! else (a filesystem root, a home folder, a person's own files, another
//! command's run) is no run folder at all: refused always, `--force` or not.

use std::path::{Path, PathBuf};

/// What each command leaves in its run folder that says "a run was here".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunKind {
    /// `run`, `train`, `test`.
    Experiment,
    Suite,
    Record,
    Replay,
    Tune,
    Soak,
    Profile,
    Teach,
}

impl RunKind {
    pub const ALL: [RunKind; 8] =
        [RunKind::Experiment, RunKind::Suite, RunKind::Record, RunKind::Replay, RunKind::Tune, RunKind::Soak, RunKind::Profile, RunKind::Teach];

    /// The command's word in messages ("an earlier soak").
    pub fn name(self) -> &'static str {
        match self {
            RunKind::Experiment => "experiment",
            RunKind::Suite => "suite",
            RunKind::Record => "recording",
            RunKind::Replay => "replay",
            RunKind::Tune => "tuning run",
            RunKind::Soak => "soak",
            RunKind::Profile => "profile",
            RunKind::Teach => "teach run",
        }
    }

    /// The files (or folders) whose presence marks a folder as this kind's
    /// run, the first being the one a finished run always leaves.
    pub fn markers(self) -> &'static [&'static str] {
        match self {
            RunKind::Experiment => &["run.toml"],
            RunKind::Suite => &["suite.json"],
            RunKind::Record => &[crate::dataset::RECORDING],
            RunKind::Replay => &["replay.json"],
            RunKind::Tune => &["tune.md"],
            // A soak cut short by a killed supervisor leaves only its learner's state.
            RunKind::Soak => &["soak.json", "learner-state"],
            RunKind::Profile => &["profile.json"],
            RunKind::Teach => &["frames.csv"],
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum OutDirError {
    #[error("{path} holds an earlier {kind} (its {marker}); pass --force to replace it, or give another --out")]
    Earlier { path: PathBuf, kind: &'static str, marker: &'static str },
    #[error(
        "{path} holds other runs' folders (e.g. {example}): --out is the folder of this run's own outputs, \
         not their parent; give --out {path}/NAME, or leave --out out for the default under runs/"
    )]
    Parent { path: PathBuf, example: PathBuf },
    #[error("{path} holds an earlier {kind} (its {marker}), not this command's; give another --out")]
    OtherKind { path: PathBuf, kind: &'static str, marker: &'static str },
    #[error(
        "{path} holds files this project did not write (e.g. {example}): --out is a folder of this run's own; \
         give a new or empty folder"
    )]
    Foreign { path: PathBuf, example: PathBuf },
    #[error("{path} is {what}, no run folder; give a folder of this run's own")]
    Reserved { path: PathBuf, what: &'static str },
    #[error("{path} is a symbolic link, which a run folder may not hold: a run's files are written only inside it")]
    Symlink { path: PathBuf },
    #[error("creating {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Lock(#[from] crate::folder_lock::LockError),
}

/// Refuses `dir` when one of its sub-folders is a run folder of any kind.
pub fn check_not_parent(dir: &Path) -> Result<(), OutDirError> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for e in entries.flatten() {
        let sub = e.path();
        if sub.is_dir() && RunKind::ALL.iter().any(|k| k.markers().iter().any(|m| sub.join(m).exists())) {
            return Err(OutDirError::Parent { path: dir.to_path_buf(), example: sub });
        }
    }
    Ok(())
}

/// A claimed run folder, held for the run. The folders the claim created
/// are removed again when it drops while they are still empty, so that a
/// run refused before it wrote anything (a recording that is not there, a
/// town that does not exist) leaves nothing behind; a folder with anything
/// in it is never removed.
#[must_use = "the claim removes the folders it created when it drops while they are empty"]
#[derive(Debug)]
pub struct Claim {
    /// Created by the claim, the run folder first.
    created: Vec<PathBuf>,
}

impl Drop for Claim {
    fn drop(&mut self) {
        remove_empty(&self.created);
    }
}

/// The folders that creating `dir` would make, `dir` first.
pub fn missing(dir: &Path) -> Vec<PathBuf> {
    dir.ancestors().take_while(|d| !d.as_os_str().is_empty() && !d.exists()).map(Path::to_path_buf).collect()
}

/// Removes `folders` (from [`missing`]) in order while they are empty.
pub fn remove_empty(folders: &[PathBuf]) {
    for d in folders {
        // remove_dir removes only an empty folder.
        if std::fs::remove_dir(d).is_err() {
            break;
        }
    }
}

/// Checks that `dir` may take a new run of `kind` and creates it: refused
/// when it holds other runs' folders, or an earlier run of `kind` and
/// `replace` is false. Replacing is the caller's to do: it knows which of
/// its files a new run rewrites.
pub fn claim(dir: &Path, kind: RunKind, replace: bool) -> Result<Claim, OutDirError> {
    check_reserved(dir)?;
    check_not_parent(dir)?;
    check_ours(dir, kind)?;
    check_earlier(dir, kind, replace)?;
    let created = missing(dir);
    create(dir)?;
    Ok(Claim { created })
}

/// [`claim`] for a run that holds its folder's lock for its lifetime
/// (experiments, soaks). The lock is taken before the check for an earlier
/// run, so that a live run is named by its pid rather than taken for an
/// earlier one, and after the check for a parent, so that a parent gets no
/// lock file.
pub fn claim_locked(dir: &Path, kind: RunKind, replace: bool) -> Result<crate::folder_lock::FolderLock, OutDirError> {
    check_reserved(dir)?;
    check_not_parent(dir)?;
    // A live run's folder is named by its pid before anything else is said of it.
    let lock = if std::fs::symlink_metadata(dir.join(LOCK)).is_ok_and(|m| m.is_file()) { Some(crate::folder_lock::FolderLock::acquire(dir)?) } else { None };
    check_ours(dir, kind)?;
    check_earlier(dir, kind, replace)?;
    let lock = match lock {
        Some(l) => l,
        None => {
            create(dir)?;
            crate::folder_lock::FolderLock::acquire(dir)?
        }
    };
    Ok(lock)
}

/// Refuses a filesystem root and the home folder, which are never a run's.
fn check_reserved(dir: &Path) -> Result<(), OutDirError> {
    let Ok(real) = dir.canonicalize() else { return Ok(()) };
    if real.parent().is_none() {
        return Err(OutDirError::Reserved { path: dir.to_path_buf(), what: "a filesystem root" });
    }
    let home = std::env::var_os("HOME").map(PathBuf::from).and_then(|h| h.canonicalize().ok());
    if home.is_some_and(|h| h == real) {
        return Err(OutDirError::Reserved { path: dir.to_path_buf(), what: "the home folder" });
    }
    Ok(())
}

/// The lock file of a run that holds its folder ([`claim_locked`]).
const LOCK: &str = ".lock";

/// What this project leaves in a run folder besides a run's marker: the
/// lock, a Slurm grid's scripts and logs (`slurm/`, docs/cluster.md) and a
/// sharded tuning's shard results (`shards/`), which its collect step
/// finds when it claims the folder.
const OWN: [&str; 3] = [LOCK, "slurm", "shards"];

/// Refuses a folder that is not this project's (a filesystem root or a
/// home folder: [`check_reserved`], which the claims run first); one whose
/// entries are symbolic links (a run's files would be
/// written through them, outside it); one holding another command's run;
/// one holding anything else that is not a run's (a person's own files).
/// A missing or empty folder, or one with a run of `kind`, passes.
fn check_ours(dir: &Path, kind: RunKind) -> Result<(), OutDirError> {
    if std::fs::symlink_metadata(dir).is_ok_and(|m| m.file_type().is_symlink()) {
        return Err(OutDirError::Symlink { path: dir.to_path_buf() });
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    let entries: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    if let Some(link) = entries.iter().find(|p| std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink())) {
        return Err(OutDirError::Symlink { path: link.clone() });
    }
    if kind.markers().iter().any(|m| dir.join(m).exists()) {
        return Ok(());
    }
    for other in RunKind::ALL {
        if let Some(marker) = other.markers().iter().find(|m| dir.join(m).exists()) {
            return Err(OutDirError::OtherKind { path: dir.to_path_buf(), kind: other.name(), marker });
        }
    }
    match entries.into_iter().find(|p| p.file_name().is_some_and(|n| !OWN.iter().any(|o| n == *o))) {
        Some(example) => Err(OutDirError::Foreign { path: dir.to_path_buf(), example }),
        None => Ok(()),
    }
}

fn check_earlier(dir: &Path, kind: RunKind, replace: bool) -> Result<(), OutDirError> {
    match kind.markers().iter().find(|m| dir.join(m).exists()) {
        Some(marker) if !replace => Err(OutDirError::Earlier { path: dir.to_path_buf(), kind: kind.name(), marker }),
        _ => Ok(()),
    }
}

fn create(dir: &Path) -> Result<(), OutDirError> {
    std::fs::create_dir_all(dir).map_err(|source| OutDirError::Io { path: dir.to_path_buf(), source })
}

/// The folder under which the commands' run folders go by default.
pub const RUNS: &str = "runs";

/// The default run folder of a command: `runs/NAME`.
pub fn default_dir(name: &str) -> PathBuf {
    Path::new(RUNS).join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_earlier_run_is_refused_unless_replaced() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("p");
        let _c = claim(&dir, RunKind::Profile, false).unwrap();
        std::fs::write(dir.join("profile.json"), "{}").unwrap();
        let e = claim(&dir, RunKind::Profile, false).unwrap_err();
        assert!(e.to_string().contains("holds an earlier profile (its profile.json)"), "{e}");
        let _c = claim(&dir, RunKind::Profile, true).unwrap();
        // Another kind's run in the same folder is refused, --force or not.
        let e = claim(&dir, RunKind::Soak, true).unwrap_err();
        assert!(matches!(e, OutDirError::OtherKind { kind: "profile", .. }), "{e}");
    }

    #[test]
    fn a_folder_that_is_not_a_runs_is_refused_even_when_replacing() {
        for root in ["/", "/."] {
            let e = claim(Path::new(root), RunKind::Experiment, true).unwrap_err();
            assert!(matches!(e, OutDirError::Reserved { .. }), "{root}: {e}");
        }
        // A person's own files, named like a run's but without its marker.
        let d = tempfile::tempdir().unwrap();
        for f in ["report.md", "summary.json", "model.qhebb"] {
            std::fs::write(d.path().join(f), "mine").unwrap();
        }
        let e = claim_locked(d.path(), RunKind::Experiment, true).unwrap_err();
        assert!(matches!(e, OutDirError::Foreign { .. }), "{e}");
        assert!(!d.path().join(LOCK).exists(), "a refused claim writes nothing");
        // A symbolic link inside, or the folder itself a link.
        let d = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink("../v1", d.path().join("learner.toml")).unwrap();
        assert!(matches!(claim_locked(d.path(), RunKind::Experiment, true), Err(OutDirError::Symlink { .. })));
        let e = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink(e.path(), d.path().join("link")).unwrap();
        std::fs::remove_file(d.path().join("learner.toml")).unwrap();
        assert!(matches!(claim(&d.path().join("link"), RunKind::Profile, false), Err(OutDirError::Symlink { .. })));
        // An empty folder, or one holding only a lock file, is a run's.
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join(LOCK), "").unwrap();
        drop(claim_locked(d.path(), RunKind::Soak, false).unwrap());
    }

    #[test]
    fn a_parent_of_run_folders_is_refused_even_when_replacing() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("a/learner-state")).unwrap();
        let e = claim(d.path(), RunKind::Experiment, true).unwrap_err();
        assert!(matches!(e, OutDirError::Parent { .. }), "{e}");
        assert!(e.to_string().contains("not their parent"), "{e}");
        // A folder whose sub-folders are no runs' is no parent (but a person's).
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("figures")).unwrap();
        check_not_parent(d.path()).unwrap();
        assert!(matches!(claim(d.path(), RunKind::Experiment, false), Err(OutDirError::Foreign { .. })));
    }

    #[test]
    fn a_refused_run_leaves_no_folder_and_a_run_keeps_its_own() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("runs/replay-x");
        drop(claim(&dir, RunKind::Replay, false).unwrap());
        assert!(!d.path().join("runs").exists(), "the empty folders the claim made are gone");
        let c = claim(&dir, RunKind::Replay, false).unwrap();
        std::fs::write(dir.join("replay.json"), "{}").unwrap();
        drop(c);
        assert!(dir.join("replay.json").is_file());
        // A folder that was there before the claim stays, empty or not.
        let empty = d.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        drop(claim(&empty, RunKind::Profile, false).unwrap());
        assert!(empty.is_dir());
    }

    #[test]
    fn a_live_run_is_named_and_a_parent_gets_no_lock_file() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("soak");
        let live = claim_locked(&dir, RunKind::Soak, false).unwrap();
        std::fs::create_dir_all(dir.join("learner-state")).unwrap();
        let e = claim_locked(&dir, RunKind::Soak, true).unwrap_err();
        assert!(matches!(e, OutDirError::Lock(crate::folder_lock::LockError::InUse { .. })), "{e}");
        drop(live);
        assert!(matches!(claim_locked(&dir, RunKind::Soak, false), Err(OutDirError::Earlier { .. })));
        assert!(matches!(claim_locked(d.path(), RunKind::Soak, true), Err(OutDirError::Parent { .. })));
        assert!(!d.path().join(".lock").exists());
    }
}
