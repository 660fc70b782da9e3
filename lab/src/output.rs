//! Writing the files of a profile or soak run, errors naming the file.

use std::path::{Path, PathBuf};

/// Why an output file was not written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("writing {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
    #[error("encoding {path}: {source}")]
    Json { path: PathBuf, source: serde_json::Error },
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

/// A JSON encoding error about `path`.
pub fn json(path: &Path) -> impl FnOnce(serde_json::Error) -> OutputError + '_ {
    move |source| OutputError::Json { path: path.to_path_buf(), source }
}

/// `std::fs::write` with the path in the error.
pub fn write(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), OutputError> {
    std::fs::write(path, contents).map_err(|source| OutputError::Write { path: path.to_path_buf(), source })
}

/// `std::fs::create_dir_all` with the path in the error.
pub fn create_dir(path: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(path).map_err(|source| OutputError::Write { path: path.to_path_buf(), source })
}
