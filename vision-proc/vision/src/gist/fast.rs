//! The per-frame GIST path: filter bank, plans, worker threads and scratch
//! built once per image size; no allocation per frame. The per-filter
//! algorithm is in `filters.rs`.

pub use super::filters::FastOptions;
use super::filters::{gain_table, Axis, FilterPlan, Scratch};
use super::prefilter::Prefilter;
use super::simd::{avx2_dispatch, columns_to_rows, rows_to_columns};
use super::spec::{self, Geometry};
use super::split::{lock, part_range, row_scratches, row_spectra, PaddedRows, RowPadding, RowScratch, Shared};
use super::workers::{claim_filters, compute_filter, Bank, Frame, Pool, Worker};
use super::{GistError, GistParams};
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::atomic::AtomicUsize;
use std::sync::{Arc, Mutex};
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
    /// The tiles of `TILE` rows of the row-major spectrum that some plan
    /// reads (sorted): only they are copied (about half of them).
    row_tiles: Vec<usize>,
    /// Filters the caller computed in the last frame.
    mine: Vec<usize>,
    /// Per filter: computed in this frame (by any thread).
    computed: Vec<bool>,
    /// Whether the caller and each worker are pinned to their own CPU.
    pinned: bool,
    pool: Pool,
    /// One scratch per part of the split stages.
    parts: Vec<Mutex<RowScratch>>,
    /// Row and FFT-scratch lengths the parts need.
    part_needs: (usize, usize),
    scratch: Scratch,
    frame: Arc<Frame>,
    phases: PhaseTimes,
    // Frame buffers.
    sums: Vec<u16>,
    logged: Vec<f32>,
    pre: Vec<f32>,
    /// Padded-grid index -> image index (symmetric padding): rows as a
    /// table, columns as runs.
    row_src: Vec<usize>,
    col_pad: RowPadding,
    /// Row spectra of the prefiltered image rows, `rows x (nc/2+1)`.
    distinct: Vec<Complex32>,
}

avx2_dispatch! {
/// `R + G + B` of each pixel of `rgb` into `sums`, 16 pixels at a time
/// (a fixed-size block, which compiles to vector shuffles).
fn pixel_sums(rgb: &[u8], sums: &mut [u16]) {
    const LANES: usize = 16;
    let mut blocks = rgb.chunks_exact(3 * LANES).zip(sums.chunks_exact_mut(LANES));
    let sum = |px: &[u8]| px[0] as u16 + px[1] as u16 + px[2] as u16;
    for (px, s) in &mut blocks {
        for i in 0..LANES {
            s[i] = sum(&px[3 * i..]);
        }
    }
    let done = sums.len() / LANES * LANES;
    for (s, px) in sums[done..].iter_mut().zip(rgb[done * 3..].chunks_exact(3)) {
        *s = sum(px);
    }
}
}

avx2_dispatch! {
/// `out[i] = table[sums[i]]`; sums are below 1024 (at most 765), so the
/// mask changes nothing but drops the bounds check, and the look-up
/// compiles to vector gathers.
fn look_up(sums: &[u16], table: &[f32; 1024], out: &mut [f32]) {
    for (v, &s) in out.iter_mut().zip(sums) {
        *v = table[s as usize & 1023];
    }
}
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
        let mut row_tiles: Vec<usize> = filters.iter().filter(|f| f.transposed).flat_map(|f| f.spectrum_lines()).map(|r| r / TILE).collect();
        row_tiles.sort_unstable();
        row_tiles.dedup();
        let need_rows = !row_tiles.is_empty();
        let r2c = RealFftPlanner::<f32>::new().plan_fft_forward(nc);
        let col_fwd = planner.plan_fft_forward(nr);
        let prefilter = Prefilter::new(params, &geo);
        let (pre_len, pre_fft) = prefilter.scratch_needs();
        let part_needs = (pre_len.max(nc), pre_fft.max(r2c.get_scratch_len()).max(col_fwd.get_inplace_scratch_len()));
        let scratch = Scratch::new(&filters, params.blocks);
        let frame = Frame {
            cols: vec![Complex32::default(); nr * nc],
            rows: if need_rows { vec![Complex32::default(); nr * nc] } else { Vec::new() },
            next: AtomicUsize::new(0),
        };
        let n_filters = filters.len();
        let mut gist = Self {
            params: params.clone(),
            geo,
            prefilter,
            bank: Arc::new(Bank::new(filters, params.blocks)),
            r2c,
            col_fwd,
            row_tiles,
            mine: Vec::with_capacity(n_filters),
            computed: vec![false; n_filters],
            pinned: false,
            pool: Pool::default(),
            parts: Vec::new(),
            part_needs,
            scratch,
            frame: Arc::new(frame),
            phases: PhaseTimes::default(),
            sums: vec![0; rows * cols],
            logged: vec![0.0; rows * cols],
            pre: vec![0.0; rows * cols],
            row_src: (0..nr).map(|r| spec::reflect(r as isize - geo.top as isize, rows)).collect(),
            col_pad: RowPadding::new(&(0..nc).map(|c| spec::reflect(c as isize - geo.left as isize, cols)).collect::<Vec<_>>()),
            distinct: vec![Complex32::default(); rows * (nc / 2 + 1)],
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

    /// Shares the filters among `n` threads: the caller plus `n - 1`
    /// persistent workers, each claiming the most expensive filter left.
    pub fn set_threads(&mut self, n: usize) {
        let n = n.clamp(1, self.bank.filters.len().max(1));
        self.pool.workers.clear();
        let cpus = super::workers::allowed_cpus();
        let cpu = |i: usize| self.pinned.then(|| cpus[i % cpus.len().max(1)]);
        if let Some(c) = cpu(0) {
            if let Err(e) = super::workers::pin_current_thread(c) {
                tracing::warn!("cannot pin the GIST caller thread to CPU {c}: {e}");
            }
        }
        for i in 1..n {
            match Worker::spawn(Arc::clone(&self.bank), cpu(i)) {
                Ok(w) => self.pool.workers.push(w),
                Err(e) => tracing::warn!("cannot start a GIST worker thread ({e}); its share runs on the others"),
            }
        }
        let (len, fft) = self.part_needs;
        self.parts = row_scratches(self.pool.parts(), len, fft);
    }

    pub fn threads(&self) -> usize {
        self.pool.parts()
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
        self.prefilter.run(&self.logged, &mut self.pre, &mut self.pool, &self.parts);
        let t2 = Instant::now();
        self.forward();
        let t3 = Instant::now();
        for w in &mut self.pool.workers {
            w.start(&self.frame);
        }
        self.mine.clear();
        claim_filters(&self.bank, &self.frame, &mut self.scratch, out, &mut self.mine);
        self.computed.iter_mut().for_each(|c| *c = false);
        for &k in &self.mine {
            self.computed[k] = true;
        }
        let per = self.params.blocks * self.params.blocks;
        for w in &mut self.pool.workers {
            w.finish(out, per, &mut self.computed);
        }
        // Filters claimed by a worker that died.
        for k in 0..self.computed.len() {
            if !self.computed[k] {
                compute_filter(&self.bank, k, &self.frame, &mut self.scratch, out);
            }
        }
        let t4 = Instant::now();
        self.phases = PhaseTimes { grey: t1 - t0, prefilter: t2 - t1, forward: t3 - t2, filters: t4 - t3 };
        Ok(())
    }

    /// `ln(I + 1)` of the scaled grey image. `I` only takes the 766 values
    /// of `R + G + B`, so the logarithm is a table look-up.
    fn log_grey(&mut self, rgb: &[u8]) {
        let len = self.sums.len();
        let scratch = &self.parts;
        // A lost worker's share is simply redone: these steps only read `rgb` and `sums`.
        loop {
            let sums = Shared::new(&mut self.sums);
            let ok = self.pool.run(&|part, parts| {
                let range = part_range(len, part, parts);
                // SAFETY: pixels `range` belong to this part.
                let dst = unsafe { sums.slice(range.clone()) };
                pixel_sums(&rgb[range.start * 3..range.end * 3], dst);
                let (lo, hi) = dst.iter().fold((u16::MAX, 0u16), |(lo, hi), &s| (lo.min(s), hi.max(s)));
                let mut s = lock(&scratch[part]);
                (s.lo, s.hi) = (lo, hi);
            });
            if ok {
                break;
            }
        }
        let (mut lo, mut hi) = (u16::MAX, 0u16);
        for s in scratch {
            let s = lock(s);
            lo = lo.min(s.lo);
            hi = hi.max(s.hi);
        }
        // 1024 entries (sums reach 765), for `look_up`.
        let mut table = [0f32; 1024];
        if hi > lo {
            let k = 255.0 / (hi - lo) as f64;
            for (s, t) in table.iter_mut().enumerate().skip(lo as usize).take((hi - lo) as usize + 1) {
                *t = ((s - lo as usize) as f64 * k + 1.0).ln() as f32;
            }
        }
        let (sums, table) = (&self.sums, &table);
        loop {
            let logged = Shared::new(&mut self.logged);
            let ok = self.pool.run(&|part, parts| {
                let range = part_range(len, part, parts);
                // SAFETY: pixels `range` belong to this part.
                let dst = unsafe { logged.slice(range.clone()) };
                look_up(&sums[range], table, dst);
            });
            if ok {
                break;
            }
        }
    }

    /// `F = fft2(padded prefiltered image)`, full spectrum, column-major
    /// (and row-major when a plan needs it), split over the pool.
    fn forward(&mut self) {
        if Arc::get_mut(&mut self.frame).is_none() {
            // A worker still holds the last frame (it died mid-frame): start afresh.
            let len = self.frame.cols.len();
            let rows_len = self.frame.rows.len();
            self.frame = Arc::new(Frame { cols: vec![Complex32::default(); len], rows: vec![Complex32::default(); rows_len], next: AtomicUsize::new(0) });
        }
        // Every step reads only `pre` or what an earlier step wrote, so a
        // worker lost mid-step costs a redo of the whole transform.
        while !self.try_forward() {}
    }

    fn try_forward(&mut self) -> bool {
        let Self { geo, frame, pre, distinct, row_src, col_pad, r2c, col_fwd, parts: scratch, pool, row_tiles, .. } = self;
        let Some(frame) = Arc::get_mut(frame) else {
            return true;
        };
        *frame.next.get_mut() = 0;
        let (nr, nc, cols) = (geo.nr, geo.nc, geo.cols);
        let half = nc / 2 + 1;
        let (r2c, col_fwd, pre) = (&**r2c, &**col_fwd, &*pre);
        let mut ok = true;
        // Padded rows repeat image rows: one real FFT per image row.
        ok &= row_spectra(pool, scratch, PaddedRows { image: pre, cols, padding: col_pad }, r2c, half, distinct);
        // Column FFTs on the half spectrum, TILE columns at a time; the
        // negative column frequencies by Hermitian symmetry.
        {
            let spectrum = Shared::new(&mut frame.cols);
            let distinct = &*distinct;
            ok &= pool.run(&|part, parts| {
                let s = &mut *lock(&scratch[part]);
                for tile in part_range(half.div_ceil(TILE), part, parts) {
                    let (c0, c1) = (tile * TILE, (tile * TILE + TILE).min(half));
                    // SAFETY: columns `c0..c1` (and their mirrors) belong to this part.
                    rows_to_columns(distinct, half, row_src, c0, c1, unsafe { spectrum.slice(c0 * nr..c1 * nr) });
                    for c in c0..c1 {
                        // SAFETY: column `c` is one of this part's `c0..c1`.
                        let col = unsafe { spectrum.slice(c * nr..(c + 1) * nr) };
                        col_fwd.process_with_scratch(col, &mut s.fft);
                        if c >= 1 && nc - c >= half {
                            // SAFETY: column `nc - c` is the mirror of this part's column `c`
                            // (>= half, so no part owns it as a tile column).
                            let dst = unsafe { spectrum.slice((nc - c) * nr..(nc - c + 1) * nr) };
                            dst[0] = col[0].conj();
                            for r in 1..nr {
                                dst[r] = col[nr - r].conj();
                            }
                        }
                    }
                }
            });
        }
        if !row_tiles.is_empty() {
            let (src, dst) = (&frame.cols, Shared::new(&mut frame.rows));
            ok &= pool.run(&|part, parts| {
                for &tile in &row_tiles[part_range(row_tiles.len(), part, parts)] {
                    let (r0, r1) = (tile * TILE, (tile * TILE + TILE).min(nr));
                    // SAFETY: rows `r0..r1` belong to this part.
                    columns_to_rows(src, nr, nc, r0, r1, unsafe { dst.slice(r0 * nc..r1 * nc) });
                }
            });
        }
        ok
    }
}
