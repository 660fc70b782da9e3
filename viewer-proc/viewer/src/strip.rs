//! The steering strip: the last seconds of the person's, the auto-pilot's,
//! the model's and the applied steering, scrolling right to left.

use sim::raster::{Canvas, Rgb};

use crate::layout::Rect;
use sim::text::Text;

/// Frames shown (10 s at 20 Hz).
pub const STRIP_FRAMES: usize = 200;

pub const PERSON: Rgb = [255, 255, 255];
pub const AUTOPILOT: Rgb = [90, 220, 90];
pub const MODEL: Rgb = [240, 80, 240];
pub const APPLIED: Rgb = [255, 200, 40];

/// One frame's steering values, each in `[-1, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Steering {
    pub person: f32,
    pub autopilot: f32,
    /// `None` while the model has no prediction.
    pub model: Option<f32>,
    pub applied: f32,
}

/// The last [`STRIP_FRAMES`] frames' steering.
#[derive(Debug, Default)]
pub struct Strip {
    rows: std::collections::VecDeque<Steering>,
}

impl Strip {
    pub fn push(&mut self, s: Steering) {
        if self.rows.len() == STRIP_FRAMES {
            self.rows.pop_front();
        }
        self.rows.push_back(s);
    }

    pub fn last(&self) -> Option<&Steering> {
        self.rows.back()
    }

    pub fn draw(&self, c: &mut Canvas, at: Rect, text: &mut Text) {
        c.fill_rect(at.x, at.y, at.right(), at.bottom(), [22, 24, 28]);
        let mid = at.y as f32 + at.h as f32 / 2.0;
        let half = at.h as f32 / 2.0 - 6.0;
        let legend_w = 150.0;
        let x0 = at.x as f32 + legend_w;
        let span = at.w as f32 - legend_w - 8.0;
        c.line([x0, mid], [at.right() as f32 - 8.0, mid], 1.0, [70, 70, 80]);
        for y in [mid - half, mid + half] {
            c.line([x0, y], [at.right() as f32 - 8.0, y], 1.0, [45, 45, 55]);
        }
        let x_of = |i: usize| x0 + span * (i + STRIP_FRAMES - self.rows.len()) as f32 / (STRIP_FRAMES - 1) as f32;
        // Left is positive, drawn up.
        let y_of = |v: f32| mid - v.clamp(-1.0, 1.0) * half;
        let trace = |c: &mut Canvas, pick: &dyn Fn(&Steering) -> Option<f32>, width: f32, col: Rgb| {
            let mut run: Vec<[f32; 2]> = Vec::new();
            for (i, s) in self.rows.iter().enumerate() {
                match pick(s) {
                    Some(v) => run.push([x_of(i), y_of(v)]),
                    None => {
                        c.polyline(&run, width, col);
                        run.clear();
                    }
                }
            }
            c.polyline(&run, width, col);
        };
        trace(c, &|s| Some(s.applied), 3.0, APPLIED);
        trace(c, &|s| Some(s.autopilot), 1.5, AUTOPILOT);
        trace(c, &|s| s.model, 1.5, MODEL);
        trace(c, &|s| Some(s.person), 1.5, PERSON);
        let now = self.rows.back().copied().unwrap_or_default();
        let rows: [(&str, Option<f32>, Rgb); 4] = [
            ("person", Some(now.person), PERSON),
            ("auto-pilot", Some(now.autopilot), AUTOPILOT),
            ("model", now.model, MODEL),
            ("applied", Some(now.applied), APPLIED),
        ];
        for (i, (name, v, col)) in rows.into_iter().enumerate() {
            let y = at.y as f32 + 8.0 + 27.0 * i as f32;
            let value = v.map_or("   --".to_string(), |v| format!("{v:+.2}"));
            text.draw(c, at.x as f32 + 8.0, y, 15.0, &format!("{name:<10} {value}"), col);
        }
        text.draw(c, at.right() as f32 - 72.0, at.y as f32 + 4.0, 12.0, "left  +1", [120, 120, 130]);
        text.draw(c, at.right() as f32 - 72.0, at.bottom() as f32 - 18.0, 12.0, "right -1", [120, 120, 130]);
    }
}
