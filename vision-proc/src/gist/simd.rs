//! Run-time CPU dispatch for the per-pixel loops of the fast path. The
//! workspace builds for baseline x86-64 (SSE2); the loops around the FFTs
//! (fold, magnitudes, block sums, transposes) run about twice as fast when
//! compiled for AVX2 + FMA, which every machine we run on has. rustfft
//! already dispatches its own kernels the same way.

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_matches_plain_sum() {
        let w: Vec<f32> = (0..37).map(|i| i as f32 * 0.5).collect();
        let x: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.01).collect();
        let plain: f32 = w.iter().zip(&x).map(|(a, b)| a * b).sum();
        assert!((dot(&w, &x) - plain).abs() <= 1e-4 * plain.abs());
    }
}
