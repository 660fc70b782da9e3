//! Writing the files of a profile or soak run, errors naming the file.

use std::path::Path;

use runtime::error::RuntimeError;

/// An error about `path` that is not an `std::io::Error` (JSON, PNG).
pub fn err(path: &Path, e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Io { path: path.to_path_buf(), source: std::io::Error::other(e.to_string()) }
}

/// `std::fs::write` with the path in the error.
pub fn write(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), RuntimeError> {
    std::fs::write(path, contents).map_err(|source| RuntimeError::Io { path: path.to_path_buf(), source })
}
