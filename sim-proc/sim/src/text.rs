//! Anti-aliased text in the embedded DejaVu Sans Mono ([`FONT_TTF`]), for
//! everything drawn on a [`Canvas`]: maps, report figures, the teach window.

use std::collections::HashMap;

use crate::raster::{Canvas, Rgb, FONT_TTF};
use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};

/// A rasterised glyph: its coverage, and where it sits from the pen position.
struct Glyph {
    dx: i64,
    dy: i64,
    w: usize,
    coverage: Vec<f32>,
    advance: f32,
}

/// The one typeface, with the glyphs drawn so far: a HUD says the same few
/// characters every frame, so each is rasterised once.
pub struct Text {
    font: FontRef<'static>,
    glyphs: HashMap<(char, u32), Glyph>,
}

impl Default for Text {
    fn default() -> Self {
        Self::new()
    }
}

impl Text {
    pub fn new() -> Self {
        Self { font: FontRef::try_from_slice(FONT_TTF).expect("the embedded font parses"), glyphs: HashMap::new() }
    }

    /// Width of `s` at `px` pixels tall.
    pub fn width(&self, px: f32, s: &str) -> f32 {
        let sf = self.font.as_scaled(PxScale::from(px));
        s.chars().map(|ch| sf.h_advance(sf.glyph_id(ch))).sum()
    }

    /// The largest size from `px` down (in half pixels, to `min`) at which
    /// every one of `lines` is at most `room` wide: text that shrinks to
    /// its panel rather than run past it.
    pub fn fit(&self, px: f32, min: f32, room: f32, lines: &[&str]) -> f32 {
        let mut px = px;
        while px > min && lines.iter().any(|s| self.width(px, s) > room) {
            px -= 0.5;
        }
        px
    }

    /// Draws `s` with its top-left corner at `(x, y)`, `px` pixels tall;
    /// returns its width. The pen advances by whole glyph advances from `x`,
    /// and glyphs are placed on whole pixels (a monospace HUD needs no more).
    pub fn draw(&mut self, c: &mut Canvas, x: f32, y: f32, px: f32, s: &str, color: Rgb) -> f32 {
        let baseline = (y + self.font.as_scaled(PxScale::from(px)).ascent()).round();
        let mut caret = x;
        for ch in s.chars() {
            let g = self.glyph(ch, px);
            let (gx, gy) = (caret.round() as i64 + g.dx, baseline as i64 + g.dy);
            for (i, &a) in g.coverage.iter().enumerate() {
                if a > 0.0 {
                    blend(c, gx + (i % g.w) as i64, gy + (i / g.w) as i64, color, a);
                }
            }
            caret += g.advance;
        }
        caret - x
    }

    fn glyph(&mut self, ch: char, px: f32) -> &Glyph {
        let font = &self.font;
        self.glyphs.entry((ch, (px * 16.0) as u32)).or_insert_with(|| {
            let scale = PxScale::from(px);
            let sf = font.as_scaled(scale);
            let id = sf.glyph_id(ch);
            let advance = sf.h_advance(id);
            match font.outline_glyph(id.with_scale_and_position(scale, point(0.0, 0.0))) {
                Some(outline) => {
                    let b = outline.px_bounds();
                    let (w, h) = (b.width() as usize, b.height() as usize);
                    let mut coverage = vec![0.0; w * h];
                    outline.draw(|x, y, a| {
                        if let Some(v) = coverage.get_mut(y as usize * w + x as usize) {
                            *v = a;
                        }
                    });
                    Glyph { dx: b.min.x as i64, dy: b.min.y as i64, w: w.max(1), coverage, advance }
                }
                None => Glyph { dx: 0, dy: 0, w: 1, coverage: Vec::new(), advance },
            }
        })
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
        let mut t = Text::new();
        let mut c = Canvas::new(200, 40, [0, 0, 0]);
        let w = t.draw(&mut c, 2.0, 2.0, 20.0, "teach", [255, 255, 255]);
        assert!(w > 50.0 && w < 80.0, "{w}");
        let lit = c.pixels().chunks(3).filter(|p| p[0] > 128).count();
        assert!(lit > 100, "{lit} lit pixels");
        // Anti-aliased: some pixels are neither background nor ink.
        assert!(c.pixels().chunks(3).any(|p| p[0] > 30 && p[0] < 220));
    }
}
