//! Model parameters (docs/learning-impl.md): sizes, learning rate, exponent, training
//! threshold and the prediction rule, validated before a model is built.

use serde::{Deserialize, Serialize};

/// Why a parameter set is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("learning rate gamma = {0} is outside (0, 1]")]
    Gamma(f64),
    #[error("exponent q = {0} must be finite and > 0")]
    Q(f64),
    #[error("{what} channel count K = {k} is below the minimum of 3")]
    Channels { what: &'static str, k: usize },
    #[error("feature count must be at least 1")]
    NoFeatures,
    #[error("training threshold tau = {0} must be finite and >= 0")]
    Tau(f32),
    #[error("coherence exponent kappa = {0} must be finite and >= 0")]
    Kappa(f64),
    #[error("steering coding range [{0}, {1}] must be finite with lo < hi inside [-1, 1]")]
    SteerRange(f32, f32),
    #[error("could not parse model parameters: {0}")]
    Toml(String),
    #[error("decoder blend ratio must be in (0, 1], got {0}")]
    BlendRatio(f32),
    #[error("{what} = {value} is above the limit of {max}")]
    TooLarge { what: &'static str, value: u128, max: u128 },
}

/// The most channels per axis (the thesis uses at most 21).
pub const MAX_CHANNELS: usize = 1024;
/// The most input features (GIST gives 2048).
pub const MAX_FEATURES: usize = 1 << 16;
/// The most linkage-matrix entries, `k_out * k_in * features`: 2^28 f64
/// entries are 2 GiB, where the thesis' model has 100 352.
pub const MAX_ENTRIES: u128 = 1 << 28;

/// How the linkage matrix turns an input into an output channel vector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "lowercase", deny_unknown_fields)]
pub enum PredictionRule {
    /// `y = sum_j x_j coh_j^kappa n_j`: flat (uninformative) columns weigh less.
    Coherence { kappa: f64 },
    /// The thesis' plain product `y = C x`.
    Plain,
}

impl Default for PredictionRule {
    fn default() -> Self {
        PredictionRule::Coherence { kappa: 8.0 }
    }
}

/// How the frozen (test) model's output channel vector becomes a steering
/// value. Training always uses docs/learning-impl.md's decoder (`strongest`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "lowercase", deny_unknown_fields)]
pub enum Decoder {
    /// docs/learning-impl.md: the strongest valid mode.
    #[default]
    Strongest,
    /// Beyond docs/learning-impl.md: a separate second mode at least `ratio` times as
    /// strong as the strongest is averaged in (`ChannelCoder::decode_blend`).
    Blend { ratio: f32 },
}

impl Decoder {
    pub fn validate(&self) -> Result<(), ParamError> {
        match *self {
            Decoder::Blend { ratio } if ratio.is_nan() || ratio <= 0.0 || ratio > 1.0 => Err(ParamError::BlendRatio(ratio)),
            _ => Ok(()),
        }
    }
}

/// Everything that defines a qHebb model apart from what it has learned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// Output (steering) channels K.
    pub k_out: usize,
    /// Channels per input feature.
    pub k_in: usize,
    /// Number of input features (2048 GIST features).
    pub features: usize,
    /// Learning rate gamma in (0, 1].
    pub gamma: f64,
    /// qHebb exponent q > 0.
    pub q: f64,
    /// Training threshold: train when `|p - a| > tau`.
    pub tau: f32,
    /// Prediction rule.
    pub prediction: PredictionRule,
    /// Steering range `[lo, hi]` the `k_out` channels cover (docs/learning-impl.md's
    /// `[-1, 1]` by default). Labels outside are clamped by the coder; a
    /// range matched to the auto-pilot's steering gives finer channels
    /// (docs/learning-impl.md).
    pub steer_range: [f32; 2],
}

impl Default for ModelParams {
    fn default() -> Self {
        Self { k_out: 7, k_in: 7, features: 2048, gamma: 0.05, q: 7.0, tau: 0.1, prediction: PredictionRule::default(), steer_range: [-1.0, 1.0] }
    }
}

impl ModelParams {
    /// Refuses parameters the update or the decoder cannot work with.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(ParamError::Gamma(self.gamma));
        }
        if !(self.q.is_finite() && self.q > 0.0) {
            return Err(ParamError::Q(self.q));
        }
        if self.k_out < 3 {
            return Err(ParamError::Channels { what: "output", k: self.k_out });
        }
        if self.k_in < 3 {
            return Err(ParamError::Channels { what: "input", k: self.k_in });
        }
        if self.features == 0 {
            return Err(ParamError::NoFeatures);
        }
        // Before anything is allocated: a config or a file can ask for terabytes.
        let bound = |what, value: usize, max: usize| {
            if value > max {
                return Err(ParamError::TooLarge { what, value: value as u128, max: max as u128 });
            }
            Ok(())
        };
        bound("output channels k_out", self.k_out, MAX_CHANNELS)?;
        bound("input channels k_in", self.k_in, MAX_CHANNELS)?;
        bound("features", self.features, MAX_FEATURES)?;
        let entries = self.k_out as u128 * self.k_in as u128 * self.features as u128;
        if entries > MAX_ENTRIES {
            return Err(ParamError::TooLarge { what: "linkage matrix entries k_out * k_in * features", value: entries, max: MAX_ENTRIES });
        }
        if !(self.tau.is_finite() && self.tau >= 0.0) {
            return Err(ParamError::Tau(self.tau));
        }
        let [lo, hi] = self.steer_range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi && lo >= -1.0 && hi <= 1.0) {
            return Err(ParamError::SteerRange(lo, hi));
        }
        if let PredictionRule::Coherence { kappa } = self.prediction {
            if !(kappa.is_finite() && kappa >= 0.0) {
                return Err(ParamError::Kappa(kappa));
            }
        }
        Ok(())
    }

    /// The steering coder: `k_out` channels over `steer_range`.
    pub fn output_coder(&self) -> Result<crate::channel::ChannelCoder, ParamError> {
        let [lo, hi] = self.steer_range;
        crate::channel::ChannelCoder::new(self.k_out, lo, hi).map_err(|_| ParamError::Channels { what: "output", k: self.k_out })
    }

    /// Input channels: `features * k_in` (14336 for 2048 x 7).
    pub fn inputs(&self) -> usize {
        self.features * self.k_in
    }

    /// Parses and validates a TOML table.
    pub fn from_toml(text: &str) -> Result<Self, ParamError> {
        let p: Self = toml::from_str(text).map_err(|e| ParamError::Toml(e.to_string()))?;
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_toml_round_trips() {
        let p = ModelParams::default();
        p.validate().unwrap();
        let text = toml::to_string(&p).unwrap();
        assert_eq!(ModelParams::from_toml(&text).unwrap(), p);
        let plain = ModelParams::from_toml("gamma = 0.2\nq = 3.0\n[prediction]\nrule = \"plain\"\n").unwrap();
        assert_eq!(plain.prediction, PredictionRule::Plain);
        assert_eq!(plain.gamma, 0.2);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let base = ModelParams::default();
        let bad = [
            ModelParams { gamma: 0.0, ..base },
            ModelParams { gamma: 1.5, ..base },
            ModelParams { gamma: f64::NAN, ..base },
            ModelParams { q: 0.0, ..base },
            ModelParams { q: -1.0, ..base },
            ModelParams { k_out: 2, ..base },
            ModelParams { k_in: 2, ..base },
            ModelParams { features: 0, ..base },
            ModelParams { tau: -0.1, ..base },
            ModelParams { prediction: PredictionRule::Coherence { kappa: -1.0 }, ..base },
            ModelParams { steer_range: [0.3, -0.3], ..base },
            ModelParams { steer_range: [-1.5, 1.0], ..base },
            ModelParams { steer_range: [f32::NAN, 1.0], ..base },
        ];
        for p in bad {
            assert!(p.validate().is_err(), "{p:?} accepted");
        }
        assert!(ModelParams { gamma: 1.0, ..base }.validate().is_ok());
        assert!(matches!(ModelParams::from_toml("gamma = 2.0"), Err(ParamError::Gamma(_))));
        assert!(matches!(ModelParams::from_toml("gamma = \"x\""), Err(ParamError::Toml(_))));
    }

    #[test]
    fn blend_ratios_outside_zero_to_one_are_refused() {
        for ratio in [0.0, -0.5, 1.01, f32::NAN] {
            assert!(matches!(Decoder::Blend { ratio }.validate(), Err(ParamError::BlendRatio(_))), "{ratio} accepted");
        }
        assert!(Decoder::Blend { ratio: 1.0 }.validate().is_ok());
        assert!(Decoder::Strongest.validate().is_ok());
        let cfg = crate::learner::LearnerConfig::from_toml("[decoder]\nrule = \"blend\"\nratio = 0.7\n").unwrap();
        assert_eq!(cfg.decoder, Decoder::Blend { ratio: 0.7 });
        assert!(crate::learner::LearnerConfig::from_toml("[decoder]\nrule = \"blend\"\nratio = 2.0\n").is_err());
        assert_eq!(crate::learner::LearnerConfig::default().decoder, Decoder::Strongest);
    }
}
