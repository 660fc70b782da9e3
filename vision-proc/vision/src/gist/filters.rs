//! Per-filter plans of the fast path and their evaluation.
//!
//! A filter's response `R = ifft2(F G)` is only needed through the block
//! means of `|R|` over the interior, and `G` is negligible outside a small
//! part of the spectrum. Per filter: (1) only bins with `G >= gain_eps` are
//! visited (precomputed runs, gains include the inverse-FFT normalisation);
//! (2) `R` is sampled on an `m1 x m2` grid (sizes with factors 2, 3, 5 only,
//! not necessarily divisors of the padded size): sampling at spacing `n/m`
//! is folding the spectrum modulo `m`, exact for the samples; the grid holds
//! `oversample` times the width of the band where `G >= band_eps`, and is
//! the full size when that would save little; (3) between samples `|R|` is
//! cubic-interpolated (Keys), so each block mean is a fixed separable weighted sum of
//! samples (exact indicator weights at full size); (4) the first 1-D pass
//! runs only on the grid columns that received bins, the second only on
//! the sample rows that touch the interior; each filter runs row-first or
//! column-first, whichever is cheaper (the spectrum is kept in both layouts).

use super::simd::{avx2_dispatch, dot, four_columns_to_rows};
use super::spec::{self, Gabor};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Accuracy knobs of the fast path (defaults: see docs/vision.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastOptions {
    /// Filter gains below this are skipped.
    pub gain_eps: f64,
    /// Gain level that delimits the band used to size the sample grid.
    pub band_eps: f64,
    /// Sample grid size over that band's width, per axis; `f64::INFINITY`
    /// turns decimation off (full-resolution responses).
    pub oversample: f64,
}

impl Default for FastOptions {
    fn default() -> Self {
        Self { gain_eps: 1e-4, band_eps: 1e-2, oversample: 3.5 }
    }
}

/// A decimated grid larger than this fraction of the full size saves too
/// little to be worth its interpolation error: use the full size.
const FULL_SIZE_FRACTION: f64 = 0.8;

/// Rows of the sample grid transformed together (one blocked transpose).
const ROW_BATCH: usize = 8;

/// One axis of the filtering problem.
pub(super) struct Axis {
    /// Padded (FFT) size.
    pub n: usize,
    /// First interior pixel.
    pub offset: usize,
    /// Block edges inside the interior.
    pub edges: Vec<usize>,
}

/// Consecutive spectrum bins of one column that fold onto consecutive bins
/// of the sample grid.
#[derive(Debug, Clone, Copy)]
struct ColumnRun {
    /// Start in the full spectrum (column-major, `n1` per column).
    src: usize,
    /// Start in the sample grid (column-major, `m1` per column).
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
    /// Cubic (Keys, a = -1/2) interpolation between samples at
    /// `j * n / m`, averaged over each block's pixels; a pixel on a sample
    /// takes it as is (so the full-size grid gives exact block means).
    /// `None` when a needed sample would wrap past either grid end.
    fn new(axis: &Axis, m: usize) -> Option<Self> {
        let step = axis.n as f64 / m as f64;
        let blocks = axis.edges.len() - 1;
        let (mut first, mut weights) = (Vec::with_capacity(blocks), Vec::with_capacity(blocks));
        let (mut lo, mut hi) = (usize::MAX, 0);
        for b in 0..blocks {
            let (p0, p1) = (axis.offset + axis.edges[b], axis.offset + axis.edges[b + 1]);
            // (sample index, weight) of every tap of every pixel.
            let mut taps: Vec<(i64, f64)> = Vec::new();
            for p in p0..p1 {
                let t = p as f64 / step;
                let j = t.round();
                if (t - j).abs() < 1e-9 {
                    taps.push((j as i64, 1.0));
                    continue;
                }
                let j = t.floor();
                let f = t - j;
                let j = j as i64;
                let (f2, f3) = (f * f, f * f * f);
                taps.push((j - 1, 0.5 * (-f3 + 2.0 * f2 - f)));
                taps.push((j, 0.5 * (3.0 * f3 - 5.0 * f2 + 2.0)));
                taps.push((j + 1, 0.5 * (-3.0 * f3 + 4.0 * f2 + f)));
                taps.push((j + 2, 0.5 * (f3 - f2)));
            }
            let j0 = taps.iter().map(|t| t.0).min()?;
            let j1 = taps.iter().map(|t| t.0).max()?;
            if j0 < 0 || j1 >= m as i64 {
                return None;
            }
            let (j0, j1) = (j0 as usize, j1 as usize);
            let mut w = vec![0f64; j1 - j0 + 1];
            for &(j, v) in &taps {
                w[j as usize - j0] += v;
            }
            let len = (p1 - p0) as f64;
            first.push(j0);
            weights.push(w.iter().map(|v| (v / len) as f32).collect());
            lo = lo.min(j0);
            hi = hi.max(j1);
        }
        Some(Self { first, weights, lo, hi })
    }
}

/// The runs and clear ranges of one live grid column, as index ranges
/// into `FilterPlan::runs` and `FilterPlan::clear`.
#[derive(Debug, Clone)]
struct LiveColumn {
    runs: std::ops::Range<usize>,
    clear: std::ops::Range<usize>,
}

pub(super) struct FilterPlan {
    /// Row-first: axis 1 is the image's columns and the spectrum is read
    /// row-major.
    pub transposed: bool,
    /// Padded size of axis 1 (the length of a line of the spectrum layout).
    n1: usize,
    m1: usize,
    m2: usize,
    runs: Vec<ColumnRun>,
    gains: Vec<f32>,
    /// Grid columns that receive bins (sorted, unique).
    live: Vec<usize>,
    /// Per entry of `live`: its runs and its `clear` ranges, so a
    /// column is cleared, folded and transformed while it is in L1.
    /// `runs` is ordered by grid column, keeping the order of the runs
    /// within one column (so the sums of a folded cell are the same).
    columns: Vec<LiveColumn>,
    /// The grid ranges to clear before the fold: with `folds`, the whole
    /// live columns (bins are summed into them); without, only the parts of
    /// the live columns that no run writes (each cell gets one bin, which
    /// is stored, not added). Nothing else of the grid is ever read, so
    /// what a previous filter left there does not matter.
    clear: Vec<(usize, usize)>,
    /// Whether two bins land on one grid cell (a decimated grid).
    folds: bool,
    /// The other grid columns, as ranges `a..b`.
    dead: Vec<(usize, usize)>,
    w1: AxisWeights,
    w2: AxisWeights,
    inv1: Arc<dyn Fft<f32>>,
    inv2: Arc<dyn Fft<f32>>,
    /// Relative cost, for choosing the pass order and splitting over threads.
    pub cost: f64,
}

/// Sample-grid size for `n` pixels that holds `need` samples.
fn grid_size(n: usize, need: f64) -> usize {
    if !need.is_finite() || need >= FULL_SIZE_FRACTION * n as f64 {
        return n;
    }
    let m = spec::smooth(need.ceil().max(2.0) as usize);
    if m as f64 > FULL_SIZE_FRACTION * n as f64 {
        n
    } else {
        m
    }
}

/// Smallest workable grid of at least `need` samples and its weights.
fn pick_grid(axis: &Axis, need: f64) -> (usize, AxisWeights) {
    let mut m = grid_size(axis.n, need);
    loop {
        if let Some(w) = AxisWeights::new(axis, m) {
            return (m, w);
        }
        m = grid_size(axis.n, (m + 1) as f64);
    }
}

/// The ranges of `0..n` not in the sorted, unique `live`.
fn complement(live: &[usize], n: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut next = 0;
    for &c in live.iter().chain(std::iter::once(&n)) {
        if c > next {
            out.push((next, c));
        }
        next = c + 1;
    }
    out
}

fn fft_cost(m: usize) -> f64 {
    m as f64 * (m as f64).log2().max(1.0)
}

/// Gains of one filter on the full `nr x nc` grid, row-major.
pub(super) fn gain_table(gabor: &Gabor, nr: usize, nc: usize) -> Vec<f64> {
    let mut t = Vec::with_capacity(nr * nc);
    for kr in 0..nr {
        let fy = spec::freq(kr, nr);
        for kc in 0..nc {
            t.push(gabor.gain(spec::freq(kc, nc), fy, nc));
        }
    }
    t
}

impl FilterPlan {
    /// Plan for axes `a1` (first pass, contiguous in the spectrum layout)
    /// and `a2`; `gain(k1, k2)` looks up the filter at those bin indices.
    pub fn new(a1: &Axis, a2: &Axis, transposed: bool, gain: impl Fn(usize, usize) -> f64, opts: &FastOptions, planner: &mut FftPlanner<f32>) -> Self {
        let (n1, n2) = (a1.n, a2.n);
        let norm = 1.0 / (n1 * n2) as f64;
        let mut support = Vec::new();
        let (mut b1, mut b2) = ((i64::MAX, i64::MIN), (i64::MAX, i64::MIN));
        for k2 in 0..n2 {
            let f2 = spec::freq(k2, n2);
            let (mut lo, mut hi) = (i64::MAX, i64::MIN);
            for k1 in 0..n1 {
                let g = gain(k1, k2);
                if g >= opts.gain_eps {
                    let f1 = spec::freq(k1, n1);
                    lo = lo.min(f1);
                    hi = hi.max(f1);
                    if g >= opts.band_eps {
                        b1 = (b1.0.min(f1), b1.1.max(f1));
                        b2 = (b2.0.min(f2), b2.1.max(f2));
                    }
                }
            }
            if lo <= hi {
                support.push((f2, lo, hi));
            }
        }
        let width = |b: (i64, i64)| if b.0 <= b.1 { (b.1 - b.0 + 1) as f64 } else { 1.0 };
        let (m1, w1) = pick_grid(a1, opts.oversample * width(b1));
        let (m2, w2) = pick_grid(a2, opts.oversample * width(b2));
        let (mut runs, mut gains, mut live) = (Vec::new(), Vec::new(), Vec::new());
        for &(f2, a, b) in &support {
            let k2 = f2.rem_euclid(n2 as i64) as usize;
            let dst_col = f2.rem_euclid(m2 as i64) as usize;
            // Split where the source or destination index wraps, so each
            // run is two plain slices.
            let mut f1 = a;
            while f1 <= b {
                let src_row = f1.rem_euclid(n1 as i64) as usize;
                let dst_row = f1.rem_euclid(m1 as i64) as usize;
                let len = ((b - f1 + 1) as usize).min(n1 - src_row).min(m1 - dst_row);
                runs.push(ColumnRun { src: k2 * n1 + src_row, dst: dst_col * m1 + dst_row, len, gain_at: gains.len() });
                gains.extend((src_row..src_row + len).map(|k1| (gain(k1, k2) * norm) as f32));
                f1 += len as i64;
            }
            live.push(dst_col);
        }
        live.sort_unstable();
        live.dedup();
        // Stable: the runs of one column keep their order.
        runs.sort_by_key(|r| r.dst / m1);
        let mut written: Vec<(usize, usize)> = runs.iter().map(|r| (r.dst, r.dst + r.len)).collect();
        written.sort_unstable();
        let folds = written.windows(2).any(|w| w[1].0 < w[0].1);
        let clear = if folds {
            live.iter().map(|&c| (c * m1, (c + 1) * m1)).collect()
        } else {
            let mut gaps = Vec::new();
            for &c in &live {
                let mut next = c * m1;
                for &(a, b) in written.iter().filter(|w| w.0 >= c * m1 && w.1 <= (c + 1) * m1) {
                    if a > next {
                        gaps.push((next, a));
                    }
                    next = b;
                }
                if next < (c + 1) * m1 {
                    gaps.push((next, (c + 1) * m1));
                }
            }
            gaps
        };
        // Both lists are ordered by grid column: each column's share is the
        // range up to the first entry of a later column.
        let mut columns = Vec::with_capacity(live.len());
        let (mut run_at, mut clear_at) = (0, 0);
        for &c in &live {
            let run_end = runs.partition_point(|r| r.dst / m1 <= c);
            let clear_end = clear.partition_point(|r| r.0 / m1 <= c);
            columns.push(LiveColumn { runs: run_at..run_end, clear: clear_at..clear_end });
            (run_at, clear_at) = (run_end, clear_end);
        }
        let dead = complement(&live, m2);
        let n_rows = (w1.hi - w1.lo + 1) as f64;
        let n_out = (w2.hi - w2.lo + 1) as f64;
        let cost = 2.0 * gains.len() as f64 + live.len() as f64 * fft_cost(m1) + n_rows * (fft_cost(m2) + 2.0 * m2 as f64 + 3.0 * n_out);
        Self {
            transposed,
            n1,
            m1,
            m2,
            runs,
            gains,
            live,
            columns,
            clear,
            folds,
            dead,
            w1,
            w2,
            inv1: planner.plan_fft_inverse(m1),
            inv2: planner.plan_fft_inverse(m2),
            cost,
        }
    }

    /// The lines of its spectrum layout (columns, or rows when
    /// `transposed`) that the plan reads, in no particular order.
    pub fn spectrum_lines(&self) -> impl Iterator<Item = usize> + '_ {
        self.runs.iter().map(|r| r.src / self.n1)
    }

    fn grid_len(&self) -> usize {
        self.m1 * self.m2
    }

    /// The 1-D inverse FFTs one frame runs for this filter, as
    /// `(length, count)` per pass.
    pub fn inverse_transforms(&self) -> [(usize, usize); 2] {
        [(self.m1, self.live.len()), (self.m2, self.w1.hi - self.w1.lo + 1)]
    }
}

/// Per-thread scratch, sized for the largest filter grid.
pub(super) struct Scratch {
    grid: Vec<Complex32>,
    rows: Vec<Complex32>,
    mag: Vec<f32>,
    /// Axis-2 block sums per sample row: `[(j - lo) * blocks + b2]`.
    row_acc: Vec<f32>,
    fft: Vec<Complex32>,
}

impl Scratch {
    pub fn new(filters: &[FilterPlan], blocks: usize) -> Self {
        let max = |f: &dyn Fn(&FilterPlan) -> usize| filters.iter().map(f).max().unwrap_or(0);
        let fft = max(&|f| f.inv1.get_inplace_scratch_len().max(f.inv2.get_inplace_scratch_len()));
        Self {
            grid: vec![Complex32::default(); max(&|f| f.grid_len())],
            rows: vec![Complex32::default(); ROW_BATCH * max(&|f| f.m2)],
            mag: vec![0.0; max(&|f| f.m2)],
            row_acc: vec![0.0; blocks * max(&|f| f.w1.hi - f.w1.lo + 1)],
            fft: vec![Complex32::default(); fft],
        }
    }
}

/// Copies rows `j0 .. j0 + batch` of the live columns of the column-major
/// grid into the row-major `rows`, four adjacent live columns at a time
/// where they are adjacent.
#[inline(always)]
fn gather_rows(grid: &[Complex32], rows: &mut [Complex32], live: &[usize], m1: usize, m2: usize, j0: usize, batch: usize) {
    let mut i = 0;
    while i < live.len() {
        let c = live[i];
        if i + 3 < live.len() && live[i + 3] == c + 3 {
            let tile = std::array::from_fn(|k| &grid[(c + k) * m1 + j0..(c + k) * m1 + j0 + batch]);
            four_columns_to_rows(tile, batch, &mut rows[c..], m2);
            i += 4;
        } else {
            for (j, v) in grid[c * m1 + j0..c * m1 + j0 + batch].iter().enumerate() {
                rows[j * m2 + c] = *v;
            }
            i += 1;
        }
    }
}

avx2_dispatch! {
/// Block means of `|R|` for filter `k` into `out[k * blocks^2 ..]`.
/// `spectrum` is the full spectrum in the plan's layout.
pub(super) fn run_filter(f: &FilterPlan, k: usize, spectrum: &[Complex32], blocks: usize, s: &mut Scratch, out: &mut [f32]) {
    let (m1, m2) = (f.m1, f.m2);
    let grid = &mut s.grid[..m1 * m2];
    // Per live column: clear, fold the filtered spectrum onto the sample
    // grid (column-major), first inverse pass.
    for (lc, &c) in f.columns.iter().zip(&f.live) {
        for &(a, b) in &f.clear[lc.clear.clone()] {
            grid[a..b].iter_mut().for_each(|v| *v = Complex32::default());
        }
        for run in &f.runs[lc.runs.clone()] {
            let src = &spectrum[run.src..run.src + run.len];
            let dst = &mut grid[run.dst..run.dst + run.len];
            let gains = &f.gains[run.gain_at..run.gain_at + run.len];
            if f.folds {
                for ((d, s), &g) in dst.iter_mut().zip(src).zip(gains) {
                    d.re += s.re * g;
                    d.im += s.im * g;
                }
            } else {
                for ((d, s), &g) in dst.iter_mut().zip(src).zip(gains) {
                    *d = Complex32::new(s.re * g, s.im * g);
                }
            }
        }
        f.inv1.process_with_scratch(&mut grid[c * m1..(c + 1) * m1], &mut s.fft);
    }
    let (w1, w2) = (&f.w1, &f.w2);
    let (n_lo, n_len) = (w2.lo, w2.hi - w2.lo + 1);
    for j0 in (w1.lo..=w1.hi).step_by(ROW_BATCH) {
        let j1 = (j0 + ROW_BATCH).min(w1.hi + 1);
        let batch = j1 - j0;
        let rows = &mut s.rows[..batch * m2];
        // Only columns that get no bins need clearing: live ones are overwritten.
        for row in rows.chunks_exact_mut(m2) {
            for &(a, b) in &f.dead {
                row[a..b].iter_mut().for_each(|v| *v = Complex32::default());
            }
        }
        gather_rows(grid, rows, &f.live, m1, m2, j0, batch);
        f.inv2.process_with_scratch(rows, &mut s.fft);
        for j in 0..batch {
            let mag = &mut s.mag[..n_len];
            for (m, v) in mag.iter_mut().zip(&rows[j * m2 + n_lo..j * m2 + n_lo + n_len]) {
                *m = (v.re * v.re + v.im * v.im).sqrt();
            }
            let acc = &mut s.row_acc[(j0 + j - w1.lo) * blocks..(j0 + j - w1.lo + 1) * blocks];
            for (b2, a) in acc.iter_mut().enumerate() {
                let start = w2.first[b2] - n_lo;
                *a = dot(&w2.weights[b2], &mag[start..]);
            }
        }
    }
    let out = &mut out[k * blocks * blocks..(k + 1) * blocks * blocks];
    for b1 in 0..blocks {
        let w = &w1.weights[b1];
        let start = w1.first[b1] - w1.lo;
        for b2 in 0..blocks {
            let v: f32 = w.iter().enumerate().map(|(i, w)| w * s.row_acc[(start + i) * blocks + b2]).sum();
            // Output order: column block major, row block fastest.
            let (br, bc) = if f.transposed { (b2, b1) } else { (b1, b2) };
            out[spec::feature_index(0, bc, br, blocks)] = v;
        }
    }
}
}

#[cfg(test)]
mod tests {
    use super::complement;

    #[test]
    fn complement_lists_the_gaps() {
        assert_eq!(complement(&[0, 1, 4, 7], 8), vec![(2, 4), (5, 7)]);
        assert_eq!(complement(&[], 3), vec![(0, 3)]);
        assert_eq!(complement(&[0, 1, 2], 3), vec![]);
    }
}
