//! GIST speed: the fast path (1 and 2 threads) against the straightforward
//! implementation (f32, precomputed filters and plans, one full-size inverse
//! 2-D FFT per filter) in the same process, plus channel coding of 2048
//! features; each against issue 3's target (met / MISSED). `cargo bench -p vision-proc --bench gist`. `GIST_SWEEP=1` also
//! prints accuracy and time for a grid of fast-path options; `GIST_PROFILE=N`
//! runs only the fast path for N frames (for `perf record`; `GIST_THREADS`
//! threads, default 1) and prints its stage times. It also times
//! the fast path's floor: the filter stage's 1-D inverse FFTs alone, on one
//! thread and split over two (how far the cores scale on FFT work), one
//! full-size 2-D FFT with the same kernel (the unit the descriptor's cost is
//! counted in), and the fast path with an idle gap before each frame, as in
//! real time.

use qhebb::channel::{ChannelCoder, SparseChannels};
use rustfft::num_complex::Complex32;
use rustfft::FftPlanner;
use std::hint::black_box;
use std::time::Instant;
use vision::gist::straightforward::Straightforward;
use vision::gist::{reference, smooth, FastOptions, Gist, GistParams, PhaseTimes};
use vision::testimage;

const ROWS: usize = 350;
const COLS: usize = 500;
/// Issue 3's targets: a frame on one thread, on two, and channel coding of
/// one descriptor (ms).
const TARGET_MS: [f64; 2] = [10.0, 6.0];
const CODING_TARGET_MS: f64 = 0.1;

fn verdict(ms: f64, target: f64) -> &'static str {
    if ms <= target {
        "met"
    } else {
        "MISSED"
    }
}

/// Idle time before each frame in the real-time comparison (a 50 ms
/// period less a frame's render and GIST).
const IDLE_GAP_MS: u64 = 30;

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

/// The stage times of the median frame (by total), as one line.
fn median_phases(ph: &mut [PhaseTimes]) -> String {
    ph.sort_by_key(|a| a.grey + a.prefilter + a.forward + a.filters);
    let p = ph[ph.len() / 2];
    format!("grey {:.3}  prefilter {:.3}  forward {:.3}  filters {:.3} ms", ms(p.grey), ms(p.prefilter), ms(p.forward), ms(p.filters))
}

fn median(t: &mut [f64]) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn rel_l2(a: &[f32], b: &[f32]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum();
    let den: f64 = b.iter().map(|y| (*y as f64).powi(2)).sum();
    (num / den).sqrt()
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Seconds per frame for the 1-D inverse FFTs `work` (`(length, count)`)
/// split over `threads` threads running at once. Batches of at most 64
/// transforms are reused so the data stays in cache, as in the real kernel.
fn fft_floor(work: &[(usize, usize)], threads: usize, frames: usize) -> f64 {
    const BATCH: usize = 64;
    let plans: Vec<_> = work.iter().map(|&(len, _)| FftPlanner::<f32>::new().plan_fft_inverse(len)).collect();
    let run = |share: usize| {
        let mut bufs: Vec<Vec<Complex32>> =
            work.iter().map(|&(len, n)| vec![Complex32::new(0.5, -0.25); len * BATCH.min(n.div_ceil(threads)).max(1)]).collect();
        let scratch_len = plans.iter().map(|p| p.get_inplace_scratch_len()).max().unwrap_or(0);
        let mut scratch = vec![Complex32::default(); scratch_len];
        let s = Instant::now();
        for _ in 0..frames {
            for ((plan, buf), &(len, n)) in plans.iter().zip(&mut bufs).zip(work) {
                // This thread's share of the count, in batches.
                let mut left = n / threads + usize::from(share < n % threads);
                while left > 0 {
                    let k = left.min(BATCH);
                    plan.process_with_scratch(&mut buf[..k * len], &mut scratch);
                    left -= k;
                }
            }
        }
        s.elapsed().as_secs_f64() / frames as f64
    };
    run(0); // warm-up
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads).map(|t| scope.spawn(move || run(t))).collect();
        handles.into_iter().map(|h| h.join().unwrap_or(f64::NAN)).fold(0.0, f64::max)
    })
}

/// Times `gist` with an idle gap before each frame against back to back,
/// alternating rounds, and prints both medians.
fn idle_comparison(label: &str, gist: &mut Gist, frame: &[u8], out: &mut [f32]) {
    let (mut warm, mut idle) = (Vec::new(), Vec::new());
    for round in 0..6 {
        for k in 0..25 {
            let gap = round % 2 == 1;
            if gap {
                std::thread::sleep(std::time::Duration::from_millis(IDLE_GAP_MS));
            }
            let s = Instant::now();
            gist.compute_rgb(black_box(frame), out).ok();
            if k > 0 {
                if gap { &mut idle } else { &mut warm }.push(s.elapsed().as_secs_f64());
            }
        }
    }
    let (t_warm, t_idle) = (median(&mut warm), median(&mut idle));
    println!(
        "fast, 2 threads{label}, {IDLE_GAP_MS} ms idle before each frame: {:8.3} ms   x{:.2} vs back to back ({:.3} ms)",
        t_idle * 1e3,
        t_idle / t_warm,
        t_warm * 1e3
    );
}

fn main() {
    let params = GistParams::default();
    let frame = testimage::road_scene(ROWS, COLS, 0.3, 7);
    let mut out = vec![0f32; params.n_features()];
    if let Some(n) = std::env::var("GIST_PROFILE").ok().and_then(|v| v.parse::<usize>().ok()) {
        // Only the fast path, for a profiler; `GIST_THREADS` threads (1).
        let threads = std::env::var("GIST_THREADS").ok().and_then(|v| v.parse::<usize>().ok()).unwrap_or(1);
        let mut gist = Gist::new(&params, ROWS, COLS).expect("plan").with_threads(threads);
        let mut ph = Vec::with_capacity(n);
        let t = time(5, n, || {
            gist.compute_rgb(black_box(&frame), &mut out).ok();
            ph.push(gist.last_phase_times());
        });
        // The timed frames only, not the warm-up.
        let timed = ph.len() - n;
        println!("fast, {threads} thread(s), {n} frames: {:.3} ms; median frame: {}", t * 1e3, median_phases(&mut ph[timed..]));
        return;
    }
    let want = reference::gist(&params, &frame, ROWS, COLS).expect("reference");

    // Interleaved rounds (one straightforward frame, then a batch of fast
    // frames per thread count), so load from other work on a shared
    // machine hits all of them alike and the ratios stay comparable.
    let mut plain = Straightforward::new(&params, ROWS, COLS).expect("plan");
    let mut fast: Vec<Gist> = [1, 2].iter().map(|&n| Gist::new(&params, ROWS, COLS).expect("plan").with_threads(n)).collect();
    if std::env::var_os("GIST_PIN").is_some() {
        // Pins this thread too, so the 1-thread figures move with it.
        fast[1].set_pinned(true);
        println!("2-thread instance pinned (GIST_PIN)");
    }
    let (rounds, per_round) = (20, 10);
    let mut t_plain = Vec::new();
    let mut t_fast = vec![Vec::new(); fast.len()];
    let mut phases = vec![Vec::new(); fast.len()];
    let mut errs = vec![0.0; fast.len()];
    for round in 0..rounds + 2 {
        let s = Instant::now();
        plain.compute_rgb(black_box(&frame), &mut out).ok();
        if round >= 2 {
            t_plain.push(s.elapsed().as_secs_f64());
        }
        for (k, gist) in fast.iter_mut().enumerate() {
            for _ in 0..per_round {
                let s = Instant::now();
                gist.compute_rgb(black_box(&frame), &mut out).ok();
                if round >= 2 {
                    t_fast[k].push(s.elapsed().as_secs_f64());
                    phases[k].push(gist.last_phase_times());
                }
            }
            errs[k] = rel_l2(&out, &want);
        }
    }
    plain.compute_rgb(&frame, &mut out).ok();
    let t_base = median(&mut t_plain);
    println!("straightforward (f32, 1 fwd + 32 full inverse 2-D FFTs):  {:8.3} ms   rel L2 {:.2e}", t_base * 1e3, rel_l2(&out, &want));
    for (k, gist) in fast.iter().enumerate() {
        let threads = gist.threads();
        let t = median(&mut t_fast[k]);
        let target = TARGET_MS.get(threads - 1).map_or(String::new(), |&m| format!("   target <= {m} ms: {}", verdict(t * 1e3, m)));
        println!(
            "fast, {threads} thread(s):                                     {:8.3} ms   x{:.1} vs straightforward   rel L2 {:.2e}{target}",
            t * 1e3,
            t_base / t,
            errs[k]
        );
        println!("  phases (median frame): {}", median_phases(&mut phases[k]));
    }

    // Real time gives the stage 20-odd ms of idle between frames: the same
    // frames with an idle gap, against back to back, alternating; then the
    // same with every thread pinned to its own CPU (on a scheduler that packs
    // the threads of a lightly loaded machine onto fewer CPUs, pinning is
    // what keeps the two threads apart after an idle gap). The pinned
    // instance lives on its own thread, so this one's affinity is left alone.
    idle_comparison("", &mut fast[1], &frame, &mut out);
    std::thread::scope(|s| {
        s.spawn(|| {
            let mut pinned = Gist::new(&params, ROWS, COLS).expect("plan").with_threads(2);
            pinned.set_pinned(true);
            idle_comparison(", pinned", &mut pinned, &frame, &mut vec![0f32; params.n_features()]);
        });
    });

    let work = fast[0].inverse_transforms();
    let desc: Vec<String> = work.iter().map(|(len, n)| format!("{n} x {len}")).collect();
    let (floor1, floor2) = (fft_floor(&work, 1, 30), fft_floor(&work, 2, 30));
    // The unit of the descriptor's cost: one full-size 2-D FFT
    // of the filter grid (its rows, then its columns, same kernel as above),
    // docs/vision.md's padded size: 432 x 576 for 350 x 500.
    let (nr, nc) = (smooth(ROWS + 2 * params.boundary), smooth(COLS + 2 * params.boundary));
    let full = fft_floor(&[(nc, nr), (nr, nc)], 1, 30);
    println!(
        "filter-stage inverse FFTs alone ({}): 1 thread {:.3} ms, 2 threads {:.3} ms (x{:.2}) = {:.1} full {nr} x {nc} 2-D FFTs",
        desc.join(", "),
        floor1 * 1e3,
        floor2 * 1e3,
        floor1 / floor2,
        floor1 / full
    );
    println!("one full {nr} x {nc} complex 2-D FFT, 1 thread: {:.3} ms", full * 1e3);

    let coder = ChannelCoder::new(7, 0.0, 0.2).expect("coder");
    let mut coded = vec![SparseChannels::default(); out.len()];
    let t = time(100, 2000, || {
        for (c, &v) in coded.iter_mut().zip(black_box(&out)) {
            *c = coder.encode(v);
        }
    });
    println!(
        "channel coding of {} features (K = 7):                  {:8.4} ms   target <= {CODING_TARGET_MS} ms: {}",
        out.len(),
        t * 1e3,
        verdict(t * 1e3, CODING_TARGET_MS)
    );

    if std::env::var_os("GIST_SWEEP").is_some() {
        let noise = testimage::noise(ROWS, COLS, 3);
        let want_noise = reference::gist(&params, &noise, ROWS, COLS).expect("reference");
        let road2 = testimage::road_scene(ROWS, COLS, -0.6, 11);
        let want_road2 = reference::gist(&params, &road2, ROWS, COLS).expect("reference");
        for gain_eps in [1e-4] {
            for band_eps in [1e-2, 1e-3] {
                for oversample in [1.5, 1.75, 2.0, 2.5, 3.0] {
                    let opts = FastOptions { gain_eps, band_eps, oversample };
                    let mut gist = Gist::with_options(&params, ROWS, COLS, opts).expect("plan");
                    let t = time(3, 15, || {
                        gist.compute_rgb(&frame, &mut out).ok();
                    });
                    let e_road = rel_l2(&out, &want);
                    gist.compute_rgb(&road2, &mut out).ok();
                    let e_road2 = rel_l2(&out, &want_road2);
                    gist.compute_rgb(&noise, &mut out).ok();
                    let e_noise = rel_l2(&out, &want_noise);
                    let floor = fft_floor(&gist.inverse_transforms(), 1, 10);
                    println!(
                        "sweep gain {gain_eps:.0e} band {band_eps:.0e} oversample {oversample:4}: {:7.3} ms (filter FFTs alone {:.3} ms)  road {e_road:.2e}  road2 {e_road2:.2e}  noise {e_noise:.2e}",
                        t * 1e3,
                        floor * 1e3
                    );
                }
            }
        }
    }
}
