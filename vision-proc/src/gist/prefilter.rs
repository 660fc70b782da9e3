//! Fast prefilter (section 2) in f32. The Gaussian low-pass keeps only
//! about `s1 * 4.3` frequencies per axis, so the column FFTs run only on
//! those columns of the row spectra, and the final row inverses only on the
//! rows that are used.

use super::spec::{self, Geometry};
use super::GistParams;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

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
    /// Padded-grid index -> image index, per axis.
    row_src: Vec<usize>,
    col_src: Vec<usize>,
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
    // Scratch.
    img: Vec<f32>,
    o: Vec<f32>,
    /// Spectrum columns `0..=kmax`, column-major (`[c * n + r]`).
    cols_t: Vec<Complex32>,
    row_real: Vec<f32>,
    row_spec: Vec<Complex32>,
    /// Row spectra of the distinct image rows (`rows x (kmax+1)`).
    distinct: Vec<Complex32>,
    scratch_real: Vec<Complex32>,
    scratch_cplx: Vec<Complex32>,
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
        let map = |len: usize, margin_len: usize| -> Vec<usize> {
            (0..n).map(|i| spec::reflect(spec::reflect(i as isize, margin_len) as isize - w, len)).collect()
        };
        let mut real = RealFftPlanner::<f32>::new();
        let mut cplx = FftPlanner::<f32>::new();
        let r2c = real.plan_fft_forward(n);
        let c2r = real.plan_fft_inverse(n);
        let col_fwd = cplx.plan_fft_forward(n);
        let col_inv = cplx.plan_fft_inverse(n);
        let scratch_real = vec![Complex32::default(); r2c.get_scratch_len().max(c2r.get_scratch_len())];
        let scratch_cplx =
            vec![Complex32::default(); col_fwd.get_inplace_scratch_len().max(col_inv.get_inplace_scratch_len())];
        Self {
            n,
            rows: geo.rows,
            cols: geo.cols,
            kmax,
            gains,
            row_src: map(geo.rows, geo.sn),
            col_src: map(geo.cols, geo.sm),
            r2c,
            c2r,
            col_fwd,
            col_inv,
            img: vec![0.0; n * n],
            o: vec![0.0; n * n],
            cols_t: vec![Complex32::default(); (kmax + 1) * n],
            row_real: vec![0.0; n],
            row_spec: vec![Complex32::default(); n / 2 + 1],
            distinct: vec![Complex32::default(); geo.rows * (kmax + 1)],
            scratch_real,
            scratch_cplx,
        }
    }

    /// `logged` (`ln(I + 1)` of the scaled grey image, `rows x cols`) ->
    /// prefiltered image in `out`.
    pub fn run(&mut self, logged: &[f32], out: &mut [f32]) {
        let (n, k1) = (self.n, self.kmax + 1);
        // Padded image. Padded rows repeat image rows, so the row FFTs
        // are computed once per image row and scattered.
        for (sr, dst) in self.distinct.chunks_exact_mut(k1).enumerate() {
            let src = &logged[sr * self.cols..(sr + 1) * self.cols];
            for (v, &c) in self.row_real.iter_mut().zip(&self.col_src) {
                *v = src[c];
            }
            self.r2c.process_with_scratch(&mut self.row_real, &mut self.row_spec, &mut self.scratch_real).ok();
            dst.copy_from_slice(&self.row_spec[..k1]);
        }
        for (r, &sr) in self.row_src.iter().enumerate() {
            let src = &logged[sr * self.cols..(sr + 1) * self.cols];
            let row = &mut self.img[r * n..(r + 1) * n];
            for (v, &c) in row.iter_mut().zip(&self.col_src) {
                *v = src[c];
            }
            let spec_row = &self.distinct[sr * k1..(sr + 1) * k1];
            for (c, v) in spec_row.iter().enumerate() {
                self.cols_t[c * n + r] = *v;
            }
        }
        self.filter_columns();
        // O = I - lowpass(I) on the whole grid; O^2 row spectra.
        for r in 0..n {
            self.inverse_row(r);
            let (img, o) = (&self.img[r * n..(r + 1) * n], &mut self.o[r * n..(r + 1) * n]);
            for ((ov, &iv), &lv) in o.iter_mut().zip(img).zip(&self.row_real) {
                *ov = iv - lv;
            }
        }
        for r in 0..n {
            for (v, &ov) in self.row_real.iter_mut().zip(&self.o[r * n..(r + 1) * n]) {
                *v = ov * ov;
            }
            self.r2c.process_with_scratch(&mut self.row_real, &mut self.row_spec, &mut self.scratch_real).ok();
            for c in 0..k1 {
                self.cols_t[c * n + r] = self.row_spec[c];
            }
        }
        self.filter_columns();
        let w = spec::PREFILTER_PAD;
        for r in 0..self.rows {
            self.inverse_row(r + w);
            let o = &self.o[(r + w) * n + w..(r + w) * n + w + self.cols];
            let l = &self.row_real[w..w + self.cols];
            for ((dst, &ov), &lv) in out[r * self.cols..(r + 1) * self.cols].iter_mut().zip(o).zip(l) {
                *dst = ov / (0.2 + lv.abs().sqrt());
            }
        }
    }

    /// Column FFT, Gaussian, inverse column FFT on the kept columns.
    fn filter_columns(&mut self) {
        let n = self.n;
        self.col_fwd.process_with_scratch(&mut self.cols_t, &mut self.scratch_cplx);
        for (v, &g) in self.cols_t.iter_mut().zip(&self.gains) {
            *v *= g;
        }
        self.col_inv.process_with_scratch(&mut self.cols_t, &mut self.scratch_cplx);
        debug_assert_eq!(self.cols_t.len() % n, 0);
    }

    /// Inverse real FFT of padded row `r` of the filtered spectrum into `row_real`.
    fn inverse_row(&mut self, r: usize) {
        let n = self.n;
        self.row_spec.iter_mut().for_each(|v| *v = Complex32::default());
        for c in 0..=self.kmax {
            self.row_spec[c] = self.cols_t[c * n + r];
        }
        // The spectrum is Hermitian in theory; drop rounding residue so the
        // real inverse accepts it.
        self.row_spec[0].im = 0.0;
        if let Some(last) = self.row_spec.last_mut() {
            last.im = 0.0;
        }
        self.c2r.process_with_scratch(&mut self.row_spec, &mut self.row_real, &mut self.scratch_real).ok();
    }
}
