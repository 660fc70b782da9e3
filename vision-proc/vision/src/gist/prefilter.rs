//! Fast prefilter (section 2) in f32. The Gaussian low-pass keeps only
//! about `s1 * 4.3` frequencies per axis, so the column FFTs run only on
//! those columns of the row spectra, and the final row inverses only on the
//! rows that are used. Every step is split over the GIST threads by rows
//! or columns (`split.rs`).

use super::spec::{self, Geometry};
use super::split::{lock, part_range, row_spectra, PaddedRows, RowPadding, RowScratch, Shared};
use super::workers::Pool;
use super::GistParams;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::{Arc, Mutex};

/// Gains below this (relative to 1 at DC) are dropped; their effect on the
/// low-pass images is far below f32 rounding of the result.
const GAIN_EPS: f64 = 1e-9;

pub struct Prefilter {
    n: usize,
    rows: usize,
    cols: usize,
    /// Highest kept frequency per axis.
    kmax: usize,
    /// `gains[c * n + r]`: Gaussian times `1 / n^2`, 0 outside the band.
    gains: Vec<f32>,
    /// Padded-grid index -> image index: rows as a table, columns as runs.
    row_src: Vec<usize>,
    col_pad: RowPadding,
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
    // Scratch.
    img: Vec<f32>,
    o: Vec<f32>,
    /// Spectrum columns `0..=kmax`, column-major (`[c * n + r]`).
    cols_t: Vec<Complex32>,
    /// Row spectra of the distinct image rows (`rows x (kmax+1)`).
    distinct: Vec<Complex32>,
}

impl Prefilter {
    pub fn new(params: &GistParams, geo: &Geometry) -> Self {
        let n = geo.n_pre;
        let s1 = spec::prefilter_sigma(params);
        let kmax = ((s1 * (1.0 / GAIN_EPS).ln().sqrt()).ceil() as usize).min(n / 2);
        let norm = 1.0 / (n * n) as f64;
        let mut gains = vec![0f32; (kmax + 1) * n];
        for c in 0..=kmax {
            for r in 0..n {
                let fy = spec::freq(r, n);
                if fy.unsigned_abs() as usize <= kmax {
                    gains[c * n + r] = (spec::prefilter_gain(c as i64, fy, s1) * norm) as f32;
                }
            }
        }
        let w = spec::PREFILTER_PAD as isize;
        let map =
            |len: usize, margin_len: usize| -> Vec<usize> { (0..n).map(|i| spec::reflect(spec::reflect(i as isize, margin_len) as isize - w, len)).collect() };
        let mut real = RealFftPlanner::<f32>::new();
        let mut cplx = FftPlanner::<f32>::new();
        let r2c = real.plan_fft_forward(n);
        let c2r = real.plan_fft_inverse(n);
        let col_fwd = cplx.plan_fft_forward(n);
        let col_inv = cplx.plan_fft_inverse(n);
        Self {
            n,
            rows: geo.rows,
            cols: geo.cols,
            kmax,
            gains,
            row_src: map(geo.rows, geo.sn),
            col_pad: RowPadding::new(&map(geo.cols, geo.sm)),
            r2c,
            c2r,
            col_fwd,
            col_inv,
            img: vec![0.0; n * n],
            o: vec![0.0; n * n],
            cols_t: vec![Complex32::default(); (kmax + 1) * n],
            distinct: vec![Complex32::default(); geo.rows * (kmax + 1)],
        }
    }

    /// Row length and FFT scratch length that each part's [`RowScratch`] needs.
    pub fn scratch_needs(&self) -> (usize, usize) {
        let fft = [self.r2c.get_scratch_len(), self.c2r.get_scratch_len(), self.col_fwd.get_inplace_scratch_len(), self.col_inv.get_inplace_scratch_len()];
        (self.n, fft.into_iter().max().unwrap_or(0))
    }

    /// `logged` (`ln(I + 1)` of the scaled grey image, `rows x cols`) ->
    /// prefiltered image in `out`, split over the pool (one scratch per part).
    pub fn run(&mut self, logged: &[f32], out: &mut [f32], pool: &mut Pool, scratch: &[Mutex<RowScratch>]) {
        // A worker that dies mid-step may leave its share half done: every
        // step reads only `logged` or what an earlier step wrote, so the
        // whole prefilter is redone (without it).
        while !self.try_run(logged, out, pool, scratch) {}
    }

    fn try_run(&mut self, logged: &[f32], out: &mut [f32], pool: &mut Pool, scratch: &[Mutex<RowScratch>]) -> bool {
        let (n, k1, rows, cols) = (self.n, self.kmax + 1, self.rows, self.cols);
        let Self { gains, row_src, col_pad, r2c, c2r, col_fwd, col_inv, img, o, cols_t, distinct, .. } = self;
        let (r2c, c2r) = (&**r2c, &**c2r);
        let mut ok = true;
        // Padded rows repeat image rows: one row FFT per image row.
        ok &= row_spectra(pool, scratch, PaddedRows { image: logged, cols, padding: col_pad }, r2c, k1, distinct);
        // The padded image, and its row spectra scattered into columns.
        {
            let (img, cols_s, distinct) = (Shared::new(img), Shared::new(cols_t), &*distinct);
            ok &= pool.run(&|part, parts| {
                for r in part_range(n, part, parts) {
                    let sr = row_src[r];
                    let src = &logged[sr * cols..(sr + 1) * cols];
                    // SAFETY: padded row `r` (and element `r` of every column) belongs to this part.
                    let row = unsafe { img.slice(r * n..(r + 1) * n) };
                    col_pad.fill(src, row);
                    for (c, v) in distinct[sr * k1..(sr + 1) * k1].iter().enumerate() {
                        // SAFETY: element `r` of column `c` belongs to this part (row `r` does).
                        unsafe { cols_s.set(c * n + r, *v) };
                    }
                }
            });
        }
        let filter_columns = |cols_s: &Shared<Complex32>, part: usize, parts: usize| {
            let s = &mut *lock(&scratch[part]);
            for c in part_range(k1, part, parts) {
                // SAFETY: column `c` belongs to this part.
                let col = unsafe { cols_s.slice(c * n..(c + 1) * n) };
                col_fwd.process_with_scratch(col, &mut s.fft);
                for (v, &g) in col.iter_mut().zip(&gains[c * n..(c + 1) * n]) {
                    *v *= g;
                }
                col_inv.process_with_scratch(col, &mut s.fft);
            }
        };
        {
            let cols_s = Shared::new(cols_t);
            ok &= pool.run(&|part, parts| filter_columns(&cols_s, part, parts));
            // O = I - lowpass(I) on the whole grid; then the row spectra of O^2.
            let (img, o_s) = (&*img, Shared::new(o));
            ok &= pool.run(&|part, parts| {
                let s = &mut *lock(&scratch[part]);
                for r in part_range(n, part, parts) {
                    // SAFETY: row `r` of `o` and element `r` of every column belong to this part.
                    inverse_row(&cols_s, r, n, k1, c2r, s);
                    // SAFETY: row `r` of `o` belongs to this part.
                    let o = unsafe { o_s.slice(r * n..(r + 1) * n) };
                    for ((ov, &iv), &lv) in o.iter_mut().zip(&img[r * n..(r + 1) * n]).zip(&s.real[..n]) {
                        *ov = iv - lv;
                    }
                    for (v, &ov) in s.real[..n].iter_mut().zip(o.iter()) {
                        *v = ov * ov;
                    }
                    r2c.process_with_scratch(&mut s.real[..n], &mut s.spec[..n / 2 + 1], &mut s.fft).ok();
                    for c in 0..k1 {
                        // SAFETY: element `r` of column `c` belongs to this part (row `r` does).
                        unsafe { cols_s.set(c * n + r, s.spec[c]) };
                    }
                }
            });
            ok &= pool.run(&|part, parts| filter_columns(&cols_s, part, parts));
            let (o, out) = (&*o, Shared::new(out));
            let w = spec::PREFILTER_PAD;
            ok &= pool.run(&|part, parts| {
                let s = &mut *lock(&scratch[part]);
                for r in part_range(rows, part, parts) {
                    // SAFETY: output row `r` belongs to this part; the columns are only read.
                    inverse_row(&cols_s, r + w, n, k1, c2r, s);
                    let o = &o[(r + w) * n + w..(r + w) * n + w + cols];
                    let l = &s.real[w..w + cols];
                    // SAFETY: output row `r` belongs to this part.
                    let dst = unsafe { out.slice(r * cols..(r + 1) * cols) };
                    for ((d, &ov), &lv) in dst.iter_mut().zip(o).zip(l) {
                        *d = ov / (0.2 + lv.abs().sqrt());
                    }
                }
            });
        }
        ok
    }
}

/// Inverse real FFT of padded row `r` of the filtered spectrum (columns
/// `0..k1` of `cols`) into `s.real[..n]`. No other part may write element
/// `r` of those columns meanwhile.
fn inverse_row(cols: &Shared<Complex32>, r: usize, n: usize, k1: usize, c2r: &dyn ComplexToReal<f32>, s: &mut RowScratch) {
    let spec = &mut s.spec[..n / 2 + 1];
    spec.iter_mut().for_each(|v| *v = Complex32::default());
    for (c, v) in spec.iter_mut().enumerate().take(k1) {
        // SAFETY: upheld by the caller.
        *v = unsafe { cols.get(c * n + r) };
    }
    // The spectrum is Hermitian in theory; drop rounding residue so the
    // real inverse accepts it.
    spec[0].im = 0.0;
    if let Some(last) = spec.last_mut() {
        last.im = 0.0;
    }
    c2r.process_with_scratch(spec, &mut s.real[..n], &mut s.fft).ok();
}
