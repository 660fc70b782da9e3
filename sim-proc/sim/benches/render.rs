//! Hood-camera frame time: render + read-back of a 500x350 frame, against a
//! baseline measured in the same run (clear + read-back, no geometry), so the
//! figure separates the scene's cost from the fixed cost of a frame. The
//! configurations are interleaved frame by frame, so a machine shared with
//! other work slows them alike and the ratios stay comparable. Also shown:
//! the same frames with tile culling off, and with the pixel-exact shortcuts
//! (sky cells below the horizon, specialised shaders) off.
//!
//! `cargo bench -p sim-proc --bench render` (target: <= 5 ms per frame).

use std::time::{Duration, Instant};

use sim::render::{Renderer, VehiclePose, Weather, FRAME_HEIGHT, FRAME_WIDTH};
use sim::town::Town;

const TARGET_MS: f64 = 5.0;

struct Stats {
    median_ms: f64,
    p95_ms: f64,
    mean_ms: f64,
}

fn stats(mut t: Vec<Duration>) -> Stats {
    t.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let n = t.len();
    Stats { median_ms: ms(t[n / 2]), p95_ms: ms(t[n * 95 / 100]), mean_ms: t.iter().map(|&d| ms(d)).sum::<f64>() / n as f64 }
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs it once quickly.
    let quick = !std::env::args().any(|a| a == "--bench");
    let frames = if quick { 20 } else { 300 };
    let town_name = std::env::var("RENDER_BENCH_TOWN").unwrap_or_else(|_| "town1".into());
    let town = Town::from_spec(&town_name).unwrap_or_else(|e| panic!("{e}"));
    let mesh = sim::scene::build_town(&town);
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
    const NAMES: [&str; 5] = ["baseline clear+read-back", "render+read-back clear", "render+read-back rain", "clear, culling off", "clear, shortcuts off"];
    let mut times: [Vec<Duration>; 5] = Default::default();
    let mut submitted = 0u64;
    for i in 0..frames + 10 {
        let mut timed = |k: usize, f: &mut dyn FnMut()| {
            let s = Instant::now();
            f();
            if i >= 10 {
                times[k].push(s.elapsed());
            }
        };
        timed(0, &mut || r.clear_only(&mut out).expect("clear"));
        timed(1, &mut || r.render(&pose(i), Weather::Clear, &mut out).expect("render"));
        submitted += u64::from(r.last_triangles().0);
        timed(2, &mut || r.render(&pose(i), Weather::Rain, &mut out).expect("render"));
        r.set_culling(false);
        timed(3, &mut || r.render(&pose(i), Weather::Clear, &mut out).expect("render"));
        r.set_culling(true);
        r.set_shortcuts(false);
        timed(4, &mut || r.render(&pose(i), Weather::Clear, &mut out).expect("render"));
        r.set_shortcuts(true);
    }
    let [base, clear, wet, all, general] = times.map(stats);
    println!("adapter: {} ({:?}, {})", info.name, info.backend, info.driver_info);
    println!("town {town_name}: 500x350 RGB, {frames} frames each, interleaved");
    println!("triangles submitted with culling: {:.0} of {} on average", submitted as f64 / (frames + 10) as f64, r.last_triangles().1);
    for (name, s) in NAMES.iter().zip([&base, &clear, &wet, &all, &general]) {
        println!("{name:<28} median {:6.3} ms  p95 {:6.3} ms  mean {:6.3} ms", s.median_ms, s.p95_ms, s.mean_ms);
    }
    println!(
        "ratio render/baseline (median): clear {:.2}x, rain {:.2}x, culling off {:.2}x, shortcuts off {:.2}x",
        clear.median_ms / base.median_ms,
        wet.median_ms / base.median_ms,
        all.median_ms / base.median_ms,
        general.median_ms / base.median_ms
    );
    let worst = clear.median_ms.max(wet.median_ms);
    println!("target <= {TARGET_MS} ms: {}", if worst <= TARGET_MS { "met" } else { "MISSED" });
}
