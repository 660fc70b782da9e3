//! What a run is: mode, town, strategy, deadlines, restart policy, where the
//! child binaries are. Serde so that experiments can keep it in TOML.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use shm_schemas::Stage;

use crate::restart::RestartPolicy;

/// How the cycle is clocked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The simulator steps frame n+1 only once the control of frame n is in
    /// (or its deadline passed): deterministic, as fast as the pipeline goes.
    Lockstep,
    /// The simulator steps on a 20 Hz wall clock; a control missing at the
    /// next tick is a miss and the fallback control is applied.
    Realtime,
}

impl Mode {
    /// Every mode, by the name a command line and a configuration use.
    pub const NAMES: [&'static str; 2] = ["lockstep", "realtime"];
}

/// A mode name that is none of [`Mode::NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown mode `{0}` (lockstep or realtime)")]
pub struct UnknownMode(pub String);

impl std::str::FromStr for Mode {
    type Err = UnknownMode;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "lockstep" => Ok(Mode::Lockstep),
            "realtime" => Ok(Mode::Realtime),
            _ => Err(UnknownMode(s.to_string())),
        }
    }
}

/// A run of the pipeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSpec {
    pub mode: Mode,
    pub town: String,
    pub strategy: String,
    /// Learner configuration file (TOML) handed to learner-proc, if any.
    pub learner_config: Option<PathBuf>,
    /// Cycle period in real-time mode.
    #[serde(with = "millis")]
    pub period: Duration,
    /// Lockstep: how long the supervisor waits for the control of a frame
    /// before it counts a miss and applies the fallback.
    #[serde(with = "millis")]
    pub lockstep_deadline: Duration,
    /// A stage that has had input but produced nothing for this long is hung: killed and restarted.
    #[serde(with = "millis")]
    pub hang_timeout: Duration,
    /// How long each child may take to report ready.
    #[serde(with = "millis")]
    pub ready_timeout: Duration,
    /// How long children get to exit after the stop command before they are killed.
    #[serde(with = "millis")]
    pub stop_timeout: Duration,
    pub restart: RestartPolicy,
    /// Directory of the child binaries (default: next to the running executable).
    pub bin_dir: Option<PathBuf>,
    /// Extra arguments per stage (appended to `serve`).
    pub child_args: BTreeMap<Stage, Vec<String>>,
    /// Binary (in `bin_dir`) started for a stage in place of its own, e.g.
    /// `replay-source` for sim when a recording is replayed (datasets.md).
    pub binaries: BTreeMap<Stage, String>,
    /// The teach window, started with the run (`supervisor teach`,
    /// docs/teach.md): the supervisor reads its wheel, and every step carries
    /// the person's hands and the weather they chose into its frame.
    pub viewer: Option<crate::viewer::ViewerSpec>,
    /// Stream the run live to Foxglove from this address (HOST:PORT; `foxglove-bridge`).
    pub foxglove: Option<String>,
    /// Record the run with the record node (`record-node`, docs/datasets.md).
    pub recorder: Option<crate::recorder::RecorderSpec>,
}

impl Default for RunSpec {
    fn default() -> Self {
        Self {
            mode: Mode::Lockstep,
            town: "town1".into(),
            strategy: "autopilot".into(),
            learner_config: None,
            period: Duration::from_millis(50),
            lockstep_deadline: Duration::from_millis(1000),
            hang_timeout: Duration::from_millis(2000),
            ready_timeout: Duration::from_secs(60),
            stop_timeout: Duration::from_millis(2000),
            restart: RestartPolicy::default(),
            bin_dir: None,
            child_args: BTreeMap::new(),
            binaries: BTreeMap::new(),
            viewer: None,
            foxglove: None,
            recorder: None,
        }
    }
}

impl RunSpec {
    /// Directory holding the child binaries.
    pub fn resolve_bin_dir(&self) -> Result<PathBuf, crate::error::StartError> {
        if let Some(d) = &self.bin_dir {
            return Ok(d.clone());
        }
        let exe = std::env::current_exe().map_err(crate::error::StartError::BinDir)?;
        let dir = exe.parent().map(PathBuf::from).unwrap_or_default();
        // Test and bench executables live one level down, in deps/.
        if dir.ends_with("deps") {
            if let Some(up) = dir.parent() {
                return Ok(up.to_path_buf());
            }
        }
        Ok(dir)
    }
}

pub(crate) mod millis {
    use std::time::Duration;

    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(d.as_millis() as u64)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Duration, D::Error> {
        Ok(Duration::from_millis(u64::deserialize(d)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_round_trips_through_toml() {
        let mut s = RunSpec::default();
        s.child_args.insert(Stage::Vision, vec!["--threads".into(), "1".into()]);
        let text = toml::to_string(&s).unwrap();
        let back: RunSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
    }
}
