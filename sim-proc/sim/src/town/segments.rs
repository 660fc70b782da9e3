//! Choosing the ordered driving segments of a town: turns, S-bends and
//! straights, each on one lane of one road, so never through a junction.

use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::{GenerationError, Pose2, Road, Segment, SegmentKind};
use crate::geometry::route::{offset_along_normals, resample, wrap_angle, Polyline};

/// How segments are cut out of the roads.
#[derive(Debug, Clone)]
pub(crate) struct SegmentTargets {
    /// Number of segments to pick (at least 8 must exist).
    pub count: usize,
    /// Straight lead-in before and lead-out after a turn (metres).
    pub lead: f32,
    /// Keep this far from road ends (junction borders, town border).
    pub end_margin: f32,
    /// Length of a straight segment.
    pub straight_len: f32,
    /// Longest segment.
    pub max_len: f32,
}

impl SegmentTargets {
    pub fn urban() -> Self {
        Self { count: 10, lead: 22.0, end_margin: 4.0, straight_len: 40.0, max_len: 130.0 }
    }

    pub fn rural() -> Self {
        Self { count: 10, lead: 20.0, end_margin: 10.0, straight_len: 60.0, max_len: 170.0 }
    }
}

/// Curvature above which a point counts as turning (1/m).
const TURN_CURVATURE: f32 = 1.0 / 400.0;
/// Turning regions closer than this are merged (S-bends).
const MERGE_GAP: f32 = 25.0;
/// Net heading change that makes a turn (radians).
const TURN_ANGLE: f32 = 0.35;

#[derive(Debug, Clone)]
pub(crate) struct Candidate {
    pub road: usize,
    pub lane: u8,
    pub forward: bool,
    pub s0: f32,
    pub s1: f32,
    pub kind: SegmentKind,
}

/// Lane centre polyline of a road in a direction, sampled <= 1 m.
pub(crate) fn lane_line(road: &Road, lane: u8, forward: bool) -> Polyline {
    let mut pts = offset_along_normals(&resample(&road.centerline, 1.0), road.lane_center_offset(lane, true));
    if !forward {
        pts = offset_along_normals(&resample(&road.centerline, 1.0), road.lane_center_offset(lane, false));
        pts.reverse();
    }
    Polyline::new(pts)
}

/// Unwrapped heading at every vertex of a polyline.
pub(crate) fn headings(pl: &Polyline) -> Vec<f32> {
    let n = pl.points.len();
    let mut out = Vec::with_capacity(n);
    let mut prev = 0.0f32;
    for i in 0..n {
        let (a, b) = if i + 1 < n { (pl.points[i], pl.points[i + 1]) } else { (pl.points[i - 1], pl.points[i]) };
        let h = (b[1] - a[1]).atan2(b[0] - a[0]);
        let h = if i == 0 { h } else { prev + wrap_angle(h - prev) };
        out.push(h);
        prev = h;
    }
    out
}

/// The turning stretches of a lane as arc-length intervals, those closer
/// than `MERGE_GAP` merged; `h` is `headings(pl)`.
pub(crate) fn turning_regions(pl: &Polyline, h: &[f32]) -> Vec<(f32, f32)> {
    let mut regions: Vec<(f32, f32)> = Vec::new();
    for i in 1..pl.points.len() {
        let ds = pl.cumulative[i] - pl.cumulative[i - 1];
        if ds <= 0.0 {
            continue;
        }
        if ((h[i] - h[i - 1]) / ds).abs() > TURN_CURVATURE {
            let (a, b) = (pl.cumulative[i - 1], pl.cumulative[i]);
            match regions.last_mut() {
                Some(last) if a - last.1 < MERGE_GAP => last.1 = b,
                _ => regions.push((a, b)),
            }
        }
    }
    regions
}

/// The unwrapped heading at arc length `s`; `h` is `headings(pl)`.
pub(crate) fn heading_at(pl: &Polyline, h: &[f32], s: f32) -> f32 {
    let i = pl.cumulative.partition_point(|&c| c < s).min(h.len() - 1);
    h[i]
}

pub(crate) fn candidates_on(road: &Road, lane: u8, forward: bool, t: &SegmentTargets, out: &mut Vec<Candidate>) {
    let pl = lane_line(road, lane, forward);
    let len = pl.length();
    let (lo, hi) = (t.end_margin, len - t.end_margin);
    if hi - lo < t.straight_len {
        return;
    }
    let h = headings(&pl);
    let regions = turning_regions(&pl, &h);
    let heading_at = |s: f32| heading_at(&pl, &h, s);
    for &(a, b) in &regions {
        let s0 = (a - t.lead).max(lo);
        let s1 = (b + t.lead).min(hi).min(s0 + t.max_len);
        // The car must start and end on a straight-ish stretch.
        if a - s0 < 8.0 || s1 - s0 < 30.0 {
            continue;
        }
        let net = heading_at(s1) - heading_at(s0);
        let kind = if net > TURN_ANGLE {
            SegmentKind::Left
        } else if net < -TURN_ANGLE {
            SegmentKind::Right
        } else {
            SegmentKind::SBend
        };
        out.push(Candidate { road: road.id, lane, forward, s0, s1, kind });
    }
    // Straights: gaps between turning regions.
    let mut gap_start = lo;
    for &(a, b) in regions.iter().chain(std::iter::once(&(hi, hi))) {
        if a - gap_start >= t.straight_len + 8.0 {
            let s0 = gap_start + 5.0;
            out.push(Candidate { road: road.id, lane, forward, s0, s1: s0 + t.straight_len, kind: SegmentKind::Straight });
        }
        gap_start = gap_start.max(b);
    }
}

/// Picks `t.count` segments (round-robin over right, left, straight and
/// S-bend candidates, shuffled by the town's RNG), non-overlapping per lane.
pub(crate) fn pick_segments(roads: &[Road], t: &SegmentTargets, rng: &mut ChaCha8Rng) -> Result<Vec<Segment>, GenerationError> {
    let mut all = Vec::new();
    for (k, road) in roads.iter().enumerate() {
        for forward in [true, false] {
            // Vary the lane across roads on multi-lane roads.
            let lane = ((k + usize::from(forward)) % usize::from(road.lanes_per_direction.max(1))) as u8;
            candidates_on(road, lane, forward, t, &mut all);
        }
    }
    let order = [SegmentKind::Right, SegmentKind::Left, SegmentKind::Straight, SegmentKind::SBend];
    let mut groups: Vec<Vec<Candidate>> = order
        .iter()
        .map(|kind| {
            let mut g: Vec<Candidate> = all.iter().filter(|c| c.kind == *kind).cloned().collect();
            g.shuffle(rng);
            g
        })
        .collect();
    let mut chosen: Vec<Candidate> = Vec::new();
    'outer: while chosen.len() < t.count {
        let mut progressed = false;
        for g in groups.iter_mut() {
            while let Some(c) = g.pop() {
                let overlaps = chosen.iter().any(|o| o.road == c.road && o.forward == c.forward && c.s0 < o.s1 && o.s0 < c.s1);
                if !overlaps {
                    chosen.push(c);
                    progressed = true;
                    break;
                }
            }
            if chosen.len() >= t.count {
                break 'outer;
            }
        }
        if !progressed {
            break;
        }
    }
    for kind in [SegmentKind::Left, SegmentKind::Right, SegmentKind::Straight] {
        if !chosen.iter().any(|c| c.kind == kind) {
            return Err(GenerationError::NoSegmentOfKind(kind.name()));
        }
    }
    if chosen.len() < 8 {
        return Err(GenerationError::TooFewSegments(chosen.len()));
    }
    Ok(chosen.iter().map(|c| build_segment(&roads[c.road], c)).collect())
}

pub(crate) fn build_segment(road: &Road, c: &Candidate) -> Segment {
    let pl = lane_line(road, c.lane, c.forward);
    segment_on_route(road.id, c.lane, c.forward, None, c.kind, &pl.slice(c.s0, c.s1))
}

/// A segment along `line` (any sampling; resampled to 2 m waypoints).
pub(crate) fn segment_on_route(road: usize, lane: u8, forward: bool, junction: Option<usize>, kind: SegmentKind, line: &[[f32; 2]]) -> Segment {
    let route = resample(line, 2.0);
    let rpl = Polyline::new(route.clone());
    let start_yaw = rpl.heading_at(0.0);
    let end_yaw = rpl.heading_at(rpl.length());
    let h = headings(&rpl);
    let heading_change = h.last().copied().unwrap_or(0.0) - h.first().copied().unwrap_or(0.0);
    let first = route[0];
    let last = route[route.len() - 1];
    Segment {
        road,
        lane,
        forward,
        junction,
        start: Pose2 { x: first[0], y: first[1], yaw: start_yaw },
        route,
        end: Pose2 { x: last[0], y: last[1], yaw: end_yaw },
        heading_change,
        kind,
    }
}
