//! The held-out protocol (docs/protocol.md): training, validation and test
//! towns are three disjoint sets. Every choice beyond the thesis' own
//! parameters is made on validation towns (validation suites and `tune`);
//! the test towns are driven only by the test suite, once the choice is fixed.

use std::fmt;

use sim::town::TownSpec;

/// The training towns: the thesis' two (its training sets are town1, 4 x
/// town1, town4), and four towns of town1's kind (its parameters, other
/// seeds) for training sets with more turns of town1's kind than town1
/// holds (docs/protocol.md, "more towns of town1's kind in training").
pub const TRAINING_TOWNS: [&str; 6] = ["town1", "town4", "town1:601", "town1:602", "town1:603", "town1:604"];

/// Generated validation towns, seeds published here and in docs/protocol.md:
/// eight of each generated style, and four of each canonical test town's
/// kind (its parameters, other seeds), so that every kind of test town has
/// validation towns of its own. The second four of each style (105 to 108,
/// 205 to 208) came when the first eight towns stopped telling the
/// candidates apart (docs/protocol.md, "Recovery starts"), the test towns'
/// kinds when sixteen did not either ("The output coding again").
pub const VALIDATION_TOWNS: [&str; 24] = [
    "urban:101",
    "urban:102",
    "urban:103",
    "urban:104",
    "urban:105",
    "urban:106",
    "urban:107",
    "urban:108",
    "rural:201",
    "rural:202",
    "rural:203",
    "rural:204",
    "rural:205",
    "rural:206",
    "rural:207",
    "rural:208",
    "town2:501",
    "town2:502",
    "town2:503",
    "town2:504",
    "town7:701",
    "town7:702",
    "town7:703",
    "town7:704",
];

/// The test towns: the thesis' two and two generated towns of each style.
pub const TEST_TOWNS: [&str; 6] = ["town2", "town7", "urban:301", "urban:302", "rural:401", "rural:402"];

/// Which of the protocol's sets a town belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    Training,
    Validation,
    Test,
}

impl Split {
    /// The towns of the set.
    pub fn towns(self) -> &'static [&'static str] {
        match self {
            Split::Training => &TRAINING_TOWNS,
            Split::Validation => &VALIDATION_TOWNS,
            Split::Test => &TEST_TOWNS,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Split::Training => "training",
            Split::Validation => "validation",
            Split::Test => "test",
        }
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A split name that is neither `validation` nor `test`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown split {name:?}: validation or test")]
pub struct UnknownSplit {
    pub name: String,
}

impl std::str::FromStr for Split {
    type Err = UnknownSplit;
    fn from_str(s: &str) -> Result<Self, UnknownSplit> {
        match s.trim().to_ascii_lowercase().as_str() {
            "validation" => Ok(Split::Validation),
            "test" => Ok(Split::Test),
            other => Err(UnknownSplit { name: other.to_string() }),
        }
    }
}

/// A town's place in one spelling (`Urban:0301`, `urban:301` and
/// `urban:301+junctions` are one town: the segments driven do not make
/// another); an unparsable spec is kept as written (the town builder
/// refuses it later).
fn canonical(town: &str) -> String {
    town.parse::<TownSpec>().map_or_else(|_| town.trim().to_ascii_lowercase(), |t| t.place.to_string())
}

/// The set `town` belongs to; `None` for a town outside the protocol.
pub fn split_of(town: &str) -> Option<Split> {
    let town = canonical(town);
    [Split::Training, Split::Validation, Split::Test].into_iter().find(|s| s.towns().iter().any(|t| *t == town))
}

/// Why a run would break the protocol.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    #[error("{use_} must not see test town {town:?}: the test towns ({}) are kept for the test suite; use validation towns ({})", TEST_TOWNS.join(", "), VALIDATION_TOWNS.join(", "))]
    TestTown { use_: &'static str, town: String },
}

/// Refuses any test town among `towns`, which `use_` (a validation run,
/// `tune`, a training set) would see.
pub fn refuse_test_towns<'a>(use_: &'static str, towns: impl IntoIterator<Item = &'a str>) -> Result<(), ProtocolError> {
    match towns.into_iter().find(|t| split_of(t) == Some(Split::Test)) {
        Some(town) => Err(ProtocolError::TestTown { use_, town: town.to_string() }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_sets_are_disjoint() {
        for s in [Split::Training, Split::Validation, Split::Test] {
            for t in s.towns() {
                assert_eq!(split_of(t), Some(s), "{t}");
            }
        }
        let all: Vec<&str> = TRAINING_TOWNS.iter().chain(&VALIDATION_TOWNS).chain(&TEST_TOWNS).copied().collect();
        let unique: std::collections::HashSet<String> = all.iter().map(|t| canonical(t)).collect();
        assert_eq!(unique.len(), all.len());
    }

    #[test]
    fn a_test_town_is_refused_in_any_spelling() {
        assert!(refuse_test_towns("tune", ["town1", "urban:101"]).is_ok());
        for t in ["town2", "TOWN7", "town7:7", "Town2:02", " urban:0301", "Rural:402", "town2+junctions", "urban:302+Junctions"] {
            let e = refuse_test_towns("a validation run", ["town1", t]).unwrap_err();
            assert!(e.to_string().contains("validation towns"), "{e}");
        }
        assert_eq!(split_of("urban:999"), None);
    }

    /// The towns of the protocol exist, and the auto-pilot completes every
    /// segment of them (a training label is the auto-pilot's; a test a model
    /// fails is the model's).
    #[test]
    fn every_protocol_town_builds_and_the_autopilot_completes_it() {
        for t in TRAINING_TOWNS.iter().chain(&VALIDATION_TOWNS).chain(&TEST_TOWNS) {
            let row = crate::experiment::reference::autopilot_reference(t, None, sim::world::Autopilot::Tuned).unwrap_or_else(|e| panic!("{t}: {e}"));
            assert!(row.segments >= 8, "{t}");
            assert_eq!(row.completed, row.segments, "{t}");
        }
    }
}
