//! Per-frame cost of predict + update, K = 7, 2048 features x 7 channels,
//! for the O(nnz(D)) model and the literal dense formula in the same run;
//! and offline batch evaluation (faer) against per-sample prediction.
//! `cargo bench -p learner-proc --bench qhebb`; target <= 0.3 ms per frame.

use std::hint::black_box;
use std::time::Instant;

use qhebb::dense_reference::DenseQHebb;
use qhebb::offline::{self, Sample};
use qhebb::{ChannelCoder, FeatureRange, InputCoder, ModelParams, PredictionRule, QHebbModel, SparseChannels};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn inputs(rng: &mut ChaCha8Rng, n: usize, features: usize) -> Vec<(Vec<f32>, Vec<SparseChannels>, f32)> {
    let coder = ChannelCoder::new(7, 0.0, 1.0).expect("coder");
    (0..n)
        .map(|_| {
            let f: Vec<f32> = (0..features).map(|_| rng.random::<f32>()).collect();
            let x = f.iter().map(|&v| coder.encode(v)).collect();
            (f, x, rng.random_range(-1.0..1.0))
        })
        .collect()
}

/// Median of `reps` timings of `f` over `frames`, in ms per frame.
fn time_per_frame(reps: usize, frames: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|r| {
            let start = Instant::now();
            for i in 0..frames {
                f(r * frames + i);
            }
            start.elapsed().as_secs_f64() * 1e3 / frames as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let features = 2048;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let frames = inputs(&mut rng, 256, features);
    println!("qHebb predict + update per frame, K_out = 7, {features} features x 7 channels");
    println!("{:<34} {:>12} {:>12} {:>8}", "configuration", "fast ms", "dense ms", "ratio");
    for (gamma, q, rule) in [
        (0.05, 7.0, PredictionRule::Coherence { kappa: 8.0 }),
        (0.05, 7.0, PredictionRule::Plain),
        (0.4, 3.0, PredictionRule::Coherence { kappa: 8.0 }),
        (0.1, 2.5, PredictionRule::Coherence { kappa: 8.0 }),
    ] {
        let params = ModelParams { k_out: 7, k_in: 7, features, gamma, q, tau: 0.0, prediction: rule, ..Default::default() };
        let mut fast = QHebbModel::new(params).expect("params");
        // Warm up to a filled matrix.
        for (_, x, a) in &frames {
            fast.train_decided(x, *a, |_| true).expect("valid");
        }
        let fast_ms = time_per_frame(9, 256, |i| {
            let (_, x, a) = &frames[i % frames.len()];
            black_box(
                fast.train_decided(x, *a, |p| {
                    black_box(p);
                    true
                })
                .expect("valid"),
            );
        });
        let mut dense = DenseQHebb::new(params);
        let dense_ms = time_per_frame(3, 8, |i| {
            let (_, x, a) = &frames[i % frames.len()];
            black_box(dense.predict_channels(x));
            dense.update(x, *a);
        });
        let name = format!("gamma {gamma} q {q} {rule:?}");
        println!("{name:<34} {fast_ms:>12.4} {dense_ms:>12.3} {:>7.0}x", dense_ms / fast_ms);
    }

    // Predict only.
    let params = ModelParams { features, ..Default::default() };
    let mut model = QHebbModel::new(params).expect("params");
    for (_, x, a) in &frames {
        model.train_decided(x, *a, |_| true).expect("valid");
    }
    let predict_ms = time_per_frame(9, 256, |i| {
        black_box(model.predict(&frames[i % frames.len()].1));
    });
    println!("predict only (coherence, kappa 8): {predict_ms:.4} ms");

    // Offline evaluation: faer batch product vs per-sample sparse prediction.
    let coder = InputCoder::new(7, features, &FeatureRange::Shared([0.0, 1.0])).expect("coder");
    let samples: Vec<Sample> = frames.iter().map(|(f, _, a)| Sample { features: f.clone(), steering: *a }).collect();
    let batch_ms = time_per_frame(3, 1, |_| {
        black_box(offline::predict_batch(&model, &coder, &samples, 128).expect("valid"));
    }) / samples.len() as f64;
    let mut coded = Vec::new();
    let single_ms = time_per_frame(3, samples.len(), |i| {
        coder.encode_into(&samples[i % samples.len()].features, &mut coded).expect("valid");
        black_box(model.predict(&coded));
    });
    println!("offline evaluation per sample: faer batch {batch_ms:.4} ms, per-sample sparse {single_ms:.4} ms (ratio {:.2})", batch_ms / single_ms);
}
