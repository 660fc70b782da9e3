//! The thesis' test metrics (section 4.4, docs/learning-impl.md): mean
//! deviation from the route the auto-pilot took (equation 4.1), average
//! sequence length difference (4.2), minimum relative distance to goal
//! (4.3), and completed segments; the first two also against the lane
//! centre, as extra figures.

use serde::{Deserialize, Serialize};

/// A planar position in metres.
pub type Point = [f32; 2];

/// How one test segment ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    Completed,
    Collision,
    OffRoad,
    TimeOut,
}

impl Outcome {
    /// The outcome as the reports, the figures and the JSON name it.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Collision => "collision",
            Outcome::OffRoad => "off-road",
            Outcome::TimeOut => "time-out",
        }
    }
}

/// One driven test segment: what the model did against what the auto-pilot did.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SegmentTrace {
    pub segment: usize,
    /// Positions of the car driven by the frozen model, one per frame.
    pub model: Vec<Point>,
    /// The auto-pilot's own driven positions on the same segment (a_s).
    pub autopilot: Vec<Point>,
    /// The segment's planned route (the lane centre).
    pub route: Vec<Point>,
    pub outcome: Outcome,
}

/// The metrics of one test town.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TownMetrics {
    /// Mean distance of the model's positions to the route the auto-pilot
    /// took, metres (equation 4.1).
    pub mu_delta: f64,
    /// Mean over segments of the model's traversed distance over the
    /// auto-pilot's (equation 4.2).
    pub asld: f64,
    /// Minimum over segments of the closest approach of the model's
    /// trajectory to the auto-pilot's final position, relative to the
    /// auto-pilot's traversed distance (equation 4.3).
    pub mrdg: f64,
    /// As `mu_delta`, against the lane centre instead.
    pub mu_delta_lane: f64,
    /// As `asld`, over the lane centre's length instead.
    pub asld_lane: f64,
    pub completed: usize,
    pub segments: usize,
}

/// Summed step lengths of a polyline.
pub fn path_length(p: &[Point]) -> f64 {
    p.windows(2).map(|w| dist(w[0], w[1])).sum()
}

fn dist(a: Point, b: Point) -> f64 {
    let (dx, dy) = ((a[0] - b[0]) as f64, (a[1] - b[1]) as f64);
    (dx * dx + dy * dy).sqrt()
}

/// Distance from `q` to the polyline `route` (to its segments, not only its
/// vertices, so the result does not depend on the sampling).
pub fn distance_to_route(q: Point, route: &[Point]) -> f64 {
    match route {
        [] => f64::INFINITY,
        [only] => dist(q, *only),
        _ => route.windows(2).map(|w| distance_to_segment(q, w[0], w[1])).fold(f64::INFINITY, f64::min),
    }
}

fn distance_to_segment(q: Point, a: Point, b: Point) -> f64 {
    let (ax, ay, bx, by) = (a[0] as f64, a[1] as f64, b[0] as f64, b[1] as f64);
    let (qx, qy) = (q[0] as f64, q[1] as f64);
    let (vx, vy) = (bx - ax, by - ay);
    let len2 = vx * vx + vy * vy;
    let t = if len2 > 0.0 { (((qx - ax) * vx + (qy - ay) * vy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (px, py) = (ax + t * vx, ay + t * vy);
    ((qx - px).powi(2) + (qy - py).powi(2)).sqrt()
}

/// The metrics over the segments of one test town; `None` for no segments.
pub fn town_metrics(traces: &[SegmentTrace]) -> Option<TownMetrics> {
    if traces.is_empty() {
        return None;
    }
    let (mut dev, mut dev_lane, mut n) = (0.0, 0.0, 0usize);
    let (mut asld, mut asld_lane, mut mrdg) = (0.0, 0.0, f64::INFINITY);
    for t in traces {
        for &p in &t.model {
            dev += distance_to_route(p, &t.autopilot);
            dev_lane += distance_to_route(p, &t.route);
            n += 1;
        }
        let driven = path_length(&t.model);
        let ap_len = path_length(&t.autopilot).max(1e-9);
        asld += driven / ap_len;
        asld_lane += driven / path_length(&t.route).max(1e-9);
        if let Some(&end) = t.autopilot.last() {
            mrdg = f64::min(mrdg, distance_to_route(end, &t.model) / ap_len);
        }
    }
    let per_frame = |sum: f64| if n > 0 { sum / n as f64 } else { 0.0 };
    Some(TownMetrics {
        mu_delta: per_frame(dev),
        asld: asld / traces.len() as f64,
        mrdg,
        mu_delta_lane: per_frame(dev_lane),
        asld_lane: asld_lane / traces.len() as f64,
        completed: traces.iter().filter(|t| t.outcome == Outcome::Completed).count(),
        segments: traces.len(),
    })
}

/// A steering jump: consecutive frames whose steering differs by more than this.
pub const JUMP: f32 = 0.1;

/// Steering jumps per 100 frame-to-frame steps over `segments` (each a
/// segment's steering, in frame order; steps never cross two segments);
/// `None` when no segment has two frames.
pub fn jumps_per_100<'a>(segments: impl IntoIterator<Item = &'a [f32]>) -> Option<f64> {
    let (mut jumps, mut steps) = (0usize, 0usize);
    for s in segments {
        steps += s.len().saturating_sub(1);
        jumps += s.windows(2).filter(|w| (w[1] - w[0]).abs() > JUMP).count();
    }
    (steps > 0).then(|| 100.0 * jumps as f64 / steps as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outcome_is_named_as_in_the_json() {
        for o in [Outcome::Completed, Outcome::Collision, Outcome::OffRoad, Outcome::TimeOut] {
            assert_eq!(serde_json::to_value(o).unwrap(), o.name());
        }
    }

    #[test]
    fn jumps_count_large_steps_within_segments_only() {
        let a = [0.0, 0.05, 0.3, 0.3];
        let b = [-0.5, 0.5];
        // Steps: 0.05, 0.25, 0.0 in a; 1.0 in b: 2 jumps of 4 steps.
        assert_eq!(jumps_per_100([&a[..], &b[..]]), Some(50.0));
        assert_eq!(jumps_per_100([&[0.2f32][..]]), None);
    }

    fn straight(n: usize, y: f32) -> Vec<Point> {
        (0..n).map(|i| [i as f32, y]).collect()
    }

    #[test]
    fn identical_drive_is_perfect() {
        let route = straight(11, 0.0);
        let t = SegmentTrace { segment: 0, model: route.clone(), autopilot: route.clone(), route, outcome: Outcome::Completed };
        let m = town_metrics(&[t]).unwrap();
        assert_eq!(m.mu_delta, 0.0);
        assert!((m.asld - 1.0).abs() < 1e-12);
        assert_eq!(m.mrdg, 0.0);
        assert_eq!((m.completed, m.segments), (1, 1));
    }

    #[test]
    fn offset_and_short_drive() {
        // Model drives 1 m beside the route and stops half way.
        let t = SegmentTrace { segment: 3, model: straight(6, 1.0), autopilot: straight(11, 0.0), route: straight(11, 0.0), outcome: Outcome::OffRoad };
        let m = town_metrics(&[t]).unwrap();
        assert!((m.mu_delta - 1.0).abs() < 1e-9);
        assert!((m.asld - 0.5).abs() < 1e-9);
        // Closest approach to (10, 0) is from (5, 1): sqrt(26) over length 10.
        assert!((m.mrdg - 26f64.sqrt() / 10.0).abs() < 1e-6);
        assert_eq!(m.completed, 0);
    }

    /// The thesis measures against the route the auto-pilot took, not the
    /// lane centre: an auto-pilot that cuts a corner by 0.5 m and a model
    /// that follows it exactly have mu_delta 0 and a lane-centre deviation
    /// of 0.5 m; ASLD and MRDG use the auto-pilot's traversed distance.
    #[test]
    fn mu_delta_is_against_the_autopilots_driven_path() {
        let route = straight(11, 0.0);
        let ap = straight(9, 0.5);
        let t = SegmentTrace { segment: 0, model: straight(5, 0.5), autopilot: ap, route, outcome: Outcome::Collision };
        let m = town_metrics(&[t]).unwrap();
        assert!(m.mu_delta.abs() < 1e-9, "{}", m.mu_delta);
        assert!((m.mu_delta_lane - 0.5).abs() < 1e-6, "{}", m.mu_delta_lane);
        assert!((m.asld - 0.5).abs() < 1e-9, "4 m of the auto-pilot's 8: {}", m.asld);
        assert!((m.asld_lane - 0.4).abs() < 1e-9, "4 m of the route's 10: {}", m.asld_lane);
        // The auto-pilot ends at (8, 0.5); the model's trajectory ends at (4, 0.5).
        assert!((m.mrdg - 0.5).abs() < 1e-6, "{}", m.mrdg);
    }

    #[test]
    fn distance_uses_segments_not_vertices() {
        let route = vec![[0.0, 0.0], [10.0, 0.0]];
        assert!((distance_to_route([5.0, 2.0], &route) - 2.0).abs() < 1e-9);
        assert!((distance_to_route([12.0, 0.0], &route) - 2.0).abs() < 1e-9);
    }

    #[test]
    fn no_segments_no_metrics() {
        assert!(town_metrics(&[]).is_none());
    }
}
