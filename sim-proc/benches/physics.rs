//! One control step (3 physics sub-steps + ray-cast vehicle + auto-pilot +
//! event checks) against a baseline measured in the same run: the bare
//! rapier pipeline step of the same world (3 `PhysicsWorld::step`s with no
//! vehicle controller). Target: at most 0.5 ms per control step.

use criterion::{criterion_group, criterion_main, Criterion};
use sim_proc::town::Town;
use sim_proc::world::{World, WorldConfig};

fn step_benches(c: &mut Criterion) {
    let cfg = WorldConfig::default();
    for spec in ["town1", "town4"] {
        let town = Town::from_spec(spec).expect("town");
        let mut group = c.benchmark_group(format!("physics/{spec}"));
        let mut world = World::new(&town, 0, &cfg).expect("world");
        group.bench_function("control_step", |b| {
            b.iter(|| {
                if world.is_done() {
                    world.reset_to_segment(0).expect("reset");
                }
                let steer = world.autopilot_steer();
                std::hint::black_box(world.step(steer).expect("step"));
            })
        });
        let mut bare = World::new(&town, 0, &cfg).expect("world");
        group.bench_function("baseline_bare_rapier_3_steps", |b| {
            b.iter(|| {
                bare.bench_bare_physics_steps();
            })
        });
        group.finish();
    }
}

criterion_group!(benches, step_benches);
criterion_main!(benches);
