//! The qHebb model: linkage matrix, prediction (both rules) and the update.
//!
//! Layout: the linkage matrix `C` (K_out x inputs) is stored column-major by
//! its q-th powers, `C^q = scale * P`. The update `C^q <- (1 - gamma) C^q +
//! gamma D^q` is then linear: the forgetting part is one multiplication of
//! `scale`, and only the non-zeros of `D = C(a) x^T` touch `P`, each with one
//! multiply-add. Roots are taken only for the entries an update changes:
//! `R = P^(1/q)` (so `C = scale^(1/q) R`) is kept entry by entry, and for the
//! coherence rule each column also keeps `w_j = coh_j^kappa * n_j` (computed
//! from `R`, a global scale does not change it), refreshed only for the
//! columns an update touches. `R` and `w` are pure functions of `P`, so a
//! loaded model matches the saved one bit for bit. See docs/learning-impl.md.

use crate::channel::{ChannelCoder, Decoded, SparseChannels};

use crate::error::LearnError;
use crate::params::{Decoder, ModelParams, ParamError, PredictionRule};
use crate::power::{Power, Root};

/// Below this `scale`, `P` is multiplied by `scale` and `scale` reset to 1,
/// long before `scale` or `1 / scale` leave f64's range.
pub const DEFAULT_RENORM_BELOW: f64 = 1e-30;

/// Frame counters of a model (persisted with it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ModelCounters {
    /// Frames (or samples) offered for training, rejected ones included.
    pub frames_seen: u64,
    /// Frames that updated the matrix.
    pub frames_trained: u64,
    /// Frames refused for non-finite or malformed input; the matrix is untouched.
    pub frames_rejected: u64,
}

/// What one training call did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainOutcome {
    /// The prediction before the update (`None`: no valid mode).
    pub prediction: Option<Decoded>,
    /// Whether the update was applied.
    pub trained: bool,
}

/// Summary statistics of the linkage matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixStats {
    /// Entries of `C` that are > 0.
    pub nonzeros: usize,
    /// All entries of `C`.
    pub entries: usize,
    /// Smallest non-zero entry (0 when the matrix is zero).
    pub min_nonzero: f64,
    /// Largest entry.
    pub max: f64,
    /// Columns with a non-zero entry.
    pub columns_used: usize,
}

/// The qHebb linkage matrix with its parameters and counters.
#[derive(Debug, Clone, PartialEq)]
pub struct QHebbModel {
    params: ModelParams,
    out_coder: ChannelCoder,
    /// `P`, column-major (column j at `j * K .. j * K + K`); `C^q = scale * P`.
    p: Vec<f64>,
    scale: f64,
    /// `R = P^(1/q)` entry by entry, column-major: `C = root_scale * R`.
    r: Vec<f64>,
    /// `scale^(1/q)`.
    root_scale: f64,
    /// Coherence rule only: `w_j = coh_j^kappa / mass_j * R[:, j]`, column-major.
    weighted: Vec<f64>,
    counters: ModelCounters,
    pow_q: Power,
    root_q: Root,
    pow_kappa: Power,
    renorm_below: f64,
    touched: Scratch,
}

/// Work buffer of the update (the touched entries' new `P`, then their
/// roots). Not part of the model's value: equal whatever it holds.
#[derive(Debug, Clone, Default)]
struct Scratch(Vec<f64>);

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl QHebbModel {
    /// A zero model; the output coder covers `params.steer_range` with `k_out` channels.
    pub fn new(params: ModelParams) -> Result<Self, ParamError> {
        params.validate()?;
        let out_coder = params.output_coder()?;
        let entries = params.k_out * params.inputs();
        let (weighted, kappa) = match params.prediction {
            PredictionRule::Coherence { kappa } => (vec![0.0; entries], kappa),
            PredictionRule::Plain => (Vec::new(), 0.0),
        };
        Ok(Self {
            params,
            out_coder,
            p: vec![0.0; entries],
            scale: 1.0,
            r: vec![0.0; entries],
            root_scale: 1.0,
            weighted,
            counters: ModelCounters::default(),
            pow_q: Power::new(params.q),
            root_q: Root::new(params.q),
            pow_kappa: Power::new(kappa),
            renorm_below: DEFAULT_RENORM_BELOW,
            touched: Scratch(vec![0.0; 9 * params.features]),
        })
    }

    /// Rebuilds a model from persisted parts (`p.len()` checked by the caller).
    pub(crate) fn from_parts(params: ModelParams, p: Vec<f64>, scale: f64, counters: ModelCounters) -> Result<Self, ParamError> {
        let mut model = Self::new(params)?;
        model.p = p;
        model.scale = scale;
        model.counters = counters;
        model.rebuild_derived();
        Ok(model)
    }

    /// Raw storage for persistence: `(P, scale)` with `C^q = scale * P`.
    pub(crate) fn raw(&self) -> (&[f64], f64) {
        (&self.p, self.scale)
    }

    /// Test hook: renormalise whenever `scale` drops below `threshold`.
    #[doc(hidden)]
    pub fn with_renorm_threshold(mut self, threshold: f64) -> Self {
        self.renorm_below = threshold;
        self
    }

    pub fn params(&self) -> &ModelParams {
        &self.params
    }

    pub fn counters(&self) -> ModelCounters {
        self.counters
    }

    /// The steering coder (K_out channels over the steering range).
    pub fn output_coder(&self) -> &ChannelCoder {
        &self.out_coder
    }

    /// Entry `C[k, j]`.
    pub fn entry(&self, k: usize, j: usize) -> f64 {
        self.root_scale * self.r[j * self.params.k_out + k]
    }

    /// `C` as a dense row-major `K x inputs` matrix (for tests and tools).
    pub fn to_dense(&self) -> Vec<f64> {
        let (k_out, n) = (self.params.k_out, self.params.inputs());
        let mut out = vec![0.0; k_out * n];
        for j in 0..n {
            for k in 0..k_out {
                out[k * n + j] = self.entry(k, j);
            }
        }
        out
    }

    /// The column-major matrix the prediction rule multiplies with `x`, and
    /// the factor to apply to the product (faer batch evaluation uses it).
    pub(crate) fn prediction_matrix(&self) -> (&[f64], f64) {
        match self.params.prediction {
            PredictionRule::Coherence { .. } => (&self.weighted, 1.0),
            PredictionRule::Plain => (&self.r, self.root_scale),
        }
    }

    pub fn stats(&self) -> MatrixStats {
        let k_out = self.params.k_out;
        let mut s = MatrixStats { nonzeros: 0, entries: self.r.len(), min_nonzero: 0.0, max: 0.0, columns_used: 0 };
        let mut min = f64::INFINITY;
        for col in self.r.chunks_exact(k_out) {
            let mut used = false;
            for &v in col {
                if v > 0.0 {
                    let c = v * self.root_scale;
                    s.nonzeros += 1;
                    min = min.min(c);
                    s.max = s.max.max(c);
                    used = true;
                }
            }
            s.columns_used += usize::from(used);
        }
        if s.nonzeros > 0 {
            s.min_nonzero = min;
        }
        s
    }

    /// Checks that `x` is a well-formed coded input for this model.
    pub fn check_input(&self, x: &[SparseChannels]) -> Result<(), LearnError> {
        if x.len() != self.params.features {
            return Err(LearnError::InputLength { got: x.len(), expected: self.params.features });
        }
        let max = self.params.k_in - 3;
        for (index, sc) in x.iter().enumerate() {
            if sc.first as usize > max {
                return Err(LearnError::ChannelIndex { index, first: sc.first, max });
            }
            if let Some(&value) = sc.values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(LearnError::ChannelValue { index, value });
            }
        }
        Ok(())
    }

    /// The predicted output channel vector `y_hat` (length K_out) for a
    /// checked input, by the model's rule.
    fn channels_unchecked(&self, x: &[SparseChannels], y: &mut [f64]) {
        let (k_out, k_in) = (self.params.k_out, self.params.k_in);
        let (mat, factor) = self.prediction_matrix();
        y.fill(0.0);
        for (f, sc) in x.iter().enumerate() {
            let base = (f * k_in + sc.first as usize) * k_out;
            let cols = &mat[base..base + 3 * k_out];
            for (col, &xv) in cols.chunks_exact(k_out).zip(&sc.values) {
                let xv = f64::from(xv);
                for (yk, &w) in y.iter_mut().zip(col) {
                    *yk += xv * w;
                }
            }
        }
        if factor != 1.0 {
            y.iter_mut().for_each(|v| *v *= factor);
        }
    }

    /// `y_hat` for `x` into `y` (length K_out).
    pub fn predict_channels(&self, x: &[SparseChannels], y: &mut [f64]) -> Result<(), LearnError> {
        self.check_input(x)?;
        assert_eq!(y.len(), self.params.k_out, "output buffer must have K_out entries");
        self.channels_unchecked(x, y);
        Ok(())
    }

    /// Decodes an output channel vector (`None`: no valid mode).
    pub fn decode(&self, y: &[f64]) -> Option<Decoded> {
        self.decode_with(y, Decoder::Strongest)
    }

    /// Decodes an output channel vector with `decoder`.
    pub fn decode_with(&self, y: &[f64], decoder: Decoder) -> Option<Decoded> {
        let mut buf = [0.0f32; 64];
        let mut heap;
        let y32: &mut [f32] = if y.len() <= buf.len() {
            &mut buf[..y.len()]
        } else {
            heap = vec![0.0f32; y.len()];
            &mut heap
        };
        for (o, &v) in y32.iter_mut().zip(y) {
            *o = v as f32;
        }
        match decoder {
            Decoder::Strongest => self.out_coder.decode(y32),
            Decoder::Blend { ratio } => self.out_coder.decode_blend(y32, ratio),
        }
        .ok()
        .flatten()
    }

    /// The predicted steering, or the reason `x` is refused.
    pub fn try_predict(&self, x: &[SparseChannels]) -> Result<Option<Decoded>, LearnError> {
        self.check_input(x)?;
        Ok(self.predict_checked(x, Decoder::Strongest))
    }

    /// The prediction decoded with `decoder`; `None` for no valid mode or a
    /// malformed input.
    pub fn predict_with(&self, x: &[SparseChannels], decoder: Decoder) -> Option<Decoded> {
        self.check_input(x).ok()?;
        self.predict_checked(x, decoder)
    }

    fn predict_checked(&self, x: &[SparseChannels], decoder: Decoder) -> Option<Decoded> {
        let mut buf = [0.0f64; 64];
        let mut heap;
        let k_out = self.params.k_out;
        let y: &mut [f64] = if k_out <= buf.len() {
            &mut buf[..k_out]
        } else {
            heap = vec![0.0; k_out];
            &mut heap
        };
        self.channels_unchecked(x, y);
        self.decode_with(y, decoder)
    }

    /// The predicted steering; `None` for no valid mode or a malformed input.
    pub fn predict(&self, x: &[SparseChannels]) -> Option<Decoded> {
        self.try_predict(x).ok().flatten()
    }

    /// Trains on `(x, label)` when `|p - a| > tau` (no prediction counts as p = 0).
    pub fn train(&mut self, x: &[SparseChannels], label: f32) -> Result<TrainOutcome, LearnError> {
        let tau = self.params.tau;
        self.train_decided(x, label, |p| (p.map_or(0.0, |d| d.value) - label).abs() > tau)
    }

    /// Counts the frame, refuses a malformed one (counted as rejected, matrix
    /// untouched), predicts, and applies the update when `decide(prediction)` says so.
    pub fn train_decided(&mut self, x: &[SparseChannels], label: f32, decide: impl FnOnce(Option<Decoded>) -> bool) -> Result<TrainOutcome, LearnError> {
        self.counters.frames_seen += 1;
        let checked = if label.is_finite() { self.check_input(x) } else { Err(LearnError::NonFiniteLabel(label)) };
        if let Err(e) = checked {
            self.counters.frames_rejected += 1;
            return Err(e);
        }
        let prediction = self.predict_checked(x, Decoder::Strongest);
        let trained = decide(prediction);
        if trained {
            self.update_unchecked(x, label);
            self.counters.frames_trained += 1;
        }
        Ok(TrainOutcome { prediction, trained })
    }

    /// Counts a frame refused before it reached the model (e.g. a NaN feature).
    pub(crate) fn count_rejected(&mut self) {
        self.counters.frames_seen += 1;
        self.counters.frames_rejected += 1;
    }

    /// Counts a frame seen without training (frozen mode).
    pub(crate) fn count_seen(&mut self) {
        self.counters.frames_seen += 1;
    }

    /// The qHebb step `C <- ((1 - gamma) C^q + gamma D^q)^(1/q)`, O(nnz(D)):
    /// `C^q = scale * P` turns it into `scale *= 1 - gamma` and
    /// `P += gamma / scale * D^q` on the 3 x 3 entries per feature of `D`;
    /// then the roots of those entries and the touched columns' cache.
    fn update_unchecked(&mut self, x: &[SparseChannels], label: f32) {
        // The grid's K_out as constants, so that the per-column loops unroll.
        match self.params.k_out {
            5 => self.update_with(x, label, 5),
            7 => self.update_with(x, label, 7),
            9 => self.update_with(x, label, 9),
            k => self.update_with(x, label, k),
        }
    }

    /// The update for `k_out == self.params.k_out`, inlined per constant.
    #[inline(always)]
    fn update_with(&mut self, x: &[SparseChannels], label: f32, k_out: usize) {
        let k_in = self.params.k_in;
        let gamma = self.params.gamma;
        let y = self.out_coder.encode(label);
        let y0 = y.first as usize;
        if gamma >= 1.0 {
            // Everything is forgotten: C = D. O(size), only for gamma = 1.
            self.p.fill(0.0);
            self.r.fill(0.0);
            self.weighted.fill(0.0);
            self.scale = 1.0;
        }
        let new = if gamma >= 1.0 { 1.0 } else { self.scale * (1.0 - gamma) };
        let coef = gamma / new;
        let yq = y.values.map(|v| coef * self.pow_q.apply(f64::from(v)));
        // 1. P += coef * y^q x^q; the new values of the touched entries, 9 per feature.
        let touched = &mut self.touched.0;
        for (f, (sc, out)) in x.iter().zip(touched.chunks_exact_mut(9)).enumerate() {
            let base = (f * k_in + sc.first as usize) * k_out + y0;
            for (r, (&xv, out)) in sc.values.iter().zip(out.chunks_exact_mut(3)).enumerate() {
                let xq = self.pow_q.apply(f64::from(xv));
                let at = base + r * k_out;
                for ((slot, o), &yqk) in self.p[at..at + 3].iter_mut().zip(out).zip(&yq) {
                    *slot += yqk * xq;
                    *o = *slot;
                }
            }
        }
        // 2. Their roots, in one vectorised pass.
        self.root_q.apply_slice(touched);
        // 3. Store R and refresh the touched columns' coherence cache.
        let coherence = !self.weighted.is_empty();
        for (f, (sc, roots)) in x.iter().zip(touched.chunks_exact(9)).enumerate() {
            let at = (f * k_in + sc.first as usize) * k_out;
            let block = &mut self.r[at..at + 3 * k_out];
            for (rc, roots) in block.chunks_exact_mut(k_out).zip(roots.chunks_exact(3)) {
                rc[y0..y0 + 3].copy_from_slice(roots);
            }
            if coherence {
                let wb = &mut self.weighted[at..at + 3 * k_out];
                for (rc, w) in block.chunks_exact(k_out).zip(wb.chunks_exact_mut(k_out)) {
                    refresh_column(rc, w, self.pow_kappa);
                }
            }
        }
        self.set_scale(new);
        if self.scale < self.renorm_below {
            self.renormalise();
        }
    }

    fn set_scale(&mut self, scale: f64) {
        self.scale = scale;
        self.root_scale = scale.powf(1.0 / self.params.q);
    }

    /// Folds `scale` into `P`; `R` and the coherence cache are recomputed so
    /// that they stay pure functions of `P` (a loaded model then matches bit
    /// for bit). O(size), every ~135 updates at gamma 0.4 (the fastest decay
    /// of the grid).
    fn renormalise(&mut self) {
        let s = self.scale;
        self.p.iter_mut().for_each(|v| *v *= s);
        self.scale = 1.0;
        self.rebuild_derived();
    }

    /// `root_scale`, `R` and the coherence cache from `P` and `scale`.
    fn rebuild_derived(&mut self) {
        self.set_scale(self.scale);
        self.r.copy_from_slice(&self.p);
        self.root_q.apply_slice(&mut self.r);
        if self.weighted.is_empty() {
            return;
        }
        let k_out = self.params.k_out;
        for (r, w) in self.r.chunks_exact(k_out).zip(self.weighted.chunks_exact_mut(k_out)) {
            refresh_column(r, w, self.pow_kappa);
        }
    }
}

/// `w = coh^kappa * n` with `n = m / sum(m)` and `coh` the largest sum of
/// three adjacent entries of `n`; a zero column stays zero.
#[inline(always)]
fn refresh_column(m: &[f64], w: &mut [f64], pow_kappa: Power) {
    let mut mass = 0.0;
    for &v in m {
        mass += v;
    }
    // Also catches a NaN mass.
    if mass.is_nan() || mass <= 0.0 {
        w.fill(0.0);
        return;
    }
    let inv = 1.0 / mass;
    let mut window = 0.0;
    for t in m.windows(3) {
        let s = t[0] + t[1] + t[2];
        window = if s > window { s } else { window };
    }
    let f = pow_kappa.apply(window * inv) * inv;
    for (o, &v) in w.iter_mut().zip(m) {
        *o = v * f;
    }
}
