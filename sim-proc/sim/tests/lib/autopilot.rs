//! The auto-pilot completes every segment (physics only), and the
//! simulation is deterministic.

use std::sync::Arc;

use sim::drive::drive_segment;
use sim::town::{Pose2, Town};
use sim::world::{Event, StartOffset, World, WorldConfig};

fn drive_all(spec: &str, config: &WorldConfig) -> Vec<String> {
    let town = Arc::new(Town::from_spec(spec).expect(spec));
    let mut failures = Vec::new();
    for i in 0..town.segments.len() {
        let r = drive_segment(Arc::clone(&town), i, config, |_| {}).expect("drive");
        if !r.completed() {
            failures.push(format!(
                "{spec} segment {i} ({}): {:?} at frame {}, max route distance {:.2}",
                town.segments[i].kind.name(),
                r.end_events,
                r.frames,
                r.max_route_distance
            ));
        }
    }
    failures
}

#[test]
fn autopilot_completes_canonical_towns() {
    let cfg = WorldConfig::default();
    let failures: Vec<String> = ["town1", "town2", "town4", "town7"].iter().flat_map(|s| drive_all(s, &cfg)).collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn autopilot_completes_24_generated_towns_per_style() {
    let cfg = WorldConfig::default();
    let failures: Vec<String> = (0..24u64).flat_map(|s| [format!("urban:{s}"), format!("rural:{s}")]).flat_map(|spec| drive_all(&spec, &cfg)).collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn autopilot_holds_the_target_speed() {
    let town = Arc::new(Town::from_spec("town2").unwrap());
    let straight = town.segments.iter().position(|s| s.kind == sim::town::SegmentKind::Straight).unwrap();
    let mut speeds = Vec::new();
    drive_segment(town, straight, &WorldConfig::default(), |o| speeds.push(o.state.speed * 3.6)).unwrap();
    let late = &speeds[speeds.len() / 2..];
    for v in late {
        assert!((v - 20.0).abs() < 1.5, "speed {v} km/h, want about 20");
    }
}

fn turn_and_straight_commands(spec: &str, config: &WorldConfig) -> (sim::drive::SteeringStats, sim::drive::SteeringStats, f64) {
    let town = Arc::new(Town::from_spec(spec).unwrap());
    let (mut turns, mut straights, mut steps) = (Vec::new(), Vec::new(), Vec::new());
    for (i, seg) in town.segments.iter().enumerate() {
        let straight = seg.kind == sim::town::SegmentKind::Straight;
        let mut cmds = Vec::new();
        drive_segment(Arc::clone(&town), i, config, |o| cmds.push(o.state.steer)).unwrap();
        if !straight {
            steps.extend(cmds.windows(2).map(|w| f64::from((w[1] - w[0]).abs())));
        }
        if straight { &mut straights } else { &mut turns }.extend(cmds);
    }
    let step = steps.iter().sum::<f64>() / steps.len().max(1) as f64;
    (sim::drive::SteeringStats::of(&turns), sim::drive::SteeringStats::of(&straights), step)
}

/// The tuned auto-pilot keeps the burst bound of its objective on the
/// training towns (docs/sim.md, "Tuning the auto-pilot"): no frame above
/// 0.9, a smooth command inside turns, and in town1's junction turns the
/// steady steering that a Town01 turn needs (0.16 to 0.35).
#[test]
fn tuned_autopilot_keeps_the_burst_bound_on_the_training_towns() {
    for spec in ["town1", "town4"] {
        let (t, s, step) = turn_and_straight_commands(spec, &WorldConfig::default());
        assert!(t.above_0_9 <= 0.005 && t.max < 0.9, "{spec} turns: {t}");
        assert!(step < 0.005, "{spec}: mean change inside turns {step}");
        assert!(s.max < 0.05, "{spec} straights: {s}");
        if spec == "town1" {
            assert!((0.16..=0.4).contains(&t.p99), "{spec}: junction turns need 0.16 to 0.35 of steering: {t}");
        }
    }
}

/// The default auto-pilot is what the tuning's objective chooses on the
/// training towns as they are now (`sim-proc tune-autopilot`), and the
/// junction towns' choice stays selectable as `tuned-junctions`.
#[test]
fn tuning_on_the_training_towns_chooses_the_default_autopilot() {
    let towns: Vec<Arc<Town>> = ["town1", "town4"].iter().map(|t| Arc::new(Town::from_spec(t).unwrap())).collect();
    let grid = sim::tuning::grid();
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows = sim::tuning::score_all(&towns, &grid, jobs).unwrap();
    let chosen = grid[sim::tuning::Objective::default().choose(&rows).expect("an admitted controller")];
    let tuned = WorldConfig::default();
    assert_eq!((chosen.planner, chosen.lookahead_m, chosen.lateral), (tuned.planner, tuned.lookahead_m, tuned.lateral), "chosen {}", chosen.label());
    let old = sim::world::Autopilot::TunedJunctions.world();
    assert!(grid.iter().any(|c| (c.planner, c.lookahead_m, c.lateral) == (old.planner, old.lookahead_m, old.lateral)));
    assert_eq!("tuned-junctions".parse::<sim::world::Autopilot>().unwrap(), sim::world::Autopilot::TunedJunctions);
}

/// The untuned CARLA 0.9.8 controller stays selectable and keeps its
/// bursts: commands near the maximum in turns (thesis 4.3), a sawtooth
/// many times rougher than the tuned one's.
#[test]
fn carla_autopilot_keeps_its_bursts() {
    let carla = sim::world::Autopilot::Carla098.world();
    let (t, s, step) = turn_and_straight_commands("town4", &carla);
    let (_, _, tuned) = turn_and_straight_commands("town4", &WorldConfig::default());
    assert!(t.above_0_4 > 0.01 && t.max > 0.9, "turns: {t}");
    assert!(step > 10.0 * tuned, "mean change inside turns {step} against the tuned {tuned}");
    assert!(s.max < 0.05, "straights: {s}");
}

#[test]
fn start_jitter_moves_the_start_pose_by_seed_within_its_bounds() {
    let town = Town::from_spec("town2").unwrap();
    let at = |seed| World::new(&town, 3, &WorldConfig { start_jitter: seed, ..WorldConfig::default() }).unwrap().state().pose;
    let plain = at(0);
    assert_eq!(plain, town.segments[3].start);
    assert_eq!(at(5), at(5), "the same seed gives the same pose");
    assert_ne!(at(5), at(6));
    for seed in 1..20 {
        let p = at(seed);
        let d = ((p.x - plain.x).powi(2) + (p.y - plain.y).powi(2)).sqrt();
        assert!(d <= 0.5 + 1e-4 && (p.yaw - plain.yaw).abs() <= 3f32.to_radians() + 1e-5, "seed {seed}: {p:?}");
    }
    // Wider bounds scale the same draws: the offsets of a seed grow in proportion.
    let wide = StartOffset { lateral_m: 1.5, yaw_deg: 10.0 };
    let far = World::new(&town, 3, &WorldConfig { start_jitter: 5, start_offset: wide, ..WorldConfig::default() }).unwrap().state().pose;
    let near = at(5);
    let dist = |p: Pose2| ((p.x - plain.x).powi(2) + (p.y - plain.y).powi(2)).sqrt();
    assert!((dist(far) - 3.0 * dist(near)).abs() < 1e-3, "{far:?} against {near:?}");
    assert!(((far.yaw - plain.yaw) - 10.0 / 3.0 * (near.yaw - plain.yaw)).abs() < 1e-4);
    let beyond = StartOffset { lateral_m: 3.0, yaw_deg: 10.0 };
    assert!(
        World::new(&town, 3, &WorldConfig { start_jitter: 5, start_offset: beyond, ..WorldConfig::default() }).is_err(),
        "a start beyond the off-road limit"
    );
}

#[test]
fn the_autopilot_recovers_from_every_wide_start_of_the_training_towns() {
    // The widest starts the recovery-starts round uses (docs/sim.md,
    // "Start-pose jitter"): the auto-pilot still completes every training
    // segment from them, so a drive never ends at its start.
    // From 1.5 m the car's corner starts on the curb (town1 segment 4, seed 1).
    let wide = StartOffset { lateral_m: 1.2, yaw_deg: 10.0 };
    // The recovery-starts round's seeds (1000 + v) and three others.
    let failures: Vec<String> = (1..=3)
        .chain(1000..=1002)
        .flat_map(|seed| {
            let config = WorldConfig { start_jitter: seed, start_offset: wide, ..WorldConfig::default() };
            ["town1", "town4"].iter().flat_map(move |s| drive_all(s, &config).into_iter().map(move |f| format!("seed {seed}: {f}"))).collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A fixed, non-trivial steering sequence.
fn wiggle(frame: usize) -> f32 {
    0.3 * ((frame as f32) * 0.21).sin()
}

#[test]
fn same_steering_gives_bit_identical_states_and_reset_equals_fresh() {
    let town = Town::from_spec("town1").unwrap();
    let cfg = WorldConfig::default();
    let run = |w: &mut World| -> Vec<u32> {
        let mut bits = Vec::new();
        for f in 0..120 {
            if w.is_done() {
                break;
            }
            let s = w.step(wiggle(f)).unwrap().state;
            bits.extend([s.pose.x.to_bits(), s.pose.y.to_bits(), s.pose.yaw.to_bits(), s.speed.to_bits()]);
        }
        bits
    };
    let mut a = World::new(&town, 1, &cfg).unwrap();
    let mut b = World::new(&town, 1, &cfg).unwrap();
    let ra = run(&mut a);
    assert_eq!(ra, run(&mut b));
    // Drive another segment, reset back: must equal a fresh world.
    a.reset_to_segment(3).unwrap();
    run(&mut a);
    a.reset_to_segment(1).unwrap();
    assert_eq!(ra, run(&mut a));
}

#[test]
fn steering_hard_off_the_route_raises_an_event() {
    let town = Town::from_spec("town1").unwrap();
    let mut w = World::new(&town, 0, &WorldConfig::default()).unwrap();
    let mut events = Vec::new();
    while !w.is_done() {
        events = w.step(-1.0).unwrap().events;
    }
    assert!(
        events.iter().any(|e| matches!(e, Event::Collision { .. } | Event::OffRoad { .. })),
        "full right lock should hit a curb or leave the road, got {events:?}"
    );
    assert!(w.step(0.0).is_err(), "stepping a finished segment is an error");
}

#[test]
fn config_rejects_long_substeps_and_bad_segment() {
    let town = Town::from_spec("town2").unwrap();
    let cfg = WorldConfig { substeps: 2, ..WorldConfig::default() };
    assert!(World::new(&town, 0, &cfg).is_err());
    let err = World::new(&town, 99, &WorldConfig::default()).err().expect("out of range").to_string();
    assert!(err.contains("99") && err.contains("valid"), "{err}");
}
