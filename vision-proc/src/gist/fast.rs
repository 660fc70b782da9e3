//! The per-frame GIST path: filter bank, plans and scratch built once per
//! image size; no allocation per frame.
//!
//! Per filter, the response `R = ifft2(F G)` is only needed through the
//! block means of `|R|` over the interior. The filter's band is limited,
//! so (1) only the spectrum bins where `G > eps` are visited; (2) the
//! response is sampled on a grid decimated by `(dr, dc)`: sampling in space
//! is folding the spectrum modulo the smaller grid, which is exact for the
//! samples; the smooth envelope `|R|` between the samples is taken as linear
//! (block means become fixed weighted sums of samples); the decimation is
//! chosen so that the grid holds `oversample` times the band's width;
//! (3) column inverses run only on the non-zero columns, row inverses only
//! on the sample rows that touch the interior.

use super::prefilter::Prefilter;
use super::spec::{self, Geometry};
use super::{GistError, GistParams};
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Accuracy knobs of the fast path; the defaults keep the relative L2 error
/// against the reference near 1e-6 on 500x350 frames: decimation then only
/// applies to narrow bands (see docs/vision.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastOptions {
    /// Filter gains below this are skipped.
    pub gain_eps: f64,
    /// Sample grid size over band width, per axis; `f64::INFINITY` turns
    /// decimation off (full-resolution responses).
    pub oversample: f64,
}

impl Default for FastOptions {
    fn default() -> Self {
        Self { gain_eps: 1e-5, oversample: 4.0 }
    }
}

/// Consecutive spectrum bins of one column (fixed `fx`, rising `fy`) that
/// fold onto consecutive bins of the decimated grid.
#[derive(Debug, Clone, Copy)]
struct ColumnRun {
    /// Start in the full spectrum (column-major, `nr` per column).
    src: usize,
    /// Start in the decimated grid (column-major, `mr` per column).
    dst: usize,
    len: usize,
    gain_at: usize,
}

/// Block-mean weights along one axis: per block, the first sample index and
/// the weights of consecutive samples.
#[derive(Debug, Clone)]
struct AxisWeights {
    first: Vec<usize>,
    weights: Vec<Vec<f32>>,
    /// Sample index range that any block uses.
    lo: usize,
    hi: usize,
}

impl AxisWeights {
    /// Linear interpolation between samples at `d * m`, averaged over the
    /// pixels `offset + edges[b] .. offset + edges[b+1]`. `None` when a needed
    /// sample would wrap past the grid end.
    fn new(edges: &[usize], offset: usize, d: usize, m: usize) -> Option<Self> {
        let blocks = edges.len() - 1;
        let mut first = Vec::with_capacity(blocks);
        let mut weights = Vec::with_capacity(blocks);
        let (mut lo, mut hi) = (usize::MAX, 0);
        for b in 0..blocks {
            let (p0, p1) = (offset + edges[b], offset + edges[b + 1]);
            let s0 = p0 / d;
            let s_last = if (p1 - 1) % d == 0 { (p1 - 1) / d } else { (p1 - 1) / d + 1 };
            if s_last >= m {
                return None;
            }
            let mut w = vec![0f64; s_last - s0 + 1];
            for p in p0..p1 {
                let (s, f) = (p / d, (p % d) as f64 / d as f64);
                w[s - s0] += 1.0 - f;
                if f > 0.0 {
                    w[s + 1 - s0] += f;
                }
            }
            let len = (p1 - p0) as f64;
            first.push(s0);
            weights.push(w.iter().map(|v| (v / len) as f32).collect());
            lo = lo.min(s0);
            hi = hi.max(s_last);
        }
        Some(Self { first, weights, lo, hi })
    }
}

struct FilterPlan {
    mr: usize,
    mc: usize,
    runs: Vec<ColumnRun>,
    gains: Vec<f32>,
    /// Decimated-grid columns that receive bins (sorted, unique).
    live_cols: Vec<usize>,
    row_w: AxisWeights,
    col_w: AxisWeights,
    col_inv: Arc<dyn Fft<f32>>,
    row_inv: Arc<dyn Fft<f32>>,
    /// Relative cost, for splitting filters over threads.
    cost: f64,
}

/// Rows of the decimated grid transformed together (one blocked transpose).
const ROW_BATCH: usize = 8;

/// Per-thread scratch, sized for the largest filter grid.
struct Scratch {
    grid: Vec<Complex32>,
    rows: Vec<Complex32>,
    mag: Vec<f32>,
    /// Column-block sums per sample row: `[(m - lo) * blocks + bc]`.
    row_acc: Vec<f32>,
    fft: Vec<Complex32>,
    /// This thread's results, at their final indices.
    features: Vec<f32>,
}

/// Fast GIST for one image size. Build once, call [`Gist::compute_rgb`] per frame.
pub struct Gist {
    params: GistParams,
    geo: Geometry,
    prefilter: Prefilter,
    filters: Vec<FilterPlan>,
    r2c: Arc<dyn RealToComplex<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    /// Filters per thread (index 0 runs on the calling thread).
    assignment: Vec<Vec<usize>>,
    scratch: Vec<Scratch>,
    // Frame buffers.
    sums: Vec<u16>,
    logged: Vec<f32>,
    pre: Vec<f32>,
    row_real: Vec<f32>,
    row_spec: Vec<Complex32>,
    /// Row spectra of the prefiltered image rows, `rows x (nc/2+1)`.
    distinct: Vec<Complex32>,
    /// Full spectrum, column-major: `[kc * nr + kr]`.
    spectrum: Vec<Complex32>,
    fwd_scratch: Vec<Complex32>,
}

/// Largest divisor `d` of `n` with `n / d >= need`.
fn decimation(n: usize, need: f64) -> usize {
    (1..=n).rev().find(|&d| n % d == 0 && (n / d) as f64 >= need).unwrap_or(1)
}

impl Gist {
    pub fn new(params: &GistParams, rows: usize, cols: usize) -> Result<Self, GistError> {
        Self::with_options(params, rows, cols, FastOptions::default())
    }

    pub fn with_options(params: &GistParams, rows: usize, cols: usize, opts: FastOptions) -> Result<Self, GistError> {
        let geo = Geometry::new(params, rows, cols)?;
        let (nr, nc) = (geo.nr, geo.nc);
        let mut planner = FftPlanner::<f32>::new();
        let er = spec::block_edges(rows, params.blocks);
        let ec = spec::block_edges(cols, params.blocks);
        let norm = 1.0 / (nr * nc) as f64;
        let mut filters = Vec::new();
        for gabor in spec::gabor_bank(params) {
            // Support: per signed fx, the fy range where the gain is kept.
            let mut cols_support: Vec<(i64, i64, i64)> = Vec::new();
            for kc in 0..nc {
                let fx = spec::freq(kc, nc);
                let kept: Vec<i64> = (0..nr)
                    .map(|kr| spec::freq(kr, nr))
                    .filter(|&fy| gabor.gain(fx, fy, nc) >= opts.gain_eps)
                    .collect();
                if let (Some(&a), Some(&b)) = (kept.iter().min(), kept.iter().max()) {
                    cols_support.push((fx, a, b));
                }
            }
            let fx_lo = cols_support.iter().map(|c| c.0).min().unwrap_or(0);
            let fx_hi = cols_support.iter().map(|c| c.0).max().unwrap_or(0);
            let fy_lo = cols_support.iter().map(|c| c.1).min().unwrap_or(0);
            let fy_hi = cols_support.iter().map(|c| c.2).max().unwrap_or(0);
            let width_c = (fx_hi - fx_lo + 1) as f64;
            let width_r = (fy_hi - fy_lo + 1) as f64;
            let pick = |n: usize, width: f64, edges: &[usize], offset: usize| {
                let mut d = decimation(n, opts.oversample * width);
                loop {
                    if let Some(w) = AxisWeights::new(edges, offset, d, n / d) {
                        return (d, w);
                    }
                    d = decimation(n, (n / d + 1) as f64);
                }
            };
            let (dr, row_w) = pick(nr, width_r, &er, geo.top);
            let (dc, col_w) = pick(nc, width_c, &ec, geo.left);
            let (mr, mc) = (nr / dr, nc / dc);
            let mut runs = Vec::new();
            let mut gains = Vec::new();
            let mut live_cols = Vec::new();
            for &(fx, a, b) in &cols_support {
                let src_col = fx.rem_euclid(nc as i64) as usize;
                let dst_col = fx.rem_euclid(mc as i64) as usize;
                // Split where the source or destination index wraps, so
                // each run is two plain slices.
                let mut fy = a;
                while fy <= b {
                    let src_row = fy.rem_euclid(nr as i64) as usize;
                    let dst_row = fy.rem_euclid(mr as i64) as usize;
                    let len = ((b - fy + 1) as usize).min(nr - src_row).min(mr - dst_row);
                    runs.push(ColumnRun { src: src_col * nr + src_row, dst: dst_col * mr + dst_row, len, gain_at: gains.len() });
                    gains.extend((fy..fy + len as i64).map(|y| (gabor.gain(fx, y, nc) * norm) as f32));
                    fy += len as i64;
                }
                live_cols.push(dst_col);
            }
            live_cols.sort_unstable();
            live_cols.dedup();
            let n_rows = (row_w.hi - row_w.lo + 1) as f64;
            let cost = gains.len() as f64
                + live_cols.len() as f64 * (mr as f64) * (mr as f64).log2()
                + n_rows * (mc as f64) * (mc as f64).log2();
            filters.push(FilterPlan {
                mr,
                mc,
                runs,
                gains,
                live_cols,
                row_w,
                col_w,
                col_inv: planner.plan_fft_inverse(mr),
                row_inv: planner.plan_fft_inverse(mc),
                cost,
            });
        }
        let r2c = RealFftPlanner::<f32>::new().plan_fft_forward(nc);
        let col_fwd = planner.plan_fft_forward(nr);
        let fwd_scratch = vec![Complex32::default(); r2c.get_scratch_len().max(col_fwd.get_inplace_scratch_len())];
        let mut gist = Self {
            params: params.clone(),
            geo,
            prefilter: Prefilter::new(params, &geo),
            filters,
            r2c,
            col_fwd,
            assignment: Vec::new(),
            scratch: Vec::new(),
            sums: vec![0; rows * cols],
            logged: vec![0.0; rows * cols],
            pre: vec![0.0; rows * cols],
            row_real: vec![0.0; nc],
            row_spec: vec![Complex32::default(); nc / 2 + 1],
            distinct: vec![Complex32::default(); rows * (nc / 2 + 1)],
            spectrum: vec![Complex32::default(); nr * nc],
            fwd_scratch,
        };
        gist.set_threads(1);
        Ok(gist)
    }

    /// Splits the filters over `n` threads (the caller's thread included).
    pub fn with_threads(mut self, n: usize) -> Self {
        self.set_threads(n);
        self
    }

    pub fn set_threads(&mut self, n: usize) {
        let n = n.clamp(1, self.filters.len().max(1));
        // Longest first onto the least loaded thread.
        let mut order: Vec<usize> = (0..self.filters.len()).collect();
        order.sort_by(|&a, &b| self.filters[b].cost.total_cmp(&self.filters[a].cost));
        let mut load = vec![0.0f64; n];
        let mut assignment = vec![Vec::new(); n];
        for k in order {
            let t = (0..n).min_by(|&a, &b| load[a].total_cmp(&load[b])).unwrap_or(0);
            load[t] += self.filters[k].cost;
            assignment[t].push(k);
        }
        let grid = self.filters.iter().map(|f| f.mr * f.mc).max().unwrap_or(0);
        let row = self.filters.iter().map(|f| f.mc).max().unwrap_or(0);
        let acc = self.filters.iter().map(|f| f.row_w.hi - f.row_w.lo + 1).max().unwrap_or(0);
        let fft = self
            .filters
            .iter()
            .map(|f| f.col_inv.get_inplace_scratch_len().max(f.row_inv.get_inplace_scratch_len()))
            .max()
            .unwrap_or(0);
        let nf = self.params.n_features();
        let blocks = self.params.blocks;
        self.scratch = (0..n)
            .map(|_| Scratch {
                grid: vec![Complex32::default(); grid],
                rows: vec![Complex32::default(); ROW_BATCH * row],
                mag: vec![0.0; ROW_BATCH * row],
                row_acc: vec![0.0; acc * blocks],
                fft: vec![Complex32::default(); fft],
                features: vec![0.0; nf],
            })
            .collect();
        self.assignment = assignment;
    }

    pub fn threads(&self) -> usize {
        self.assignment.len()
    }

    pub fn n_features(&self) -> usize {
        self.params.n_features()
    }

    pub fn rows(&self) -> usize {
        self.geo.rows
    }

    pub fn cols(&self) -> usize {
        self.geo.cols
    }

    pub fn params(&self) -> &GistParams {
        &self.params
    }

    /// The descriptor of one RGB frame (`rows * cols * 3` bytes, row-major)
    /// into `out` (`n_features()` entries). A constant frame gives all zeros.
    pub fn compute_rgb(&mut self, rgb: &[u8], out: &mut [f32]) -> Result<(), GistError> {
        let (rows, cols) = (self.geo.rows, self.geo.cols);
        if rgb.len() != rows * cols * 3 {
            return Err(GistError::InputSize { expected: rows * cols * 3, got: rgb.len() });
        }
        if out.len() != self.n_features() {
            return Err(GistError::OutputSize { expected: self.n_features(), got: out.len() });
        }
        self.log_grey(rgb);
        self.prefilter.run(&self.logged, &mut self.pre);
        self.forward();
        let (filters, spectrum, blocks) = (&self.filters, &self.spectrum, self.params.blocks);
        let (first, rest) = self.scratch.split_at_mut(1);
        let assignment = &self.assignment;
        std::thread::scope(|scope| {
            for (t, scratch) in rest.iter_mut().enumerate() {
                let mine = &assignment[t + 1];
                scope.spawn(move || {
                    for &k in mine {
                        run_filter(&filters[k], k, spectrum, blocks, scratch);
                    }
                });
            }
            for &k in &assignment[0] {
                run_filter(&filters[k], k, spectrum, blocks, &mut first[0]);
            }
        });
        let per = blocks * blocks;
        for (t, ks) in self.assignment.iter().enumerate() {
            for &k in ks {
                out[k * per..(k + 1) * per].copy_from_slice(&self.scratch[t].features[k * per..(k + 1) * per]);
            }
        }
        Ok(())
    }

    /// `ln(I + 1)` of the scaled grey image. `I` only takes the 766 values
    /// of `R + G + B`, so the logarithm is a table look-up.
    fn log_grey(&mut self, rgb: &[u8]) {
        let (mut lo, mut hi) = (u16::MAX, 0u16);
        for (s, px) in self.sums.iter_mut().zip(rgb.chunks_exact(3)) {
            *s = px[0] as u16 + px[1] as u16 + px[2] as u16;
            lo = lo.min(*s);
            hi = hi.max(*s);
        }
        let mut table = [0f32; 766];
        if hi > lo {
            let k = 255.0 / (hi - lo) as f64;
            for (s, t) in table.iter_mut().enumerate().skip(lo as usize).take((hi - lo) as usize + 1) {
                *t = ((s - lo as usize) as f64 * k + 1.0).ln() as f32;
            }
        }
        for (v, &s) in self.logged.iter_mut().zip(&self.sums) {
            *v = table[s as usize];
        }
    }

    /// `F = fft2(padded prefiltered image)`, full spectrum, column-major.
    fn forward(&mut self) {
        let geo = &self.geo;
        let (nr, nc, rows, cols) = (geo.nr, geo.nc, geo.rows, geo.cols);
        let half = nc / 2 + 1;
        // Padded rows repeat image rows: one real FFT per image row.
        for r in 0..rows {
            let src = &self.pre[r * cols..(r + 1) * cols];
            for (c, v) in self.row_real.iter_mut().enumerate() {
                *v = src[spec::reflect(c as isize - geo.left as isize, cols)];
            }
            self.r2c.process_with_scratch(&mut self.row_real, &mut self.row_spec, &mut self.fwd_scratch).ok();
            self.distinct[r * half..(r + 1) * half].copy_from_slice(&self.row_spec);
        }
        for r0 in (0..nr).step_by(ROW_BATCH) {
            let r1 = (r0 + ROW_BATCH).min(nr);
            for c in 0..half {
                for r in r0..r1 {
                    let sr = spec::reflect(r as isize - geo.top as isize, rows);
                    self.spectrum[c * nr + r] = self.distinct[sr * half + c];
                }
            }
        }
        self.col_fwd.process_with_scratch(&mut self.spectrum[..half * nr], &mut self.fwd_scratch);
        // Negative column frequencies by Hermitian symmetry.
        let (pos, neg) = self.spectrum.split_at_mut(half * nr);
        for c in half..nc {
            let mirror = &pos[(nc - c) * nr..(nc - c + 1) * nr];
            let dst = &mut neg[(c - half) * nr..(c - half + 1) * nr];
            dst[0] = mirror[0].conj();
            for r in 1..nr {
                dst[r] = mirror[nr - r].conj();
            }
        }
    }
}

/// Block means of `|R|` for filter `k` into `scratch.features`.
fn run_filter(f: &FilterPlan, k: usize, spectrum: &[Complex32], blocks: usize, s: &mut Scratch) {
    let (mr, mc) = (f.mr, f.mc);
    let grid = &mut s.grid[..mr * mc];
    // Fold the filtered spectrum onto the decimated grid (column-major).
    for run in &f.runs {
        let src = &spectrum[run.src..run.src + run.len];
        let dst = &mut grid[run.dst..run.dst + run.len];
        let gains = &f.gains[run.gain_at..run.gain_at + run.len];
        for ((d, s), &g) in dst.iter_mut().zip(src).zip(gains) {
            *d += *s * g;
        }
    }
    for &c in &f.live_cols {
        f.col_inv.process_with_scratch(&mut grid[c * mr..(c + 1) * mr], &mut s.fft);
    }
    let (rw, cw) = (&f.row_w, &f.col_w);
    let n_lo = cw.lo;
    let n_len = cw.hi - cw.lo + 1;
    for m0 in (rw.lo..=rw.hi).step_by(ROW_BATCH) {
        let m1 = (m0 + ROW_BATCH).min(rw.hi + 1);
        let batch = m1 - m0;
        let rows = &mut s.rows[..batch * mc];
        rows.iter_mut().for_each(|v| *v = Complex32::default());
        for &c in &f.live_cols {
            let col = &grid[c * mr + m0..c * mr + m1];
            for (j, v) in col.iter().enumerate() {
                rows[j * mc + c] = *v;
            }
        }
        f.row_inv.process_with_scratch(rows, &mut s.fft);
        for j in 0..batch {
            let mag = &mut s.mag[..n_len];
            for (m, v) in mag.iter_mut().zip(&rows[j * mc + n_lo..j * mc + n_lo + n_len]) {
                *m = (v.re * v.re + v.im * v.im).sqrt();
            }
            let acc = &mut s.row_acc[(m0 + j - rw.lo) * blocks..(m0 + j - rw.lo + 1) * blocks];
            for (bc, a) in acc.iter_mut().enumerate() {
                let w = &cw.weights[bc];
                let start = cw.first[bc] - n_lo;
                *a = w.iter().zip(&mag[start..start + w.len()]).map(|(w, m)| w * m).sum();
            }
        }
    }
    let out = &mut s.features[k * blocks * blocks..(k + 1) * blocks * blocks];
    for br in 0..blocks {
        let w = &rw.weights[br];
        let start = rw.first[br] - rw.lo;
        for bc in 0..blocks {
            let v: f32 = w.iter().enumerate().map(|(i, w)| w * s.row_acc[(start + i) * blocks + bc]).sum();
            out[spec::feature_index(0, bc, br, blocks)] = v;
        }
    }
    // Leave the grid zero for the next filter.
    for &c in &f.live_cols {
        grid[c * mr..(c + 1) * mr].iter_mut().for_each(|v| *v = Complex32::default());
    }
}
