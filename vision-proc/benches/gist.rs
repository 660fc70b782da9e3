//! GIST speed: the fast path (1 and 2 threads) against the straightforward
//! reference in the same process, plus channel coding of 2048 features.
//! `cargo bench -p vision-proc --bench gist`. Set `GIST_SWEEP=1` to also
//! print accuracy and time for a grid of fast-path options.

use std::hint::black_box;
use std::time::Instant;
use vision_proc::channel::{ChannelCoder, SparseChannels};
use vision_proc::gist::{reference, FastOptions, Gist, GistParams};
use vision_proc::testimage;

const ROWS: usize = 350;
const COLS: usize = 500;

/// Median seconds per call over `iters` calls after `warm` calls.
fn time<F: FnMut()>(warm: usize, iters: usize, mut f: F) -> f64 {
    for _ in 0..warm {
        f();
    }
    let mut t: Vec<f64> = (0..iters)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn rel_l2(a: &[f32], b: &[f32]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum();
    let den: f64 = b.iter().map(|y| (*y as f64).powi(2)).sum();
    (num / den).sqrt()
}

fn main() {
    let params = GistParams::default();
    let frame = testimage::road_scene(ROWS, COLS, 0.3, 7);
    let mut out = vec![0f32; params.n_features()];

    let t_ref = time(1, 5, || {
        black_box(reference::gist(&params, &frame, ROWS, COLS).ok());
    });
    let want = reference::gist(&params, &frame, ROWS, COLS).expect("reference");
    println!("reference (one full inverse FFT per filter, f64): {:8.3} ms", t_ref * 1e3);

    for threads in [1, 2] {
        let mut gist = Gist::new(&params, ROWS, COLS).expect("plan").with_threads(threads);
        let t = time(20, 200, || {
            gist.compute_rgb(black_box(&frame), &mut out).ok();
        });
        let err = rel_l2(&out, &want);
        println!(
            "fast, {threads} thread(s):                          {:8.3} ms   x{:.1} vs reference   rel L2 {err:.2e}",
            t * 1e3,
            t_ref / t
        );
    }

    let coder = ChannelCoder::new(7, 0.0, 0.2).expect("coder");
    let mut coded = vec![SparseChannels::default(); out.len()];
    let t = time(100, 2000, || {
        for (c, &v) in coded.iter_mut().zip(black_box(&out)) {
            *c = coder.encode(v);
        }
    });
    println!("channel coding of {} features (K = 7):       {:8.4} ms   target 0.1 ms", out.len(), t * 1e3);

    if std::env::var_os("GIST_SWEEP").is_some() {
        let noise = testimage::noise(ROWS, COLS, 3);
        let want_noise = reference::gist(&params, &noise, ROWS, COLS).expect("reference");
        for eps in [1e-3, 1e-4, 1e-5, 1e-6] {
            for oversample in [1.5, 2.0, 2.5, 3.0, 4.0, f64::INFINITY] {
                let opts = FastOptions { gain_eps: eps, oversample };
                let mut gist = Gist::with_options(&params, ROWS, COLS, opts).expect("plan");
                let t = time(5, 30, || {
                    gist.compute_rgb(&frame, &mut out).ok();
                });
                let e_road = rel_l2(&out, &want);
                gist.compute_rgb(&noise, &mut out).ok();
                let e_noise = rel_l2(&out, &want_noise);
                println!("sweep eps {eps:.0e} oversample {oversample:4}: {:7.3} ms  road {e_road:.2e}  noise {e_noise:.2e}", t * 1e3);
            }
        }
    }
}
