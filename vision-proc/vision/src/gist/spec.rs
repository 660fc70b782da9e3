//! The formulas of docs/vision.md ("The descriptor") that both implementations share:
//! sizes, symmetric padding, frequency grids, the filters and block edges.
//! Kept in one place so the reference and the fast path cannot drift apart.

use super::{GistError, GistParams};

/// Smallest even integer `>= n` whose only prime factors are 2, 3 and 5.
pub fn smooth(n: usize) -> usize {
    let mut m = n.max(2);
    loop {
        if m.is_multiple_of(2) {
            let mut r = m;
            for p in [2, 3, 5] {
                while r.is_multiple_of(p) {
                    r /= p;
                }
            }
            if r == 1 {
                return m;
            }
        }
        m += 1;
    }
}

/// Index into a signal of length `len` for position `i` (relative to its
/// first sample) under symmetric padding that repeats the edge sample
/// (`[b a | a b c | c b]`). Works for pads longer than the signal, like
/// MATLAB's `padarray(..., 'symmetric')`.
pub fn reflect(i: isize, len: usize) -> usize {
    let period = 2 * len as isize;
    let m = i.rem_euclid(period) as usize;
    if m < len {
        m
    } else {
        2 * len - 1 - m
    }
}

/// Signed integer frequency of DFT index `k` on a grid of even size `n`
/// (`fftshift` layout of `-n/2 ..= n/2 - 1`).
pub fn freq(k: usize, n: usize) -> i64 {
    if k < n / 2 {
        k as i64
    } else {
        k as i64 - n as i64
    }
}

/// Width of the whitening/normalisation margin (section 2).
pub const PREFILTER_PAD: usize = 5;

/// Sizes derived from the image size and the parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Geometry {
    pub rows: usize,
    pub cols: usize,
    /// Prefilter: size after the 5-pixel margin, and the square FFT size.
    pub sn: usize,
    pub sm: usize,
    pub n_pre: usize,
    /// Gabor stage: padded FFT size and the offsets of the interior.
    pub nr: usize,
    pub nc: usize,
    pub top: usize,
    pub left: usize,
}

impl Geometry {
    pub fn new(params: &GistParams, rows: usize, cols: usize) -> Result<Self, GistError> {
        params.validate()?;
        if rows == 0 || cols == 0 {
            return Err(GistError::EmptyImage { rows, cols });
        }
        if rows < params.blocks || cols < params.blocks {
            return Err(GistError::TooSmall { rows, cols, blocks: params.blocks });
        }
        let sn = rows + 2 * PREFILTER_PAD;
        let sm = cols + 2 * PREFILTER_PAD;
        let n_pre = smooth(sn.max(sm));
        let nr = smooth(rows + 2 * params.boundary);
        let nc = smooth(cols + 2 * params.boundary);
        Ok(Self { rows, cols, sn, sm, n_pre, nr, nc, top: (nr - rows) / 2, left: (nc - cols) / 2 })
    }
}

/// Grey image scaled to [0, 255] (section 1). A constant frame has no
/// contrast to scale: it becomes all zeros (and so yields all-zero features)
/// instead of dividing by zero.
pub fn grey_scaled(rgb: &[u8], out: &mut [f64]) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (o, px) in out.iter_mut().zip(rgb.chunks_exact(3)) {
        let v = (px[0] as f64 + px[1] as f64 + px[2] as f64) / 3.0;
        lo = lo.min(v);
        hi = hi.max(v);
        *o = v;
    }
    let range = hi - lo;
    if range > 0.0 {
        let k = 255.0 / range;
        out.iter_mut().for_each(|v| *v = (*v - lo) * k);
    } else {
        out.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// `s1` of the prefilter Gaussian.
pub fn prefilter_sigma(params: &GistParams) -> f64 {
    params.fc_prefilt / std::f64::consts::LN_2.sqrt()
}

/// Prefilter Gaussian `exp(-(fx^2 + fy^2) / s1^2)` at integer frequencies.
pub fn prefilter_gain(fx: i64, fy: i64, s1: f64) -> f64 {
    (-((fx * fx + fy * fy) as f64) / (s1 * s1)).exp()
}

/// One Gabor filter of the bank (section 3).
#[derive(Debug, Clone, Copy)]
pub struct Gabor {
    pub f0: f64,
    pub b: f64,
    pub theta: f64,
}

/// The bank in output order (scale-major).
pub fn gabor_bank(params: &GistParams) -> Vec<Gabor> {
    let mut bank = Vec::new();
    for (i, &o) in params.orientations_per_scale.iter().enumerate() {
        let f0 = 0.3 / 1.85f64.powi(i as i32);
        let b = 16.0 * (o * o) as f64 / (32.0 * 32.0);
        for j in 0..o {
            bank.push(Gabor { f0, b, theta: std::f64::consts::PI * j as f64 / o as f64 });
        }
    }
    bank
}

impl Gabor {
    /// Gain at signed integer frequency `(fx, fy)` on an `nr x nc` grid.
    pub fn gain(&self, fx: i64, fy: i64, nc: usize) -> f64 {
        use std::f64::consts::PI;
        const A: f64 = 0.35;
        let (x, y) = (fx as f64, fy as f64);
        let fr = (x * x + y * y).sqrt();
        let mut tr = y.atan2(x) + self.theta;
        if tr < -PI {
            tr += 2.0 * PI;
        } else if tr > PI {
            tr -= 2.0 * PI;
        }
        let u = fr / nc as f64 / self.f0 - 1.0;
        (-10.0 * A * u * u - 2.0 * self.b * PI * tr * tr).exp()
    }
}

/// Block edges `fix(linspace(0, size, blocks + 1))`.
pub fn block_edges(size: usize, blocks: usize) -> Vec<usize> {
    (0..=blocks).map(|m| m * size / blocks).collect()
}

/// Output index of filter `k`, column block `bc`, row block `br`.
pub fn feature_index(k: usize, bc: usize, br: usize, blocks: usize) -> usize {
    k * blocks * blocks + bc * blocks + br
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_matches_spec_examples() {
        assert_eq!(smooth(414), 432);
        assert_eq!(smooth(564), 576);
        assert_eq!(smooth(510), 512);
        assert_eq!(smooth(7), 8);
        assert_eq!(smooth(1), 2);
    }

    #[test]
    fn reflect_repeats_edge_sample() {
        // [a b c] padded by 2: [b a | a b c | c b]
        let idx: Vec<usize> = (-2..5).map(|i| reflect(i, 3)).collect();
        assert_eq!(idx, vec![1, 0, 0, 1, 2, 2, 1]);
        // Longer than the signal: keeps mirroring.
        assert_eq!(reflect(-4, 3), 2);
        assert_eq!(reflect(7, 3), 1);
    }

    #[test]
    fn geometry_of_default_frame() {
        let g = Geometry::new(&GistParams::default(), 350, 500).unwrap();
        assert_eq!((g.nr, g.nc, g.top, g.left, g.n_pre), (432, 576, 41, 38, 512));
    }

    #[test]
    fn block_edges_are_floor_linspace() {
        assert_eq!(block_edges(350, 8), vec![0, 43, 87, 131, 175, 218, 262, 306, 350]);
    }
}
