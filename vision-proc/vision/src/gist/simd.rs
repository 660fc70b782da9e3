//! Run-time CPU dispatch for the per-pixel loops of the fast path. The
//! workspace builds for baseline x86-64 (SSE2); the loops around the FFTs
//! (fold, magnitudes, block sums, transposes) run about twice as fast when
//! compiled for AVX2 + FMA, which every machine we run on has. rustfft
//! already dispatches its own kernels the same way.

use rustfft::num_complex::Complex32;

/// Defines a free function whose body is compiled twice: for AVX2 + FMA
/// (used when the CPU has them, checked per call: a cached atomic load)
/// and for the baseline target.
macro_rules! avx2_dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                unsafe fn avx2($($arg: $ty),*) {
                    body($($arg),*)
                }
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}
pub(super) use avx2_dispatch;

/// `sum(w[i] * x[i])` with eight partial sums, so it vectorises.
#[inline(always)]
pub(super) fn dot(w: &[f32], x: &[f32]) -> f32 {
    let n = w.len().min(x.len());
    let (w, x) = (&w[..n], &x[..n]);
    let mut acc = [0f32; 8];
    let (wc, xc) = (w.chunks_exact(8), x.chunks_exact(8));
    let tail: f32 = wc.remainder().iter().zip(xc.remainder()).map(|(a, b)| a * b).sum();
    for (a, b) in wc.zip(xc) {
        for i in 0..8 {
            acc[i] += a[i] * b[i];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// Moves `rows` rows of four adjacent columns into row-major `dst`
/// (`dst[j * stride + k] = cols[k][j]`): the 4 x 4 blocks of a transpose,
/// one 4-wide store per row. With AVX, each block is four 32-byte loads
/// and eight shuffles (bit moves only: the values are copied exactly).
#[inline(always)]
pub(super) fn four_columns_to_rows(cols: [&[Complex32]; 4], rows: usize, dst: &mut [Complex32], stride: usize) {
    let cols = cols.map(|c| &c[..rows]);
    let mut j = 0;
    #[cfg(target_arch = "x86_64")]
    if rows >= 4 && std::is_x86_feature_detected!("avx") {
        j = rows / 4 * 4;
        assert!(dst.len() >= (j - 1) * stride + 4, "transpose destination too short");
        // SAFETY: AVX is present (checked); every column holds `rows >= j`
        // values and `dst` holds row `j - 1` (checked).
        unsafe { blocks_avx(cols, j, dst, stride) };
    }
    for j in j..rows {
        let d = &mut dst[j * stride..j * stride + 4];
        for k in 0..4 {
            d[k] = cols[k][j];
        }
    }
}

/// The 4 x 4 blocks of rows `0..rows` (a multiple of 4) for
/// [`four_columns_to_rows`]; each complex value moves as one 64-bit lane.
///
/// # Safety
/// The CPU has AVX; each column has at least `rows` values and `dst` at
/// least `(rows - 1) * stride + 4`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn blocks_avx(cols: [&[Complex32]; 4], rows: usize, dst: &mut [Complex32], stride: usize) {
    use std::arch::x86_64::{_mm256_loadu_pd, _mm256_permute2f128_pd, _mm256_storeu_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd};
    let out = dst.as_mut_ptr().cast::<f64>();
    for j in (0..rows).step_by(4) {
        // SAFETY: rows `j..j + 4` of each column are in bounds by the caller's contract.
        let [a, b, c, d] = cols.map(|col| unsafe { _mm256_loadu_pd(col.as_ptr().add(j).cast::<f64>()) });
        let (ab_even, ab_odd) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (cd_even, cd_odd) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
        let row = [
            _mm256_permute2f128_pd::<0x20>(ab_even, cd_even),
            _mm256_permute2f128_pd::<0x20>(ab_odd, cd_odd),
            _mm256_permute2f128_pd::<0x31>(ab_even, cd_even),
            _mm256_permute2f128_pd::<0x31>(ab_odd, cd_odd),
        ];
        for (i, r) in row.into_iter().enumerate() {
            // SAFETY: row `j + i` of `dst` has 4 values at `(j + i) * stride`, by the caller's contract.
            unsafe { _mm256_storeu_pd(out.add((j + i) * stride), r) };
        }
    }
}

/// `dst[j * stride + k] = line(k)[j]` for `k < lines`, `j < len`: the
/// transpose of `lines` equal-length lines, four at a time through
/// [`four_columns_to_rows`], the remainder one by one.
#[inline(always)]
fn transpose_lines<'a>(line: impl Fn(usize) -> &'a [Complex32], lines: usize, len: usize, dst: &mut [Complex32], stride: usize) {
    let mut k = 0;
    while k + 4 <= lines {
        four_columns_to_rows(std::array::from_fn(|i| line(k + i)), len, &mut dst[k..], stride);
        k += 4;
    }
    for k in k..lines {
        for (j, v) in line(k)[..len].iter().enumerate() {
            dst[j * stride + k] = *v;
        }
    }
}

avx2_dispatch! {
/// Rows `r0..r1` of a column-major `nr x nc` matrix (`src[c * nr + r]`)
/// into the row-major `dst` (`dst[(r - r0) * nc + c]`).
pub(super) fn columns_to_rows(src: &[Complex32], nr: usize, nc: usize, r0: usize, r1: usize, dst: &mut [Complex32]) {
    transpose_lines(|c| &src[c * nr + r0..c * nr + r1], nc, r1 - r0, dst, nc);
}
}

avx2_dispatch! {
/// Columns `c0..c1` of the rows `rows` (in that order) of the row-major
/// `src` (`stride` per row) into the column-major `dst`
/// (`dst[(c - c0) * rows.len() + i] = src[rows[i] * stride + c]`).
pub(super) fn rows_to_columns(src: &[Complex32], stride: usize, rows: &[usize], c0: usize, c1: usize, dst: &mut [Complex32]) {
    transpose_lines(|i| &src[rows[i] * stride + c0..rows[i] * stride + c1], rows.len(), c1 - c0, dst, rows.len());
}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_to_columns_gathers_the_listed_rows() {
        let (rows, stride) = (5, 9);
        let src: Vec<Complex32> = (0..rows * stride).map(|i| Complex32::new(i as f32, 1.0)).collect();
        let pick = [4, 0, 0, 2, 3, 1, 4];
        let (c0, c1) = (1, 8);
        let mut dst = vec![Complex32::default(); pick.len() * (c1 - c0)];
        rows_to_columns(&src, stride, &pick, c0, c1, &mut dst);
        for (i, &r) in pick.iter().enumerate() {
            for c in c0..c1 {
                assert_eq!(dst[(c - c0) * pick.len() + i], src[r * stride + c]);
            }
        }
    }

    #[test]
    fn columns_to_rows_transposes() {
        // 10 rows: two 4 x 4 blocks and a remainder; 10 columns likewise.
        let (nr, nc, r0, r1) = (13, 10, 1, 11);
        let src: Vec<Complex32> = (0..nr * nc).map(|i| Complex32::new(i as f32, -(i as f32))).collect();
        let mut dst = vec![Complex32::default(); (r1 - r0) * nc];
        columns_to_rows(&src, nr, nc, r0, r1, &mut dst);
        for r in r0..r1 {
            for c in 0..nc {
                assert_eq!(dst[(r - r0) * nc + c], src[c * nr + r]);
            }
        }
    }

    #[test]
    fn dot_matches_plain_sum() {
        let w: Vec<f32> = (0..37).map(|i| i as f32 * 0.5).collect();
        let x: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.01).collect();
        let plain: f32 = w.iter().zip(&x).map(|(a, b)| a * b).sum();
        assert!((dot(&w, &x) - plain).abs() <= 1e-4 * plain.abs());
    }
}
