//! Placement checks that keep props off the roads.

use super::Road;

/// Distance from the road centre to the outer edge of everything the road
/// occupies (carriageway, shoulder, sidewalk).
fn extent(road: &Road, with_sidewalk: bool) -> f32 {
    let sw = if with_sidewalk { road.sidewalk.map_or(0.0, |s| s.width) } else { 0.0 };
    road.paved_half_width() + sw
}

/// Smallest distance from `pos` to the edge of any road (negative inside).
fn clearance(pos: [f32; 2], roads: &[Road], with_sidewalk: bool, stop_below: f32) -> f32 {
    let mut best = f32::INFINITY;
    for road in roads {
        let e = extent(road, with_sidewalk);
        for w in road.centerline.windows(2) {
            let d = point_segment_distance(pos, w[0], w[1]) - e;
            if d < best {
                best = d;
                if best < stop_below {
                    return best;
                }
            }
        }
    }
    best
}

pub(crate) fn point_segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 { (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let q = [a[0] + ab[0] * t - p[0], a[1] + ab[1] * t - p[1]];
    (q[0] * q[0] + q[1] * q[1]).sqrt()
}

/// Whether `pos` is at least `margin` beyond every road's sidewalk.
pub(crate) fn clear_of_roads(pos: [f32; 2], roads: &[Road], margin: f32) -> bool {
    clearance(pos, roads, true, margin) >= margin
}

/// Whether `pos` is at least `margin` off every carriageway (sidewalks allowed).
pub(crate) fn clear_of_carriageways(pos: [f32; 2], roads: &[Road], margin: f32) -> bool {
    clearance(pos, roads, false, margin) >= margin
}

/// Whether a `w` x `d` rectangle centred at `center`, rotated by `yaw`, is
/// at least `margin` beyond every road's sidewalk (perimeter sampled).
pub(crate) fn rect_clear_of_roads(center: [f32; 2], w: f32, d: f32, yaw: f32, roads: &[Road], margin: f32) -> bool {
    let (s, c) = yaw.sin_cos();
    let corners = [[-0.5 * w, -0.5 * d], [0.5 * w, -0.5 * d], [0.5 * w, 0.5 * d], [-0.5 * w, 0.5 * d]];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / 1.5).ceil().max(1.0) as usize;
        for i in 0..n {
            let t = i as f32 / n as f32;
            let l = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
            let p = [center[0] + c * l[0] - s * l[1], center[1] + s * l[0] + c * l[1]];
            if !clear_of_roads(p, roads, margin) {
                return false;
            }
        }
    }
    true
}
