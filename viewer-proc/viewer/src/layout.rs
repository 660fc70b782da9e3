//! Where each part of the window is, in window pixels. The camera is shown
//! at its own size, pixel for pixel, so that what the window shows can be
//! compared with `sim-proc render`.

use sim::render::{FRAME_HEIGHT, FRAME_WIDTH};

/// An axis-aligned rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x: i64,
    pub y: i64,
    pub w: u32,
    pub h: u32,
}

impl Rect {
    pub fn right(&self) -> i64 {
        self.x + i64::from(self.w)
    }

    pub fn bottom(&self) -> i64 {
        self.y + i64::from(self.h)
    }
}

/// The window's parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    /// The live hood camera, 1:1.
    pub camera: Rect,
    /// The bird's-eye map with the route, the car and its trail.
    pub map: Rect,
    /// The steering strip: person, auto-pilot, model, applied.
    pub strip: Rect,
    /// Who drives, counters, segment and outcome.
    pub hud: Rect,
}

impl Default for Layout {
    fn default() -> Self {
        let m = 10;
        let camera = Rect { x: m, y: m, w: FRAME_WIDTH, h: FRAME_HEIGHT };
        let width = 1000;
        let map = Rect { x: camera.right() + m, y: m, w: width - FRAME_WIDTH - 3 * m as u32, h: FRAME_HEIGHT };
        let strip = Rect { x: m, y: camera.bottom() + m, w: width - 2 * m as u32, h: 120 };
        let hud = Rect { x: m, y: strip.bottom() + m, w: width - 2 * m as u32, h: 118 };
        Self { width, height: (hud.bottom() + m) as u32, camera, map, strip, hud }
    }
}
