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
    #[error("image {path} is {cols} x {rows}; the largest side this reads is {MAX_SIDE} pixels (GIST resizes every frame to 256 x 256)")]
    TooLarge { path: PathBuf, rows: u32, cols: u32 },
}

/// The largest image side `load_rgb` decodes: a small file can announce a
/// huge image (a 2.6 MB PNG of 10000 x 10000), and decoding it would take
/// minutes and gigabytes for a descriptor that resizes to 256 x 256.
pub const MAX_SIDE: u32 = 8192;

/// Decodes any supported file (by content, not extension) to RGB; alpha
/// is dropped, grey is expanded.
pub fn load_rgb(path: &Path) -> Result<RgbFrame, ImageError> {
    let read_err = |source| ImageError::Read { path: path.to_path_buf(), source };
    let open = || -> Result<_, ImageError> {
        image::ImageReader::open(path)
            .map_err(|e| read_err(image::ImageError::IoError(e)))?
            .with_guessed_format()
            .map_err(|e| read_err(image::ImageError::IoError(e)))
    };
    // The header's size first, before anything is allocated for the pixels.
    let (w, h) = open()?.into_dimensions().map_err(read_err)?;
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(ImageError::TooLarge { path: path.to_path_buf(), rows: h, cols: w });
    }
    let img = open()?.decode().map_err(read_err)?.into_rgb8();
    let (cols, rows) = (img.width() as usize, img.height() as usize);
    if rows == 0 || cols == 0 {
        return Err(ImageError::Empty { path: path.to_path_buf(), rows, cols });
    }
    Ok(RgbFrame { rows, cols, data: img.into_raw() })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file announcing a side above the bound is refused before its
    /// pixels are decoded; one at the bound loads.
    #[test]
    fn an_oversized_image_is_refused_by_its_header() {
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.png");
        image::RgbImage::new(MAX_SIDE + 1, 1).save(&big).unwrap();
        let err = load_rgb(&big).unwrap_err();
        assert!(matches!(err, ImageError::TooLarge { cols, rows: 1, .. } if cols == MAX_SIDE + 1), "{err}");
        assert!(err.to_string().contains("8192"), "the error names the limit: {err}");
        let ok = dir.path().join("ok.png");
        image::RgbImage::new(MAX_SIDE, 1).save(&ok).unwrap();
        assert_eq!(load_rgb(&ok).unwrap().cols, MAX_SIDE as usize);
    }
}
