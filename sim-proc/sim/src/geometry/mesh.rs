//! Polylines in f64 world metres, as the renderer builds its meshes: road
//! edges and walls offset with mitred joints (exactly `d` from both edges of
//! a corner), dashes cut by arc length, straight runs thinned.

/// The polyline without the points that lie within `tol` of the chord
/// between the kept points around them (the ends are always kept).
pub fn drop_collinear(line: &[[f64; 2]], tol: f64) -> Vec<[f64; 2]> {
    let Some(&first) = line.first() else { return Vec::new() };
    let mut out = vec![first];
    let mut anchor = 0;
    for end in 1..line.len() - 1 {
        // Can the chord from the anchor reach `end + 1` past every point in between?
        let (a, b) = (line[anchor], line[end + 1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy);
        let on_chord = |p: &[f64; 2]| {
            let (px, py) = (p[0] - a[0], p[1] - a[1]);
            (px * dy - py * dx).abs() / l <= tol && px * dx + py * dy >= 0.0
        };
        if l == 0.0 || !line[anchor + 1..=end].iter().all(on_chord) {
            out.push(line[end]);
            anchor = end;
        }
    }
    if line.len() > 1 {
        out.push(line[line.len() - 1]);
    }
    out
}

/// The polyline shifted sideways by `d` (left positive), with mitred joints.
pub fn offset_mitred(line: &[[f64; 2]], d: f64) -> Vec<[f64; 2]> {
    let n = line.len();
    let dir = |i: usize, j: usize| {
        let (dx, dy) = (line[j][0] - line[i][0], line[j][1] - line[i][1]);
        let l = (dx * dx + dy * dy).sqrt().max(1e-12);
        [dx / l, dy / l]
    };
    (0..n)
        .map(|i| {
            let t = if i == 0 {
                dir(0, 1)
            } else if i == n - 1 {
                dir(n - 2, n - 1)
            } else {
                let (a, b) = (dir(i - 1, i), dir(i, i + 1));
                let m = [a[0] + b[0], a[1] + b[1]];
                let l = (m[0] * m[0] + m[1] * m[1]).sqrt();
                if l < 1e-6 {
                    a
                } else {
                    // Mitre: scale so the offset stays `d` from both segments.
                    let m = [m[0] / l, m[1] / l];
                    let cos = (m[0] * a[0] + m[1] * a[1]).max(0.25);
                    [m[0] / cos, m[1] / cos]
                }
            };
            [line[i][0] - t[1] * d, line[i][1] + t[0] * d]
        })
        .collect()
}

/// Total length of a polyline.
pub fn length(line: &[[f64; 2]]) -> f64 {
    line.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
}

/// The point at arc length `s` along the polyline (clamped to its ends).
pub fn point_at(line: &[[f64; 2]], s: f64) -> [f64; 2] {
    let mut acc = 0.0;
    for w in line.windows(2) {
        let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if acc + l >= s && l > 0.0 {
            let t = ((s - acc) / l).clamp(0.0, 1.0);
            return [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
        }
        acc += l;
    }
    line.last().copied().unwrap_or([0.0, 0.0])
}

/// The part of the polyline between arc lengths `s0` and `s1`.
pub fn sub_polyline(line: &[[f64; 2]], s0: f64, s1: f64) -> Vec<[f64; 2]> {
    let mut out = vec![point_at(line, s0)];
    let mut acc = 0.0;
    for w in line.windows(2) {
        acc += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if acc > s0 && acc < s1 {
            out.push(w[1]);
        }
    }
    out.push(point_at(line, s1));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::STRAIGHT_TOLERANCE;

    #[test]
    fn collinear_points_are_dropped_and_corners_kept() {
        let straight: Vec<[f64; 2]> = (0..=10).map(|i| [2.0 * i as f64, 0.0]).collect();
        assert_eq!(drop_collinear(&straight, STRAIGHT_TOLERANCE), vec![[0.0, 0.0], [20.0, 0.0]]);
        let mut corner = straight.clone();
        corner.extend((1..=5).map(|i| [20.0, 2.0 * i as f64]));
        assert_eq!(drop_collinear(&corner, STRAIGHT_TOLERANCE), vec![[0.0, 0.0], [20.0, 0.0], [20.0, 10.0]]);
        // A 200 m radius bend sags 2.5 mm between waypoints 2 m apart: all kept.
        let bend: Vec<[f64; 2]> = (0..20).map(|i| [200.0 * (i as f64 * 0.01).sin(), 200.0 * (1.0 - (i as f64 * 0.01).cos())]).collect();
        assert_eq!(drop_collinear(&bend, STRAIGHT_TOLERANCE), bend);
        assert!(drop_collinear(&[], STRAIGHT_TOLERANCE).is_empty());
        assert_eq!(drop_collinear(&[[1.0, 2.0]], STRAIGHT_TOLERANCE), vec![[1.0, 2.0]]);
    }

    #[test]
    fn offset_of_a_right_angle_keeps_distance_from_both_legs() {
        let line = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let off = offset_mitred(&line, 2.0);
        assert_eq!(off[0], [0.0, 2.0]);
        assert!((off[1][0] - 8.0).abs() < 1e-9 && (off[1][1] - 2.0).abs() < 1e-9, "{:?}", off[1]);
        assert!((off[2][0] - 8.0).abs() < 1e-9);
    }
}
