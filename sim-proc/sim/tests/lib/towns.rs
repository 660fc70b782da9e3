//! Town generation: determinism, segment rules, spec errors.

use sim::geometry::route::length as polyline_length;
use sim::town::{SegmentKind, Style, Town, TownError};

const CANONICAL: [&str; 4] = ["town1", "town2", "town4", "town7"];

#[test]
fn same_spec_gives_the_same_town() {
    for spec in ["town1", "town4", "urban:7", "rural:7", "urban:123456789"] {
        let a = Town::from_spec(spec).expect(spec);
        let b = Town::from_spec(spec).expect(spec);
        assert_eq!(a, b, "{spec} differs between two generations");
    }
}

#[test]
fn different_seeds_give_different_towns() {
    for style in ["urban", "rural"] {
        let a = Town::from_spec(&format!("{style}:1")).unwrap();
        let b = Town::from_spec(&format!("{style}:2")).unwrap();
        assert_ne!(a.roads, b.roads, "{style}:1 and {style}:2 have the same roads");
    }
}

#[test]
fn canonical_styles_and_sizes() {
    let t1 = Town::from_spec("town1").unwrap();
    let t2 = Town::from_spec("town2").unwrap();
    assert_eq!(t1.style, Style::Urban);
    assert_eq!(t2.style, Style::Urban);
    assert_eq!(Town::from_spec("town4").unwrap().style, Style::Rural);
    assert_eq!(Town::from_spec("town7").unwrap().style, Style::Rural);
    let area = |t: &Town| t.bounds.size()[0] * t.bounds.size()[1];
    assert!(area(&t2) < area(&t1), "town2 must be smaller than town1");
    assert!(!t1.junctions.is_empty(), "an urban grid has junctions");
}

/// `town7:701` is drawn from town7's parameters with another seed: other
/// roads, the same lane counts; with the canonical seed it is town7 itself.
#[test]
fn a_canonical_kind_with_another_seed_is_another_town_of_that_kind() {
    let t7 = Town::from_spec("town7").unwrap();
    let kin = Town::from_spec("town7:701").unwrap();
    assert_eq!(kin.name, "town7:701");
    assert_eq!(kin.style, Style::Rural);
    assert_ne!(kin.roads, t7.roads);
    let lanes = |t: &Town| t.roads.iter().map(|r| r.lanes_per_direction).collect::<Vec<_>>();
    assert_eq!(lanes(&kin), lanes(&t7));
    assert_eq!(Town::from_spec("Town7:7").unwrap(), t7, "the canonical seed names the canonical town");
    let t2 = Town::from_spec("town2").unwrap();
    let kin2 = Town::from_spec("town2:501").unwrap();
    assert_eq!(kin2.style, Style::Urban);
    assert_ne!(kin2.roads, t2.roads);
    assert!(matches!(Town::from_spec("town3:1"), Err(TownError::UnknownSpec { .. })));
    assert!(matches!(Town::from_spec("town2:x"), Err(TownError::BadSeed { .. })));
}

fn check_segments(town: &Town) {
    assert!(town.segments.len() >= 8, "{}: only {} segments", town.name, town.segments.len());
    let has = |k: SegmentKind| town.segments.iter().any(|s| s.kind == k);
    assert!(has(SegmentKind::Left) && has(SegmentKind::Right), "{}: needs left and right turns", town.name);
    assert!(has(SegmentKind::Straight), "{}: needs a straight", town.name);
    for (i, seg) in town.segments.iter().enumerate() {
        assert!(seg.route.len() >= 2);
        for w in seg.route.windows(2) {
            let d = polyline_length(w);
            assert!(d <= 2.0 + 1e-3, "{} segment {i}: waypoints {d} m apart", town.name);
        }
        assert_eq!([seg.start.x, seg.start.y], seg.route[0]);
        assert_eq!([seg.end.x, seg.end.y], *seg.route.last().unwrap());
        // Through at most its own junction, and on its lane everywhere else:
        // every waypoint outside a junction at the lane offset from a road.
        for (k, j) in town.junctions.iter().enumerate() {
            if seg.junction == Some(k) {
                assert!(seg.route.iter().any(|p| j.contains(*p)), "{} segment {i} misses its junction {k}", town.name);
                continue;
            }
            for p in &seg.route {
                assert!(!j.contains(*p), "{} segment {i} passes through junction {k} at {:?}", town.name, j.center);
            }
        }
        for p in seg.route.iter().step_by(5).filter(|p| !town.junctions.iter().any(|j| j.contains(**p))) {
            let on_lane = town.roads.iter().any(|road| {
                let want = road.lane_center_offset(seg.lane, seg.forward).abs();
                let d = sim::town::Polyline::new(road.centerline.clone()).project(*p).distance;
                (d - want).abs() < 0.3
            });
            assert!(on_lane, "{} segment {i}: waypoint {p:?} on no lane centre", town.name);
        }
    }
}

#[test]
fn segments_follow_the_rules_in_canonical_and_generated_towns() {
    for spec in CANONICAL.iter().map(|s| s.to_string()).chain((0..5).flat_map(|s| [format!("urban:{s}"), format!("rural:{s}")])) {
        check_segments(&Town::from_spec(&spec).expect(&spec));
    }
}

#[test]
fn props_stay_off_the_carriageway() {
    for spec in ["town1", "town4", "rural:3"] {
        let town = Town::from_spec(spec).unwrap();
        for prop in town.props.iter().filter(|p| p.kind.is_solid()) {
            for road in &town.roads {
                let d = sim::town::Polyline::new(road.centerline.clone()).project(prop.position).distance;
                assert!(d > road.half_width(), "{spec}: prop {:?} on road {} ({d} m from its centre)", prop.kind, road.id);
            }
        }
    }
}

#[test]
fn bad_specs_list_the_valid_ones() {
    for bad in ["town3", "", "urban", "urban:x", "forest:1", "rural:-1"] {
        let err = Town::from_spec(bad).expect_err(bad);
        let msg = err.to_string();
        assert!(msg.contains("town1") && msg.contains("rural:SEED"), "{bad}: {msg}");
    }
    let town = Town::from_spec("town2").unwrap();
    let n = town.segments.len();
    match town.segment(n) {
        Err(TownError::SegmentOutOfRange { count, .. }) => assert_eq!(count, n),
        other => panic!("expected out of range, got {other:?}"),
    }
}

/// A segment's one-line summary names its kind, turn, length and lane:
/// town7 drives both lanes of its two-lane road and town1 only one lane.
#[test]
fn segment_summaries_name_kind_turn_length_and_lane() {
    let t7 = Town::from_spec("town7").unwrap();
    let summaries: Vec<String> = t7.segments.iter().map(|s| s.summary(&t7.roads)).collect();
    let s0 = &summaries[0];
    assert!(s0.starts_with(t7.segments[0].kind.name()), "{s0}");
    assert!(s0.contains(&format!("{:.0} m", t7.segments[0].length())), "{s0}");
    assert!(summaries.iter().any(|s| s.ends_with("lane 1 of 2")) && summaries.iter().any(|s| s.ends_with("lane 2 of 2")), "{summaries:?}");
    let t1 = Town::from_spec("town1").unwrap();
    assert!(t1.segments.iter().all(|s| s.summary(&t1.roads).ends_with("lane 1 of 1")));
    assert!(t1.segments.iter().all(|s| !s.summary(&t1.roads).contains("junction")));
    let t1j = Town::from_spec("town1+junctions").unwrap();
    let through = t1j.segments.iter().find(|s| s.junction.is_some()).expect("a junction segment");
    assert!(through.summary(&t1j.roads).contains(&format!("through junction {}", through.junction.unwrap())));
}

/// Radius of the circle through three points (infinite when collinear).
fn circumradius(a: [f32; 2], b: [f32; 2], c: [f32; 2]) -> f32 {
    let (ab, bc, ca) = (polyline_length(&[a, b]), polyline_length(&[b, c]), polyline_length(&[c, a]));
    let cross = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
    if cross < 1e-6 {
        f32::INFINITY
    } else {
        ab * bc * ca / (2.0 * cross)
    }
}

/// The urban towns and their plans' specs: the canonical and protocol
/// towns and 24 generated ones.
fn urban_specs(suffix: &str) -> Vec<String> {
    ["town1", "town2"]
        .iter()
        .map(|s| s.to_string())
        .chain((0..24).chain(101..=104).chain(301..=302).map(|s| format!("urban:{s}")))
        .map(|s| s + suffix)
        .collect()
}

/// The points of a route where it turns (heading changing by more than
/// 0.02 rad per waypoint).
fn turning_points(route: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let h: Vec<f32> = route.windows(2).map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0])).collect();
    (1..h.len()).filter(|&i| sim::town::wrap_angle(h[i] - h[i - 1]).abs() > 0.02).map(|i| route[i]).collect()
}

/// The urban towns are Town01's kind (docs/sim.md, "Urban towns against
/// Town01"): every junction a T (or, in a generated town, an X), 4 m lanes
/// with a 0.3 m shoulder and 4 m sidewalks. With `+junctions`, every
/// junction turn is a quarter circle whose lane radius lies within 20 % of
/// Town01's connecting roads (7.3 to 13.1 m), and every urban town has
/// junction turns of both directions among its segments.
#[test]
fn urban_towns_have_town01_junction_turns() {
    for spec in &urban_specs("+junctions") {
        let town = Town::from_spec(spec).unwrap();
        assert!(town.junctions.len() >= 2, "{spec}: {} junctions", town.junctions.len());
        for j in &town.junctions {
            assert!(j.arms.len() == 3 || (j.arms.len() == 4 && spec.starts_with("urban:")), "{spec}: a junction with {} arms", j.arms.len());
        }
        for road in &town.roads {
            assert_eq!((road.lane_width, road.shoulder, road.lanes_per_direction), (4.0, 0.3, 1), "{spec}");
            assert_eq!(road.sidewalk.map(|s| s.width), Some(4.0), "{spec}");
        }
        let mut turns = [0usize; 2];
        for seg in town.segments.iter().filter(|s| s.junction.is_some() && s.kind != SegmentKind::Straight) {
            let j = &town.junctions[seg.junction.unwrap()];
            let inside: Vec<[f32; 2]> = seg.route.iter().copied().filter(|p| j.contains(*p)).collect();
            assert!(inside.len() >= 3, "{spec}: a junction turn with {} waypoints inside", inside.len());
            let r = circumradius(inside[0], inside[inside.len() / 2], inside[inside.len() - 1]);
            assert!((7.3 * 0.8..=13.1 * 1.2).contains(&r), "{spec}: junction turn radius {r} m");
            assert!((seg.heading_change.abs() - std::f32::consts::FRAC_PI_2).abs() < 0.1, "{spec}: {}", seg.heading_change);
            turns[usize::from(seg.kind == SegmentKind::Left)] += 1;
        }
        assert!(turns[0] >= 1 && turns[1] >= 1, "{spec}: junction turns right/left {turns:?}");
    }
}

/// The thesis' segments (section 1: "no traffic junctions will be used.
/// Only straights and turns"): no route of any urban town enters a
/// junction; its turns are 90° corners of a street whose lane radius lies
/// within 20 % of Town01's outer-loop corners (8 to 12 m); 3 or 4 turns
/// each way and straights in every town.
#[test]
fn urban_segments_enter_no_junction() {
    for spec in &urban_specs("") {
        let town = Town::from_spec(spec).unwrap();
        let mut kinds = [0usize; 3];
        for (i, seg) in town.segments.iter().enumerate() {
            assert_eq!(seg.junction, None, "{spec} segment {i}");
            for p in &seg.route {
                assert!(!town.junctions.iter().any(|j| j.contains(*p)), "{spec} segment {i} enters a junction at {p:?}");
            }
            match seg.kind {
                SegmentKind::Straight => kinds[2] += 1,
                SegmentKind::Left | SegmentKind::Right => {
                    kinds[usize::from(seg.kind == SegmentKind::Left)] += 1;
                    assert!((seg.heading_change.abs() - std::f32::consts::FRAC_PI_2).abs() < 0.1, "{spec} segment {i}: {}", seg.heading_change);
                    let arc = turning_points(&seg.route);
                    let r = circumradius(arc[0], arc[arc.len() / 2], arc[arc.len() - 1]);
                    assert!((8.0 * 0.8..=12.0 * 1.2).contains(&r), "{spec} segment {i}: corner radius {r} m");
                }
                SegmentKind::SBend => panic!("{spec} segment {i}: an S-bend in an urban town"),
            }
        }
        assert!((3..=4).contains(&kinds[0]) && (3..=4).contains(&kinds[1]) && kinds[2] >= 1, "{spec}: right, left, straight {kinds:?}");
    }
}

/// No two urban towns drive the same sequence: in either plan the kinds'
/// order or the segments' lengths differ between any two of the canonical
/// and protocol towns and 24 generated ones.
#[test]
fn urban_towns_differ_in_order_and_lengths() {
    for suffix in ["", "+junctions"] {
        let specs = urban_specs(suffix);
        let signature = |t: &Town| t.segments.iter().map(|s| format!("{}{:.0}", s.kind.name(), s.length())).collect::<Vec<_>>().join(",");
        let sigs: Vec<String> = specs.iter().map(|s| signature(&Town::from_spec(s).unwrap())).collect();
        for a in 0..sigs.len() {
            for b in a + 1..sigs.len() {
                assert_ne!(sigs[a], sigs[b], "{} and {} drive the same segments", specs[a], specs[b]);
            }
        }
        let orders: std::collections::BTreeSet<String> =
            specs.iter().map(|s| Town::from_spec(s).unwrap().segments.iter().map(|g| g.kind.name()).collect::<Vec<_>>().join(",")).collect();
        assert!(orders.len() > specs.len() / 2, "only {} distinct orders of segment kinds in {} towns", orders.len(), specs.len());
    }
}

/// A junction plan is for urban towns only, and a spec names its plan.
#[test]
fn junction_plan_is_urban_and_named() {
    for bad in ["town4+junctions", "rural:3+junctions"] {
        assert!(matches!(Town::from_spec(bad), Err(TownError::NoJunctions { .. })), "{bad}");
    }
    assert_eq!(Town::from_spec("Town2+Junctions").unwrap().name, "town2+junctions");
    let (a, b) = (Town::from_spec("town2").unwrap(), Town::from_spec("town2+junctions").unwrap());
    assert_eq!(a.roads, b.roads, "the plan changes the segments, not the roads");
    assert_ne!(a.segments, b.segments);
}
