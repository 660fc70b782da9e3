//! The bird's-eye map panel: the town's map (as `sim-proc map` draws it,
//! scaled to the panel once), the segment's route, the car's trail since
//! the segment started, and the car.

use sim::map::{base_map, View};
use sim::raster::{Canvas, Rgb};
use sim::town::Town;

use crate::layout::Rect;

const ROUTE: Rgb = [255, 150, 30];
/// The trail's colour; the e2e test counts these pixels.
pub const TRAIL: Rgb = [0, 230, 255];
const CAR: Rgb = [230, 30, 30];
const BACKGROUND: Rgb = [30, 34, 38];
/// Trail points closer than this to the last one are not kept (m).
const TRAIL_STEP: f32 = 0.5;

/// The map of one town, fitted to a panel.
pub struct MapPanel {
    base: Canvas,
    view: View,
    /// Panel pixels per full-map pixel, and the offset that centres the map.
    k: f32,
    offset: [f32; 2],
    segment: Option<u32>,
    trail: Vec<[f32; 2]>,
}

impl MapPanel {
    pub fn new(town: &Town, w: u32, h: u32) -> Self {
        let (full, view) = base_map(town);
        let k = (w as f32 / full.width() as f32).min(h as f32 / full.height() as f32);
        let (dw, dh) = (full.width() as f32 * k, full.height() as f32 * k);
        let offset = [(w as f32 - dw) / 2.0, (h as f32 - dh) / 2.0];
        let mut base = Canvas::new(w, h, BACKGROUND);
        // Box filter: each panel pixel averages the full-map pixels under it.
        let inv = 1.0 / k;
        for py in 0..h {
            for px in 0..w {
                let (x0, y0) = ((px as f32 - offset[0]) * inv, (py as f32 - offset[1]) * inv);
                if x0 < 0.0 || y0 < 0.0 || x0 >= full.width() as f32 || y0 >= full.height() as f32 {
                    continue;
                }
                let (x1, y1) = ((x0 + inv).ceil() as i64, (y0 + inv).ceil() as i64);
                let (mut sum, mut n) = ([0u32; 3], 0u32);
                for y in y0 as i64..y1.max(y0 as i64 + 1) {
                    for x in x0 as i64..x1.max(x0 as i64 + 1) {
                        if let Some(c) = full.get(x, y) {
                            for i in 0..3 {
                                sum[i] += u32::from(c[i]);
                            }
                            n += 1;
                        }
                    }
                }
                if let Some(mean) = [0, 1, 2].map(|i| sum[i].checked_div(n)).into_iter().collect::<Option<Vec<u32>>>() {
                    base.put(i64::from(px), i64::from(py), [mean[0] as u8, mean[1] as u8, mean[2] as u8]);
                }
            }
        }
        Self { base, view, k, offset, segment: None, trail: Vec::new() }
    }

    /// Panel pixel of a world point.
    pub fn to_panel(&self, p: [f32; 2]) -> [f32; 2] {
        let q = self.view.px(p);
        [q[0] * self.k + self.offset[0], q[1] * self.k + self.offset[1]]
    }

    /// The car at `pos` in `segment`; a new segment (or its restart) clears the trail.
    pub fn observe(&mut self, segment: u32, pos: [f32; 2], segment_start: bool) {
        if segment_start || self.segment != Some(segment) {
            self.trail.clear();
            self.segment = Some(segment);
        }
        let far = self.trail.last().is_none_or(|l| (l[0] - pos[0]).hypot(l[1] - pos[1]) >= TRAIL_STEP);
        if far {
            self.trail.push(pos);
        }
    }

    /// Trail points kept since the segment started.
    pub fn trail_len(&self) -> usize {
        self.trail.len()
    }

    /// Draws the panel at `at` with the car at `pos`, heading `heading` (rad).
    pub fn draw(&self, c: &mut Canvas, at: Rect, town: &Town, pos: Option<([f32; 2], f32)>) {
        c.blit(at.x, at.y, self.base.width(), self.base.height(), self.base.pixels());
        let shift = |p: [f32; 2]| [p[0] + at.x as f32, p[1] + at.y as f32];
        if let Some(seg) = self.segment.and_then(|s| town.segments.get(s as usize)) {
            let route: Vec<[f32; 2]> = seg.route.iter().map(|&p| shift(self.to_panel(p))).collect();
            c.polyline(&route, 2.0, ROUTE);
        }
        let trail: Vec<[f32; 2]> = self.trail.iter().map(|&p| shift(self.to_panel(p))).collect();
        if trail.len() >= 2 {
            c.polyline(&trail, 2.5, TRAIL);
        }
        if let Some((p, heading)) = pos {
            let q = shift(self.to_panel(p));
            let nose = [q[0] + 10.0 * heading.cos(), q[1] - 10.0 * heading.sin()];
            c.line(q, nose, 2.0, [255, 255, 255]);
            c.disc(q[0], q[1], 4.5, CAR);
        }
    }
}
