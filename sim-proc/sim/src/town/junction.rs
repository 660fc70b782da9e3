//! The geometry inside an urban junction: where its curbs run and the path
//! of each movement (straight on, or a 90° turn onto the crossing street).
//!
//! A junction is a square of half side `half` around a grid node; the
//! streets end at its border. A movement enters at the approach lane's
//! centre and leaves on the exit lane's centre; a turn is the quarter
//! circle tangent to both, centred on the junction's corner between the
//! two arms, so a right turn's radius is `half - lane_offset` and a left
//! turn's `half + lane_offset` (right-hand traffic), as the two families
//! of connecting roads in CARLA's Town01 (docs/sim.md).

use std::f32::consts::FRAC_PI_2;

use crate::geometry::route::{wrap_angle, Turtle};

/// The four arm directions, counter-clockwise from east.
pub(crate) const AXES: [[f32; 2]; 4] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];

fn add(a: [f32; 2], b: [f32; 2], k: f32) -> [f32; 2] {
    [a[0] + k * b[0], a[1] + k * b[1]]
}

fn same_dir(a: [f32; 2], b: [f32; 2]) -> bool {
    a[0] * b[0] + a[1] * b[1] > 0.99
}

/// The curb lines of a junction, each with the sidewalk on its left: a
/// quarter circle of radius `half - edge` between two neighbouring arms
/// (it meets both streets' curbs where they end), a straight line across
/// the mouth of a missing arm. `edge` is the distance from a street's
/// centre to its curb.
pub(crate) fn curbs(center: [f32; 2], arms: &[[f32; 2]], half: f32, edge: f32) -> Vec<Vec<[f32; 2]>> {
    let present: Vec<bool> = AXES.iter().map(|&d| arms.iter().any(|&a| same_dir(a, d))).collect();
    let mut out = Vec::new();
    for k in 0..4 {
        let d1 = AXES[k];
        if !present[k] {
            let t = [d1[1], -d1[0]];
            let mid = add(center, d1, edge);
            let n = (2.0 * half).ceil() as usize;
            out.push((0..=n).map(|i| add(mid, t, -half + 2.0 * half * i as f32 / n as f32)).collect());
            continue;
        }
        let d2 = AXES[(k + 1) % 4];
        if !present[(k + 1) % 4] {
            continue;
        }
        let corner = add(add(center, d1, half), d2, half);
        let r = half - edge;
        let n = 12;
        out.push(
            (0..=n)
                .map(|i| {
                    let phi = FRAC_PI_2 * i as f32 / n as f32;
                    add(add(corner, d1, -r * phi.cos()), d2, -r * phi.sin())
                })
                .collect(),
        );
    }
    out
}

/// The path through a junction from the street of arm `from` onto the
/// street of arm `to` (both unit axis directions, `from != to`), for a
/// lane whose centre is `lane_offset` right of the street's centre;
/// sampled at most 1 m apart, first point on the entry border, last on
/// the exit border.
pub(crate) fn movement(center: [f32; 2], half: f32, lane_offset: f32, from: [f32; 2], to: [f32; 2]) -> Vec<[f32; 2]> {
    let u = [-from[0], -from[1]];
    let right_in = [u[1], -u[0]];
    let right_out = [to[1], -to[0]];
    let p_in = add(add(center, from, half), right_in, lane_offset);
    let p_out = add(add(center, to, half), right_out, lane_offset);
    let heading = u[1].atan2(u[0]);
    let turn = wrap_angle(to[1].atan2(to[0]) - heading);
    if turn.abs() < 0.1 {
        let n = (2.0 * half).ceil() as usize;
        return (0..=n).map(|i| add(p_in, [p_out[0] - p_in[0], p_out[1] - p_in[1]], i as f32 / n as f32)).collect();
    }
    let radius = if turn < 0.0 { half - lane_offset } else { half + lane_offset };
    let mut t = Turtle::new(p_in, heading, 0.5);
    t.arc(radius, turn.signum() * FRAC_PI_2);
    let mut pts = t.points;
    // The arc ends on the exit lane's centre; snap away the rounding.
    if let Some(last) = pts.last_mut() {
        *last = p_out;
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::route::{length, Polyline};

    #[test]
    fn turns_are_quarter_circles_of_the_two_radii() {
        let (h, lo) = (9.5, 2.0);
        // From the east arm (driving west): right is north, left is south.
        let right = movement([0.0, 0.0], h, lo, AXES[0], AXES[1]);
        let left = movement([0.0, 0.0], h, lo, AXES[0], AXES[3]);
        assert!((right[0][0] - h).abs() < 1e-4 && (right[0][1] - lo).abs() < 1e-4, "{:?}", right[0]);
        assert_eq!(*right.last().unwrap(), [lo, h]);
        assert_eq!(*left.last().unwrap(), [-lo, -h]);
        let quarter = |r: f32| r * FRAC_PI_2;
        assert!((length(&right) - quarter(h - lo)).abs() < 0.05, "{}", length(&right));
        assert!((length(&left) - quarter(h + lo)).abs() < 0.05, "{}", length(&left));
        // Every point at the radius from the corner it turns around.
        for p in &right {
            let r = ((p[0] - h).powi(2) + (p[1] - h).powi(2)).sqrt();
            assert!((r - (h - lo)).abs() < 0.01, "{r}");
        }
        let pl = Polyline::new(right);
        assert!((pl.heading_at(0.0) - std::f32::consts::PI).abs() < 0.1);
    }

    #[test]
    fn a_t_junction_has_two_corners_and_one_straight_curb() {
        let arms = [AXES[0], AXES[2], AXES[3]];
        let c = curbs([0.0, 0.0], &arms, 9.5, 4.3);
        assert_eq!(c.len(), 3);
        // The straight one closes the missing north arm at y = 4.3, its
        // sidewalk (left of eastwards) to the north.
        let straight = c.iter().find(|l| l.iter().all(|p| (p[1] - 4.3).abs() < 1e-4)).expect("straight curb");
        assert!(straight[1][0] > straight[0][0]);
        // Corner curbs end where the streets' curbs begin.
        for l in c.iter().filter(|l| l.len() == 13) {
            for p in [l[0], l[12]] {
                assert!((p[0].abs() - 9.5).abs() < 1e-4 || (p[1].abs() - 9.5).abs() < 1e-4, "{p:?}");
            }
        }
    }
}
