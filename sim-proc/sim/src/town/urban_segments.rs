//! Choosing an urban town's driving segments. Two plans (`SegmentPlan`):
//! - streets, the thesis' delimitation (section 1: "no traffic junctions
//!   will be used. Only straights and turns"): the 90° corners of the
//!   streets themselves (the outer loop's, and those left where a street
//!   was removed) and straights along a street, no route entering a
//!   junction;
//! - junctions, the routes of CARLA's Town01: mostly 90° turns through a
//!   junction onto the crossing street, a few straights (along a street or
//!   straight on through a junction), now and then a corner of the loop.
//!
//! Lead-in and lead-out lengths are drawn per segment and the order is
//! shuffled, so no two towns drive the same sequence.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::junction::movement;
use super::segments::{build_segment, candidates_on, heading_at, headings, lane_line, segment_on_route, turning_regions, SegmentTargets};
use super::{GenerationError, Junction, Road, Segment, SegmentKind, SegmentPlan};
use crate::geometry::route::{wrap_angle, Polyline};

/// Which junction (index in the town's list) each end of a road meets.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RoadEnds {
    pub start: Option<usize>,
    pub end: Option<usize>,
}

/// Shortest and longest straight run before and after a junction (metres).
const LEAD: (f32, f32) = (15.0, 32.0);
/// Distance kept from the far end of a street (the next junction's border).
const FAR_END_MARGIN: f32 = 4.0;
/// Shortest and longest straight segment along a street (metres).
const STRAIGHT_LEN: (f32, f32) = (25.0, 45.0);
/// How far a corner's net turn may be from 90° (radians): two corners
/// merged into one turning stretch are neither a left nor a right turn.
const CORNER_TOLERANCE: f32 = 0.3;
/// How far a street may bend and still count as straight (radians).
const STRAIGHT_TOLERANCE: f32 = 0.03;

/// A road's lane that leaves (`leaving`) or enters junction `j`, as the
/// polyline in the direction of travel, with its straight length next to
/// the junction.
fn lane_at(road: &Road, ends: RoadEnds, j: usize, leaving: bool) -> Option<(Polyline, bool, f32)> {
    let at_start = ends.start == Some(j);
    if !at_start && ends.end != Some(j) {
        return None;
    }
    // Leaving from the road's start, or entering at its end, runs forward.
    let forward = at_start == leaving;
    let pl = lane_line(road, 0, forward);
    let h = headings(&pl);
    let n = pl.points.len();
    let straight = if leaving {
        let k = (1..n).find(|&i| (h[i] - h[0]).abs() > STRAIGHT_TOLERANCE).unwrap_or(n - 1);
        pl.cumulative[k.saturating_sub(1)]
    } else {
        let k = (0..n - 1).rev().find(|&i| (h[i] - h[n - 1]).abs() > STRAIGHT_TOLERANCE).unwrap_or(0);
        pl.length() - pl.cumulative[(k + 1).min(n - 1)]
    };
    Some((pl.clone(), forward, straight.min(pl.length() - FAR_END_MARGIN)))
}

/// Every movement through every junction (straight on, left, right) with
/// lead lengths drawn from `rng`.
fn junction_movements(roads: &[Road], ends: &[RoadEnds], junctions: &[Junction], lane_offset: f32, rng: &mut ChaCha8Rng) -> Vec<Segment> {
    let mut out = Vec::new();
    for (j, junction) in junctions.iter().enumerate() {
        // The road on each arm: the one whose end at this junction points along it.
        let arm_road = |arm: [f32; 2]| {
            (0..roads.len()).find(|&k| {
                lane_at(&roads[k], ends[k], j, true).is_some_and(|(pl, _, _)| {
                    let p = pl.points[0];
                    let d = [p[0] - junction.center[0], p[1] - junction.center[1]];
                    d[0] * arm[0] + d[1] * arm[1] > 0.5 * junction.half_size()
                })
            })
        };
        for &from in &junction.arms {
            for &to in &junction.arms {
                if from == to {
                    continue;
                }
                let (Some(rin), Some(rout)) = (arm_road(from), arm_road(to)) else { continue };
                let (Some((pin, fwd_in, straight_in)), Some((pout, _, straight_out))) =
                    (lane_at(&roads[rin], ends[rin], j, false), lane_at(&roads[rout], ends[rout], j, true))
                else {
                    continue;
                };
                let lead_in = rng.random_range(LEAD.0..=LEAD.1).min(straight_in);
                let lead_out = rng.random_range(LEAD.0..=LEAD.1).min(straight_out);
                if lead_in < LEAD.0 || lead_out < LEAD.0 {
                    continue;
                }
                let mut line = pin.slice(pin.length() - lead_in, pin.length());
                line.extend(movement(junction.center, junction.half_size(), lane_offset, from, to).into_iter().skip(1));
                line.extend(pout.slice(0.0, lead_out).into_iter().skip(1));
                let turn = wrap_angle(to[1].atan2(to[0]) - (-from[1]).atan2(-from[0]));
                let kind = if turn > 0.5 {
                    SegmentKind::Left
                } else if turn < -0.5 {
                    SegmentKind::Right
                } else {
                    SegmentKind::Straight
                };
                out.push(segment_on_route(rin, 0, fwd_in, Some(j), kind, &line));
            }
        }
    }
    out
}

/// Whether two routes share a stretch driven the same way (points within
/// 1.5 m with headings within 45°).
fn overlaps(a: &Segment, b: &Segment) -> bool {
    let (pa, pb) = (Polyline::new(a.route.clone()), Polyline::new(b.route.clone()));
    let (ha, hb) = (headings(&pa), headings(&pb));
    a.route
        .iter()
        .zip(&ha)
        .any(|(p, &h)| b.route.iter().zip(&hb).any(|(q, &g)| (p[0] - q[0]).hypot(p[1] - q[1]) < 1.5 && wrap_angle(h - g).abs() < std::f32::consts::FRAC_PI_4))
}

/// Picks `count` segments of `plan`: 3 or 4 right turns, 3 or 4 left
/// turns, the rest straights; no two share a stretch of lane; then
/// shuffles the order.
pub(crate) fn pick(
    roads: &[Road],
    ends: &[RoadEnds],
    junctions: &[Junction],
    count: usize,
    plan: SegmentPlan,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Segment>, GenerationError> {
    let pools = match plan {
        SegmentPlan::Streets => street_pools(roads, count, rng),
        SegmentPlan::Junctions => junction_pools(roads, ends, junctions, count, rng),
    };
    choose(pools, count, rng)
}

/// Every single 90° corner of every street lane, both ways, and straights
/// along the streets between them, with lead and straight lengths drawn
/// from `rng`; none reaches closer than `FAR_END_MARGIN` to a street's end
/// (a junction's border or the town's edge).
fn street_segments(roads: &[Road], rng: &mut ChaCha8Rng) -> Vec<Segment> {
    let mut out = Vec::new();
    for road in roads {
        for forward in [true, false] {
            let pl = lane_line(road, 0, forward);
            let h = headings(&pl);
            let (lo, hi) = (FAR_END_MARGIN, pl.length() - FAR_END_MARGIN);
            let regions = turning_regions(&pl, &h);
            let mut gaps = Vec::new();
            for (i, &(a, b)) in regions.iter().enumerate() {
                let before = if i == 0 { lo } else { regions[i - 1].1 };
                let after = regions.get(i + 1).map_or(hi, |r| r.0);
                gaps.push((before, a));
                let lead_in = rng.random_range(LEAD.0..=LEAD.1).min(a - before);
                let lead_out = rng.random_range(LEAD.0..=LEAD.1).min(after - b);
                let net = heading_at(&pl, &h, b) - heading_at(&pl, &h, a);
                if lead_in < LEAD.0 || lead_out < LEAD.0 || (net.abs() - std::f32::consts::FRAC_PI_2).abs() > CORNER_TOLERANCE {
                    continue;
                }
                let kind = if net > 0.0 { SegmentKind::Left } else { SegmentKind::Right };
                out.push(segment_on_route(road.id, 0, forward, None, kind, &pl.slice(a - lead_in, b + lead_out)));
            }
            gaps.push((regions.last().map_or(lo, |r| r.1), hi));
            for (a, b) in gaps {
                let len = rng.random_range(STRAIGHT_LEN.0..=STRAIGHT_LEN.1);
                if b - a >= len + 2.0 {
                    let s0 = a + rng.random_range(1.0..=(b - a - len - 1.0));
                    out.push(segment_on_route(road.id, 0, forward, None, SegmentKind::Straight, &pl.slice(s0, s0 + len)));
                }
            }
        }
    }
    out
}

/// How many of each kind to pick: 3 or 4 right turns, 3 or 4 left turns,
/// the rest straights.
fn kind_plan(count: usize, rng: &mut ChaCha8Rng) -> [(SegmentKind, usize); 3] {
    let (rights, lefts) = (rng.random_range(3..=4usize), rng.random_range(3..=4usize));
    [(SegmentKind::Right, rights), (SegmentKind::Left, lefts), (SegmentKind::Straight, count.saturating_sub(rights + lefts))]
}

/// The streets plan's pools: right turns, left turns, straights, each
/// shuffled, with the number wanted of each.
fn street_pools(roads: &[Road], count: usize, rng: &mut ChaCha8Rng) -> Vec<(Vec<Segment>, usize)> {
    let all = street_segments(roads, rng);
    let plan = kind_plan(count, rng);
    plan.iter()
        .map(|&(kind, n)| {
            let mut pool: Vec<Segment> = all.iter().filter(|s| s.kind == kind).cloned().collect();
            pool.shuffle(rng);
            (pool, n)
        })
        .collect()
}

/// The junctions plan's pools: junction turns first, a corner of the outer
/// loop at most once each way, straights along a street or through a
/// junction alike.
fn junction_pools(roads: &[Road], ends: &[RoadEnds], junctions: &[Junction], count: usize, rng: &mut ChaCha8Rng) -> Vec<(Vec<Segment>, usize)> {
    let lane_offset = roads.first().map_or(2.0, |r| r.lane_width * 0.5);
    let through = junction_movements(roads, ends, junctions, lane_offset, rng);
    let mut corners = Vec::new();
    let targets = SegmentTargets::urban();
    for road in roads {
        for forward in [true, false] {
            candidates_on(road, 0, forward, &targets, &mut corners);
        }
    }
    let corners: Vec<Segment> = corners.iter().map(|c| build_segment(&roads[c.road], c)).collect();
    let pool = |kind: SegmentKind, rng: &mut ChaCha8Rng| {
        let mut main: Vec<Segment> = through.iter().filter(|s| s.kind == kind).cloned().collect();
        main.shuffle(rng);
        let mut extra: Vec<Segment> = corners.iter().filter(|s| s.kind == kind).cloned().collect();
        extra.shuffle(rng);
        if kind == SegmentKind::Straight {
            // Straights along a street and straight on through a junction alike.
            main.extend(extra);
            main.shuffle(rng);
        } else if let Some(corner) = extra.into_iter().next() {
            if rng.random::<bool>() {
                let at = rng.random_range(0..=main.len().min(count));
                main.insert(at, corner);
            }
        }
        main
    };
    let plan = kind_plan(count, rng);
    plan.iter().map(|&(k, n)| (pool(k, rng), n)).collect()
}

/// Takes the wanted number from each pool, skipping a segment that shares
/// a stretch of lane with one already taken, fills up from any pool if one
/// ran dry, and shuffles the order.
fn choose(mut pools: Vec<(Vec<Segment>, usize)>, count: usize, rng: &mut ChaCha8Rng) -> Result<Vec<Segment>, GenerationError> {
    let mut chosen: Vec<Segment> = Vec::new();
    let take = |pool: &mut Vec<Segment>, want: usize, chosen: &mut Vec<Segment>| {
        let mut got = 0;
        while got < want {
            let Some(c) = pool.first().cloned() else { break };
            pool.remove(0);
            if !chosen.iter().any(|o| overlaps(o, &c)) {
                chosen.push(c);
                got += 1;
            }
        }
    };
    for (pool, want) in pools.iter_mut() {
        take(pool, *want, &mut chosen);
    }
    // Fill up from any kind if a pool ran dry.
    for (pool, _) in pools.iter_mut() {
        let missing = count.saturating_sub(chosen.len());
        take(pool, missing, &mut chosen);
    }
    for kind in [SegmentKind::Left, SegmentKind::Right, SegmentKind::Straight] {
        if !chosen.iter().any(|c| c.kind == kind) {
            return Err(GenerationError::NoSegmentOfKind(kind.name()));
        }
    }
    if chosen.len() < 8 {
        return Err(GenerationError::TooFewSegments(chosen.len()));
    }
    chosen.shuffle(rng);
    Ok(chosen)
}
