//! Loading frames from image files into the packed RGB layout GIST takes.

use std::path::{Path, PathBuf};

/// An 8-bit RGB frame, row-major, `rows * cols * 3` bytes.
#[derive(Debug, Clone)]
pub struct RgbFrame {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<u8>,
}

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("cannot read image {path}: {source}")]
    Read { path: PathBuf, source: image::ImageError },
    #[error("image {path} is empty ({cols} x {rows})")]
    Empty { path: PathBuf, rows: usize, cols: usize },
}

/// Decodes any supported file (by content, not extension) to RGB; alpha
/// is dropped, grey is expanded.
pub fn load_rgb(path: &Path) -> Result<RgbFrame, ImageError> {
    let read_err = |source| ImageError::Read { path: path.to_path_buf(), source };
    let img = image::ImageReader::open(path)
        .map_err(|e| read_err(image::ImageError::IoError(e)))?
        .with_guessed_format()
        .map_err(|e| read_err(image::ImageError::IoError(e)))?
        .decode()
        .map_err(read_err)?
        .into_rgb8();
    let (cols, rows) = (img.width() as usize, img.height() as usize);
    if rows == 0 || cols == 0 {
        return Err(ImageError::Empty { path: path.to_path_buf(), rows, cols });
    }
    Ok(RgbFrame { rows, cols, data: img.into_raw() })
}
