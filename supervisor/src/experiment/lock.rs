//! One run per run folder: an exclusive `flock` on `RUN/.lock`, held for
//! the run's lifetime. The kernel drops it when the process dies, so a
//! killed run never leaves a stale lock behind.

use std::fs::File;
use std::io::Write as _;
use std::os::fd::AsRawFd;
use std::path::Path;

use super::ExperimentError;

/// The held lock; dropping it (or the process ending) releases it.
#[derive(Debug)]
pub struct RunLock {
    _file: File,
}

impl RunLock {
    /// Takes the lock of `dir`, or says which process holds it.
    pub fn acquire(dir: &Path) -> Result<Self, ExperimentError> {
        let path = dir.join(".lock");
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(super::io("opening", &path))?;
        // SAFETY: `file` is an open descriptor for the whole call; flock
        // only reads the descriptor and the flag bits.
        let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if rc != 0 {
            let err = std::io::Error::last_os_error();
            if err.raw_os_error() == Some(libc::EWOULDBLOCK) {
                let pid = std::fs::read_to_string(&path).unwrap_or_default().trim().to_string();
                return Err(ExperimentError::Locked { path: dir.display().to_string(), pid });
            }
            return Err(super::io("locking", &path)(err));
        }
        file.set_len(0).map_err(super::io("writing", &path))?;
        write!(file, "{}", std::process::id()).map_err(super::io("writing", &path))?;
        Ok(Self { _file: file })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_run_of_one_folder_is_refused_until_the_first_ends() {
        let dir = tempfile::tempdir().unwrap();
        let first = RunLock::acquire(dir.path()).unwrap();
        match RunLock::acquire(dir.path()) {
            Err(ExperimentError::Locked { pid, .. }) => assert_eq!(pid, std::process::id().to_string()),
            other => panic!("second lock: {other:?}"),
        }
        drop(first);
        RunLock::acquire(dir.path()).expect("free again once the first run ended");
    }
}
