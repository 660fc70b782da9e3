//! The straightforward form of the specification in f32, kept as the speed
//! baseline of the benchmark: filters and plans precomputed, full complex
//! 2-D FFTs everywhere (prefilter: two 512x512 round trips; Gabor stage: one
//! forward and one full-size inverse per filter), block means of `|R|` over
//! the interior. Allocation-free per frame, single-threaded.

use super::spec::{self, Geometry};
use super::{GistError, GistParams};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Row and column plans of one direction for a `rows x cols` grid.
struct Plan2 {
    rows: usize,
    cols: usize,
    row: Arc<dyn Fft<f32>>,
    col: Arc<dyn Fft<f32>>,
}

impl Plan2 {
    fn new(planner: &mut FftPlanner<f32>, rows: usize, cols: usize, inverse: bool) -> Self {
        let mut plan = |n| if inverse { planner.plan_fft_inverse(n) } else { planner.plan_fft_forward(n) };
        let (row, col) = (plan(cols), plan(rows));
        Self { rows, cols, row, col }
    }

    fn scratch_len(&self) -> usize {
        self.row.get_inplace_scratch_len().max(self.col.get_inplace_scratch_len())
    }

    /// Forward: row-major `data` -> spectrum transposed (`[c * rows + r]`) in `t`.
    fn forward(&self, data: &mut [Complex32], t: &mut [Complex32], scratch: &mut [Complex32]) {
        self.row.process_with_scratch(data, scratch);
        transpose(data, t, self.rows, self.cols);
        self.col.process_with_scratch(t, scratch);
    }

    /// Inverse (unnormalised): transposed spectrum `t` -> row-major `data`.
    fn inverse(&self, t: &mut [Complex32], data: &mut [Complex32], scratch: &mut [Complex32]) {
        self.col.process_with_scratch(t, scratch);
        transpose(t, data, self.cols, self.rows);
        self.row.process_with_scratch(data, scratch);
    }
}

/// `dst[c * rows + r] = src[r * cols + c]`, in tiles.
fn transpose(src: &[Complex32], dst: &mut [Complex32], rows: usize, cols: usize) {
    const T: usize = 16;
    for r0 in (0..rows).step_by(T) {
        for c0 in (0..cols).step_by(T) {
            for r in r0..(r0 + T).min(rows) {
                for c in c0..(c0 + T).min(cols) {
                    dst[c * rows + r] = src[r * cols + c];
                }
            }
        }
    }
}

pub struct Straightforward {
    params: GistParams,
    geo: Geometry,
    pre_fwd: Plan2,
    pre_inv: Plan2,
    fwd: Plan2,
    inv: Plan2,
    /// Prefilter Gaussian, transposed layout, times `1 / n^2`.
    pre_gain: Vec<f32>,
    /// Gabor filters, transposed layout, times `1 / (nr nc)`.
    gains: Vec<Vec<f32>>,
    er: Vec<usize>,
    ec: Vec<usize>,
    grey: Vec<f32>,
    img: Vec<f32>,
    o: Vec<f32>,
    o2: Vec<f32>,
    a: Vec<Complex32>,
    b: Vec<Complex32>,
    spectrum: Vec<Complex32>,
    resp_t: Vec<Complex32>,
    resp: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl Straightforward {
    pub fn new(params: &GistParams, rows: usize, cols: usize) -> Result<Self, GistError> {
        let geo = Geometry::new(params, rows, cols)?;
        let (n, nr, nc) = (geo.n_pre, geo.nr, geo.nc);
        let mut planner = FftPlanner::new();
        let pre_fwd = Plan2::new(&mut planner, n, n, false);
        let pre_inv = Plan2::new(&mut planner, n, n, true);
        let fwd = Plan2::new(&mut planner, nr, nc, false);
        let inv = Plan2::new(&mut planner, nr, nc, true);
        let s1 = spec::prefilter_sigma(params);
        let mut pre_gain = vec![0f32; n * n];
        for c in 0..n {
            for r in 0..n {
                let g = spec::prefilter_gain(spec::freq(c, n), spec::freq(r, n), s1);
                pre_gain[c * n + r] = (g / (n * n) as f64) as f32;
            }
        }
        let gains = spec::gabor_bank(params)
            .iter()
            .map(|g| {
                let mut t = vec![0f32; nr * nc];
                for c in 0..nc {
                    for r in 0..nr {
                        t[c * nr + r] = (g.gain(spec::freq(c, nc), spec::freq(r, nr), nc) / (nr * nc) as f64) as f32;
                    }
                }
                t
            })
            .collect();
        let scratch = [&pre_fwd, &pre_inv, &fwd, &inv].iter().map(|p| p.scratch_len()).max().unwrap_or(0);
        let big = (n * n).max(nr * nc);
        Ok(Self {
            params: params.clone(),
            geo,
            pre_fwd,
            pre_inv,
            fwd,
            inv,
            pre_gain,
            gains,
            er: spec::block_edges(rows, params.blocks),
            ec: spec::block_edges(cols, params.blocks),
            grey: vec![0.0; rows * cols],
            img: vec![0.0; n * n],
            o: vec![0.0; n * n],
            o2: vec![0.0; n * n],
            a: vec![Complex32::default(); big],
            b: vec![Complex32::default(); big],
            spectrum: vec![Complex32::default(); nr * nc],
            resp_t: vec![Complex32::default(); nr * nc],
            resp: vec![Complex32::default(); nr * nc],
            scratch: vec![Complex32::default(); scratch],
        })
    }

    /// `ifft2(fft2(x) * gf)` of the padded image (or of `O^2`) into `self.a` (row-major).
    fn lowpass(&mut self, squared: bool) {
        let n = self.geo.n_pre;
        let src = if squared { &self.o2 } else { &self.img };
        for (d, &v) in self.a[..n * n].iter_mut().zip(src) {
            *d = Complex32::new(v, 0.0);
        }
        self.pre_fwd.forward(&mut self.a[..n * n], &mut self.b[..n * n], &mut self.scratch);
        for (v, &g) in self.b[..n * n].iter_mut().zip(&self.pre_gain) {
            *v *= g;
        }
        self.pre_inv.inverse(&mut self.b[..n * n], &mut self.a[..n * n], &mut self.scratch);
    }

    pub fn compute_rgb(&mut self, rgb: &[u8], out: &mut [f32]) -> Result<(), GistError> {
        let geo = self.geo;
        let (rows, cols, n, nr, nc) = (geo.rows, geo.cols, geo.n_pre, geo.nr, geo.nc);
        if rgb.len() != rows * cols * 3 {
            return Err(GistError::InputSize { expected: rows * cols * 3, got: rgb.len() });
        }
        if out.len() != self.params.n_features() {
            return Err(GistError::OutputSize { expected: self.params.n_features(), got: out.len() });
        }
        // Grey, scaled to [0, 255], logged.
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (g, px) in self.grey.iter_mut().zip(rgb.chunks_exact(3)) {
            *g = (px[0] as f32 + px[1] as f32 + px[2] as f32) / 3.0;
            lo = lo.min(*g);
            hi = hi.max(*g);
        }
        let k = if hi > lo { 255.0 / (hi - lo) } else { 0.0 };
        self.grey.iter_mut().for_each(|g| *g = ((*g - lo) * k + 1.0).ln());
        // Prefilter on the symmetric-padded n x n grid.
        let w = spec::PREFILTER_PAD as isize;
        for r in 0..n {
            let sr = spec::reflect(spec::reflect(r as isize, geo.sn) as isize - w, rows);
            for c in 0..n {
                let sc = spec::reflect(spec::reflect(c as isize, geo.sm) as isize - w, cols);
                self.img[r * n + c] = self.grey[sr * cols + sc];
            }
        }
        self.lowpass(false);
        for ((o, &v), l) in self.o.iter_mut().zip(&self.img).zip(&self.a) {
            *o = v - l.re;
        }
        for (o2, &o) in self.o2.iter_mut().zip(&self.o) {
            *o2 = o * o;
        }
        self.lowpass(true);
        let w = spec::PREFILTER_PAD;
        for r in 0..rows {
            for c in 0..cols {
                let i = (r + w) * n + c + w;
                self.grey[r * cols + c] = self.o[i] / (0.2 + self.a[i].norm().sqrt());
            }
        }
        // Gabor stage.
        for r in 0..nr {
            let sr = spec::reflect(r as isize - geo.top as isize, rows);
            for c in 0..nc {
                let sc = spec::reflect(c as isize - geo.left as isize, cols);
                self.a[r * nc + c] = Complex32::new(self.grey[sr * cols + sc], 0.0);
            }
        }
        self.fwd.forward(&mut self.a[..nr * nc], &mut self.spectrum, &mut self.scratch);
        let blocks = self.params.blocks;
        for (kf, g) in self.gains.iter().enumerate() {
            for ((d, &s), &g) in self.resp_t.iter_mut().zip(&self.spectrum).zip(g) {
                *d = s * g;
            }
            self.inv.inverse(&mut self.resp_t, &mut self.resp, &mut self.scratch);
            for bc in 0..blocks {
                for br in 0..blocks {
                    let mut sum = 0.0f32;
                    for r in self.er[br]..self.er[br + 1] {
                        let row = &self.resp[(r + geo.top) * nc + geo.left..];
                        sum += row[self.ec[bc]..self.ec[bc + 1]].iter().map(|v| (v.re * v.re + v.im * v.im).sqrt()).sum::<f32>();
                    }
                    let count = ((self.er[br + 1] - self.er[br]) * (self.ec[bc + 1] - self.ec[bc])) as f32;
                    out[spec::feature_index(kf, bc, br, blocks)] = sum / count;
                }
            }
        }
        Ok(())
    }
}
