//! The literal dense formulas of docs/learning-impl.md, kept as the reference that the
//! fast model is tested and benchmarked against. O(K x inputs) per call.
//! Index loops on purpose: they read like the formulas they transcribe.
#![expect(clippy::needless_range_loop, reason = "index loops read like the formulas they transcribe")]

use crate::channel::{ChannelCoder, SparseChannels};

use crate::params::{ModelParams, PredictionRule};

/// A dense, row-major `K x inputs` linkage matrix updated literally.
#[derive(Debug, Clone)]
pub struct DenseQHebb {
    pub params: ModelParams,
    pub coder: ChannelCoder,
    /// `C[k][j]` at `k * inputs + j`.
    pub c: Vec<f64>,
}

impl DenseQHebb {
    pub fn new(params: ModelParams) -> Self {
        let coder = params.output_coder().expect("valid parameters");
        Self { params, coder, c: vec![0.0; params.k_out * params.inputs()] }
    }

    /// The dense input vector `x` (length inputs).
    pub fn dense_input(&self, x: &[SparseChannels]) -> Vec<f64> {
        let mut dense = vec![0.0; self.params.inputs()];
        for (f, sc) in x.iter().enumerate() {
            for (r, &v) in sc.values.iter().enumerate() {
                dense[f * self.params.k_in + sc.first as usize + r] = f64::from(v);
            }
        }
        dense
    }

    /// `C <- ((1 - gamma) C^q + gamma D^q)^(1/q)` with `D = C(a) x^T`, every entry.
    pub fn update(&mut self, x: &[SparseChannels], label: f32) {
        let n = self.params.inputs();
        let (gamma, q) = (self.params.gamma, self.params.q);
        let mut y = vec![0.0f32; self.params.k_out];
        self.coder.encode_dense(label, &mut y).expect("length K_out");
        let xd = self.dense_input(x);
        for k in 0..self.params.k_out {
            for j in 0..n {
                let d = f64::from(y[k]) * xd[j];
                let c = &mut self.c[k * n + j];
                *c = ((1.0 - gamma) * c.powf(q) + gamma * d.powf(q)).powf(1.0 / q);
            }
        }
    }

    /// `y_hat` by the model's rule: plain `C x`, or
    /// `sum_j x_j coh_j^kappa n_j` with `n_j = C[:, j] / m_j`.
    pub fn predict_channels(&self, x: &[SparseChannels]) -> Vec<f64> {
        let (k_out, n) = (self.params.k_out, self.params.inputs());
        let xd = self.dense_input(x);
        let mut y = vec![0.0; k_out];
        match self.params.prediction {
            PredictionRule::Plain => {
                for k in 0..k_out {
                    y[k] = (0..n).map(|j| self.c[k * n + j] * xd[j]).sum();
                }
            }
            PredictionRule::Coherence { kappa } => {
                for j in 0..n {
                    let col: Vec<f64> = (0..k_out).map(|k| self.c[k * n + j]).collect();
                    let m: f64 = col.iter().sum();
                    if m <= 0.0 {
                        continue;
                    }
                    let nj: Vec<f64> = col.iter().map(|v| v / m).collect();
                    let coh = (0..=k_out - 3).map(|i| nj[i] + nj[i + 1] + nj[i + 2]).fold(0.0, f64::max);
                    for k in 0..k_out {
                        y[k] += xd[j] * coh.powf(kappa) * nj[k];
                    }
                }
            }
        }
        y
    }
}
