//! Rural generator: separate winding roads (straights, arcs of many radii
//! and angles, S-bends), 1 to 3 lanes per direction, with fields, trees,
//! barns, fences and utility poles beside them.

use std::f32::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::props::{clear_of_roads, rect_clear_of_roads};
use super::segments::{pick_segments, SegmentTargets};
use super::{GenerationError, Prop, PropKind, Road, Style, Town};
use crate::geometry::route::{dist, offset_along_normals, Polyline, Turtle};

/// Parameters of one rural layout.
#[derive(Debug, Clone)]
pub struct RuralParams {
    /// Lanes per direction of each road (one road per entry, 1..=3).
    pub lanes: Vec<u8>,
    /// Approximate length of each road (metres).
    pub road_length: f32,
    /// Range of arc radii at the road centre (metres); the lower bound is
    /// raised per road so the inner lane keeps a sensible radius.
    pub radius: (f32, f32),
    /// Distance between the bands the roads run in (metres).
    pub band: f32,
}

impl RuralParams {
    /// Training town (like CARLA Town04): a wide road, a narrow one, a 3-lane one.
    pub fn town4() -> Self {
        Self { lanes: vec![2, 1, 3], road_length: 1000.0, radius: (18.0, 220.0), band: 240.0 }
    }

    /// Test town (like CARLA Town07): narrow country roads.
    pub fn town7() -> Self {
        Self { lanes: vec![1, 1, 2], road_length: 900.0, radius: (15.0, 180.0), band: 220.0 }
    }

    /// A random layout for `rural:SEED`.
    pub fn random(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x72_75_72_61_6c);
        let n = rng.random_range(2..=3);
        Self {
            lanes: (0..n).map(|_| rng.random_range(1..=3)).collect(),
            road_length: rng.random_range(800.0..1100.0),
            radius: (rng.random_range(15.0..25.0), rng.random_range(120.0..250.0)),
            band: 230.0,
        }
    }
}

const LANE_WIDTH: f32 = 3.5;
const SHOULDER: f32 = 1.0;
/// How far a road may wander from its band's centre line.
const BAND_HALF: f32 = 70.0;
/// Longest single arc (metres of centreline), so turns fit in a segment.
const MAX_ARC: f32 = 110.0;

/// Generates a rural town.
pub fn generate(name: &str, p: &RuralParams, seed: u64) -> Result<Town, GenerationError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut roads: Vec<Road> = Vec::new();
    for (k, &lanes) in p.lanes.iter().enumerate() {
        let lanes = lanes.clamp(1, 3);
        let half = LANE_WIDTH * f32::from(lanes) + SHOULDER;
        let min_r = p.radius.0.max(half + 8.0);
        let y0 = k as f32 * p.band;
        let mut found = None;
        for _attempt in 0..200 {
            let pts = winding_road(&mut rng, [0.0, y0], p.road_length, (min_r, p.radius.1.max(min_r + 10.0)));
            let in_band = pts.iter().all(|q| (q[1] - y0).abs() <= 1.5 * BAND_HALF);
            let apart = roads.iter().all(|r| far_from(&pts, &r.centerline, half + r.paved_half_width() + 15.0));
            if in_band && apart && self_clear(&pts, 2.0 * half + 6.0) {
                found = Some(pts);
                break;
            }
        }
        let centerline = found.ok_or(GenerationError::RoadOverlap(k))?;
        roads.push(Road {
            id: k,
            centerline,
            closed: false,
            lanes_per_direction: lanes,
            lane_width: LANE_WIDTH,
            shoulder: SHOULDER,
            sidewalk: None,
            dashed_center: lanes == 1,
        });
    }
    let props = place_props(&mut rng, &roads);
    let segments = pick_segments(&roads, &SegmentTargets::rural(), &mut rng)?;
    let bounds = Town::compute_bounds(&roads, &props, 10.0);
    Ok(Town { name: name.to_string(), style: Style::Rural, roads, junctions: Vec::new(), props, segments, bounds })
}

/// One road eastwards from `start`: straights, arcs and S-bends, keeping
/// the heading within ±100° of east and the road within its band.
fn winding_road(rng: &mut ChaCha8Rng, start: [f32; 2], length: f32, radius: (f32, f32)) -> Vec<[f32; 2]> {
    let mut t = Turtle::new(start, 0.0, 1.0);
    // A long first straight guarantees the town a straight segment.
    t.straight(80.0);
    let mut travelled = 80.0;
    let max_heading = 100f32.to_radians();
    while travelled < length {
        let choice = rng.random_range(0..10);
        if choice < 3 {
            let l = rng.random_range(30.0..110.0f32);
            t.straight(l);
            travelled += l;
            continue;
        }
        // Log-uniform radius: as many tight bends as gentle ones.
        let r = (rng.random_range(radius.0.ln()..radius.1.ln())).exp();
        let max_angle = (MAX_ARC / r).min(PI * 0.6);
        let angle = rng.random_range(0.25f32.min(max_angle)..=max_angle);
        // Turn back towards the band centre and towards east when drifting.
        let drift = t.pos[1] - start[1];
        let toward = if drift.abs() > 0.5 * BAND_HALF {
            -drift.signum()
        } else if rng.random::<bool>() {
            1.0
        } else {
            -1.0
        };
        let mut sign = toward;
        if (t.heading + sign * angle).abs() > max_heading {
            sign = -sign;
        }
        if (t.heading + sign * angle).abs() > max_heading {
            t.straight(20.0);
            travelled += 20.0;
            continue;
        }
        t.arc(r, sign * angle);
        travelled += r * angle;
        if choice >= 8 {
            // S-bend: the opposite bend right after.
            let r2 = (rng.random_range(radius.0.ln()..radius.1.ln())).exp();
            let a2 = (angle * r / r2).min(MAX_ARC / r2).min(PI * 0.6);
            if (t.heading - sign * a2).abs() <= max_heading {
                t.arc(r2, -sign * a2);
                travelled += r2 * a2;
            }
        }
        // Steer back towards the band.
        if (t.pos[1] - start[1]).abs() > BAND_HALF {
            let back = -(t.pos[1] - start[1]).signum();
            let need = back * 0.5 - t.heading;
            if need.abs() > 0.05 {
                let r3 = radius.0.max(40.0).min(radius.1);
                t.arc(r3, need.clamp(-PI * 0.55, PI * 0.55));
            }
            t.straight(20.0);
        }
    }
    t.straight(30.0);
    t.points
}

/// Whether every point of `a` is at least `min_dist` from every point of `b`.
fn far_from(a: &[[f32; 2]], b: &[[f32; 2]], min_dist: f32) -> bool {
    a.iter().step_by(3).all(|p| b.iter().step_by(3).all(|q| dist(*p, *q) >= min_dist))
}

/// Whether no two parts of the road that are far apart along it come
/// closer than `min_dist` (no self-overlap).
fn self_clear(pts: &[[f32; 2]], min_dist: f32) -> bool {
    let step = 4;
    let n = pts.len();
    let skip = (min_dist * 2.0) as usize + 10;
    for i in (0..n).step_by(step) {
        for j in ((i + skip)..n).step_by(step) {
            if dist(pts[i], pts[j]) < min_dist {
                return false;
            }
        }
    }
    true
}

/// Fields and barns beside the roads, trees scattered, fences along parts
/// of the roadside, utility poles along one side.
fn place_props(rng: &mut ChaCha8Rng, roads: &[Road]) -> Vec<Prop> {
    let mut props: Vec<Prop> = Vec::new();
    let fits = |props: &[Prop], pos: [f32; 2], r: f32| {
        props.iter().all(|q| {
            let keep = if matches!(q.kind, PropKind::Field { .. }) && !matches!(q.kind, PropKind::Barn { .. }) { 0.0 } else { 1.0 };
            keep == 0.0 || dist(q.position, pos) > super::prop_radius(&q.kind) + r + 1.0
        })
    };
    for road in roads {
        let poly = Polyline::new(road.centerline.clone());
        let len = poly.length();
        let edge = road.paved_half_width();
        // Fields (and a barn now and then) every ~80 m on alternating sides.
        let mut s = 20.0;
        while s < len - 20.0 {
            let side = if rng.random::<bool>() { 1.0 } else { -1.0f32 };
            let (w, d) = (rng.random_range(40.0..80.0f32), rng.random_range(25.0..50.0f32));
            let h = poly.heading_at(s);
            let base = poly.point_at(s);
            let off = edge + 6.0 + 0.5 * d;
            let (sh, ch) = h.sin_cos();
            let pos = [base[0] - sh * off * side, base[1] + ch * off * side];
            if rect_clear_of_roads(pos, w, d, h, roads, 4.0) {
                props.push(Prop { kind: PropKind::Field { w, d }, position: pos, yaw: h });
                if rng.random::<f32>() < 0.35 {
                    let (bw, bd) = (rng.random_range(10.0..16.0f32), rng.random_range(8.0..12.0f32));
                    let boff = off + 0.5 * d + 4.0 + 0.5 * bd;
                    let bpos = [base[0] - sh * boff * side, base[1] + ch * boff * side];
                    if rect_clear_of_roads(bpos, bw, bd, h, roads, 6.0) {
                        let kind = PropKind::Barn { w: bw, d: bd, h: rng.random_range(5.0..8.0) };
                        props.push(Prop { kind, position: bpos, yaw: h });
                    }
                }
                // A fence between the road and the field, in 4 m pieces.
                if rng.random::<f32>() < 0.6 {
                    let foff = (edge + 3.0) * side;
                    let line = Polyline::new(offset_along_normals(&poly.slice((s - 0.4 * w).max(0.0), (s + 0.4 * w).min(len)), foff));
                    let mut fs = 0.0;
                    while fs + 4.0 <= line.length() {
                        let a = line.point_at(fs);
                        let b = line.point_at(fs + 4.0);
                        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                        if clear_of_roads(mid, roads, 1.5) {
                            let yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
                            props.push(Prop { kind: PropKind::Fence { length: 4.0, height: 1.2 }, position: mid, yaw });
                        }
                        fs += 4.0;
                    }
                }
            }
            s += rng.random_range(60.0..100.0f32);
        }
        // Utility poles on one side.
        let pole_off = -(edge + 2.5);
        let line = Polyline::new(offset_along_normals(&road.centerline, pole_off));
        let mut s = 10.0;
        while s < line.length() {
            let pos = line.point_at(s);
            if clear_of_roads(pos, roads, 1.5) && fits(&props, pos, 0.3) {
                props.push(Prop { kind: PropKind::Pole { height: 8.0 }, position: pos, yaw: 0.0 });
            }
            s += 40.0;
        }
        // Scattered trees near the road.
        for _ in 0..(len / 12.0) as usize {
            let s = rng.random_range(0.0..len);
            let side = if rng.random::<bool>() { 1.0 } else { -1.0f32 };
            let off = side * (edge + rng.random_range(4.0..40.0f32));
            let h = poly.heading_at(s);
            let base = poly.point_at(s);
            let pos = [base[0] - h.sin() * off, base[1] + h.cos() * off];
            let crown = rng.random_range(1.5..3.5f32);
            if clear_of_roads(pos, roads, crown + 1.5) && fits(&props, pos, crown) {
                let kind = PropKind::Tree { height: rng.random_range(5.0..12.0), crown_radius: crown };
                props.push(Prop { kind, position: pos, yaw: 0.0 });
            }
        }
    }
    props
}
