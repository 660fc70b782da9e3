//! Anti-aliased text from DejaVu Sans Mono, embedded so the window looks
//! the same on every machine (assets/DejaVuSansMono.LICENSE).

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use sim::raster::{Canvas, Rgb};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");

/// The window's one typeface.
pub struct Text {
    font: FontRef<'static>,
}

impl Default for Text {
    fn default() -> Self {
        Self::new()
    }
}

impl Text {
    pub fn new() -> Self {
        Self { font: FontRef::try_from_slice(FONT).expect("the embedded font parses") }
    }

    /// Width of `s` at `px` pixels tall.
    pub fn width(&self, px: f32, s: &str) -> f32 {
        let sf = self.font.as_scaled(PxScale::from(px));
        s.chars().map(|ch| sf.h_advance(sf.glyph_id(ch))).sum()
    }

    /// Draws `s` with its top-left corner at `(x, y)`, `px` pixels tall;
    /// returns its width.
    pub fn draw(&self, c: &mut Canvas, x: f32, y: f32, px: f32, s: &str, color: Rgb) -> f32 {
        let scale = PxScale::from(px);
        let sf = self.font.as_scaled(scale);
        let baseline = y + sf.ascent();
        let mut caret = x;
        for ch in s.chars() {
            let id = sf.glyph_id(ch);
            let glyph = id.with_scale_and_position(scale, point(caret, baseline));
            caret += sf.h_advance(id);
            if let Some(outline) = self.font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    blend(c, b.min.x as i64 + i64::from(gx), b.min.y as i64 + i64::from(gy), color, coverage);
                });
            }
        }
        caret - x
    }
}

/// Mixes `color` into the pixel at `(x, y)` with opacity `alpha`.
pub fn blend(c: &mut Canvas, x: i64, y: i64, color: Rgb, alpha: f32) {
    if let Some(bg) = c.get(x, y) {
        let a = alpha.clamp(0.0, 1.0);
        let mix = |i: usize| (f32::from(bg[i]) + (f32::from(color[i]) - f32::from(bg[i])) * a).round() as u8;
        c.put(x, y, [mix(0), mix(1), mix(2)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_in_lower_case_too() {
        let t = Text::new();
        let mut c = Canvas::new(200, 40, [0, 0, 0]);
        let w = t.draw(&mut c, 2.0, 2.0, 20.0, "teach", [255, 255, 255]);
        assert!(w > 50.0 && w < 80.0, "{w}");
        let lit = c.pixels().chunks(3).filter(|p| p[0] > 128).count();
        assert!(lit > 100, "{lit} lit pixels");
        // Anti-aliased: some pixels are neither background nor ink.
        assert!(c.pixels().chunks(3).any(|p| p[0] > 30 && p[0] < 220));
    }
}
