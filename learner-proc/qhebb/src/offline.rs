//! Offline training and evaluation on recorded samples (thesis 4.2): the
//! parameter tuning builds on it. Evaluation multiplies a batch of samples
//! as one dense product with faer.

use crate::channel::SparseChannels;
use faer::{linalg::matmul::matmul, Accum, Mat, MatRef, Par};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::LearnError;
use crate::input::InputCoder;
use crate::model::QHebbModel;

/// One recorded frame: the features and the auto-pilot's steering.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub features: Vec<f32>,
    pub steering: f32,
}

/// The order training frames are presented in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "order", rename_all = "lowercase")]
pub enum Order {
    /// As recorded, every epoch.
    Chronological,
    /// A fresh seeded permutation every epoch.
    Random { seed: u64 },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainOptions {
    pub epochs: usize,
    pub order: Order,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self { epochs: 1, order: Order::Chronological }
    }
}

/// What an offline training run did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TrainReport {
    pub presented: u64,
    pub trained: u64,
    pub rejected: u64,
}

/// Trains `model` on `samples` (each trained when `|p - a| > tau`);
/// malformed samples are counted as rejected and skipped.
pub fn train(model: &mut QHebbModel, coder: &InputCoder, samples: &[Sample], opts: &TrainOptions) -> TrainReport {
    let mut order: Vec<usize> = (0..samples.len()).collect();
    let mut rng = match opts.order {
        Order::Random { seed } => Some(ChaCha8Rng::seed_from_u64(seed)),
        Order::Chronological => None,
    };
    let mut coded = Vec::with_capacity(coder.features());
    let mut report = TrainReport::default();
    for _ in 0..opts.epochs {
        if let Some(rng) = rng.as_mut() {
            order.shuffle(rng);
        }
        for &i in &order {
            report.presented += 1;
            let s = &samples[i];
            let result = match coder.encode_into(&s.features, &mut coded) {
                Ok(()) => model.train(&coded, s.steering),
                Err(e) => {
                    model.count_rejected();
                    Err(e)
                }
            };
            match result {
                Ok(o) => report.trained += u64::from(o.trained),
                Err(_) => report.rejected += 1,
            }
        }
    }
    report
}

/// Samples with `|a| <= band` count as straight; `a < -band` left, `a > band` right.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvalOptions {
    pub straight_band: f32,
    /// Samples per dense product.
    pub batch: usize,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self { straight_band: 0.05, batch: 128 }
    }
}

/// Mean absolute steering error overall and per class (`None`: no sample).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct ErrorStats {
    pub mae: Option<f64>,
    pub mae_left: Option<f64>,
    pub mae_right: Option<f64>,
    pub mae_straight: Option<f64>,
    pub n: usize,
    pub n_left: usize,
    pub n_right: usize,
    pub n_straight: usize,
    /// Samples without a valid mode (scored as `p = 0`).
    pub n_no_prediction: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    pub stats: ErrorStats,
    /// Per sample, in order.
    pub predictions: Vec<Option<f32>>,
}

/// Scores predictions against labels.
pub fn score(predictions: &[Option<f32>], labels: &[f32], straight_band: f32) -> ErrorStats {
    let mut sums = [0.0f64; 4]; // all, left, right, straight
    let mut counts = [0usize; 4];
    let mut none = 0;
    for (p, &a) in predictions.iter().zip(labels) {
        none += usize::from(p.is_none());
        let e = f64::from((p.unwrap_or(0.0) - a).abs());
        let class = if a < -straight_band {
            1
        } else if a > straight_band {
            2
        } else {
            3
        };
        for c in [0, class] {
            sums[c] += e;
            counts[c] += 1;
        }
    }
    let mean = |c: usize| (counts[c] > 0).then(|| sums[c] / counts[c] as f64);
    ErrorStats {
        mae: mean(0),
        mae_left: mean(1),
        mae_right: mean(2),
        mae_straight: mean(3),
        n: counts[0],
        n_left: counts[1],
        n_right: counts[2],
        n_straight: counts[3],
        n_no_prediction: none,
    }
}

/// Predicts every sample (batched dense products) and scores the errors.
/// The model is not changed; a malformed sample is an error.
pub fn evaluate(model: &QHebbModel, coder: &InputCoder, samples: &[Sample], opts: &EvalOptions) -> Result<Evaluation, LearnError> {
    let predictions = predict_batch(model, coder, samples, opts.batch.max(1))?;
    let labels: Vec<f32> = samples.iter().map(|s| s.steering).collect();
    if let Some(&bad) = labels.iter().find(|v| !v.is_finite()) {
        return Err(LearnError::NonFiniteLabel(bad));
    }
    Ok(Evaluation { stats: score(&predictions, &labels, opts.straight_band), predictions })
}

/// Decoded predictions of `samples`, `batch` at a time as `Y = W X` with
/// `W` the model's prediction matrix (K x inputs) and `X` the dense inputs.
pub fn predict_batch(model: &QHebbModel, coder: &InputCoder, samples: &[Sample], batch: usize) -> Result<Vec<Option<f32>>, LearnError> {
    let p = *model.params();
    let (k_out, n_in) = (p.k_out, p.inputs());
    let (w, factor) = model.prediction_matrix();
    let w = MatRef::from_column_major_slice(w, k_out, n_in);
    let mut coded: Vec<SparseChannels> = Vec::with_capacity(p.features);
    let mut out = Vec::with_capacity(samples.len());
    let mut y = vec![0.0f64; k_out];
    for chunk in samples.chunks(batch.max(1)) {
        let mut x = Mat::<f64>::zeros(n_in, chunk.len());
        for (c, s) in chunk.iter().enumerate() {
            coder.encode_into(&s.features, &mut coded)?;
            model.check_input(&coded)?;
            let col = x.col_as_slice_mut(c);
            for (f, sc) in coded.iter().enumerate() {
                let base = f * p.k_in + sc.first as usize;
                for (r, &v) in sc.values.iter().enumerate() {
                    col[base + r] = f64::from(v);
                }
            }
        }
        let mut prod = Mat::<f64>::zeros(k_out, chunk.len());
        matmul(prod.as_mut(), Accum::Replace, w, x.as_ref(), factor, Par::Seq);
        for c in 0..chunk.len() {
            y.copy_from_slice(prod.col_as_slice(c));
            out.push(model.decode(&y).map(|d| d.value));
        }
    }
    Ok(out)
}
