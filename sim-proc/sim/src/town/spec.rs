//! Town specs (`town1`, `urban:42`, ...) and their errors.

use std::str::FromStr;

use super::{rural, urban, Town};

/// The canonical towns: (name, style, use in the thesis).
pub const CANONICAL_TOWNS: [(&str, &str); 4] =
    [("town1", "urban, training"), ("town2", "urban, testing (smaller than town1)"), ("town4", "rural, training"), ("town7", "rural, testing")];

/// Every form of a town spec, for error messages here and in command lines.
pub const VALID: &str = "town1, town2, town4, town7, urban:SEED, rural:SEED (SEED an unsigned integer)";

#[derive(Debug, thiserror::Error)]
pub enum TownError {
    #[error("unknown town spec {spec:?}; valid: {VALID}")]
    UnknownSpec { spec: String },
    #[error("bad seed in town spec {spec:?}: {source}; valid: {VALID}")]
    BadSeed { spec: String, source: std::num::ParseIntError },
    #[error("segment index {index} out of range for town {town}: it has {count} segments (valid 0..={})", count.saturating_sub(1))]
    SegmentOutOfRange { town: String, index: usize, count: usize },
    #[error("town generation for {spec} failed: {source}")]
    Generation { spec: String, source: GenerationError },
}

/// Why a town generator found no town for its parameters and seed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerationError {
    #[error("an urban grid needs at least 3x3 nodes, got {cols}x{rows}")]
    GridTooSmall { cols: usize, rows: usize },
    #[error("the node at {0:?} keeps four streets")]
    FourWayNode([f32; 2]),
    #[error("could not lay out road {0} without self-overlap")]
    RoadOverlap(usize),
    #[error("no {0} segment found")]
    NoSegmentOfKind(&'static str),
    #[error("only {0} segments found, need at least 8")]
    TooFewSegments(usize),
}

/// A parsed town spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TownSpec {
    Town1,
    Town2,
    Town4,
    Town7,
    Urban(u64),
    Rural(u64),
}

impl FromStr for TownSpec {
    type Err = TownError;

    fn from_str(s: &str) -> Result<Self, TownError> {
        let lower = s.trim().to_ascii_lowercase();
        let seed = |rest: &str| rest.parse::<u64>().map_err(|e| TownError::BadSeed { spec: s.to_string(), source: e });
        match lower.as_str() {
            "town1" => Ok(Self::Town1),
            "town2" => Ok(Self::Town2),
            "town4" => Ok(Self::Town4),
            "town7" => Ok(Self::Town7),
            other => {
                if let Some(rest) = other.strip_prefix("urban:") {
                    Ok(Self::Urban(seed(rest)?))
                } else if let Some(rest) = other.strip_prefix("rural:") {
                    Ok(Self::Rural(seed(rest)?))
                } else {
                    Err(TownError::UnknownSpec { spec: s.to_string() })
                }
            }
        }
    }
}

impl std::fmt::Display for TownSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Town1 => write!(f, "town1"),
            Self::Town2 => write!(f, "town2"),
            Self::Town4 => write!(f, "town4"),
            Self::Town7 => write!(f, "town7"),
            Self::Urban(s) => write!(f, "urban:{s}"),
            Self::Rural(s) => write!(f, "rural:{s}"),
        }
    }
}

impl TownSpec {
    /// Generates the town. Canonical towns are fixed parameter sets with
    /// fixed seeds, so they never change.
    pub fn build(&self) -> Result<Town, TownError> {
        let name = self.to_string();
        let town = match *self {
            Self::Town1 => urban::generate(&name, &urban::UrbanParams::town1(), 1),
            Self::Town2 => urban::generate(&name, &urban::UrbanParams::town2(), 2),
            Self::Urban(seed) => urban::generate(&name, &urban::UrbanParams::random(seed), seed),
            Self::Town4 => rural::generate(&name, &rural::RuralParams::town4(), 4),
            Self::Town7 => rural::generate(&name, &rural::RuralParams::town7(), 7),
            Self::Rural(seed) => rural::generate(&name, &rural::RuralParams::random(seed), seed),
        };
        town.map_err(|source| TownError::Generation { spec: name, source })
    }
}
