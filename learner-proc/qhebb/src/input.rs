//! Channel coding of the perception input: each feature coded with K_in
//! channels over its range (one range for all features, or one per feature),
//! by the one channel coder ([`crate::channel`]).

use crate::channel::{ChannelCoder, ChannelError, SparseChannels};
use serde::{Deserialize, Serialize};

use crate::error::LearnError;

/// The feature coding range(s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FeatureRange {
    /// `[lo, hi]` for every feature (the thesis' choice).
    Shared([f32; 2]),
    /// One `[lo, hi]` per feature.
    PerFeature(Vec<[f32; 2]>),
}

impl Default for FeatureRange {
    fn default() -> Self {
        FeatureRange::Shared([0.0, 1.0])
    }
}

/// Why an input coder cannot be built.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("feature range: {0}")]
    Channel(#[from] ChannelError),
    #[error("{got} per-feature ranges for {expected} features")]
    RangeCount { got: usize, expected: usize },
}

/// Codes a feature vector into one [`SparseChannels`] per feature.
#[derive(Debug, Clone, PartialEq)]
pub struct InputCoder {
    coders: Vec<ChannelCoder>,
    features: usize,
}

impl InputCoder {
    pub fn new(k_in: usize, features: usize, range: &FeatureRange) -> Result<Self, InputError> {
        let coders = match range {
            FeatureRange::Shared([lo, hi]) => vec![ChannelCoder::new(k_in, *lo, *hi)?],
            FeatureRange::PerFeature(r) => {
                if r.len() != features {
                    return Err(InputError::RangeCount { got: r.len(), expected: features });
                }
                r.iter().map(|[lo, hi]| ChannelCoder::new(k_in, *lo, *hi)).collect::<Result<_, _>>()?
            }
        };
        Ok(Self { coders, features })
    }

    pub fn features(&self) -> usize {
        self.features
    }

    /// Codes `features` into `out` (resized); a wrong length or a NaN or
    /// infinite feature is refused before anything is coded.
    pub fn encode_into(&self, features: &[f32], out: &mut Vec<SparseChannels>) -> Result<(), LearnError> {
        if features.len() != self.features {
            return Err(LearnError::InputLength { got: features.len(), expected: self.features });
        }
        if let Some((index, &value)) = features.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LearnError::NonFiniteFeature { index, value });
        }
        out.clear();
        if let [coder] = self.coders.as_slice() {
            out.extend(features.iter().map(|&v| coder.encode(v)));
        } else {
            out.extend(features.iter().zip(&self.coders).map(|(&v, c)| c.encode(v)));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_refuses() {
        let c = InputCoder::new(7, 3, &FeatureRange::Shared([0.0, 2.0])).unwrap();
        let mut out = Vec::new();
        c.encode_into(&[0.0, 1.0, 2.0], &mut out).unwrap();
        assert_eq!(out.len(), 3);
        assert_eq!(out[1].first, 2); // centre channel 3 for the mid value
        assert!(matches!(c.encode_into(&[0.0, f32::NAN, 1.0], &mut out), Err(LearnError::NonFiniteFeature { index: 1, .. })));
        assert!(matches!(c.encode_into(&[0.0], &mut out), Err(LearnError::InputLength { .. })));
        let per = InputCoder::new(7, 2, &FeatureRange::PerFeature(vec![[0.0, 1.0], [10.0, 20.0]])).unwrap();
        per.encode_into(&[0.5, 15.0], &mut out).unwrap();
        assert_eq!(out[0], out[1]);
        assert!(InputCoder::new(7, 3, &FeatureRange::PerFeature(vec![[0.0, 1.0]])).is_err());
        assert!(InputCoder::new(7, 3, &FeatureRange::Shared([1.0, 1.0])).is_err());
    }
}
