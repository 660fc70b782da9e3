//! Hood-camera frames of real towns: at the start of every segment of an
//! urban and a rural town, the painted lines of the town data must appear
//! where the camera math projects them.
//!
//! Set `SIM_PROC_DUMP_FRAMES=DIR` to write the frames as PNGs.

use nalgebra::Point3;
use sim::geometry::route::offset_along_normals;
use sim::render::{Renderer, VehiclePose, Weather, FRAME_HEIGHT, FRAME_WIDTH};
use sim::scene::{road_section, LineStyle, MARKING_Z};
use sim::town::Town;

fn point_along(line: &[[f32; 2]], s: f32) -> [f32; 2] {
    let mut acc = 0.0;
    for w in line.windows(2) {
        let l = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        if acc + l >= s && l > 0.0 {
            let t = (s - acc) / l;
            return [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
        }
        acc += l;
    }
    *line.last().expect("non-empty route")
}

fn rgb(img: &[u8], width: u32, px: f64, py: f64) -> [u8; 3] {
    let i = (py.floor() as usize * width as usize + px.floor() as usize) * 3;
    [img[i], img[i + 1], img[i + 2]]
}

fn check_town(spec: &str) {
    let town = Town::from_spec(spec).unwrap_or_else(|e| panic!("{e}"));
    let mut r = Renderer::new(FRAME_WIDTH, FRAME_HEIGHT, &town).unwrap_or_else(|e| panic!("renderer: {e}"));
    let mut img = vec![0u8; r.frame_len()];
    let mut failures = Vec::new();
    for (k, seg) in town.segments.iter().enumerate() {
        let road = &town.roads[seg.road];
        let pose = VehiclePose::new(f64::from(seg.start.x), f64::from(seg.start.y), f64::from(seg.start.yaw));
        r.render(&pose, Weather::Clear, &mut img).unwrap_or_else(|e| panic!("render: {e}"));
        if let Ok(dir) = std::env::var("SIM_PROC_DUMP_FRAMES") {
            let path = std::path::Path::new(&dir).join(format!("{spec}-seg{k}.png").replace(':', "_"));
            image::save_buffer(&path, &img, r.width(), r.height(), image::ExtendedColorType::Rgb8).expect("png");
        }
        let cam = r.camera(&pose);
        // Lateral offsets, left of the direction of travel positive, from the
        // lane centre (the route) to the centre line and the right edge line.
        let section = road_section(road);
        let lane_off = road.lane_width * (f32::from(seg.lane) + 0.5);
        let edge = section.markings.iter().find(|m| m.offset < 0.0 && m.style == LineStyle::Solid).expect("edge line").offset;
        let to_edge = -(edge.abs() as f32 - lane_off);
        let center_dashed = road.dashed_center;
        let probe = |offset: f32, s: f32| {
            let line = offset_along_normals(&seg.route, offset);
            let p = point_along(&line, s);
            cam.project(&Point3::new(f64::from(p[0]), f64::from(p[1]), MARKING_Z)).map(|(x, y)| rgb(&img, r.width(), x, y))
        };
        // Solid edge line: white at 9-12 m ahead (any sample; one is enough
        // to rule out luck, several guard against a tree trunk in the way).
        let edge_hits = [9.0, 10.0, 11.0, 12.0]
            .iter()
            .filter_map(|&s| probe(to_edge, s))
            .filter(|c| c.iter().all(|&v| v > 165) && c.iter().max().unwrap() - c.iter().min().unwrap() < 45)
            .count();
        // Centre line: yellow; sampled every metre over one dash period.
        let yellow_hits = (0..9).filter_map(|i| probe(lane_off, 8.0 + i as f32)).filter(|c| c[0] > 140 && c[0] as i32 - c[2] as i32 > 60).count();
        let need_yellow = if center_dashed { 2 } else { 6 };
        if edge_hits < 2 || yellow_hits < need_yellow {
            failures.push(format!("segment {k} ({}): edge hits {edge_hits}/4, yellow hits {yellow_hits}/9", seg.kind.name()));
        }
    }
    assert!(failures.is_empty(), "{spec}: {failures:#?}");
}

#[test]
fn urban_town_markings_at_every_segment_start() {
    check_town("town1");
}

#[test]
fn rural_town_markings_at_every_segment_start() {
    check_town("town7");
}

/// The renderer's shortcuts (sky cells below the horizon skipped, scene
/// shaders specialised per shading group and for dry weather) change no
/// pixel: at every third segment start of an urban and a rural town, in
/// every weather (fog draws least far, so shows most sky below the horizon),
/// the frame is the same byte for byte as without them.
#[test]
fn renderer_shortcuts_change_no_pixel() {
    for spec in ["town1", "town7"] {
        let town = Town::from_spec(spec).unwrap_or_else(|e| panic!("{e}"));
        let mut r = Renderer::new(FRAME_WIDTH, FRAME_HEIGHT, &town).unwrap_or_else(|e| panic!("renderer: {e}"));
        let (mut skipped, mut full) = (vec![0u8; r.frame_len()], vec![0u8; r.frame_len()]);
        for seg in town.segments.iter().step_by(3) {
            let pose = VehiclePose::new(f64::from(seg.start.x), f64::from(seg.start.y), f64::from(seg.start.yaw));
            for weather in Weather::ALL {
                r.set_shortcuts(true);
                r.render(&pose, weather, &mut skipped).unwrap_or_else(|e| panic!("render: {e}"));
                r.set_shortcuts(false);
                r.render(&pose, weather, &mut full).unwrap_or_else(|e| panic!("render: {e}"));
                let differ = skipped.chunks_exact(3).zip(full.chunks_exact(3)).filter(|(a, b)| a != b).count();
                assert_eq!(differ, 0, "{spec} {weather:?} at {:?}: {differ} pixels differ", seg.start);
            }
        }
    }
}
