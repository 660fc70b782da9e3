//! The report's figures: each test town's map with the auto-pilot's and the
//! model's route per segment (thesis fig. 5.3, 5.4), the model's against the
//! auto-pilot's steering (fig. 5.5), the training run's steering with the
//! take-overs shaded, and a hood-camera GIF of one test segment.

use std::fs::File;
use std::path::Path;

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};
use sim::raster::Canvas;
use sim::render::{Renderer, VehiclePose, Weather};
use sim::town::Town;

use super::config::ExperimentConfig;
use super::drive::{Sample, SegmentDrive, MODE_MISSED};
use super::report::Report;
use super::ExperimentError;
use crate::metrics::Outcome;
use crate::plot::{Chart, Style};

const AUTOPILOT_ROUTE: [u8; 3] = [40, 90, 230];
const MODEL_ROUTE: [u8; 3] = [230, 40, 40];

pub fn fig_err(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> ExperimentError {
    ExperimentError::Figure { path: path.display().to_string(), source: Box::new(e) }
}

/// Writes every figure of `report` into `dir`.
pub fn write_all(report: &Report, cfg: &ExperimentConfig, dir: &Path) -> Result<(), ExperimentError> {
    for t in &report.test.towns {
        let town = Town::from_spec(&t.drive.town).map_err(|e| fig_err(dir, e))?;
        let p = dir.join(format!("{}-routes.png", t.drive.town));
        route_map(&town, &t.drive.segments).save_png(&p).map_err(|e| fig_err(&p, e))?;
        let p = dir.join(format!("{}-steering.png", t.drive.town));
        steering_chart(&format!("{}: model vs auto-pilot steering", t.drive.town), &t.drive.segments, false).save(&p).map_err(|e| fig_err(&p, e))?;
    }
    if let Some(train) = &report.train {
        let segs: Vec<SegmentDrive> = train.towns.iter().flat_map(|t| t.segments.iter().cloned()).collect();
        let p = dir.join("train-steering.png");
        steering_chart("training: applied vs auto-pilot steering (shaded: auto-pilot drives)", &segs, true).save(&p).map_err(|e| fig_err(&p, e))?;
    }
    if let Some((ti, si)) = cfg.test.animate {
        if let Some(seg) = report.test.towns.get(ti).and_then(|t| t.drive.segments.iter().find(|s| s.segment == si)) {
            let weather: Weather = cfg.test.weather.parse().map_err(|e| fig_err(dir, e))?;
            let p = dir.join("test-segment.gif");
            hood_gif(seg, weather, &p)?;
        }
    }
    Ok(())
}

/// The town's map with, per driven segment, the auto-pilot's route (blue)
/// and the model's positions (red), numbered.
pub fn route_map(town: &Town, drives: &[SegmentDrive]) -> Canvas {
    let (base, view) = sim::map::base_map(town);
    let mut c = sim::map::with_caption_band(&base);
    let mut text = sim::text::Text::new();
    let w = (1.0 * view.scale).max(2.0);
    for d in drives {
        let Some(seg) = town.segments.get(d.segment) else { continue };
        c.polyline(&view.line(&seg.route), w, AUTOPILOT_ROUTE);
        let model: Vec<[f32; 2]> = d.samples.iter().map(|s| [s.x, s.y]).collect();
        c.polyline(&view.line(&model), w, MODEL_ROUTE);
        let mark = if d.outcome == Outcome::Completed { "" } else { " x" };
        sim::map::label(&mut c, &mut text, view.px([seg.start.x, seg.start.y]), &format!("{}{mark}", d.segment), 15.0);
    }
    let done = drives.iter().filter(|d| d.outcome == Outcome::Completed).count();
    let title = format!("{}: the model completed {done} of {} test segments (x: not completed)", town.name, drives.len());
    sim::map::caption(&mut c, &mut text, &view, &title, &[("auto-pilot route", AUTOPILOT_ROUTE), ("the model's drive", MODEL_ROUTE)]);
    c
}

/// Steering over the frames of consecutive segments: the auto-pilot's and
/// the model's (prediction) or, for training, the applied control; frames
/// where the auto-pilot drove are shaded when `shade_autopilot`.
pub fn steering_chart(title: &str, drives: &[SegmentDrive], shade_autopilot: bool) -> Chart {
    let samples: Vec<&Sample> = drives.iter().flat_map(|d| d.samples.iter()).collect();
    let pts = |f: &dyn Fn(&Sample) -> Option<f32>| -> Vec<[f64; 2]> {
        samples.iter().enumerate().filter_map(|(i, s)| f(s).map(|v| [i as f64, f64::from(v)])).collect()
    };
    let mut chart = Chart::new(title, "frame", "steering").with("auto-pilot", pts(&|s| Some(s.autopilot)), Style::Line);
    chart = if shade_autopilot {
        chart.with("applied", pts(&|s| Some(s.applied)), Style::Line)
    } else {
        chart.with("model", pts(&|s| s.predicted.or(Some(0.0))), Style::Line)
    };
    chart.y_range = Some((-1.05, 1.05));
    // Where each segment starts, with its number and how it ended.
    let mut start = 0;
    for d in drives {
        chart.marks.push((start as f64, format!("{} {}", d.segment, d.outcome.name())));
        start += d.samples.len();
    }
    if shade_autopilot {
        let mut start = None;
        for (i, s) in samples.iter().enumerate() {
            let ap = s.mode == 0 || s.mode == MODE_MISSED;
            match (ap, start) {
                (true, None) => start = Some(i),
                (false, Some(a)) => {
                    chart.spans.push((a as f64, i as f64));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(a) = start {
            chart.spans.push((a as f64, samples.len() as f64));
        }
    }
    chart
}

/// Draws a steering gauge: a bar from the centre, one per value, its name
/// on the left.
fn draw_gauge(c: &mut Canvas, text: &mut sim::text::Text, y: i64, value: f32, colour: [u8; 3], label: &str) {
    let w = c.width() as i64;
    let (cx, half) = (w / 2 + 40, w / 2 - 60);
    c.fill_rect(0, y - 3, 96, y + 12, [0, 0, 0]);
    text.draw(c, 4.0, (y - 3) as f32, 13.0, label, [255, 255, 255]);
    c.fill_rect(cx - half, y, cx + half, y + 8, [40, 40, 40]);
    let end = cx + (value.clamp(-1.0, 1.0) * half as f32) as i64;
    c.fill_rect(cx.min(end), y, cx.max(end) + 1, y + 8, colour);
    c.fill_rect(cx, y - 2, cx + 1, y + 10, [255, 255, 255]);
}

/// Renders the segment's recorded poses from the hood camera (real wgpu
/// rendering, in this process) and writes an animated GIF with the model's
/// and the auto-pilot's steering drawn on each frame.
pub fn hood_gif(seg: &SegmentDrive, weather: Weather, path: &Path) -> Result<(), ExperimentError> {
    let town = Town::from_spec(&seg.town).map_err(|e| fig_err(path, e))?;
    let (w, h) = (shm_schemas::FRAME_WIDTH as u32, shm_schemas::FRAME_HEIGHT as u32);
    let mut renderer = Renderer::new(w, h, &town).map_err(|e| fig_err(path, e))?;
    let file = File::create(path).map_err(super::io("creating", path))?;
    let mut gif = GifEncoder::new_with_speed(file, 10);
    gif.set_repeat(Repeat::Infinite).map_err(|e| fig_err(path, e))?;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    let mut text = sim::text::Text::new();
    let caption = format!("{}, segment {}: the frozen model drives ({})", seg.town, seg.segment, seg.outcome.name());
    // At most 120 frames: every n-th sample, 10 frames per second of GIF.
    let step = seg.samples.len().div_ceil(120).max(1);
    for s in seg.samples.iter().step_by(step) {
        let pose = VehiclePose::new(f64::from(s.x), f64::from(s.y), f64::from(s.heading));
        renderer.render(&pose, weather, &mut rgb).map_err(|e| fig_err(path, e))?;
        let Some(mut c) = Canvas::from_rgb(w, h, rgb.clone()) else { continue };
        c.fill_rect(0, 0, w as i64, 22, [0, 0, 0]);
        text.draw(&mut c, 6.0, 3.0, 14.0, &caption, [255, 255, 255]);
        draw_gauge(&mut c, &mut text, h as i64 - 36, s.autopilot, AUTOPILOT_ROUTE, "auto-pilot");
        draw_gauge(&mut c, &mut text, h as i64 - 18, s.predicted.unwrap_or(0.0), MODEL_ROUTE, "model");
        let rgba: Vec<u8> = c.pixels().chunks(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        let Some(img) = RgbaImage::from_raw(w, h, rgba) else { continue };
        gif.encode_frame(Frame::from_parts(img, 0, 0, Delay::from_numer_denom_ms(100 * step as u32 / 2, 1))).map_err(|e| fig_err(path, e))?;
    }
    Ok(())
}
