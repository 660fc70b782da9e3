//! Polylines in f32 metres, as the towns, the physics and the auto-pilot use
//! them: lane centre lines offset along averaged vertex normals, arc-length
//! lookup and projection through [`Polyline`], and turtle-graphics builders.

/// Total length of a polyline.
pub fn length(points: &[[f32; 2]]) -> f32 {
    points.windows(2).map(|w| dist(w[0], w[1])).sum()
}

pub(crate) fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Inserts points so that consecutive points are at most `max_step` apart.
pub fn resample(points: &[[f32; 2]], max_step: f32) -> Vec<[f32; 2]> {
    let mut out = Vec::with_capacity(points.len());
    for w in points.windows(2) {
        let d = dist(w[0], w[1]);
        let n = (d / max_step).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f32 / n as f32;
            out.push(lerp(w[0], w[1], t));
        }
    }
    if let Some(&last) = points.last() {
        out.push(last);
    }
    out
}

fn lerp(a: [f32; 2], b: [f32; 2], t: f32) -> [f32; 2] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

/// Unit direction at each vertex (average of the adjacent edges).
fn vertex_tangents(points: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let n = points.len();
    (0..n)
        .map(|i| {
            let a = points[i.saturating_sub(1)];
            let b = points[(i + 1).min(n - 1)];
            normalize([b[0] - a[0], b[1] - a[1]])
        })
        .collect()
}

pub(crate) fn normalize(v: [f32; 2]) -> [f32; 2] {
    let l = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if l > 0.0 {
        [v[0] / l, v[1] / l]
    } else {
        [1.0, 0.0]
    }
}

/// The polyline shifted sideways by `offset` (positive = to the left of
/// the direction of travel) along each vertex's averaged normal, without a
/// mitre: at a vertex that turns by `a` the result is `offset * (1 -
/// cos(a/2))` closer to the line than [`super::mesh::offset_mitred`]'s.
/// Valid while |offset| is below the smallest radius of curvature, which the
/// generators guarantee.
pub fn offset_along_normals(points: &[[f32; 2]], offset: f32) -> Vec<[f32; 2]> {
    let tangents = vertex_tangents(points);
    points.iter().zip(&tangents).map(|(p, t)| [p[0] - t[1] * offset, p[1] + t[0] * offset]).collect()
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f32) -> f32 {
    let two_pi = std::f32::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f32::consts::PI {
        a -= two_pi;
    } else if a <= -std::f32::consts::PI {
        a += two_pi;
    }
    a
}

/// A polyline with cumulative arc lengths, for projection and lookup.
#[derive(Debug, Clone)]
pub struct Polyline {
    pub points: Vec<[f32; 2]>,
    /// `cumulative[i]` = arc length from the start to `points[i]`.
    pub cumulative: Vec<f32>,
}

/// Result of projecting a point onto a polyline.
#[derive(Debug, Clone, Copy)]
pub struct Projection {
    /// Arc length of the closest point.
    pub s: f32,
    /// Distance from the point to the polyline.
    pub distance: f32,
    /// Index of the edge holding the closest point.
    pub edge: usize,
}

impl Polyline {
    pub fn new(points: Vec<[f32; 2]>) -> Self {
        let mut cumulative = Vec::with_capacity(points.len());
        let mut acc = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                acc += dist(points[i - 1], *p);
            }
            cumulative.push(acc);
        }
        Self { points, cumulative }
    }

    pub fn length(&self) -> f32 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// Closest point on edges `from..to` (clamped to the valid range).
    pub fn project_range(&self, p: [f32; 2], from: usize, to: usize) -> Projection {
        let last_edge = self.points.len().saturating_sub(2);
        let to = to.min(last_edge);
        let mut best = Projection { s: 0.0, distance: f32::INFINITY, edge: from.min(last_edge) };
        for i in from.min(to)..=to {
            let a = self.points[i];
            let b = self.points[i + 1];
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = ab[0] * ab[0] + ab[1] * ab[1];
            let t = if len2 > 0.0 { (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let q = lerp(a, b, t);
            let d = dist(p, q);
            if d < best.distance {
                best = Projection { s: self.cumulative[i] + t * len2.sqrt(), distance: d, edge: i };
            }
        }
        best
    }

    /// Closest point on the whole polyline.
    pub fn project(&self, p: [f32; 2]) -> Projection {
        self.project_range(p, 0, usize::MAX)
    }

    /// The point at arc length `s` (clamped to the ends).
    pub fn point_at(&self, s: f32) -> [f32; 2] {
        let s = s.clamp(0.0, self.length());
        let i = self.cumulative.partition_point(|&c| c <= s).clamp(1, self.points.len().max(2) - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let seg = self.cumulative[i] - self.cumulative[i - 1];
        let t = if seg > 0.0 { (s - self.cumulative[i - 1]) / seg } else { 0.0 };
        lerp(a, b, t)
    }

    /// Heading (yaw) of the edge at arc length `s`.
    pub fn heading_at(&self, s: f32) -> f32 {
        let s = s.clamp(0.0, self.length());
        let i = self.cumulative.partition_point(|&c| c <= s).clamp(1, self.points.len().max(2) - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        (b[1] - a[1]).atan2(b[0] - a[0])
    }

    /// The sub-polyline between arc lengths `s0 < s1`, with both end points.
    pub fn slice(&self, s0: f32, s1: f32) -> Vec<[f32; 2]> {
        let mut out = vec![self.point_at(s0)];
        for (p, &c) in self.points.iter().zip(&self.cumulative) {
            if c > s0 + 1e-3 && c < s1 - 1e-3 {
                out.push(*p);
            }
        }
        out.push(self.point_at(s1));
        out
    }
}

/// Builds a polyline from straight pieces and circular arcs, sampled at
/// most `step` apart (turtle graphics).
#[derive(Debug, Clone)]
pub(crate) struct Turtle {
    pub pos: [f32; 2],
    pub heading: f32,
    pub points: Vec<[f32; 2]>,
    step: f32,
}

impl Turtle {
    pub fn new(pos: [f32; 2], heading: f32, step: f32) -> Self {
        Self { pos, heading, points: vec![pos], step }
    }

    pub fn straight(&mut self, length: f32) {
        let n = (length / self.step).ceil().max(1.0) as usize;
        let (s, c) = self.heading.sin_cos();
        let start = self.pos;
        for k in 1..=n {
            let d = length * k as f32 / n as f32;
            self.points.push([start[0] + c * d, start[1] + s * d]);
        }
        self.pos = *self.points.last().unwrap_or(&start);
    }

    /// Arc of `radius` turning by `angle` (positive = left).
    pub fn arc(&mut self, radius: f32, angle: f32) {
        let length = radius * angle.abs();
        let n = (length / self.step).ceil().max(1.0) as usize;
        let sign = angle.signum();
        // Centre of the circle, to the left for a left turn.
        let (s, c) = self.heading.sin_cos();
        let centre = [self.pos[0] - s * radius * sign, self.pos[1] + c * radius * sign];
        let h0 = self.heading;
        for k in 1..=n {
            let h = h0 + angle * k as f32 / n as f32;
            let (sh, ch) = h.sin_cos();
            self.points.push([centre[0] + sh * radius * sign, centre[1] - ch * radius * sign]);
        }
        self.heading = h0 + angle;
        if let Some(&p) = self.points.last() {
            self.pos = p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turtle_quarter_circle_ends_where_expected() {
        let mut t = Turtle::new([0.0, 0.0], 0.0, 1.0);
        t.arc(10.0, std::f32::consts::FRAC_PI_2);
        assert!((t.pos[0] - 10.0).abs() < 1e-3 && (t.pos[1] - 10.0).abs() < 1e-3, "{:?}", t.pos);
        t.arc(10.0, -std::f32::consts::FRAC_PI_2);
        assert!((t.pos[0] - 20.0).abs() < 1e-3 && (t.pos[1] - 20.0).abs() < 1e-3, "{:?}", t.pos);
    }

    #[test]
    fn offset_goes_left() {
        let line = vec![[0.0, 0.0], [10.0, 0.0]];
        let off = offset_along_normals(&line, 2.0);
        assert_eq!(off[0], [0.0, 2.0]);
    }

    #[test]
    fn projection_and_lookup_agree() {
        let pl = Polyline::new(resample(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], 2.0));
        let pr = pl.project([12.0, 5.0]);
        assert!((pr.s - 15.0).abs() < 1e-4 && (pr.distance - 2.0).abs() < 1e-4);
        assert_eq!(pl.point_at(15.0), [10.0, 5.0]);
    }
}
