//! What one picture of the teach window costs on the CPU: `Screen::draw`
//! (camera, map, strip, HUD) and the conversion to the window's 0RGB
//! buffer, against a baseline measured in the same run: copying one camera
//! frame out of shared memory, which any viewer must do.

use std::hint::black_box;
use std::time::Instant;

use sim::render::{FRAME_HEIGHT, FRAME_WIDTH};
use sim::town::Town;
use viewer::screen::{Counters, FrameView};
use viewer::strip::Steering;
use viewer::{Controls, Driver, Screen};

fn per_call_ms(n: u32, mut f: impl FnMut(u32)) -> f64 {
    for i in 0..n / 10 {
        f(i);
    }
    let t = Instant::now();
    for i in 0..n {
        f(i);
    }
    t.elapsed().as_secs_f64() * 1e3 / f64::from(n)
}

fn main() {
    let town = Town::from_spec("town1").expect("town1");
    let start = town.segments[0].start;
    let t0 = Instant::now();
    let mut screen = Screen::new(town);
    let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
    let frame: Vec<u8> = (0..FRAME_WIDTH * FRAME_HEIGHT * 3).map(|i| (i % 251) as u8).collect();
    let mut copy = vec![0u8; frame.len()];
    let copy_ms = per_call_ms(2000, |_| {
        copy.copy_from_slice(black_box(&frame));
        black_box(&copy);
    });
    let controls = Controls::new(Driver::Person);
    let mut out = vec![0u32; (screen.layout.width * screen.layout.height) as usize];
    let draw_ms = per_call_ms(400, |i| {
        screen.show_camera(&frame);
        let s = (i as f32 * 0.05).sin();
        screen.observe(FrameView {
            frame_id: u64::from(i),
            pos: [start.x + 0.1 * i as f32, start.y],
            heading: start.yaw,
            steering: Steering { person: s, autopilot: -s, model: Some(0.5 * s), applied: s },
            ..Default::default()
        });
        let c = screen.draw(&controls, &Counters::default());
        for (o, p) in out.iter_mut().zip(c.pixels().chunks_exact(3)) {
            *o = (u32::from(p[0]) << 16) | (u32::from(p[1]) << 8) | u32::from(p[2]);
        }
        black_box(&out);
    });
    println!("teach window, one picture: draw + convert {draw_ms:.3} ms; baseline copy of one camera frame {copy_ms:.4} ms; ratio {:.1}", draw_ms / copy_ms);
    println!("per second at the pipeline's 20 Hz: {:.1} ms of one core ({:.1} %); map set-up once: {setup_ms:.0} ms", 20.0 * draw_ms, 2.0 * draw_ms);
}
