//! Town specs (`town1`, `urban:42`, ...) and their errors.

use std::str::FromStr;

use super::{rural, urban, Style, Town};

/// Every form of a town spec, for error messages here and in command lines.
pub const VALID: &str =
    "town1, town2, town4, town7, urban:SEED, rural:SEED, or a canonical town's kind with another seed (town2:SEED, town7:SEED, ...; SEED an unsigned integer); an urban town with +junctions (town1+junctions, urban:SEED+junctions) drives turns through its junctions";

/// The help line of every command-line `--town` option.
pub const HELP: &str = "Town spec: town1, town2, town4, town7, urban:SEED, rural:SEED or a canonical town's kind with another seed (town7:701); an urban one with +junctions drives through its junctions";

/// The suffix that selects an urban town's junction segments.
const JUNCTIONS_SUFFIX: &str = "+junctions";

#[derive(Debug, thiserror::Error)]
pub enum TownError {
    #[error("unknown town spec {spec:?}; valid: {VALID}")]
    UnknownSpec { spec: String },
    #[error("bad seed in town spec {spec:?}: {source}; valid: {VALID}")]
    BadSeed { spec: String, source: std::num::ParseIntError },
    #[error("segment index {index} out of range for town {town}: it has {count} segments (valid 0..={})", count.saturating_sub(1))]
    SegmentOutOfRange { town: String, index: usize, count: usize },
    #[error("town spec {spec:?}: only urban towns have junctions to drive through; valid: {VALID}")]
    NoJunctions { spec: String },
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

/// Which segments an urban town drives (rural towns have one kind).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SegmentPlan {
    /// The thesis' delimitation (section 1: "no traffic junctions will be
    /// used. Only straights and turns"): 90° corners of the streets
    /// themselves and straights along them; no route enters a junction.
    #[default]
    Streets,
    /// Turns and straights through the junctions onto the crossing street,
    /// as CARLA's Town01 routes go (`town1+junctions`): the world of the
    /// junction-town results in docs/results.
    Junctions,
}

/// A parsed town spec: the place and the segments driven in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TownSpec {
    pub place: Place,
    pub segments: SegmentPlan,
}

/// The thesis' four towns, each a fixed parameter set of its generator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Canonical {
    /// Urban, the thesis' training town.
    Town1,
    /// Urban and smaller than town1, a thesis test town.
    Town2,
    /// Rural, the thesis' training town.
    Town4,
    /// Rural, a thesis test town.
    Town7,
}

impl Canonical {
    pub const ALL: [Self; 4] = [Self::Town1, Self::Town2, Self::Town4, Self::Town7];

    /// The canonical town named `name` (lower case), if any.
    fn named(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Town1 => "town1",
            Self::Town2 => "town2",
            Self::Town4 => "town4",
            Self::Town7 => "town7",
        }
    }

    /// The seed the canonical town itself is drawn with.
    pub fn seed(self) -> u64 {
        match self {
            Self::Town1 => 1,
            Self::Town2 => 2,
            Self::Town4 => 4,
            Self::Town7 => 7,
        }
    }

    pub fn style(self) -> Style {
        match self {
            Self::Town1 | Self::Town2 => Style::Urban,
            Self::Town4 | Self::Town7 => Style::Rural,
        }
    }
}

/// A town's roads, props and generator seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// A canonical town's parameters drawn with `seed`: with the canonical
    /// seed the canonical town itself (`town7`), with another one a town of
    /// the same kind (`town7:701`), so validation towns can be drawn like a
    /// test town without being it.
    Kind(Canonical, u64),
    Urban(u64),
    Rural(u64),
}

impl FromStr for TownSpec {
    type Err = TownError;

    fn from_str(s: &str) -> Result<Self, TownError> {
        let lower = s.trim().to_ascii_lowercase();
        let (place, segments) = match lower.strip_suffix(JUNCTIONS_SUFFIX) {
            Some(place) => (place, SegmentPlan::Junctions),
            None => (lower.as_str(), SegmentPlan::Streets),
        };
        let place = Place::parse(place, s)?;
        if segments == SegmentPlan::Junctions && place.style() != Style::Urban {
            return Err(TownError::NoJunctions { spec: s.to_string() });
        }
        Ok(Self { place, segments })
    }
}

impl std::fmt::Display for TownSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let suffix = if self.segments == SegmentPlan::Junctions { JUNCTIONS_SUFFIX } else { "" };
        write!(f, "{}{suffix}", self.place)
    }
}

impl TownSpec {
    /// Generates the town. Canonical towns are fixed parameter sets with
    /// fixed seeds, so they never change.
    pub fn build(&self) -> Result<Town, TownError> {
        let name = self.to_string();
        let plan = self.segments;
        let town = match self.place {
            Place::Kind(kind, seed) => match kind {
                Canonical::Town1 => urban::generate(&name, &urban::UrbanParams::town1(), seed, plan),
                Canonical::Town2 => urban::generate(&name, &urban::UrbanParams::town2(), seed, plan),
                Canonical::Town4 => rural::generate(&name, &rural::RuralParams::town4(), seed),
                Canonical::Town7 => rural::generate(&name, &rural::RuralParams::town7(), seed),
            },
            Place::Urban(seed) => urban::generate(&name, &urban::UrbanParams::random(seed), seed, plan),
            Place::Rural(seed) => rural::generate(&name, &rural::RuralParams::random(seed), seed),
        };
        town.map_err(|source| TownError::Generation { spec: name, source })
    }
}

impl Place {
    pub fn style(&self) -> Style {
        match self {
            Self::Kind(kind, _) => kind.style(),
            Self::Urban(_) => Style::Urban,
            Self::Rural(_) => Style::Rural,
        }
    }

    /// `lower` is the place part of the spec, `s` the spec as written.
    fn parse(lower: &str, s: &str) -> Result<Self, TownError> {
        let seed = |rest: &str| rest.parse::<u64>().map_err(|e| TownError::BadSeed { spec: s.to_string(), source: e });
        if let Some(kind) = Canonical::named(lower) {
            return Ok(Self::Kind(kind, kind.seed()));
        }
        let Some((prefix, rest)) = lower.split_once(':') else { return Err(TownError::UnknownSpec { spec: s.to_string() }) };
        match prefix {
            "urban" => Ok(Self::Urban(seed(rest)?)),
            "rural" => Ok(Self::Rural(seed(rest)?)),
            _ => match Canonical::named(prefix) {
                Some(kind) => Ok(Self::Kind(kind, seed(rest)?)),
                None => Err(TownError::UnknownSpec { spec: s.to_string() }),
            },
        }
    }
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Kind(kind, seed) if *seed == kind.seed() => write!(f, "{}", kind.name()),
            Self::Kind(kind, seed) => write!(f, "{}:{seed}", kind.name()),
            Self::Urban(s) => write!(f, "urban:{s}"),
            Self::Rural(s) => write!(f, "rural:{s}"),
        }
    }
}
