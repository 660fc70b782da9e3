//! Strategy configuration: a serde enum (TOML), a compact command-line
//! spec (`siphon:0.05,0.40`), validation, and [`build`].

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::{AutopilotStrategy, GuidedEqual, GuidedLogistic, ManualStrategy, NoisyStrategy, SiphonStrategy, Strategy};

/// The noise of the noisy strategy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "lowercase", deny_unknown_fields)]
pub enum NoiseKind {
    /// `e ~ U(-r, r)`.
    Uniform { r: f32 },
    /// `e ~ N(0, sigma^2)`.
    Gaussian { sigma: f32 },
}

fn one() -> u32 {
    1
}
fn default_k() -> f32 {
    GuidedLogistic::DEFAULT_K
}
fn default_e0() -> f32 {
    GuidedLogistic::DEFAULT_E0
}

/// Which strategy runs, with its parameters. TOML: `kind = "siphon"`,
/// `t_low = 0.05`, `t_high = 0.4`; noisy: `kind = "noisy"`, `hold = 1`,
/// `noise = { dist = "uniform", r = 0.25 }`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StrategyConfig {
    #[default]
    Autopilot,
    Noisy {
        noise: NoiseKind,
        /// Frames each draw is held (1: a fresh draw every frame).
        #[serde(default = "one")]
        hold: u32,
    },
    GuidedEqual,
    GuidedLogistic {
        #[serde(default = "default_k")]
        k: f32,
        #[serde(default = "default_e0")]
        e0: f32,
    },
    Siphon {
        t_low: f32,
        t_high: f32,
        #[serde(default, skip_serializing_if = "SiphonLearning::is_always")]
        learning: SiphonLearning,
    },
    /// A person at the wheel is the label (`supervisor teach`, docs/teach.md).
    Manual,
}

/// What siphon learning trains on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SiphonLearning {
    /// docs/learning-impl.md: every frame with `|p - a| > t_low`, whoever drives.
    #[default]
    Always,
    /// Only the frames the auto-pilot drives after a take-over (and with
    /// `|p - a| > t_low`): the model learns from the corrections alone, like
    /// a driving instructor's interventions (docs/experiments.md).
    Corrections,
}

impl SiphonLearning {
    fn is_always(&self) -> bool {
        *self == SiphonLearning::Always
    }

    /// The strategy's name in specs (`NAME:T_LOW,T_HIGH`) and run names.
    pub fn spec_name(self) -> &'static str {
        match self {
            SiphonLearning::Always => "siphon",
            SiphonLearning::Corrections => "siphon-corrections",
        }
    }
}

/// The command-line forms of a strategy, as a literal: the one list that
/// parse errors ([`SPEC_FORMS`]) and every command's `--help` (`concat!`)
/// show.
#[macro_export]
macro_rules! strategy_forms {
    () => {
        "autopilot | noisy-uniform:R[,HOLD] | noisy-gauss:SIGMA[,HOLD] | guided-equal | guided-logistic[:K,E0] | siphon:T_LOW,T_HIGH | siphon-corrections:T_LOW,T_HIGH | manual"
    };
}

/// The command-line forms, listed in parse errors.
pub const SPEC_FORMS: &str = crate::strategy_forms!();

/// Why a strategy configuration is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StrategyError {
    #[error("unknown strategy spec {spec:?}; valid forms: {SPEC_FORMS}")]
    UnknownSpec { spec: String },
    #[error("strategy spec {spec:?}: {reason}; valid forms: {SPEC_FORMS}")]
    BadSpec { spec: String, reason: String },
    #[error("noise width {0} must be finite and >= 0")]
    NoiseWidth(f32),
    #[error("noise hold must be at least 1 frame")]
    Hold,
    #[error("siphon thresholds need 0 <= t_low <= t_high, got t_low = {t_low}, t_high = {t_high}")]
    Thresholds { t_low: f32, t_high: f32 },
    #[error("logistic blending needs finite k and e0, got k = {k}, e0 = {e0}")]
    Logistic { k: f32, e0: f32 },
    #[error("training threshold tau = {0} must be finite and >= 0")]
    Tau(f32),
    #[error("could not parse strategy configuration: {0}")]
    Toml(String),
}

impl StrategyConfig {
    /// Siphon learning as docs/learning-impl.md defines it (trains whoever drives).
    pub fn siphon(t_low: f32, t_high: f32) -> Self {
        StrategyConfig::Siphon { t_low, t_high, learning: SiphonLearning::Always }
    }

    pub fn validate(&self) -> Result<(), StrategyError> {
        match *self {
            StrategyConfig::Autopilot | StrategyConfig::GuidedEqual | StrategyConfig::Manual => Ok(()),
            StrategyConfig::Noisy { noise, hold } => {
                let w = match noise {
                    NoiseKind::Uniform { r } => r,
                    NoiseKind::Gaussian { sigma } => sigma,
                };
                if !(w.is_finite() && w >= 0.0) {
                    return Err(StrategyError::NoiseWidth(w));
                }
                if hold == 0 {
                    return Err(StrategyError::Hold);
                }
                Ok(())
            }
            StrategyConfig::GuidedLogistic { k, e0 } => {
                if k.is_finite() && e0.is_finite() {
                    Ok(())
                } else {
                    Err(StrategyError::Logistic { k, e0 })
                }
            }
            StrategyConfig::Siphon { t_low, t_high, .. } => {
                if t_low >= 0.0 && t_low <= t_high && t_high.is_finite() {
                    Ok(())
                } else {
                    Err(StrategyError::Thresholds { t_low, t_high })
                }
            }
        }
    }

    /// Parses and validates a TOML table (`kind = ...`).
    pub fn from_toml(text: &str) -> Result<Self, StrategyError> {
        let c: Self = toml::from_str(text).map_err(|e| StrategyError::Toml(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }
}

impl FromStr for StrategyConfig {
    type Err = StrategyError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let (name, args) = match spec.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a)),
            None => (spec.trim(), None),
        };
        let bad = |reason: String| StrategyError::BadSpec { spec: spec.to_string(), reason };
        let nums: Vec<f32> = match args {
            None => Vec::new(),
            Some(a) => a.split(',').map(|t| t.trim().parse::<f32>().map_err(|e| bad(format!("{t:?}: {e}")))).collect::<Result<_, _>>()?,
        };
        let arity = |min: usize, max: usize| {
            if nums.len() < min || nums.len() > max {
                Err(bad(format!("{name} takes {min} to {max} numbers, got {}", nums.len())))
            } else {
                Ok(())
            }
        };
        let hold = |i: usize| -> Result<u32, StrategyError> {
            match nums.get(i) {
                None => Ok(1),
                Some(&h) if h >= 1.0 && h.fract() == 0.0 && h <= u32::MAX as f32 => Ok(h as u32),
                Some(h) => Err(bad(format!("hold {h} must be a whole number >= 1"))),
            }
        };
        let config = match name {
            "autopilot" => {
                arity(0, 0)?;
                StrategyConfig::Autopilot
            }
            "noisy-uniform" => {
                arity(1, 2)?;
                StrategyConfig::Noisy { noise: NoiseKind::Uniform { r: nums[0] }, hold: hold(1)? }
            }
            "noisy-gauss" => {
                arity(1, 2)?;
                StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma: nums[0] }, hold: hold(1)? }
            }
            "manual" => {
                arity(0, 0)?;
                StrategyConfig::Manual
            }
            "guided-equal" => {
                arity(0, 0)?;
                StrategyConfig::GuidedEqual
            }
            "guided-logistic" => {
                if nums.is_empty() {
                    StrategyConfig::GuidedLogistic { k: default_k(), e0: default_e0() }
                } else {
                    arity(2, 2)?;
                    StrategyConfig::GuidedLogistic { k: nums[0], e0: nums[1] }
                }
            }
            "siphon" | "siphon-corrections" => {
                arity(2, 2)?;
                let learning = if name == "siphon" { SiphonLearning::Always } else { SiphonLearning::Corrections };
                StrategyConfig::Siphon { t_low: nums[0], t_high: nums[1], learning }
            }
            _ => return Err(StrategyError::UnknownSpec { spec: spec.to_string() }),
        };
        config.validate()?;
        Ok(config)
    }
}

/// The command-line spec (`siphon:0.05,0.4`), what reports print: it
/// parses back to the same configuration.
impl std::fmt::Display for StrategyConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let hold = |h: u32| if h == 1 { String::new() } else { format!(",{h}") };
        match *self {
            StrategyConfig::Autopilot => write!(f, "autopilot"),
            StrategyConfig::Noisy { noise: NoiseKind::Uniform { r }, hold: h } => write!(f, "noisy-uniform:{r}{}", hold(h)),
            StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma }, hold: h } => write!(f, "noisy-gauss:{sigma}{}", hold(h)),
            StrategyConfig::GuidedEqual => write!(f, "guided-equal"),
            StrategyConfig::Manual => write!(f, "manual"),
            StrategyConfig::GuidedLogistic { k, e0 } => write!(f, "guided-logistic:{k},{e0}"),
            StrategyConfig::Siphon { t_low, t_high, learning } => write!(f, "{}:{t_low},{t_high}", learning.spec_name()),
        }
    }
}

/// Builds the strategy; `tau` is the training threshold of every strategy
/// but siphon (which trains above `t_low`), `seed` drives the noise draws.
pub fn build(config: &StrategyConfig, tau: f32, seed: u64) -> Result<Box<dyn Strategy>, StrategyError> {
    config.validate()?;
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(StrategyError::Tau(tau));
    }
    Ok(match *config {
        StrategyConfig::Autopilot => Box::new(AutopilotStrategy::new(tau)),
        StrategyConfig::Noisy { noise, hold } => Box::new(NoisyStrategy::new(tau, noise, hold, seed)),
        StrategyConfig::GuidedEqual => Box::new(GuidedEqual::new(tau)),
        StrategyConfig::GuidedLogistic { k, e0 } => Box::new(GuidedLogistic::new(tau, k, e0)),
        StrategyConfig::Siphon { t_low, t_high, learning } => Box::new(SiphonStrategy::new(t_low, t_high, learning)),
        StrategyConfig::Manual => Box::new(ManualStrategy::new(tau)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse() {
        let cases = [
            ("autopilot", StrategyConfig::Autopilot),
            ("siphon:0.05,0.40", StrategyConfig::siphon(0.05, 0.4)),
            ("siphon-corrections:0.05,0.15", StrategyConfig::Siphon { t_low: 0.05, t_high: 0.15, learning: SiphonLearning::Corrections }),
            ("noisy-uniform:0.25", StrategyConfig::Noisy { noise: NoiseKind::Uniform { r: 0.25 }, hold: 1 }),
            ("noisy-gauss:0.251,5", StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma: 0.251 }, hold: 5 }),
            ("guided-equal", StrategyConfig::GuidedEqual),
            ("manual", StrategyConfig::Manual),
            ("guided-logistic", StrategyConfig::GuidedLogistic { k: 20.0, e0: 0.2 }),
            ("guided-logistic:10,0.3", StrategyConfig::GuidedLogistic { k: 10.0, e0: 0.3 }),
        ];
        for (spec, want) in cases {
            assert_eq!(spec.parse::<StrategyConfig>().unwrap(), want, "{spec}");
            // What reports print parses back to the same strategy.
            assert_eq!(want.to_string().parse::<StrategyConfig>().unwrap(), want, "{want}");
        }
        assert_eq!(StrategyConfig::siphon(0.05, 0.4).to_string(), "siphon:0.05,0.4");
        assert_eq!(StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma: 0.251 }, hold: 5 }.to_string(), "noisy-gauss:0.251,5");
    }

    #[test]
    fn bad_specs_list_the_valid_forms() {
        for spec in ["fly", "siphon:0.4,0.05", "siphon:0.1", "noisy-uniform:-0.1", "noisy-gauss:x", "noisy-uniform:0.1,0", "autopilot:1"] {
            let err = spec.parse::<StrategyConfig>().unwrap_err();
            let text = err.to_string();
            assert!(matches!(err, StrategyError::Thresholds { .. } | StrategyError::NoiseWidth(_)) || text.contains(SPEC_FORMS), "{spec}: {text}");
        }
    }

    #[test]
    fn toml_round_trips_and_validates() {
        let configs = [
            StrategyConfig::Autopilot,
            StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma: 0.251 }, hold: 3 },
            StrategyConfig::GuidedLogistic { k: 20.0, e0: 0.2 },
            StrategyConfig::siphon(0.01, 0.15),
            StrategyConfig::Siphon { t_low: 0.05, t_high: 0.15, learning: SiphonLearning::Corrections },
        ];
        for c in configs {
            let text = toml::to_string(&c).unwrap();
            assert_eq!(StrategyConfig::from_toml(&text).unwrap(), c, "{text}");
        }
        let noisy = StrategyConfig::from_toml("kind = \"noisy\"\nnoise = { dist = \"uniform\", r = 0.1 }\n").unwrap();
        assert_eq!(noisy, StrategyConfig::Noisy { noise: NoiseKind::Uniform { r: 0.1 }, hold: 1 });
        assert!(matches!(StrategyConfig::from_toml("kind = \"siphon\"\nt_low = 0.5\nt_high = 0.1\n"), Err(StrategyError::Thresholds { .. })));
        assert!(matches!(StrategyConfig::from_toml("kind = \"noisy\"\nnoise = { dist = \"gaussian\", sigma = -1.0 }\n"), Err(StrategyError::NoiseWidth(_))));
        assert!(build(&StrategyConfig::Autopilot, -1.0, 0).is_err());
    }
}
