//! `sim-proc render`: the hood-camera frame at a segment's start, as PNG.

use std::path::PathBuf;

use sim::render::{RenderError, Renderer, VehiclePose, Weather, FRAME_HEIGHT, FRAME_WIDTH};
use sim::town::{Polyline, Town, TownError};

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    #[arg(long, help = sim::town::TOWN_HELP)]
    pub town: String,
    /// Segment index (the frame is taken at its start pose).
    #[arg(long, default_value_t = 0)]
    pub segment: usize,
    /// Weather preset: clear, cloudy, wet, wet-cloudy, rain, sunset, fog.
    #[arg(long, default_value = "clear")]
    pub weather: Weather,
    /// Metres to move ahead along the route before taking the frame.
    #[arg(long, default_value_t = 0.0, value_parser = finite_non_negative)]
    pub ahead: f32,
    /// Output PNG path.
    #[arg(long, value_name = "FILE")]
    pub png: PathBuf,
}

#[derive(Debug, thiserror::Error)]
pub enum RenderCmdError {
    #[error(transparent)]
    Town(#[from] TownError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error("cannot write {path}: {source}")]
    Write { path: PathBuf, source: image::ImageError },
}

/// The pose `ahead` metres along a route, heading along it.
fn pose_along(route: &[[f32; 2]], ahead: f32) -> VehiclePose {
    let line = Polyline::new(route.to_vec());
    let p = line.point_at(ahead);
    VehiclePose::new(f64::from(p[0]), f64::from(p[1]), f64::from(line.heading_at(ahead)))
}

pub fn run_render(args: &RenderArgs) -> Result<(), RenderCmdError> {
    let town = Town::from_spec(&args.town)?;
    let seg = town.segment(args.segment)?;
    let pose = if args.ahead > 0.0 && seg.route.len() >= 2 {
        pose_along(&seg.route, args.ahead)
    } else {
        VehiclePose::new(f64::from(seg.start.x), f64::from(seg.start.y), f64::from(seg.start.yaw))
    };
    let mut r = Renderer::new(FRAME_WIDTH, FRAME_HEIGHT, &town)?;
    let mut frame = vec![0u8; r.frame_len()];
    r.render(&pose, args.weather, &mut frame)?;
    image::save_buffer(&args.png, &frame, r.width(), r.height(), image::ExtendedColorType::Rgb8)
        .map_err(|source| RenderCmdError::Write { path: args.png.clone(), source })?;
    let info = r.adapter_info();
    println!(
        "wrote {} segment {} ({}) weather {} to {} [{} via {:?}]",
        town.name,
        args.segment,
        seg.kind.name(),
        args.weather,
        args.png.display(),
        info.name,
        info.backend
    );
    Ok(())
}

/// A finite distance of 0 or more: negatives and NaN are refused.
fn finite_non_negative(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is not a finite distance of 0 m or more")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}
