//! Bird's-eye map of a town: roads, junctions, props and the numbered
//! segments (start disc with its number, route line, end square).

use std::path::Path;

use crate::geometry::route::offset_along_normals;
use crate::raster::{Canvas, RasterError, Rgb};
use crate::text::Text;
use crate::town::{PropKind, Town};

const GRASS: Rgb = [118, 160, 88];
const ASPHALT: Rgb = [70, 70, 74];
const SIDEWALK: Rgb = [175, 172, 165];
const MARKING: Rgb = [235, 235, 235];
const BUILDING: Rgb = [150, 120, 100];
const BARN: Rgb = [150, 45, 40];
const TREE: Rgb = [40, 100, 40];
const POLE: Rgb = [30, 30, 30];
const FENCE: Rgb = [110, 80, 50];
const FIELD: Rgb = [190, 175, 90];
/// Distinct route colours, cycled by segment index.
const ROUTE: [Rgb; 6] = [[230, 40, 40], [40, 90, 230], [240, 160, 20], [200, 40, 200], [20, 200, 220], [250, 250, 60]];

/// Longest image side (pixels); the scale is at most 2 px per metre.
const MAX_SIDE: f32 = 2400.0;

/// World-to-pixel transform of a map (y flipped so north is up); reports
/// draw driven routes over a map with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Pixels per metre.
    pub scale: f32,
    min: [f32; 2],
    max_y: f32,
}

impl View {
    /// Pixel position of the world point `p`.
    pub fn px(&self, p: [f32; 2]) -> [f32; 2] {
        [(p[0] - self.min[0]) * self.scale, (self.max_y - p[1]) * self.scale]
    }

    /// Pixel positions of a world polyline.
    pub fn line(&self, pts: &[[f32; 2]]) -> Vec<[f32; 2]> {
        pts.iter().map(|&p| self.px(p)).collect()
    }
}

/// Height of the caption band under a map (pixels): the caption, the
/// legend and the scale bar live there, never over the town.
pub const CAPTION_BAND: u32 = 78;

/// Draws the map of `town`: roads, props and the numbered segments, with a
/// caption band (title, legend, scale bar).
pub fn render_map(town: &Town) -> Canvas {
    let (c, view) = base_map(town);
    let mut c = with_caption_band(&c);
    let scale = view.scale;
    let mut text = Text::new();
    draw_segments(&mut c, &view, town, scale, &mut text);
    let title = format!("{}: {} segments, numbered from 0; disc start, square end", town.name, town.segments.len());
    caption(&mut c, &mut text, &view, &title, &[]);
    c
}

/// `map` with an empty white band of [`CAPTION_BAND`] pixels below it.
pub fn with_caption_band(map: &Canvas) -> Canvas {
    // Rows are contiguous: the band is white rows appended to the pixels.
    let (w, h) = (map.width(), map.height());
    let mut pixels = map.pixels().to_vec();
    pixels.resize(pixels.len() + (w * CAPTION_BAND * 3) as usize, 255);
    Canvas::from_rgb(w, h + CAPTION_BAND, pixels).expect("the size matches the pixels")
}

/// Writes the caption band of a map made by [`with_caption_band`]: `title`
/// on its first line; on the second the legend (a swatch per entry) and a
/// scale bar of a round length.
pub fn caption(c: &mut Canvas, text: &mut Text, view: &View, title: &str, legend: &[(&str, Rgb)]) {
    let (w, h) = (c.width() as i64, c.height() as i64);
    let top = h - i64::from(CAPTION_BAND);
    let ink = [20, 20, 20];
    // Text shrinks to the map's width rather than run past it.
    let room = w as f32 - 16.0;
    text.draw(c, 8.0, (top + 5) as f32, text.fit(16.0, 9.0, room, &[title]), title, ink);
    let legend_text: String = legend.iter().map(|(l, _)| format!("      {l}   ")).collect();
    let lpx = text.fit(14.0, 9.0, room, &[&legend_text]);
    let mut y = top + 29;
    let mut x = 8.0;
    for (label, colour) in legend {
        c.fill_rect(x as i64, y + 4, x as i64 + 22, y + 10, *colour);
        x += 28.0;
        x += text.draw(c, x, y as f32, lpx, label, ink) + 18.0;
    }
    // The scale bar: the round length closest to a fifth of the width, on
    // the legend's line when it fits beside it, else on its own.
    let target = (w as f32 / 5.0) / view.scale;
    let metres =
        [10.0f32, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0].into_iter().min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs())).unwrap_or(100.0);
    let len = (metres * view.scale) as i64;
    let label = format!("{metres:.0} m");
    let lw = text.width(14.0, &label) as i64;
    if x as i64 + len + lw + 32 > w {
        y += 24;
    }
    let x1 = w - 12 - lw - 8;
    let x0 = x1 - len;
    c.fill_rect(x0, y + 6, x1, y + 9, ink);
    c.fill_rect(x0, y + 1, x0 + 2, y + 14, ink);
    c.fill_rect(x1 - 2, y + 1, x1, y + 14, ink);
    text.draw(c, (x1 + 8) as f32, y as f32, 14.0, &label, ink);
}

/// Draws roads and props only, and returns the transform for overlays.
pub fn base_map(town: &Town) -> (Canvas, View) {
    let size = town.bounds.size();
    let scale = (MAX_SIDE / size[0].max(size[1])).min(2.0);
    let view = View { scale, min: town.bounds.min, max_y: town.bounds.max[1] };
    let (w, h) = ((size[0] * scale).ceil() as u32 + 1, (size[1] * scale).ceil() as u32 + 1);
    let mut c = Canvas::new(w, h, GRASS);

    for prop in &town.props {
        if let PropKind::Field { w, d } = prop.kind {
            fill_rotated_rect(&mut c, &view, prop.position, w, d, prop.yaw, FIELD);
        }
    }
    for road in &town.roads {
        if let Some(sw) = road.sidewalk {
            c.polyline(&view.line(&road.centerline), 2.0 * (road.half_width() + sw.width) * scale, SIDEWALK);
        }
    }
    for road in &town.roads {
        c.polyline(&view.line(&road.centerline), 2.0 * road.paved_half_width() * scale, ASPHALT);
    }
    for j in &town.junctions {
        let r = j.half_size();
        fill_rotated_rect(&mut c, &view, j.center, 2.0 * r, 2.0 * r, 0.0, ASPHALT);
    }
    for j in &town.junctions {
        if let Some(sw) = j.sidewalk {
            for curb in &j.curbs {
                c.polyline(&view.line(&offset_along_normals(curb, 0.5 * sw.width)), sw.width * scale, SIDEWALK);
            }
        }
    }
    let mark_w = (0.3 * scale).max(1.0);
    for road in &town.roads {
        c.polyline(&view.line(&road.centerline), mark_w, MARKING);
        for off in [road.half_width(), -road.half_width()] {
            c.polyline(&view.line(&offset_along_normals(&road.centerline, off)), mark_w, MARKING);
        }
    }
    for prop in &town.props {
        match prop.kind {
            PropKind::Building { w, d, .. } => fill_rotated_rect(&mut c, &view, prop.position, w, d, prop.yaw, BUILDING),
            PropKind::Barn { w, d, .. } => fill_rotated_rect(&mut c, &view, prop.position, w, d, prop.yaw, BARN),
            PropKind::Tree { crown_radius, .. } => {
                let p = view.px(prop.position);
                c.disc(p[0], p[1], (crown_radius * scale).max(1.5), TREE);
            }
            PropKind::Pole { .. } => {
                let p = view.px(prop.position);
                c.disc(p[0], p[1], (0.4 * scale).max(1.0), POLE);
            }
            PropKind::Fence { length, .. } => {
                let (s, co) = prop.yaw.sin_cos();
                let [x, y] = prop.position;
                let a = [x - 0.5 * length * co, y - 0.5 * length * s];
                let b = [x + 0.5 * length * co, y + 0.5 * length * s];
                c.line(view.px(a), view.px(b), (0.4 * scale).max(1.0), FENCE);
            }
            PropKind::Field { .. } => {}
        }
    }
    (c, view)
}

fn draw_segments(c: &mut Canvas, view: &View, town: &Town, scale: f32, text: &mut Text) {
    let px = if scale >= 1.5 { 22.0 } else { 15.0 };
    for (i, seg) in town.segments.iter().enumerate() {
        let col = ROUTE[i % ROUTE.len()];
        c.polyline(&view.line(&seg.route), (1.2 * scale).max(2.0), col);
        let end = view.px([seg.end.x, seg.end.y]);
        let r = (2.0 * scale).max(3.0) as i64;
        c.fill_rect(end[0] as i64 - r, end[1] as i64 - r, end[0] as i64 + r, end[1] as i64 + r, col);
        let start = view.px([seg.start.x, seg.start.y]);
        c.disc(start[0], start[1], (2.5 * scale).max(4.0), col);
        label(c, text, start, &i.to_string(), px);
    }
}

/// A segment's number on a white box just above and right of `at` (pixels).
pub fn label(c: &mut Canvas, text: &mut Text, at: [f32; 2], s: &str, px: f32) {
    let (tw, th) = (text.width(px, s) as i64, px as i64);
    let (lx, ly) = (at[0] as i64 + 6, at[1] as i64 - th - 6);
    c.fill_rect(lx - 3, ly - 1, lx + tw + 3, ly + th + 2, [255, 255, 255]);
    text.draw(c, lx as f32, ly as f32, px, s, [0, 0, 0]);
}

/// Draws the map of `town` and writes it as PNG.
pub fn write_map(town: &Town, path: &Path) -> Result<(), RasterError> {
    render_map(town).save_png(path)
}

/// Fills a rectangle `w` x `d` metres centred at `center`, rotated by `yaw`.
fn fill_rotated_rect(c: &mut Canvas, view: &View, center: [f32; 2], w: f32, d: f32, yaw: f32, col: Rgb) {
    let p = view.px(center);
    let (hw, hd) = (0.5 * w * view.scale, 0.5 * d * view.scale);
    let r = (hw * hw + hd * hd).sqrt().ceil() as i64;
    // Pixel y points south, so the rotation is mirrored.
    let (s, co) = (-yaw).sin_cos();
    let (cx, cy) = (p[0] as i64, p[1] as i64);
    for y in cy - r..=cy + r {
        for x in cx - r..=cx + r {
            let (dx, dy) = (x as f32 + 0.5 - p[0], y as f32 + 0.5 - p[1]);
            let (lx, ly) = (co * dx + s * dy, -s * dx + co * dy);
            if lx.abs() <= hw && ly.abs() <= hd {
                c.put(x, y, col);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The caption band holds real text (anti-aliased: greys between the
    /// ink and the white, which a bitmap font never draws), the legend's
    /// swatches and a scale bar of a round length; nothing of it is drawn
    /// over the town.
    #[test]
    fn a_map_has_its_caption_legend_and_scale_bar_below_the_town() {
        let town = Town::from_spec("town1").unwrap();
        let (base, view) = base_map(&town);
        let mut c = with_caption_band(&base);
        assert_eq!((c.width(), c.height()), (base.width(), base.height() + CAPTION_BAND));
        let swatch = [230, 40, 40];
        caption(&mut c, &mut Text::new(), &view, "town1: a caption", &[("the model's drive", swatch)]);
        let band: Vec<Rgb> =
            (base.height()..c.height()).flat_map(|y| (0..c.width()).map(move |x| (x, y))).filter_map(|(x, y)| c.get(x.into(), y.into())).collect();
        let grey = band.iter().filter(|p| p[0] == p[1] && p[1] == p[2] && p[0] > 40 && p[0] < 215).count();
        assert!(grey > 100, "{grey} anti-aliased text pixels in the caption band");
        assert!(band.iter().filter(|p| **p == swatch).count() >= 22 * 6, "the legend's swatch");
        // The scale bar: the longest run of ink in a row of the band is a
        // round number of metres at the map's scale.
        let run = (base.height()..c.height())
            .map(|y| {
                let (mut best, mut cur) = (0, 0);
                for x in 0..c.width() {
                    cur = if c.get(x.into(), y.into()) == Some([20, 20, 20]) { cur + 1 } else { 0 };
                    best = best.max(cur);
                }
                best
            })
            .max()
            .unwrap();
        let metres = run as f32 / view.scale;
        assert!([10.0f32, 20.0, 50.0, 100.0, 200.0, 500.0].iter().any(|m| (m - metres).abs() <= 2.0 / view.scale + 0.5), "a scale bar of {metres} m");
        // Above the band the map is untouched.
        assert!((0..base.height()).all(|y| (0..base.width()).all(|x| c.get(x.into(), y.into()) == base.get(x.into(), y.into()))));
    }
}
