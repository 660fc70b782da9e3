//! The messages of Foxglove's own schemas that a run is shown with, one
//! family for the live bridge and for recordings: the town as
//! `foxglove.SceneUpdate` primitives in the `world` frame (the simulator's
//! metres, z up: carriageways, lane markings, sidewalks, junctions and
//! buildings), the driven trail, the car's `foxglove.FrameTransform`, the
//! hood camera's `foxglove.CameraCalibration` (a pinhole of its field of
//! view) and its image. All protobuf: MCAP readers decode them from the
//! descriptors the file carries (`mcap-protobuf-support` in Python).

pub use ::foxglove::messages::Timestamp;
use ::foxglove::messages::{
    CameraCalibration, Color, CompressedImage, CubePrimitive, FrameTransform, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate, Vector3,
};
use sim::render::CameraParams;
use sim::town::{PropKind, Town};

/// A timestamp `ns` nanoseconds after the Unix epoch (saturating in 2106).
pub fn timestamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

fn color(r: f64, g: f64, b: f64) -> Option<Color> {
    Some(Color { r, g, b, a: 1.0 })
}

fn line(points: &[[f32; 2]], z: f64, thickness: f64, c: Option<Color>) -> LinePrimitive {
    LinePrimitive {
        r#type: ::foxglove::messages::line_primitive::Type::LineStrip as i32,
        pose: Some(Pose { position: Some(Vector3 { x: 0.0, y: 0.0, z }), orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }) }),
        thickness,
        scale_invariant: false,
        points: points.iter().map(|p| Point3 { x: f64::from(p[0]), y: f64::from(p[1]), z: 0.0 }).collect(),
        color: c,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

fn yaw(angle: f32) -> Option<Quaternion> {
    let (s, c) = (0.5 * angle).sin_cos();
    Some(Quaternion { x: 0.0, y: 0.0, z: f64::from(s), w: f64::from(c) })
}

fn entity(id: &str, time: Timestamp) -> SceneEntity {
    SceneEntity { timestamp: Some(time), frame_id: "world".into(), id: id.into(), frame_locked: true, ..Default::default() }
}

/// The town: one entity of roads (sidewalk, carriageway, centre marking,
/// each a thick line along the road's centre line), one of junction
/// squares and buildings.
pub fn town(t: &Town, time: Timestamp) -> SceneUpdate {
    let mut roads = entity("town/roads", time);
    for r in &t.roads {
        if let Some(sw) = r.sidewalk {
            roads.lines.push(line(&r.centerline, 0.0, 2.0 * f64::from(r.half_width() + sw.width), color(0.68, 0.67, 0.65)));
        }
        roads.lines.push(line(&r.centerline, 0.01, 2.0 * f64::from(r.paved_half_width()), color(0.27, 0.27, 0.29)));
        roads.lines.push(line(&r.centerline, 0.02, 0.15, color(0.95, 0.8, 0.2)));
    }
    let mut solids = entity("town/solids", time);
    for j in &t.junctions {
        let s = 2.0 * f64::from(j.half_size());
        solids.cubes.push(CubePrimitive {
            pose: Some(Pose { position: Some(Vector3 { x: f64::from(j.center[0]), y: f64::from(j.center[1]), z: 0.0 }), orientation: yaw(0.0) }),
            size: Some(Vector3 { x: s, y: s, z: 0.03 }),
            color: color(0.27, 0.27, 0.29),
        });
    }
    for p in &t.props {
        let (w, d, h, c) = match p.kind {
            PropKind::Building { w, d, h } => (w, d, h, color(0.59, 0.47, 0.39)),
            PropKind::Barn { w, d, h } => (w, d, h, color(0.59, 0.18, 0.16)),
            _ => continue,
        };
        solids.cubes.push(CubePrimitive {
            pose: Some(Pose {
                position: Some(Vector3 { x: f64::from(p.position[0]), y: f64::from(p.position[1]), z: f64::from(h) / 2.0 }),
                orientation: yaw(p.yaw),
            }),
            size: Some(Vector3 { x: f64::from(w), y: f64::from(d), z: f64::from(h) }),
            color: c,
        });
    }
    SceneUpdate { deletions: Vec::new(), entities: vec![roads, solids] }
}

/// Segment `segment` of `town` being driven: its route (the lane centre it
/// asks for, blue, when the town is known) and the car's trail so far (the
/// model's or the auto-pilot's drive, red, above it).
pub fn drive(town: Option<&Town>, segment: u32, trail: &[[f32; 2]], time: Timestamp) -> SceneUpdate {
    let mut entities = Vec::new();
    if let Some(route) = town.and_then(|t| t.segments.get(segment as usize)).map(|s| s.route.as_slice()) {
        let mut e = entity("route", time);
        e.lines.push(line(route, 0.04, 0.25, color(0.2, 0.45, 0.95)));
        entities.push(e);
    }
    let mut e = entity("trail", time);
    e.lines.push(line(trail, 0.05, 0.4, color(0.9, 0.16, 0.16)));
    entities.push(e);
    SceneUpdate { deletions: Vec::new(), entities }
}

/// The hood camera as a pinhole of its horizontal field of view, square
/// pixels, no distortion (what the renderer draws).
pub fn calibration(width: u32, height: u32, time: Timestamp) -> CameraCalibration {
    let f = f64::from(width) / 2.0 / (CameraParams::default().hfov / 2.0).tan();
    let (cx, cy) = (f64::from(width) / 2.0, f64::from(height) / 2.0);
    CameraCalibration {
        timestamp: Some(time),
        frame_id: HOOD_CAMERA.into(),
        width,
        height,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: vec![f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

/// The car at `(x, y)` heading `yaw` (radians from +x, counter-clockwise):
/// frame `car` in `world`, so that the 3D panel follows the drive.
pub fn car_pose(x: f32, y: f32, yaw: f32, time: Timestamp) -> FrameTransform {
    let (half_sin, half_cos) = (0.5 * f64::from(yaw)).sin_cos();
    FrameTransform {
        timestamp: Some(time),
        parent_frame_id: "world".into(),
        child_frame_id: "car".into(),
        translation: Some(Vector3 { x: f64::from(x), y: f64::from(y), z: 0.0 }),
        rotation: Some(Quaternion { x: 0.0, y: 0.0, z: half_sin, w: half_cos }),
    }
}

/// The frame id of the hood camera's images and calibration.
pub const HOOD_CAMERA: &str = "hood_camera";

/// A camera frame as PNG (lossless, so that a replay feeds vision exactly
/// the recorded pixels; about a quarter of the raw RGB the live bridge sends).
pub fn png_image(png: Vec<u8>, time: Timestamp) -> CompressedImage {
    CompressedImage { timestamp: Some(time), frame_id: HOOD_CAMERA.into(), data: png.into(), format: "png".into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_town_has_its_roads_and_buildings() {
        let t = Town::from_spec("town1").unwrap();
        let u = town(&t, timestamp(0));
        let roads = &u.entities[0];
        assert!(roads.lines.len() >= 2 * t.roads.len());
        let buildings = t.props.iter().filter(|p| matches!(p.kind, PropKind::Building { .. })).count();
        assert_eq!(u.entities[1].cubes.len(), t.junctions.len() + buildings);
        let k = calibration(500, 350, timestamp(0)).k;
        assert!((k[0] - 250.0).abs() < 1e-9, "a 90 degree field of view over 500 pixels: f = 250");
    }
}
