//! The run key: a random secret the supervisor makes for each run and hands
//! to each child it starts through an inherited pipe (never the environment,
//! which any process of the user can read and copy). Every message carries
//! a tag of its header keyed with it, so a process that was given the run's
//! id and root but not its key (a second `learner-proc` started by hand, a
//! copied command line) is refused by every receiver of the run, and can
//! itself verify nothing it receives.

use std::io::Read as _;
use std::os::fd::{FromRawFd as _, OwnedFd};

use crate::messages::Header;

/// Environment variable naming the file descriptor the key is read from
/// (the number is no secret; the pipe behind it is).
pub const ENV_KEY_FD: &str = "QHEBB_KEY_FD";

/// The descriptor a child finds its key on.
pub const KEY_FD: i32 = 3;

/// Why a process has no key of the run.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    #[error("{ENV_KEY_FD} is not set: this process was not started by the run's supervisor, which hands each child the run's key")]
    NotHandedDown,
    #[error("{ENV_KEY_FD}={0:?} is not a file descriptor number")]
    BadFd(String),
    #[error("reading the run's key from descriptor {fd}: {source} (only the run's supervisor can hand it down)")]
    Read { fd: i32, source: std::io::Error },
    #[error("no randomness for a run key: {0}")]
    Random(std::io::Error),
    #[error("a pipe for the run's key: {0}")]
    Pipe(std::io::Error),
}

/// 128 random bits of one run.
#[derive(Clone, PartialEq, Eq)]
pub struct RunKey([u8; 16]);

impl std::fmt::Debug for RunKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RunKey(..)")
    }
}

impl RunKey {
    /// A fresh key from the kernel's random source.
    pub fn fresh() -> Result<Self, KeyError> {
        let mut k = [0u8; 16];
        let mut got = 0;
        while got < k.len() {
            // SAFETY: getrandom(2) writes at most the given length into the buffer.
            let n = unsafe { libc::getrandom(k[got..].as_mut_ptr().cast(), k.len() - got, 0) };
            if n < 0 {
                let e = std::io::Error::last_os_error();
                if e.kind() != std::io::ErrorKind::Interrupted {
                    return Err(KeyError::Random(e));
                }
                continue;
            }
            got += n as usize;
        }
        Ok(Self(k))
    }

    /// A key of the given bytes (tests; a process that wants a key of its own).
    pub fn from_bytes(k: [u8; 16]) -> Self {
        Self(k)
    }

    /// The key handed down to this process: read from the descriptor
    /// [`ENV_KEY_FD`] names, which is closed afterwards (so call it once:
    /// [`crate::RunIdentity::from_env`] does).
    pub fn handed_down() -> Result<Self, KeyError> {
        let v = std::env::var(ENV_KEY_FD).map_err(|_| KeyError::NotHandedDown)?;
        let fd: i32 = v.parse().map_err(|_| KeyError::BadFd(v.clone()))?;
        if fd < 0 {
            return Err(KeyError::BadFd(v));
        }
        // SAFETY: fcntl(F_GETFD) only asks whether the descriptor is open.
        if unsafe { libc::fcntl(fd, libc::F_GETFD) } < 0 {
            return Err(KeyError::Read { fd, source: std::io::Error::last_os_error() });
        }
        // SAFETY: the descriptor is open (checked above) and handed to this
        // process for this one read; nothing else in the process uses it.
        let mut file = std::fs::File::from(unsafe { OwnedFd::from_raw_fd(fd) });
        let mut k = [0u8; 16];
        file.read_exact(&mut k).map_err(|source| KeyError::Read { fd, source })?;
        Ok(Self(k))
    }

    /// A pipe holding the key, for a child: the read end, close-on-exec
    /// (the child gets it as [`KEY_FD`] through `dup2`; see
    /// [`RunKey::inherit_in_child`] and [`crate::RunIdentity::hand_down`]).
    pub fn pipe(&self) -> Result<OwnedFd, KeyError> {
        let mut fds = [0i32; 2];
        // SAFETY: pipe2 writes two descriptors into the array.
        if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
            return Err(KeyError::Pipe(std::io::Error::last_os_error()));
        }
        // SAFETY: both descriptors were just created and are owned here.
        let (read, write) = unsafe { (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
        let mut w = std::fs::File::from(write);
        std::io::Write::write_all(&mut w, &self.0).map_err(KeyError::Pipe)?;
        Ok(read)
    }

    /// In a forked child before exec: makes `read` (from [`RunKey::pipe`])
    /// the child's [`KEY_FD`], open across exec. Async-signal-safe.
    pub fn inherit_in_child(fd: std::os::fd::RawFd) -> std::io::Result<()> {
        // SAFETY: dup2 and fcntl are async-signal-safe and act on
        // descriptors this process holds.
        let r = unsafe {
            if fd == KEY_FD {
                // dup2 onto itself keeps close-on-exec: clear it instead.
                libc::fcntl(fd, libc::F_SETFD, 0)
            } else {
                libc::dup2(fd, KEY_FD)
            }
        };
        if r < 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(())
    }

    /// The tag of `h`: SipHash-2-4 under this key of every header field but
    /// the tag itself.
    pub fn tag(&self, h: &Header) -> u64 {
        use std::hash::Hasher as _;
        let mut s = siphasher::sip::SipHasher24::new_with_key(&self.0);
        let mut copy = *h;
        copy.tag = 0;
        s.write(bytemuck::bytes_of(&copy));
        s.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::MessageKind;

    #[test]
    fn a_tag_needs_the_key_and_the_header() {
        let (a, b) = (RunKey::fresh().unwrap(), RunKey::fresh().unwrap());
        assert_ne!(a, b);
        let mut h = Header::new(5, MessageKind::Control, 9, 3);
        let t = a.tag(&h);
        assert_ne!(t, b.tag(&h), "another key, another tag");
        h.tag = t;
        assert_eq!(a.tag(&h), t, "the tag field is not tagged");
        h.frame_id = 4;
        assert_ne!(a.tag(&h), t, "another frame, another tag");
        assert_eq!(format!("{a:?}"), "RunKey(..)", "the key is never printed");
    }

    #[test]
    fn the_pipe_holds_the_key() {
        let k = RunKey::fresh().unwrap();
        let read = k.pipe().unwrap();
        let mut got = [0u8; 16];
        std::fs::File::from(read).read_exact(&mut got).unwrap();
        assert_eq!(RunKey(got), k);
    }
}
