//! Feature-range tuning (thesis 4.2.1): the coding range of the GIST
//! features from the training frames' statistics, by the `vision` library's rule
//! (pooled 1st..99th percentile), one range for all features as in the
//! thesis; per-feature ranges (the same rule per feature) for comparison.

use qhebb::input::{FeatureRange, InputCoder};
use qhebb::offline::{ErrorStats, Sample};
use serde::Serialize;
use vision::feature_stats::summarise;

use super::grid::Group;
use super::{run_group, Split, TuneError, TuneSpec, K_IN};

/// The ranges the statistics suggest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeChoice {
    /// One range for every feature.
    pub shared: [f32; 2],
    /// One range per feature.
    #[serde(skip)]
    pub per_feature: Vec<[f32; 2]>,
    /// Frames the statistics came from.
    pub frames: usize,
}

fn stats_err(e: vision::feature_stats::StatsError) -> TuneError {
    TuneError::FeatureStats(e)
}

impl RangeChoice {
    pub fn from_samples(samples: &[Sample]) -> Result<Self, TuneError> {
        let frames: Vec<Vec<f32>> = samples.iter().map(|s| s.features.clone()).collect();
        let all = summarise(&frames).map_err(stats_err)?;
        let n = frames.first().map_or(0, Vec::len);
        let mut per_feature = Vec::with_capacity(n);
        for i in 0..n {
            let column: Vec<Vec<f32>> = frames.iter().map(|f| vec![f[i]]).collect();
            let s = summarise(&column).map_err(stats_err)?;
            per_feature.push([s.alpha as f32, s.beta as f32]);
        }
        Ok(Self { shared: [all.alpha as f32, all.beta as f32], per_feature, frames: frames.len() })
    }

    /// Smallest low and largest high end of the per-feature ranges.
    pub fn per_feature_span(&self) -> [f32; 2] {
        self.per_feature.iter().fold([f32::INFINITY, f32::NEG_INFINITY], |[lo, hi], r| [lo.min(r[0]), hi.max(r[1])])
    }
}

/// One range's test error with a fixed configuration.
#[derive(Debug, Clone, Serialize)]
pub struct RangeComparison {
    pub label: String,
    pub range: String,
    pub errors: ErrorStats,
}

fn describe(range: &FeatureRange) -> String {
    match range {
        FeatureRange::Shared([lo, hi]) => format!("[{lo:.4}, {hi:.4}]"),
        FeatureRange::PerFeature(r) => format!("{} ranges", r.len()),
    }
}

/// Trains `group` for `epochs` with each candidate range and scores it.
pub fn compare(group: &Group, epochs: usize, split: &Split, candidates: &[(String, FeatureRange)], spec: &TuneSpec) -> Result<Vec<RangeComparison>, TuneError> {
    let features = split.train.first().map_or(0, |s| s.features.len());
    let mut out = Vec::new();
    for (label, range) in candidates {
        let coder = InputCoder::new(K_IN, features, range)?;
        let (r, _) = run_group(group, &[epochs], split, &coder, spec)?;
        let errors = r.first().map(|r| r.errors).unwrap_or_default();
        out.push(RangeComparison { label: label.clone(), range: describe(range), errors });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_follow_the_percentile_rule() {
        // Feature 0 spans 0..100, feature 1 spans 1000..1100.
        let samples: Vec<Sample> = (0..=100).map(|i| Sample { features: vec![i as f32, 1000.0 + i as f32], steering: 0.0 }).collect();
        let c = RangeChoice::from_samples(&samples).unwrap();
        assert!((c.per_feature[0][0] - 1.0).abs() < 1e-3 && (c.per_feature[0][1] - 99.0).abs() < 1e-3);
        assert!((c.per_feature[1][0] - 1001.0).abs() < 1e-3, "{:?}", c.per_feature[1]);
        assert!(c.shared[0] < 5.0 && c.shared[1] > 1050.0, "{:?}", c.shared);
        assert_eq!(c.per_feature_span(), [c.per_feature[0][0], c.per_feature[1][1]]);
    }
}
