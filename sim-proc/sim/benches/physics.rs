//! One control step (3 physics sub-steps + ray-cast vehicle + auto-pilot +
//! event checks) against a baseline measured in the same run: the bare
//! rapier pipeline step of the same world (3 `PhysicsWorld::step`s with no
//! vehicle controller). The two are interleaved in rounds, so a machine
//! shared with other work slows them alike. Target: at most 0.5 ms per
//! control step.
//!
//! `cargo bench -p sim --bench physics`

use std::time::{Duration, Instant};

use sim::town::Town;
use sim::world::{World, WorldConfig};

const TARGET_MS: f64 = 0.5;

/// Median of per-step times (ms).
fn median_ms(mut t: Vec<Duration>) -> f64 {
    t.sort();
    t[t.len() / 2].as_secs_f64() * 1e3
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs it once quickly.
    let quick = !std::env::args().any(|a| a == "--bench");
    let (rounds, per_round) = if quick { (3, 20) } else { (50, 200) };
    let cfg = WorldConfig::default();
    println!("{:<8} {:>14} {:>16} {:>7}", "town", "step ms (p50)", "bare rapier ms", "ratio");
    for spec in ["town1", "town4"] {
        let town = Town::from_spec(spec).unwrap_or_else(|e| panic!("{e}"));
        let mut world = World::new(&town, 0, &cfg).unwrap_or_else(|e| panic!("{e}"));
        let mut bare = World::new(&town, 0, &cfg).unwrap_or_else(|e| panic!("{e}"));
        let (mut step, mut base) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            let t = Instant::now();
            for _ in 0..per_round {
                if world.is_done() {
                    world.reset_to_segment(0).unwrap_or_else(|e| panic!("{e}"));
                }
                let steer = world.autopilot_steer();
                std::hint::black_box(world.step(steer).unwrap_or_else(|e| panic!("{e}")));
            }
            step.push(t.elapsed() / per_round);
            let t = Instant::now();
            for _ in 0..per_round {
                bare.bench_bare_physics_steps();
            }
            base.push(t.elapsed() / per_round);
        }
        let (s, b) = (median_ms(step), median_ms(base));
        println!("{spec:<8} {s:>14.4} {b:>16.4} {:>7.2}", s / b);
        if !quick && s > TARGET_MS {
            println!("  above the {TARGET_MS} ms target");
        }
    }
}
