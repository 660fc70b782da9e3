//! Hood-camera frames of the self-contained demo scene: what the GPU drew
//! must agree with the camera math (lane markings where their projection
//! falls, sky at the top), weather must change the image, and the same
//! inputs must give the same bytes. Runs on a software adapter.
//!
//! Set `SIM_PROC_DUMP_FRAMES=DIR` to write the frames as PNGs for a look.

use std::sync::{Mutex, MutexGuard, OnceLock};

use nalgebra::Point3;
use sim::render::{RenderError, Renderer, VehiclePose, Weather, FRAME_HEIGHT, FRAME_WIDTH};
use sim::scene::{self, MARKING_Z};

/// One renderer for all tests: opening a device is the slow part.
fn renderer() -> MutexGuard<'static, Renderer> {
    static R: OnceLock<Mutex<Renderer>> = OnceLock::new();
    R.get_or_init(|| {
        let (mesh, _, _) = scene::demo_scene();
        let r = Renderer::from_mesh(FRAME_WIDTH, FRAME_HEIGHT, &mesh).unwrap_or_else(|e| panic!("renderer: {e}"));
        eprintln!("adapter: {:?}", r.adapter_info());
        Mutex::new(r)
    })
    .lock()
    .unwrap_or_else(|e| e.into_inner())
}

/// In the right-hand lane of the demo street, heading east.
fn lane_pose() -> VehiclePose {
    VehiclePose::new(0.0, -1.75, 0.0)
}

fn frame(r: &mut Renderer, pose: &VehiclePose, w: Weather) -> Vec<u8> {
    let mut out = vec![0u8; r.frame_len()];
    r.render(pose, w, &mut out).unwrap_or_else(|e| panic!("render {w}: {e}"));
    if let Ok(dir) = std::env::var("SIM_PROC_DUMP_FRAMES") {
        let path = std::path::Path::new(&dir).join(format!("demo-{w}-{:.0}-{:.0}.png", pose.x, pose.y));
        image::save_buffer(&path, &out, r.width(), r.height(), image::ExtendedColorType::Rgb8).expect("write png");
    }
    out
}

fn pixel(r: &Renderer, img: &[u8], px: f64, py: f64) -> [u8; 3] {
    let (x, y) = (px.floor() as usize, py.floor() as usize);
    let i = (y * r.width() as usize + x) * 3;
    [img[i], img[i + 1], img[i + 2]]
}

fn pixel_at(r: &Renderer, img: &[u8], pose: &VehiclePose, p: [f64; 3]) -> [u8; 3] {
    let cam = r.camera(pose);
    let (px, py) = cam.project(&Point3::new(p[0], p[1], p[2])).unwrap_or_else(|| panic!("{p:?} not in view"));
    pixel(r, img, px, py)
}

fn is_white(c: [u8; 3]) -> bool {
    c.iter().all(|&v| v > 170) && c.iter().max().unwrap() - c.iter().min().unwrap() < 40
}

fn is_yellow(c: [u8; 3]) -> bool {
    c[0] > 150 && c[1] > 100 && (c[0] as i32 - c[2] as i32) > 70
}

#[test]
fn lane_markings_are_drawn_where_the_camera_math_projects_them() {
    let mut r = renderer();
    let pose = lane_pose();
    let img = frame(&mut r, &pose, Weather::Clear);
    // Right edge line (solid white) of the demo street: lateral -3.5 + 0.15.
    for x in [6.0, 9.0, 14.0, 20.0] {
        let c = pixel_at(&r, &img, &pose, [x, -3.35, MARKING_Z]);
        assert!(is_white(c), "edge line at x={x}: {c:?}");
    }
    // Dashed yellow centre line: dashes every 8 m starting at -47.5 m; the one
    // covering 8.5..11.5 m is in view, the gap 11.5..16.5 m is asphalt.
    let dash = pixel_at(&r, &img, &pose, [10.0, 0.0, MARKING_Z]);
    assert!(is_yellow(dash), "centre dash: {dash:?}");
    let gap = pixel_at(&r, &img, &pose, [14.0, 0.0, MARKING_Z]);
    assert!(!is_yellow(gap) && gap.iter().all(|&v| v < 150), "centre gap is asphalt: {gap:?}");
    // The lane itself is asphalt grey, darker than the markings.
    let lane = pixel_at(&r, &img, &pose, [10.0, -1.75, 0.0]);
    assert!(lane.iter().all(|&v| (50..150).contains(&v)), "asphalt: {lane:?}");
}

#[test]
fn sky_fills_the_top_and_road_the_bottom() {
    let mut r = renderer();
    let img = frame(&mut r, &lane_pose(), Weather::Clear);
    let w = r.width() as usize;
    let mean_row = |y: usize| {
        let row = &img[y * w * 3..(y + 1) * w * 3];
        let mut s = [0f64; 3];
        for p in row.chunks_exact(3) {
            for k in 0..3 {
                s[k] += p[k] as f64 / w as f64;
            }
        }
        s
    };
    let top = mean_row(2);
    assert!(top[2] > top[0] + 30.0 && top[2] > 150.0, "clear sky is blue: {top:?}");
    let bottom = mean_row(r.height() as usize - 3);
    assert!(bottom[2] < top[2] - 40.0, "road at the bottom is darker than the sky: {bottom:?}");
    // Not a flat image: many distinct colours.
    let mut seen = std::collections::HashSet::new();
    for p in img.chunks_exact(3) {
        seen.insert([p[0] >> 3, p[1] >> 3, p[2] >> 3]);
    }
    assert!(seen.len() > 200, "only {} distinct colours", seen.len());
}

#[test]
fn every_weather_gives_a_different_image() {
    let mut r = renderer();
    let pose = lane_pose();
    let frames: Vec<_> = Weather::ALL.iter().map(|&w| (w, frame(&mut r, &pose, w))).collect();
    for (i, (wa, a)) in frames.iter().enumerate() {
        for (wb, b) in &frames[i + 1..] {
            let diff: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).abs()).sum::<f64>() / a.len() as f64;
            assert!(diff > 2.0, "{wa} vs {wb}: mean abs difference {diff:.2}");
        }
    }
    // Wet: the asphalt of the lane mirrors the bright sky somewhere ahead.
    let (dry, wet) = (&frames[0].1, &frames[2].1);
    assert_eq!(frames[2].0, Weather::Wet);
    let lower = (r.height() as usize / 2) * r.width() as usize * 3;
    let mean = |img: &[u8]| img[lower..].iter().map(|&v| v as f64).sum::<f64>() / (img.len() - lower) as f64;
    assert!((mean(wet) - mean(dry)).abs() > 3.0, "wet road changes the lower half");
}

#[test]
fn rendering_is_deterministic() {
    let mut r = renderer();
    let a = frame(&mut r, &lane_pose(), Weather::Rain);
    let other = VehiclePose::new(40.0, 1.75, std::f64::consts::PI);
    let b = frame(&mut r, &other, Weather::Sunset);
    let again = frame(&mut r, &lane_pose(), Weather::Rain);
    assert!(a == again, "same pose and weather give the same bytes");
    assert!(a != b);
}

#[test]
fn wrong_buffer_size_is_an_error() {
    let mut r = renderer();
    let mut small = vec![0u8; r.frame_len() - 1];
    match r.render(&lane_pose(), Weather::Clear, &mut small) {
        Err(RenderError::BufferSize { expected, got }) => {
            assert_eq!(expected, 500 * 350 * 3);
            assert_eq!(got, expected - 1);
        }
        other => panic!("expected BufferSize, got {other:?}"),
    }
}
