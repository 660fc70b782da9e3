//! Per-feature statistics over recorded frames and the coding range rule
//! (thesis 4.2.1: one channel-coding range `[alpha, beta]` for all GIST
//! features, chosen from their distribution over a data set).
//!
//! Rule: `alpha` and `beta` are the 1st and 99th percentiles of all feature
//! values of all frames pooled. One range for all features, as in the
//! thesis; percentiles instead of min/max so that a few outliers do not
//! stretch the range and starve the 7 channels of resolution (values outside
//! clamp to the edge channels).

use serde::Serialize;

/// Pooled quantiles used by the rule.
pub const LOW_QUANTILE: f64 = 0.01;
pub const HIGH_QUANTILE: f64 = 0.99;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub std: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub frames: usize,
    pub per_feature: Vec<Stat>,
    /// Suggested coding range `[alpha, beta]` for every feature.
    pub alpha: f64,
    pub beta: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StatsError {
    #[error("no frames given")]
    NoFrames,
    #[error("frame {index} has {got} features, the first had {expected}")]
    Length { index: usize, expected: usize, got: usize },
    #[error("frame {index} feature {feature} is not finite")]
    NotFinite { index: usize, feature: usize },
}

/// Statistics of `frames` (each one descriptor).
pub fn summarise(frames: &[Vec<f32>]) -> Result<Summary, StatsError> {
    let first = frames.first().ok_or(StatsError::NoFrames)?;
    let n = first.len();
    let mut pooled = Vec::with_capacity(n * frames.len());
    let mut acc = vec![(f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64); n];
    for (index, frame) in frames.iter().enumerate() {
        if frame.len() != n {
            return Err(StatsError::Length { index, expected: n, got: frame.len() });
        }
        for (feature, (&v, a)) in frame.iter().zip(acc.iter_mut()).enumerate() {
            if !v.is_finite() {
                return Err(StatsError::NotFinite { index, feature });
            }
            let v = v as f64;
            a.0 = a.0.min(v);
            a.1 = a.1.max(v);
            a.2 += v;
            a.3 += v * v;
            pooled.push(v);
        }
    }
    let count = frames.len() as f64;
    let per_feature = acc
        .iter()
        .map(|&(min, max, sum, sq)| {
            let mean = sum / count;
            Stat { min, max, mean, std: (sq / count - mean * mean).max(0.0).sqrt() }
        })
        .collect();
    pooled.sort_by(f64::total_cmp);
    let (alpha, mut beta) = (quantile(&pooled, LOW_QUANTILE), quantile(&pooled, HIGH_QUANTILE));
    if beta <= alpha {
        // Degenerate data (e.g. constant frames): keep a usable range.
        beta = alpha + 1.0;
    }
    Ok(Summary { frames: frames.len(), per_feature, alpha, beta })
}

/// Linear-interpolated quantile of sorted, non-empty data.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    let next = sorted[(i + 1).min(sorted.len() - 1)];
    sorted[i] * (1.0 - f) + next * f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_feature_moments() {
        let s = summarise(&[vec![1.0, 10.0], vec![3.0, 10.0]]).unwrap();
        assert_eq!(s.per_feature[0], Stat { min: 1.0, max: 3.0, mean: 2.0, std: 1.0 });
        assert_eq!(s.per_feature[1].std, 0.0);
    }

    #[test]
    fn range_is_pooled_percentiles() {
        let frames: Vec<Vec<f32>> = (0..=100).map(|i| vec![i as f32, i as f32]).collect();
        let s = summarise(&frames).unwrap();
        assert!((s.alpha - 1.0).abs() < 1e-9 && (s.beta - 99.0).abs() < 1e-9, "{} {}", s.alpha, s.beta);
    }

    #[test]
    fn bad_input_is_refused() {
        assert_eq!(summarise(&[]), Err(StatsError::NoFrames));
        assert!(matches!(summarise(&[vec![1.0], vec![1.0, 2.0]]), Err(StatsError::Length { .. })));
        assert!(matches!(summarise(&[vec![f32::NAN]]), Err(StatsError::NotFinite { .. })));
        let s = summarise(&[vec![0.0; 4]]).unwrap();
        assert!(s.beta > s.alpha);
    }
}
