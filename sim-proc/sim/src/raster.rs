//! A small RGB raster canvas for maps and report plots: thick lines, discs,
//! rectangles and a built-in 5x7 bitmap font, saved as PNG.
//!
//! Kept dependency-free (beyond `image` for the PNG) so maps and plots look
//! the same on every machine, with no system fonts needed.

use std::path::Path;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// DejaVu Sans Mono (assets/DejaVuSansMono.LICENSE): the typeface of the
/// teach window and of the report figures, embedded so that both look the
/// same on every machine with no system fonts.
pub const FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");

/// Errors writing a canvas.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    #[error("cannot write image {path}: {source}")]
    Write { path: String, source: image::ImageError },
}

/// A row-major RGB8 image.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: Rgb) -> Self {
        let mut pixels = Vec::with_capacity(width as usize * height as usize * 3);
        for _ in 0..width as usize * height as usize {
            pixels.extend_from_slice(&background);
        }
        Self { width, height, pixels }
    }

    /// Wraps an existing RGB8 buffer (e.g. a camera frame) of `width * height * 3` bytes.
    pub fn from_rgb(width: u32, height: u32, pixels: Vec<u8>) -> Option<Self> {
        (pixels.len() == width as usize * height as usize * 3).then_some(Self { width, height, pixels })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGB8 bytes, row-major.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// The colour at `(x, y)`, `None` outside.
    pub fn get(&self, x: i64, y: i64) -> Option<Rgb> {
        self.index(x, y).map(|i| [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]])
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height).then(|| (y as usize * self.width as usize + x as usize) * 3)
    }

    /// Sets one pixel; outside the canvas is ignored (drawing clips).
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if let Some(i) = self.index(x, y) {
            self.pixels[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Copies a `w x h` RGB8 image (row-major) with its top-left at `(x0, y0)`, clipped.
    pub fn blit(&mut self, x0: i64, y0: i64, w: u32, h: u32, rgb: &[u8]) {
        let (cw, ch) = (i64::from(self.width), i64::from(self.height));
        let (sx0, sx1) = ((-x0).max(0), i64::from(w).min(cw - x0));
        if sx1 <= sx0 || rgb.len() < w as usize * h as usize * 3 {
            return;
        }
        for sy in (-y0).max(0)..i64::from(h).min(ch - y0) {
            let src = (sy as usize * w as usize + sx0 as usize) * 3;
            let dst = ((y0 + sy) as usize * self.width as usize + (x0 + sx0) as usize) * 3;
            let n = (sx1 - sx0) as usize * 3;
            self.pixels[dst..dst + n].copy_from_slice(&rgb[src..src + n]);
        }
    }

    /// Fills the axis-aligned rectangle `[x0, x1) x [y0, y1)`.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        if x1 <= x0 {
            return;
        }
        let w = self.width as usize;
        for y in y0..y1 {
            let row = (y as usize * w + x0 as usize) * 3..(y as usize * w + x1 as usize) * 3;
            for px in self.pixels[row].chunks_exact_mut(3) {
                px.copy_from_slice(&c);
            }
        }
    }

    /// A filled disc of radius `r` pixels centred at `(cx, cy)`.
    pub fn disc(&mut self, cx: f32, cy: f32, r: f32, c: Rgb) {
        let r2 = r * r;
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f32 - cx, y as f32 - cy);
                if dx * dx + dy * dy <= r2 {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// A line of `width` pixels from `a` to `b` (sub-pixel end points).
    pub fn line(&mut self, a: [f32; 2], b: [f32; 2], width: f32, c: Rgb) {
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        let r = (width / 2.0).max(0.5);
        for s in 0..=steps {
            let t = s as f32 / steps as f32;
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            if r <= 0.5 {
                self.put(x.round() as i64, y.round() as i64, c);
            } else {
                self.disc(x, y, r, c);
            }
        }
    }

    /// A polyline through `points`.
    pub fn polyline(&mut self, points: &[[f32; 2]], width: f32, c: Rgb) {
        for w in points.windows(2) {
            self.line(w[0], w[1], width, c);
        }
    }

    /// Writes the canvas as PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), RasterError> {
        image::save_buffer(path, &self.pixels, self.width, self.height, image::ExtendedColorType::Rgb8)
            .map_err(|source| RasterError::Write { path: path.display().to_string(), source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_marks_its_pixels() {
        let mut c = Canvas::new(40, 20, [0, 0, 0]);
        c.line([0.0, 10.0], [39.0, 10.0], 1.0, [255, 0, 0]);
        assert_eq!(c.get(20, 10), Some([255, 0, 0]));
        assert_eq!(c.get(20, 5), Some([0, 0, 0]));
        assert_eq!(c.get(-1, 0), None);
    }

    #[test]
    fn png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.png");
        let mut c = Canvas::new(8, 4, [1, 2, 3]);
        c.put(7, 3, [9, 9, 9]);
        c.save_png(&path).unwrap();
        let back = image::open(&path).unwrap().to_rgb8();
        assert_eq!(back.as_raw().as_slice(), c.pixels());
    }
}
