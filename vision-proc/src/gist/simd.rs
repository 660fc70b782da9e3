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
/// which compile to vector shuffles and one 4-wide store per row.
#[inline(always)]
pub(super) fn four_columns_to_rows(cols: [&[Complex32]; 4], rows: usize, dst: &mut [Complex32], stride: usize) {
    let cols = cols.map(|c| &c[..rows]);
    for j in 0..rows {
        let d = &mut dst[j * stride..j * stride + 4];
        for k in 0..4 {
            d[k] = cols[k][j];
        }
    }
}

avx2_dispatch! {
/// Rows `r0..r1` of a column-major `nr x nc` matrix (`src[c * nr + r]`)
/// into the row-major `dst` (`dst[(r - r0) * nc + c]`).
pub(super) fn columns_to_rows(src: &[Complex32], nr: usize, nc: usize, r0: usize, r1: usize, dst: &mut [Complex32]) {
    let col = |c: usize| &src[c * nr + r0..c * nr + r1];
    let mut c = 0;
    while c + 4 <= nc {
        four_columns_to_rows(std::array::from_fn(|k| col(c + k)), r1 - r0, &mut dst[c..], nc);
        c += 4;
    }
    for c in c..nc {
        for (j, v) in col(c).iter().enumerate() {
            dst[j * nc + c] = *v;
        }
    }
}
}

avx2_dispatch! {
/// Columns `c0..c1` of the rows `rows` (in that order) of the row-major
/// `src` (`stride` per row) into the column-major `dst`
/// (`dst[(c - c0) * rows.len() + i] = src[rows[i] * stride + c]`).
pub(super) fn rows_to_columns(src: &[Complex32], stride: usize, rows: &[usize], c0: usize, c1: usize, dst: &mut [Complex32]) {
    let n = rows.len();
    let row = |i: usize| &src[rows[i] * stride + c0..rows[i] * stride + c1];
    let mut i = 0;
    while i + 4 <= n {
        four_columns_to_rows(std::array::from_fn(|k| row(i + k)), c1 - c0, &mut dst[i..], n);
        i += 4;
    }
    for i in i..n {
        for (j, v) in row(i).iter().enumerate() {
            dst[j * n + i] = *v;
        }
    }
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
        let mut dst = vec![Complex32::default(); pick.len() * 3];
        rows_to_columns(&src, stride, &pick, 2, 5, &mut dst);
        for (i, &r) in pick.iter().enumerate() {
            for c in 2..5 {
                assert_eq!(dst[(c - 2) * pick.len() + i], src[r * stride + c]);
            }
        }
    }

    #[test]
    fn columns_to_rows_transposes() {
        let (nr, nc) = (7, 10);
        let src: Vec<Complex32> = (0..nr * nc).map(|i| Complex32::new(i as f32, -(i as f32))).collect();
        let mut dst = vec![Complex32::default(); 3 * nc];
        columns_to_rows(&src, nr, nc, 2, 5, &mut dst);
        for r in 2..5 {
            for c in 0..nc {
                assert_eq!(dst[(r - 2) * nc + c], src[c * nr + r]);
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
