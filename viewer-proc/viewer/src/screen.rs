//! The whole window: camera, map, steering strip, HUD and the help, drawn
//! into one RGB canvas from what the viewer has seen of the run.

use sim::raster::{Canvas, Rgb};
use sim::render::{FRAME_HEIGHT, FRAME_WIDTH};
use sim::town::Town;

use crate::controls::{Controls, Driver, HELP};
use crate::layout::Layout;
use crate::map_panel::MapPanel;
use crate::strip::{Steering, Strip};
use sim::text::Text;

const BACKGROUND: Rgb = [12, 13, 16];
const INK: Rgb = [225, 228, 232];
const DIM: Rgb = [150, 155, 165];

/// What one frame (and its control, when it came) says.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameView {
    pub frame_id: u64,
    pub segment: u32,
    pub segment_start: bool,
    pub pos: [f32; 2],
    pub heading: f32,
    pub speed: f32,
    pub weather: u32,
    pub steering: Steering,
    /// Who drove this frame, as the learner decided (`None` before its control).
    pub driven_by: Option<Driver>,
    /// `shm_schemas::event` bits that ended the segment, if any.
    pub ended: Option<&'static str>,
}

/// Counters the HUD shows.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Counters {
    pub trained: u64,
    pub misses: u64,
    pub pipeline_hz: f32,
    pub window_fps: f32,
}

/// The viewer's picture of the run and the canvas it draws.
pub struct Screen {
    pub layout: Layout,
    text: Text,
    town: Town,
    map: MapPanel,
    strip: Strip,
    camera: Vec<u8>,
    /// The camera darkened under the help.
    shaded: Vec<u8>,
    last: Option<FrameView>,
    outcome: Option<(u32, &'static str)>,
    canvas: Canvas,
}

impl Screen {
    pub fn new(town: Town) -> Self {
        let layout = Layout::default();
        let map = MapPanel::new(&town, layout.map.w, layout.map.h);
        Self {
            layout,
            text: Text::new(),
            town,
            map,
            strip: Strip::default(),
            camera: vec![40; (FRAME_WIDTH * FRAME_HEIGHT * 3) as usize],
            shaded: Vec::new(),
            last: None,
            outcome: None,
            canvas: Canvas::new(layout.width, layout.height, BACKGROUND),
        }
    }

    /// A new camera frame (RGB8, the simulator's size), straight from shared memory.
    pub fn show_camera(&mut self, pixels: &[u8]) {
        if pixels.len() == self.camera.len() {
            self.camera.copy_from_slice(pixels);
        }
    }

    /// A frame's state and steering.
    pub fn observe(&mut self, f: FrameView) {
        self.map.observe(f.segment, f.pos, f.segment_start);
        self.strip.push(f.steering);
        if let Some(e) = f.ended {
            self.outcome = Some((f.segment, e));
        }
        self.last = Some(f);
    }

    /// The weather code of the last frame (0 before any).
    pub fn weather(&self) -> u32 {
        self.last.map_or(0, |f| f.weather)
    }

    /// Trail points on the map (tests).
    pub fn trail_len(&self) -> usize {
        self.map.trail_len()
    }

    /// Draws everything; the canvas is the window's picture.
    pub fn draw(&mut self, controls: &Controls, counters: &Counters) -> &Canvas {
        let l = self.layout;
        let c = &mut self.canvas;
        // The margins keep the background they were created with; each part paints its own area.
        c.fill_rect(l.hud.x, l.hud.y, l.hud.right(), l.hud.bottom(), BACKGROUND);
        if controls.help {
            // The key list is laid over a darkened camera.
            self.shaded.clear();
            self.shaded.extend(self.camera.iter().map(|&v| (u16::from(v) * 72 / 256) as u8));
            c.blit(l.camera.x, l.camera.y, FRAME_WIDTH, FRAME_HEIGHT, &self.shaded);
        } else {
            c.blit(l.camera.x, l.camera.y, FRAME_WIDTH, FRAME_HEIGHT, &self.camera);
        }
        self.map.draw(c, l.map, &self.town, self.last.map(|f| (f.pos, f.heading)));
        self.text.draw(
            c,
            l.map.x as f32 + 6.0,
            l.map.y as f32 + 4.0,
            14.0,
            &map_title(self.town.name.as_str(), self.last.map(|f| f.segment), self.town.segments.len()),
            INK,
        );
        self.strip.draw(c, l.strip, &mut self.text);
        hud(c, &mut self.text, l, controls, counters, self.last.as_ref(), self.outcome);
        if controls.help {
            help(c, &mut self.text, l);
        }
        &self.canvas
    }
}

fn driver_banner(controls: &Controls, paused: bool, last: Option<&FrameView>) -> (String, Rgb) {
    if paused {
        return ("PAUSED  (F2 resumes)".into(), [200, 200, 200]);
    }
    match controls.driver {
        // Watching: who drove the last frame, as the learner's strategy decided.
        Driver::Watch => match last.and_then(|f| f.driven_by) {
            Some(Driver::Model) => ("WATCHING  - the model drives".into(), [240, 80, 240]),
            Some(_) => ("WATCHING  - the auto-pilot drives".into(), [90, 220, 90]),
            None => ("WATCHING".into(), [200, 200, 200]),
        },
        Driver::Person => ("YOU DRIVE  - the model learns from you".into(), [90, 170, 255]),
        Driver::Model if controls.wheel.touched() => ("YOU CORRECT THE MODEL  - learning".into(), [255, 170, 40]),
        Driver::Model => ("THE MODEL DRIVES  - hands off, not learning".into(), [240, 80, 240]),
        Driver::Autopilot => ("THE AUTO-PILOT DRIVES  - the model learns from it".into(), [90, 220, 90]),
    }
}

fn hud(c: &mut Canvas, text: &mut Text, l: Layout, controls: &Controls, n: &Counters, last: Option<&FrameView>, outcome: Option<(u32, &'static str)>) {
    let (x, y) = (l.hud.x as f32, l.hud.y as f32);
    let (banner, col) = driver_banner(controls, controls.paused, last);
    c.fill_rect(l.hud.x, l.hud.y, l.hud.x + 6, l.hud.y + 28, col);
    text.draw(c, x + 14.0, y, 22.0, &banner, col);
    let weather = last.map_or("-", |f| sim::render::Weather::NAMES.get(f.weather as usize).copied().unwrap_or("?"));
    let line1 = match last {
        Some(f) => format!("frame {:>6}   speed {:4.1} m/s   weather {weather}", f.frame_id, f.speed),
        None => "waiting for the first frame".to_string(),
    };
    text.draw(c, x, y + 34.0, 16.0, &line1, INK);
    let line2 = format!("trained {:>5} frames   pipeline {:4.1} Hz   window {:4.1} fps   deadline misses {}", n.trained, n.pipeline_hz, n.window_fps, n.misses);
    text.draw(c, x, y + 56.0, 16.0, &line2, if n.misses > 0 { [255, 120, 100] } else { INK });
    let line3 = match outcome {
        Some((s, what)) => format!("segment {s}: {what}"),
        None => "segment: driving".to_string(),
    };
    text.draw(c, x, y + 78.0, 16.0, &line3, INK);
    text.draw(c, x, y + 100.0, 13.0, "F1 help   arrows steer   Space model   T auto-pilot   N/P/R segment   W weather   S save   Esc quit", DIM);
}

/// The map's title: the town and the segment driven, numbered from 0 as
/// everywhere else (`sim-proc map`, `--train-set town1@N`, the reports).
fn map_title(town: &str, segment: Option<u32>, segments: usize) -> String {
    match segment {
        Some(s) => format!("{town} - segment {s} of 0-{}", segments.saturating_sub(1)),
        None => format!("{town} - {segments} segments"),
    }
}

/// Where the help's descriptions start, right of the keys.
const HELP_TEXT_X: f32 = 180.0;

/// The help's text size: 15 px, smaller if a description would run past
/// the camera panel it is drawn over (text outside it would stay behind
/// once the help closes).
fn help_px(text: &Text, panel_width: f32) -> f32 {
    let lines: Vec<&str> = HELP.iter().map(|(_, what)| *what).collect();
    text.fit(15.0, 8.0, panel_width - HELP_TEXT_X - 8.0, &lines)
}

fn help(c: &mut Canvas, text: &mut Text, l: Layout) {
    let r = l.camera;
    text.draw(c, r.x as f32 + 16.0, r.y as f32 + 12.0, 18.0, "Keys", INK);
    let px = help_px(text, r.w as f32);
    for (i, (key, what)) in HELP.iter().enumerate() {
        let y = r.y as f32 + 44.0 + 27.0 * i as f32;
        text.draw(c, r.x as f32 + 16.0, y, px, key, [255, 200, 40]);
        text.draw(c, r.x as f32 + HELP_TEXT_X, y, px, what, INK);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_help_stays_inside_the_camera_panel() {
        let text = Text::new();
        let w = FRAME_WIDTH as f32;
        let px = help_px(&text, w);
        for (key, what) in HELP {
            assert!(16.0 + text.width(px, key) < HELP_TEXT_X, "{key}");
            assert!(HELP_TEXT_X + text.width(px, what) <= w - 8.0, "{what} runs past the panel at {px} px");
        }
        assert_eq!(map_title("town1", Some(0), 10), "town1 - segment 0 of 0-9");
    }

    #[test]
    fn the_camera_is_shown_pixel_for_pixel_and_the_trail_grows() {
        let town = Town::from_spec("town1").unwrap();
        let start = town.segments[0].start;
        let mut s = Screen::new(town);
        let frame: Vec<u8> = (0..FRAME_WIDTH * FRAME_HEIGHT * 3).map(|i| (i % 251) as u8).collect();
        s.show_camera(&frame);
        for i in 0..20 {
            let pos = [start.x + i as f32 * start.yaw.cos(), start.y + i as f32 * start.yaw.sin()];
            s.observe(FrameView { frame_id: i, pos, heading: start.yaw, segment_start: i == 0, ..Default::default() });
        }
        assert_eq!(s.trail_len(), 20);
        let l = s.layout;
        let c = s.draw(&Controls::new(Driver::Person), &Counters::default());
        for (x, y) in [(0u32, 0u32), (499, 349), (123, 77)] {
            let i = ((y * FRAME_WIDTH + x) * 3) as usize;
            assert_eq!(c.get(l.camera.x + i64::from(x), l.camera.y + i64::from(y)), Some([frame[i], frame[i + 1], frame[i + 2]]));
        }
        let trail = c.pixels().chunks(3).filter(|p| p == &crate::map_panel::TRAIL).count();
        assert!(trail > 10, "{trail} trail pixels");
    }
}
