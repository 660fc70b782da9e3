//! The literal form of the specification, in f64: full complex FFTs, one
//! full-size inverse FFT per filter. Slow (allocates, plans per call) and
//! kept only as the baseline the fast path is measured against.

use super::spec::{self, Geometry};
use super::{GistError, GistParams};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

/// 2-D DFT in place on a row-major `rows x cols` grid (`inverse` normalises).
fn fft2(planner: &mut FftPlanner<f64>, data: &mut [Complex64], rows: usize, cols: usize, inverse: bool) {
    let (row_fft, col_fft) = if inverse {
        (planner.plan_fft_inverse(cols), planner.plan_fft_inverse(rows))
    } else {
        (planner.plan_fft_forward(cols), planner.plan_fft_forward(rows))
    };
    row_fft.process(data);
    let mut col = vec![Complex64::default(); rows];
    for c in 0..cols {
        for r in 0..rows {
            col[r] = data[r * cols + c];
        }
        col_fft.process(&mut col);
        for r in 0..rows {
            data[r * cols + c] = col[r];
        }
    }
    if inverse {
        let k = 1.0 / (rows * cols) as f64;
        data.iter_mut().for_each(|v| *v *= k);
    }
}

/// Symmetric padding of a `rows x cols` image into an `out_rows x out_cols`
/// grid with the image's top-left at (`top`, `left`).
fn pad(img: &[f64], rows: usize, cols: usize, out_rows: usize, out_cols: usize, top: usize, left: usize) -> Vec<f64> {
    let mut out = vec![0.0; out_rows * out_cols];
    for r in 0..out_rows {
        let sr = spec::reflect(r as isize - top as isize, rows);
        for c in 0..out_cols {
            out[r * out_cols + c] = img[sr * cols + spec::reflect(c as isize - left as isize, cols)];
        }
    }
    out
}

/// Low-pass `ifft2(fft2(x) * gf)` on the square `n x n` grid.
fn lowpass(planner: &mut FftPlanner<f64>, x: &[f64], n: usize, s1: f64) -> Vec<Complex64> {
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    fft2(planner, &mut buf, n, n, false);
    for r in 0..n {
        for c in 0..n {
            buf[r * n + c] *= spec::prefilter_gain(spec::freq(c, n), spec::freq(r, n), s1);
        }
    }
    fft2(planner, &mut buf, n, n, true);
    buf
}

/// Section 2: whitening and local contrast normalisation; returns the
/// `rows x cols` prefiltered image.
pub fn prefilter(params: &GistParams, geo: &Geometry, grey: &[f64]) -> Vec<f64> {
    let w = spec::PREFILTER_PAD;
    let n = geo.n_pre;
    let s1 = spec::prefilter_sigma(params);
    let logged: Vec<f64> = grey.iter().map(|&v| (v + 1.0).ln()).collect();
    // Margin on all sides, then extend at the end to n x n; both symmetric.
    let margin = pad(&logged, geo.rows, geo.cols, geo.sn, geo.sm, w, w);
    let img = pad(&margin, geo.sn, geo.sm, n, n, 0, 0);
    let low = lowpass(&mut FftPlanner::new(), &img, n, s1);
    let o: Vec<f64> = img.iter().zip(&low).map(|(v, l)| v - l.re).collect();
    let o2: Vec<f64> = o.iter().map(|v| v * v).collect();
    let local = lowpass(&mut FftPlanner::new(), &o2, n, s1);
    let mut out = vec![0.0; geo.rows * geo.cols];
    for r in 0..geo.rows {
        for c in 0..geo.cols {
            let i = (r + w) * n + (c + w);
            out[r * geo.cols + c] = o[i] / (0.2 + local[i].norm().sqrt());
        }
    }
    out
}

/// The descriptor of an RGB frame (`rows * cols * 3` bytes), per the spec.
pub fn gist(params: &GistParams, rgb: &[u8], rows: usize, cols: usize) -> Result<Vec<f32>, GistError> {
    let geo = Geometry::new(params, rows, cols)?;
    if rgb.len() != rows * cols * 3 {
        return Err(GistError::InputSize { expected: rows * cols * 3, got: rgb.len() });
    }
    let mut grey = vec![0.0; rows * cols];
    spec::grey_scaled(rgb, &mut grey);
    let pre = prefilter(params, &geo, &grey);

    let (nr, nc) = (geo.nr, geo.nc);
    let padded = pad(&pre, rows, cols, nr, nc, geo.top, geo.left);
    let mut planner = FftPlanner::new();
    let mut spectrum: Vec<Complex64> = padded.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    fft2(&mut planner, &mut spectrum, nr, nc, false);

    let blocks = params.blocks;
    let er = spec::block_edges(rows, blocks);
    let ec = spec::block_edges(cols, blocks);
    let mut out = vec![0.0f32; params.n_features()];
    let mut resp = vec![Complex64::default(); nr * nc];
    for (k, gabor) in spec::gabor_bank(params).iter().enumerate() {
        for r in 0..nr {
            for c in 0..nc {
                let g = gabor.gain(spec::freq(c, nc), spec::freq(r, nr), nc);
                resp[r * nc + c] = spectrum[r * nc + c] * g;
            }
        }
        fft2(&mut planner, &mut resp, nr, nc, true);
        for bc in 0..blocks {
            for br in 0..blocks {
                let mut sum = 0.0;
                for r in er[br]..er[br + 1] {
                    for c in ec[bc]..ec[bc + 1] {
                        sum += resp[(r + geo.top) * nc + c + geo.left].norm();
                    }
                }
                let count = ((er[br + 1] - er[br]) * (ec[bc + 1] - ec[bc])) as f64;
                out[spec::feature_index(k, bc, br, blocks)] = (sum / count) as f32;
            }
        }
    }
    Ok(out)
}
