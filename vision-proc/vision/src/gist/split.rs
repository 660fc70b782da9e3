//! Splitting a serial frame stage (grey image, prefilter, forward spectrum)
//! over the caller and the GIST workers. Each part owns a contiguous share
//! of rows or columns and writes only its own elements of the shared
//! buffers, and every row or column is computed by the same code whichever
//! part owns it, so the result is the same, bit for bit, for any number of
//! parts.

use super::workers::Pool;
use realfft::RealToComplex;
use rustfft::num_complex::Complex32;
use std::marker::PhantomData;
use std::ops::Range;
use std::sync::{Mutex, MutexGuard};

/// A split stage: `stage(part, parts)` does the `part`-th share of the work.
pub(super) type Stage<'a> = dyn Fn(usize, usize) + Sync + 'a;

/// The `part`-th of `parts` contiguous shares of `0..len`.
pub(super) fn part_range(len: usize, part: usize, parts: usize) -> Range<usize> {
    len * part / parts..len * (part + 1) / parts
}

/// A stage with its lifetime erased, so that it can travel to a worker
/// thread through a channel. [`super::workers::Pool::run`] keeps the stage
/// alive until every worker that received it has reported back or died.
pub(super) struct ErasedStage(*const Stage<'static>);

// SAFETY: the pointee is `Sync`, and `Pool::run` outlives every use.
unsafe impl Send for ErasedStage {}

impl ErasedStage {
    /// # Safety
    /// `stage` must stay alive until every receiver has finished running it.
    pub unsafe fn new(stage: &Stage<'_>) -> Self {
        // SAFETY: only the lifetime changes; the caller upholds it.
        Self(unsafe { std::mem::transmute::<*const Stage<'_>, *const Stage<'static>>(stage) })
    }

    /// # Safety
    /// The stage given to [`ErasedStage::new`] must still be alive.
    pub unsafe fn run(&self, part: usize, parts: usize) {
        // SAFETY: upheld by the caller.
        unsafe { (*self.0)(part, parts) }
    }
}

/// A mutable buffer that the parts of a stage write at disjoint places.
pub(super) struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _buffer: PhantomData<&'a mut [T]>,
}

// SAFETY: access is through the unsafe methods, whose callers keep the
// parts' elements disjoint.
unsafe impl<T: Send> Send for Shared<'_, T> {}
// SAFETY: shared references hand out elements only through the unsafe
// methods, whose callers keep the parts' elements disjoint.
unsafe impl<T: Send> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    pub fn new(buffer: &'a mut [T]) -> Self {
        Self { ptr: buffer.as_mut_ptr(), len: buffer.len(), _buffer: PhantomData }
    }

    /// # Safety
    /// No other part touches `range` while the slice is alive.
    #[expect(clippy::mut_from_ref, reason = "disjoint ranges of one buffer, each handed to one thread; the caller promises it")]
    pub unsafe fn slice(&self, range: Range<usize>) -> &mut [T] {
        assert!(range.start <= range.end && range.end <= self.len, "shared slice out of bounds");
        // SAFETY: in bounds (checked); exclusive by the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.end - range.start) }
    }

    /// # Safety
    /// No other part touches element `i` meanwhile.
    pub unsafe fn set(&self, i: usize, value: T) {
        assert!(i < self.len, "shared index out of bounds");
        // SAFETY: in bounds (checked); exclusive by the caller's contract.
        unsafe { self.ptr.add(i).write(value) }
    }

    /// # Safety
    /// No other part writes element `i` meanwhile.
    pub unsafe fn get(&self, i: usize) -> T
    where
        T: Copy,
    {
        assert!(i < self.len, "shared index out of bounds");
        // SAFETY: in bounds (checked); not written concurrently by contract.
        unsafe { self.ptr.add(i).read() }
    }
}

/// One part's buffers for row and column transforms.
pub(super) struct RowScratch {
    pub real: Vec<f32>,
    pub spec: Vec<Complex32>,
    pub fft: Vec<Complex32>,
    /// The part's minimum and maximum of the grey sums.
    pub lo: u16,
    pub hi: u16,
}

/// Buffers for `parts` parts: rows of at most `len` reals, FFT scratch of
/// `fft_len`.
pub(super) fn row_scratches(parts: usize, len: usize, fft_len: usize) -> Vec<Mutex<RowScratch>> {
    (0..parts)
        .map(|_| {
            Mutex::new(RowScratch {
                real: vec![0.0; len],
                spec: vec![Complex32::default(); len / 2 + 1],
                fft: vec![Complex32::default(); fft_len],
                lo: 0,
                hi: 0,
            })
        })
        .collect()
}

/// Locks a part's scratch (each part has its own, so it is never contended;
/// a panicked part leaves nothing that the next frame does not overwrite).
pub(super) fn lock(scratch: &Mutex<RowScratch>) -> MutexGuard<'_, RowScratch> {
    scratch.lock().unwrap_or_else(|e| e.into_inner())
}

/// A padding map (padded index -> image index, e.g. symmetric padding) as
/// runs of consecutive indices, so that a padded row is a few slice copies
/// instead of one indexed load per element.
pub(super) struct RowPadding {
    /// `(padded start, image start, length, ascending)`; a descending run
    /// reads `image start, image start - 1, ...`.
    runs: Vec<(usize, usize, usize, bool)>,
}

impl RowPadding {
    pub fn new(map: &[usize]) -> Self {
        // Some(true) if `b` follows `a` upwards, Some(false) downwards.
        let step = |a: usize, b: usize| match () {
            _ if b == a + 1 => Some(true),
            _ if a == b + 1 => Some(false),
            _ => None,
        };
        let mut runs = Vec::new();
        let mut d = 0;
        while d < map.len() {
            let dir = map.get(d + 1).and_then(|&t| step(map[d], t));
            let mut len = 1;
            if dir.is_some() {
                while d + len < map.len() && step(map[d + len - 1], map[d + len]) == dir {
                    len += 1;
                }
            }
            runs.push((d, map[d], len, dir.unwrap_or(true)));
            d += len;
        }
        Self { runs }
    }

    /// The padded row of `src` into `dst` (its first `map.len()` values).
    pub fn fill(&self, src: &[f32], dst: &mut [f32]) {
        for &(d, s, len, ascending) in &self.runs {
            let out = &mut dst[d..d + len];
            if ascending {
                out.copy_from_slice(&src[s..s + len]);
            } else {
                for (v, &x) in out.iter_mut().zip(src[s + 1 - len..=s].iter().rev()) {
                    *v = x;
                }
            }
        }
    }
}

/// An image's rows as an FFT sees them: each padded to the FFT length
/// through `padding`.
pub(super) struct PaddedRows<'a> {
    pub image: &'a [f32],
    pub cols: usize,
    pub padding: &'a RowPadding,
}

/// Real FFTs of every padded row, split over the pool: bins `0..keep` of
/// row `r` go to `out[r * keep..]`. The prefilter and the forward spectrum
/// both start this way. False if a worker died mid-step (see
/// [`Pool::run`]).
pub(super) fn row_spectra(
    pool: &mut Pool,
    scratch: &[Mutex<RowScratch>],
    rows: PaddedRows<'_>,
    r2c: &dyn RealToComplex<f32>,
    keep: usize,
    out: &mut [Complex32],
) -> bool {
    let PaddedRows { image, cols, padding } = rows;
    let n = r2c.len();
    let out = Shared::new(out);
    pool.run(&|part, parts| {
        let s = &mut *lock(&scratch[part]);
        for r in part_range(image.len() / cols, part, parts) {
            let src = &image[r * cols..(r + 1) * cols];
            let real = &mut s.real[..n];
            padding.fill(src, real);
            // SAFETY: row `r` belongs to this part.
            let dst = unsafe { out.slice(r * keep..(r + 1) * keep) };
            if keep == n / 2 + 1 {
                r2c.process_with_scratch(real, dst, &mut s.fft).ok();
            } else {
                let spec = &mut s.spec[..n / 2 + 1];
                r2c.process_with_scratch(real, spec, &mut s.fft).ok();
                dst.copy_from_slice(&spec[..keep]);
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::RowPadding;
    use crate::gist::spec::reflect;

    #[test]
    fn row_padding_copies_what_the_map_says() {
        let src: Vec<f32> = (0..7).map(|i| i as f32 * 1.5 - 2.0).collect();
        // Symmetric padding as the forward spectrum and the prefilter use it.
        let maps: [Vec<usize>; 3] = [
            (0..12).map(|c| reflect(c as isize - 3, 7)).collect(),
            (0..16).map(|c| reflect(reflect(c as isize, 9) as isize - 1, 7)).collect(),
            vec![0, 0, 0, 3, 2, 5, 6],
        ];
        for map in &maps {
            let mut dst = vec![f32::NAN; map.len()];
            RowPadding::new(map).fill(&src, &mut dst);
            let want: Vec<f32> = map.iter().map(|&c| src[c]).collect();
            assert_eq!(dst, want, "map {map:?}");
        }
    }
}
