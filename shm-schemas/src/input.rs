//! Reading a configuration file that a person names (`--config`,
//! `--learner-config`, `--params`, `QHEBB_FEATURE_RANGE`): one bounded
//! reader for every process, so that `/dev/zero`, a FIFO or a huge file is
//! refused with a clear error instead of blocking or exhausting memory.

use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest configuration file read; the project's own are a few KB.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// Why a configuration file was not read.
#[derive(Debug, thiserror::Error)]
pub enum ReadConfigError {
    #[error("reading {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path} is {kind}, not a regular file")]
    NotAFile { path: PathBuf, kind: &'static str },
    #[error("{path} is larger than {limit} bytes, too large for a configuration file")]
    TooLarge { path: PathBuf, limit: u64 },
    #[error("{path} is not UTF-8 text")]
    NotText { path: PathBuf },
}

/// Reads `path` as UTF-8 text of at most [`MAX_CONFIG_BYTES`]: a regular
/// file only (checked before it is opened, so a FIFO never blocks).
pub fn read_config(path: &Path) -> Result<String, ReadConfigError> {
    let io = |source| ReadConfigError::Io { path: path.to_path_buf(), source };
    let kind = std::fs::metadata(path).map_err(io)?.file_type();
    if !kind.is_file() {
        use std::os::unix::fs::FileTypeExt;
        let kind = match () {
            () if kind.is_dir() => "a folder",
            () if kind.is_fifo() => "a FIFO",
            () if kind.is_char_device() || kind.is_block_device() => "a device",
            () if kind.is_socket() => "a socket",
            () => "not a file",
        };
        return Err(ReadConfigError::NotAFile { path: path.to_path_buf(), kind });
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path).map_err(io)?.take(MAX_CONFIG_BYTES + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > MAX_CONFIG_BYTES {
        return Err(ReadConfigError::TooLarge { path: path.to_path_buf(), limit: MAX_CONFIG_BYTES });
    }
    String::from_utf8(bytes).map_err(|_| ReadConfigError::NotText { path: path.to_path_buf() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_fifos_folders_and_huge_files_are_refused() {
        assert!(matches!(read_config(Path::new("/dev/zero")), Err(ReadConfigError::NotAFile { kind: "a device", .. })));
        let d = tempfile::tempdir().unwrap();
        assert!(matches!(read_config(d.path()), Err(ReadConfigError::NotAFile { kind: "a folder", .. })));
        let fifo = d.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo reads the NUL-terminated path only.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert!(matches!(read_config(&fifo), Err(ReadConfigError::NotAFile { kind: "a FIFO", .. })));
        let big = d.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; MAX_CONFIG_BYTES as usize + 1]).unwrap();
        assert!(matches!(read_config(&big), Err(ReadConfigError::TooLarge { .. })));
        let ok = d.path().join("ok.toml");
        std::fs::write(&ok, "seed = 2\n").unwrap();
        assert_eq!(read_config(&ok).unwrap(), "seed = 2\n");
    }
}
