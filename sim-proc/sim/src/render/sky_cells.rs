//! Which rows of the sky grid can show sky at all.
//!
//! The sky is drawn after the scene, as a grid of screen cells, into the
//! pixels the scene left at the cleared depth. Below the horizon nearly every
//! pixel is ground, so the sky cells there only fail the depth test; on
//! llvmpipe they still cost rasterisation (the whole sky pass is
//! 0.5-0.9 ms of a 10 ms frame under load; skipping them saves a part of
//! that). A cell row is skipped
//! when the view rays along its top edge (the row's far side) hit one ground
//! rectangle within the distance up to which its tiles are still drawn:
//! then every pixel of the rows below sees that ground, and the frame is the
//! same as with the whole grid (a test compares the bytes).

use nalgebra::{Matrix4, Point3, Vector4};

use crate::scene::GroundRect;

/// Ground hits closer than this to a rectangle's edge, or farther than this
/// fraction of the draw distance, do not count: rasterisation rounding.
const EDGE_MARGIN_M: f64 = 1.0;
const DISTANCE_MARGIN: f64 = 0.98;

/// Number of cell rows, counted from the bottom of the image, whose every
/// pixel is covered by ground. `inv_view_proj` maps clip space to the world
/// (the camera's inverse), `eye` is the camera position, `max_dist` the
/// distance beyond which tiles are not drawn, `rows` the grid's cell rows.
pub fn covered_rows(inv_view_proj: &Matrix4<f64>, eye: &Point3<f64>, grounds: &[GroundRect], max_dist: f64, rows: u32) -> u32 {
    let ray = |x: f64, y: f64| {
        // Any point on the pixel's ray: NDC depth 0.5 is in front of the eye.
        let h = inv_view_proj * Vector4::new(x, y, 0.5, 1.0);
        Point3::from(h.xyz() / h.w) - eye
    };
    let sees = |g: &GroundRect, d: nalgebra::Vector3<f64>| {
        if d.z >= 0.0 {
            return false;
        }
        let t = (g.z - eye.z) / d.z;
        let hit = eye + d * t;
        let inside = (0..2).all(|a| hit[a] >= g.min[a] + EDGE_MARGIN_M && hit[a] <= g.max[a] - EDGE_MARGIN_M);
        t > 0.0 && inside && (d * t).norm() <= DISTANCE_MARGIN * max_dist
    };
    for r in 0..rows {
        let top = -1.0 + 2.0 * f64::from(r + 1) / f64::from(rows);
        // The hits along a row lie on a segment of the ground plane: inside
        // a (convex) rectangle and within a distance if both ends are.
        let (left, right) = (ray(-1.0, top), ray(1.0, top));
        if !grounds.iter().any(|g| sees(g, left) && sees(g, right)) {
            return r;
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{Camera, CameraParams, VehiclePose};

    fn rows_for(pose: VehiclePose, grounds: &[GroundRect], max_dist: f64) -> u32 {
        let cam = Camera::hood(&pose, &CameraParams::default(), 500, 350);
        let inv = cam.view_proj().try_inverse().expect("invertible");
        covered_rows(&inv, &cam.eye, grounds, max_dist, 18)
    }

    const BIG: GroundRect = GroundRect { min: [-2000.0, -2000.0], max: [2000.0, 2000.0], z: -0.03 };

    #[test]
    fn ground_to_the_horizon_covers_the_rows_below_it() {
        // Pitched 8° down: the horizon is above the image centre, so at least
        // the lower half is ground, and the rows above it are never skipped.
        let k = rows_for(VehiclePose::new(0.0, 0.0, 0.3), &[BIG], f64::INFINITY);
        assert!((9..=11).contains(&k), "covered rows {k}");
    }

    #[test]
    fn nearer_draw_distance_or_ground_edge_covers_fewer_rows() {
        let pose = VehiclePose::new(0.0, 0.0, 0.0);
        let far = rows_for(pose, &[BIG], f64::INFINITY);
        assert!(rows_for(pose, &[BIG], 20.0) < far);
        // Ground ending 15 m ahead.
        let short = GroundRect { max: [15.0, 2000.0], ..BIG };
        assert!(rows_for(pose, &[short], f64::INFINITY) < far);
        // No ground: every row may show sky.
        assert_eq!(rows_for(pose, &[], f64::INFINITY), 0);
        // Ground above the eye is never seen from above.
        assert_eq!(rows_for(pose, &[GroundRect { z: 5.0, ..BIG }], f64::INFINITY), 0);
    }
}
