//! The GIST descriptor of docs/vision.md ("The descriptor") (LMgist with FFT-friendly
//! padded sizes).
//!
//! [`Gist`] is the fast, allocation-free path used per frame;
//! [`reference`] is the literal form of the specification (one full-size
//! inverse FFT per filter), kept as the accuracy and speed baseline.

mod fast;
mod filters;
mod prefilter;
pub mod reference;
mod simd;
pub(crate) mod spec;
mod split;
#[cfg(feature = "baselines")]
pub mod straightforward;
mod workers;

pub use fast::{FastOptions, Gist, PhaseTimes};
pub use spec::smooth;

use serde::{Deserialize, Serialize};

/// GIST parameters; the defaults give 2048 features for 500x350.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GistParams {
    /// Blocks per axis (`blocks x blocks` averages per filter).
    pub blocks: usize,
    /// Orientations of each scale; its length is the number of scales.
    pub orientations_per_scale: Vec<usize>,
    /// Prefilter cut-off (cycles per image).
    pub fc_prefilt: f64,
    /// Symmetric padding around the image before the Gabor filtering.
    pub boundary: usize,
}

impl Default for GistParams {
    fn default() -> Self {
        Self { blocks: 8, orientations_per_scale: vec![8, 8, 8, 8], fc_prefilt: 4.0, boundary: 32 }
    }
}

impl GistParams {
    /// Number of Gabor filters.
    pub fn n_filters(&self) -> usize {
        self.orientations_per_scale.iter().sum()
    }

    /// Length of the descriptor.
    pub fn n_features(&self) -> usize {
        self.n_filters() * self.blocks * self.blocks
    }

    pub fn validate(&self) -> Result<(), GistError> {
        let bad = |why: &str| Err(GistError::InvalidParams(why.to_string()));
        if self.blocks == 0 {
            return bad("blocks must be at least 1");
        }
        if self.orientations_per_scale.is_empty() || self.orientations_per_scale.contains(&0) {
            return bad("orientations_per_scale needs at least one scale, each with >= 1 orientation");
        }
        if !(self.fc_prefilt.is_finite() && self.fc_prefilt > 0.0) {
            return bad("fc_prefilt must be a positive number");
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum GistError {
    #[error("invalid GIST parameters: {0}")]
    InvalidParams(String),
    #[error("empty image ({rows} x {cols})")]
    EmptyImage { rows: usize, cols: usize },
    #[error("image {rows} x {cols} is smaller than the {blocks} x {blocks} block grid")]
    TooSmall { rows: usize, cols: usize, blocks: usize },
    #[error("RGB buffer has {got} bytes, expected {expected} for the configured size")]
    InputSize { expected: usize, got: usize },
    #[error("output buffer has {got} entries, expected {expected}")]
    OutputSize { expected: usize, got: usize },
}
