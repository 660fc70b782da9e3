//! The per-frame GIST path: filter bank, plans, worker threads and scratch
//! built once per image size; no allocation per frame. The per-filter
//! algorithm is in `filters.rs`.

use super::filters::{gain_table, Axis, FilterPlan, Scratch};
use super::prefilter::Prefilter;
use super::spec::{self, Geometry};
use super::workers::{run_filters, Bank, Frame, Worker};
use super::{GistError, GistParams};
pub use super::filters::FastOptions;
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Tile edge of the blocked spectrum transpose.
const TILE: usize = 16;

/// Wall time of each stage of the last frame (for profiling).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    pub grey: Duration,
    pub prefilter: Duration,
    pub forward: Duration,
    pub filters: Duration,
}

/// Fast GIST for one image size. Build once, call [`Gist::compute_rgb`] per frame.
pub struct Gist {
    params: GistParams,
    geo: Geometry,
    prefilter: Prefilter,
    bank: Arc<Bank>,
    r2c: Arc<dyn RealToComplex<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    /// Whether any plan reads the row-major spectrum.
    need_rows: bool,
    /// Filters of the calling thread.
    mine: Vec<usize>,
    /// Whether the caller and each worker are pinned to their own CPU.
    pinned: bool,
    workers: Vec<Worker>,
    scratch: Scratch,
    frame: Arc<Frame>,
    phases: PhaseTimes,
    // Frame buffers.
    sums: Vec<u16>,
    logged: Vec<f32>,
    pre: Vec<f32>,
    row_real: Vec<f32>,
    row_spec: Vec<Complex32>,
    /// Padded-grid index -> image index (symmetric padding), per axis.
    row_src: Vec<usize>,
    col_src: Vec<usize>,
    /// Row spectra of the prefiltered image rows, `rows x (nc/2+1)`.
    distinct: Vec<Complex32>,
    fwd_scratch: Vec<Complex32>,
}

impl Gist {
    pub fn new(params: &GistParams, rows: usize, cols: usize) -> Result<Self, GistError> {
        Self::with_options(params, rows, cols, FastOptions::default())
    }

    pub fn with_options(params: &GistParams, rows: usize, cols: usize, opts: FastOptions) -> Result<Self, GistError> {
        let geo = Geometry::new(params, rows, cols)?;
        let (nr, nc) = (geo.nr, geo.nc);
        let mut planner = FftPlanner::<f32>::new();
        let ax_r = Axis { n: nr, offset: geo.top, edges: spec::block_edges(rows, params.blocks) };
        let ax_c = Axis { n: nc, offset: geo.left, edges: spec::block_edges(cols, params.blocks) };
        let mut filters = Vec::new();
        for gabor in spec::gabor_bank(params) {
            let t = gain_table(&gabor, nr, nc);
            let col_first = FilterPlan::new(&ax_r, &ax_c, false, |kr, kc| t[kr * nc + kc], &opts, &mut planner);
            let row_first = FilterPlan::new(&ax_c, &ax_r, true, |kc, kr| t[kr * nc + kc], &opts, &mut planner);
            filters.push(if row_first.cost < col_first.cost { row_first } else { col_first });
        }
        let need_rows = filters.iter().any(|f| f.transposed);
        let r2c = RealFftPlanner::<f32>::new().plan_fft_forward(nc);
        let col_fwd = planner.plan_fft_forward(nr);
        let fwd_scratch = vec![Complex32::default(); r2c.get_scratch_len().max(col_fwd.get_inplace_scratch_len())];
        let scratch = Scratch::new(&filters, params.blocks);
        let frame = Frame {
            cols: vec![Complex32::default(); nr * nc],
            rows: if need_rows { vec![Complex32::default(); nr * nc] } else { Vec::new() },
        };
        let mut gist = Self {
            params: params.clone(),
            geo,
            prefilter: Prefilter::new(params, &geo),
            bank: Arc::new(Bank { filters, blocks: params.blocks }),
            r2c,
            col_fwd,
            need_rows,
            mine: Vec::new(),
            pinned: false,
            workers: Vec::new(),
            scratch,
            frame: Arc::new(frame),
            phases: PhaseTimes::default(),
            sums: vec![0; rows * cols],
            logged: vec![0.0; rows * cols],
            pre: vec![0.0; rows * cols],
            row_real: vec![0.0; nc],
            row_src: (0..nr).map(|r| spec::reflect(r as isize - geo.top as isize, rows)).collect(),
            col_src: (0..nc).map(|c| spec::reflect(c as isize - geo.left as isize, cols)).collect(),
            row_spec: vec![Complex32::default(); nc / 2 + 1],
            distinct: vec![Complex32::default(); rows * (nc / 2 + 1)],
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

    /// Pins the calling thread and each worker to its own CPU (of those
    /// the process may use), so that no thread migrates and finds its cache
    /// cold; this changes the calling thread's affinity for good. Applies
    /// to the current and later [`Gist::set_threads`].
    pub fn set_pinned(&mut self, pinned: bool) {
        self.pinned = pinned;
        self.set_threads(self.threads());
    }

    /// Splits the filters over `n` threads: the caller plus `n - 1`
    /// persistent workers (longest filter first onto the least loaded).
    pub fn set_threads(&mut self, n: usize) {
        let filters = &self.bank.filters;
        let n = n.clamp(1, filters.len().max(1));
        let mut order: Vec<usize> = (0..filters.len()).collect();
        order.sort_by(|&a, &b| filters[b].cost.total_cmp(&filters[a].cost));
        let mut load = vec![0.0f64; n];
        let mut assignment = vec![Vec::new(); n];
        for k in order {
            let t = (0..n).min_by(|&a, &b| load[a].total_cmp(&load[b])).unwrap_or(0);
            load[t] += filters[k].cost;
            assignment[t].push(k);
        }
        self.workers.clear();
        let mut rest = assignment.split_off(1);
        self.mine = assignment.pop().unwrap_or_default();
        let cpus = super::workers::allowed_cpus();
        let cpu = |i: usize| self.pinned.then(|| cpus[i % cpus.len().max(1)]);
        if let Some(c) = cpu(0) {
            if let Err(e) = super::workers::pin_current_thread(c) {
                tracing::warn!("cannot pin the GIST caller thread to CPU {c}: {e}");
            }
        }
        for (i, ks) in rest.drain(..).enumerate() {
            match Worker::spawn(Arc::clone(&self.bank), ks.clone(), self.params.n_features(), cpu(i + 1)) {
                Ok(w) => self.workers.push(w),
                Err(e) => {
                    tracing::warn!("cannot start a GIST worker thread ({e}); running its filters on the caller");
                    self.mine.extend(ks);
                }
            }
        }
    }

    pub fn threads(&self) -> usize {
        1 + self.workers.len()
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

    /// The 1-D inverse FFTs of one frame's filter stage as `(length,
    /// count)`, summed over the filters: the FFT work that no faster kernel
    /// around them can remove (the benchmark times them alone).
    pub fn inverse_transforms(&self) -> Vec<(usize, usize)> {
        let mut work: Vec<(usize, usize)> = Vec::new();
        for (len, count) in self.bank.filters.iter().flat_map(|f| f.inverse_transforms()) {
            match work.iter_mut().find(|w| w.0 == len) {
                Some(w) => w.1 += count,
                None => work.push((len, count)),
            }
        }
        work.sort_unstable();
        work
    }

    /// Stage times of the last [`Gist::compute_rgb`].
    pub fn last_phase_times(&self) -> PhaseTimes {
        self.phases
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
        let t0 = Instant::now();
        self.log_grey(rgb);
        let t1 = Instant::now();
        self.prefilter.run(&self.logged, &mut self.pre);
        let t2 = Instant::now();
        self.forward();
        let t3 = Instant::now();
        for w in &mut self.workers {
            w.start(&self.frame);
        }
        run_filters(&self.bank, &self.mine, &self.frame, &mut self.scratch, out);
        let per = self.params.blocks * self.params.blocks;
        for w in &mut self.workers {
            if !w.finish(out, per) {
                run_filters(&self.bank, &w.filters, &self.frame, &mut self.scratch, out);
            }
        }
        let t4 = Instant::now();
        self.phases = PhaseTimes { grey: t1 - t0, prefilter: t2 - t1, forward: t3 - t2, filters: t4 - t3 };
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

    /// `F = fft2(padded prefiltered image)`, full spectrum, column-major
    /// (and row-major when a plan needs it).
    fn forward(&mut self) {
        if Arc::get_mut(&mut self.frame).is_none() {
            // A worker still holds the last frame (it died mid-frame): start afresh.
            let len = self.frame.cols.len();
            let rows_len = self.frame.rows.len();
            self.frame = Arc::new(Frame { cols: vec![Complex32::default(); len], rows: vec![Complex32::default(); rows_len] });
        }
        let Some(frame) = Arc::get_mut(&mut self.frame) else { return };
        let geo = &self.geo;
        let (nr, nc, rows, cols) = (geo.nr, geo.nc, geo.rows, geo.cols);
        let half = nc / 2 + 1;
        // Padded rows repeat image rows: one real FFT per image row.
        for r in 0..rows {
            let src = &self.pre[r * cols..(r + 1) * cols];
            for (v, &c) in self.row_real.iter_mut().zip(&self.col_src) {
                *v = src[c];
            }
            self.r2c.process_with_scratch(&mut self.row_real, &mut self.row_spec, &mut self.fwd_scratch).ok();
            self.distinct[r * half..(r + 1) * half].copy_from_slice(&self.row_spec);
        }
        let spectrum = &mut frame.cols;
        for r0 in (0..nr).step_by(TILE) {
            let r1 = (r0 + TILE).min(nr);
            for c in 0..half {
                for (r, &sr) in self.row_src[r0..r1].iter().enumerate() {
                    spectrum[c * nr + r0 + r] = self.distinct[sr * half + c];
                }
            }
        }
        self.col_fwd.process_with_scratch(&mut spectrum[..half * nr], &mut self.fwd_scratch);
        // Negative column frequencies by Hermitian symmetry.
        let (pos, neg) = spectrum.split_at_mut(half * nr);
        for c in half..nc {
            let mirror = &pos[(nc - c) * nr..(nc - c + 1) * nr];
            let dst = &mut neg[(c - half) * nr..(c - half + 1) * nr];
            dst[0] = mirror[0].conj();
            for r in 1..nr {
                dst[r] = mirror[nr - r].conj();
            }
        }
        if self.need_rows {
            let (src, dst) = (&frame.cols, &mut frame.rows);
            for c0 in (0..nc).step_by(TILE) {
                for r0 in (0..nr).step_by(TILE) {
                    for c in c0..(c0 + TILE).min(nc) {
                        for r in r0..(r0 + TILE).min(nr) {
                            dst[r * nc + c] = src[c * nr + r];
                        }
                    }
                }
            }
        }
    }
}
