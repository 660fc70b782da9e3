//! Hood-camera frame time: render + read-back of a 500x350 frame, against a
//! baseline measured in the same run (clear + read-back, no geometry), so the
//! figure separates the scene's cost from the fixed cost of a frame.
//!
//! `cargo bench -p sim-proc --bench render` (target: <= 5 ms per frame).

use std::time::{Duration, Instant};

use sim_proc::render::{Renderer, VehiclePose, Weather, FRAME_HEIGHT, FRAME_WIDTH};
use sim_proc::town::Town;

const TARGET_MS: f64 = 5.0;

struct Stats {
    median_ms: f64,
    p95_ms: f64,
    mean_ms: f64,
}

fn measure(frames: usize, mut f: impl FnMut(usize)) -> Stats {
    for i in 0..10 {
        f(i);
    }
    let mut t: Vec<Duration> = (0..frames)
        .map(|i| {
            let s = Instant::now();
            f(i);
            s.elapsed()
        })
        .collect();
    t.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    Stats {
        median_ms: ms(t[frames / 2]),
        p95_ms: ms(t[frames * 95 / 100]),
        mean_ms: t.iter().map(|&d| ms(d)).sum::<f64>() / frames as f64,
    }
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs it once quickly.
    let quick = !std::env::args().any(|a| a == "--bench");
    let frames = if quick { 20 } else { 300 };
    let town_name = std::env::var("RENDER_BENCH_TOWN").unwrap_or_else(|_| "town1".into());
    let town = Town::from_spec(&town_name).unwrap_or_else(|e| panic!("{e}"));
    let mesh = sim_proc::scene::build_town(&town);
    println!("scene: {} vertices, {} triangles", mesh.vertices.len(), mesh.indices.len() / 3);
    let mut r = Renderer::from_mesh(FRAME_WIDTH, FRAME_HEIGHT, &mesh).unwrap_or_else(|e| panic!("{e}"));
    let info = r.adapter_info().clone();
    let mut out = vec![0u8; r.frame_len()];
    let seg = town.segments.first().map(|s| s.route.clone()).unwrap_or_default();
    // Drive along the first segment's route so each frame sees a new view.
    let pose = |i: usize| {
        let k = i % seg.len().saturating_sub(1).max(1);
        let (a, b) = (seg[k], seg[(k + 1).min(seg.len() - 1)]);
        let yaw = f64::from(b[1] - a[1]).atan2(f64::from(b[0] - a[0]));
        VehiclePose::new(f64::from(a[0]), f64::from(a[1]), yaw)
    };
    let base = measure(frames, |_| r.clear_only(&mut out).expect("clear"));
    let clear = measure(frames, |i| r.render(&pose(i), Weather::Clear, &mut out).expect("render"));
    let (drawn, total) = r.last_triangles();
    println!("triangles submitted (last frame): {drawn} of {total}");
    let wet = measure(frames, |i| r.render(&pose(i), Weather::Rain, &mut out).expect("render"));
    println!("adapter: {} ({:?}, {})", info.name, info.backend, info.driver_info);
    println!("town {town_name}: 500x350 RGB, {frames} frames each");
    for (name, s) in [("baseline clear+read-back", &base), ("render+read-back clear", &clear), ("render+read-back rain", &wet)] {
        println!("{name:<28} median {:6.3} ms  p95 {:6.3} ms  mean {:6.3} ms", s.median_ms, s.p95_ms, s.mean_ms);
    }
    println!("ratio render/baseline (median): clear {:.2}x, rain {:.2}x", clear.median_ms / base.median_ms, wet.median_ms / base.median_ms);
    let worst = clear.median_ms.max(wet.median_ms);
    println!("target <= {TARGET_MS} ms: {}", if worst <= TARGET_MS { "met" } else { "MISSED" });
}
