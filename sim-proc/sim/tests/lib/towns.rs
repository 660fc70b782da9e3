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
        // Never through a junction: no waypoint inside a junction area.
        for j in &town.junctions {
            let r = j.outline.iter().map(|p| (p[0] - j.center[0]).abs()).fold(0.0, f32::max);
            for p in &seg.route {
                let inside = (p[0] - j.center[0]).abs() < r && (p[1] - j.center[1]).abs() < r;
                assert!(!inside, "{} segment {i} passes through the junction at {:?}", town.name, j.center);
            }
        }
        // On its own lane: every waypoint at the lane offset from its road.
        let road = &town.roads[seg.road];
        let want = road.lane_center_offset(seg.lane, seg.forward).abs();
        let line = sim::town::Polyline::new(road.centerline.clone());
        for p in seg.route.iter().step_by(5) {
            let d = line.project(*p).distance;
            assert!((d - want).abs() < 0.3, "{} segment {i}: waypoint {d} m off the road centre, want {want}", town.name);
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
}
