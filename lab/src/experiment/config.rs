//! One experiment, fully described by one TOML file (written into the run
//! folder as `run.toml`): training set, strategy, model, test towns, seeds.

use std::fmt;
use std::str::FromStr;

use qhebb::learner::LearnerConfig;
use qhebb::strategy::StrategyConfig;
use serde::{Deserialize, Serialize};

/// Why an experiment configuration is refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("could not parse experiment configuration {path}: {message}")]
    Parse { path: String, message: String },
    #[error(transparent)]
    Read(#[from] shm_schemas::input::ReadConfigError),
    #[error("training set {spec:?}: {reason}; valid forms: TOWN, NxTOWN or TOWN@SEGMENTS (e.g. town1, 4xtown1, rural:7, town4@7+1-2), comma separated")]
    TrainingSet { spec: String, reason: String },
    #[error("learner: {0}")]
    Learner(#[from] qhebb::learner::ConfigError),
    #[error("learner.model.features = {given}, but the vision stage sends {sent} GIST features a frame: every frame would be refused")]
    Features { given: usize, sent: usize },
    #[error("town {spec:?}: {message}")]
    Town { spec: String, message: String },
    #[error("weather {name:?}: {message}")]
    Weather { name: String, message: String },
    #[error("train: {0}")]
    World(#[from] sim::world::WorldConfigError),
    #[error("run name {0:?} must be one folder name (no `/`, `..` or absolute path): its default folder is runs/NAME")]
    Name(String),
}

/// Towns driven in order, each `repeats` times (thesis: town1, 4 x town1, town4).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TownPass {
    pub town: String,
    pub repeats: u32,
    /// The segments driven, in this order; `None`: all of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<Vec<usize>>,
}

impl TownPass {
    /// The segments to drive in a town of `count` segments.
    pub fn segment_list(&self, count: usize) -> Vec<usize> {
        self.segments.clone().unwrap_or_else(|| (0..count).collect())
    }
}

/// `0-2+5` -> [0, 1, 2, 5]: indices and inclusive ranges joined by `+`.
fn parse_segments(list: &str) -> Result<Vec<usize>, String> {
    let index = |v: &str| v.trim().parse::<usize>().map_err(|_| format!("segment {v:?} is not an index"));
    let mut out = Vec::new();
    for item in list.split('+') {
        match item.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (index(a)?, index(b)?);
                if a > b {
                    return Err(format!("segment range {a}-{b} runs backwards"));
                }
                if b - a >= MAX_SEGMENTS - out.len() {
                    return Err(format!("more than {MAX_SEGMENTS} segments in one list"));
                }
                out.extend(a..=b);
            }
            None => out.push(index(item)?),
        }
        if out.len() > MAX_SEGMENTS {
            return Err(format!("more than {MAX_SEGMENTS} segments in one list"));
        }
    }
    Ok(out)
}

/// Most passes over the towns of a training set, repeats and comma list
/// together (the thesis uses 4): a typo such as `4294967295xtown1` is
/// refused instead of exhausting memory.
pub const MAX_REPEATS: u32 = 100;

/// Most segments one `TOWN@LIST` names (a town has a few dozen): checked
/// before the list is built, so `town1@0-99999999999` allocates nothing.
pub const MAX_SEGMENTS: usize = 1000;

/// A training set such as `4xtown1`, `town1,town4` or `town4@7,town1`
/// (`TOWN@0-2+5` drives only those segments, in that order).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct TrainingSet(pub Vec<TownPass>);

impl FromStr for TrainingSet {
    type Err = ConfigError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let bad = |reason: &str| ConfigError::TrainingSet { spec: spec.to_string(), reason: reason.to_string() };
        let mut passes = Vec::new();
        let mut total = 0u32;
        for part in spec.split(',').map(str::trim) {
            if part.is_empty() {
                return Err(bad("empty town"));
            }
            let (repeats, town) = match part.split_once(['x', '×']) {
                Some((n, town)) if !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()) => {
                    (n.parse::<u32>().map_err(|_| bad("repeat count too large"))?, town)
                }
                _ => (1, part),
            };
            if repeats == 0 {
                return Err(bad("a town repeated 0 times"));
            }
            if repeats > MAX_REPEATS {
                return Err(bad(&format!("a town repeated {repeats} times; at most {MAX_REPEATS}")));
            }
            total += repeats;
            if total > MAX_REPEATS {
                return Err(bad(&format!("more than {MAX_REPEATS} passes over towns in one training set")));
            }
            let (town, segments) = match town.split_once('@') {
                Some((town, list)) => (town, Some(parse_segments(list).map_err(|e| bad(&e))?)),
                None => (town, None),
            };
            let built = sim::town::Town::from_spec(town).map_err(|e| bad(&e.to_string()))?;
            if let Some(&i) = segments.iter().flatten().find(|&&i| i >= built.segments.len()) {
                return Err(bad(&format!("{town} has segments 0..={}, not {i}", built.segments.len() - 1)));
            }
            passes.push(TownPass { town: town.to_string(), repeats, segments });
        }
        Ok(TrainingSet(passes))
    }
}

impl TryFrom<String> for TrainingSet {
    type Error = ConfigError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<TrainingSet> for String {
    fn from(t: TrainingSet) -> String {
        t.to_string()
    }
}

impl fmt::Display for TrainingSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .0
            .iter()
            .map(|p| {
                let town = match &p.segments {
                    Some(list) => {
                        let list: Vec<String> = list.iter().map(usize::to_string).collect();
                        format!("{}@{}", p.town, list.join("+"))
                    }
                    None => p.town.clone(),
                };
                if p.repeats == 1 {
                    town
                } else {
                    format!("{}x{town}", p.repeats)
                }
            })
            .collect();
        f.write_str(&parts.join(","))
    }
}

impl TrainingSet {
    /// The towns in driving order, repeats expanded.
    pub fn passes(&self) -> impl Iterator<Item = &str> {
        self.0.iter().flat_map(|p| std::iter::repeat_n(p.town.as_str(), p.repeats as usize))
    }
}

/// The training half.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    pub set: TrainingSet,
    pub weather: String,
    /// Seed of the training drives' start-pose jitter (0: none; sim-proc
    /// `--start-jitter`): a variation of a deterministic strategy by chance alone.
    #[serde(skip_serializing_if = "is_zero")]
    pub start_jitter: u64,
    /// Bounds of that jitter (sim-proc `--start-offset-m`, `--start-offset-deg`):
    /// wide enough, the auto-pilot's recovery from each start is a label
    /// (docs/sim.md, "Start-pose jitter").
    #[serde(skip_serializing_if = "is_default_offset")]
    pub start_offset: sim::world::StartOffset,
    /// Only the first N segments of each pass (a smoke-size run; `None`: all).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segments: Option<usize>,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

fn is_default_offset(v: &sim::world::StartOffset) -> bool {
    *v == sim::world::StartOffset::default()
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            set: TrainingSet(vec![TownPass { town: "town1".into(), repeats: 1, segments: None }]),
            weather: "clear".into(),
            start_jitter: 0,
            start_offset: Default::default(),
            segments: None,
        }
    }
}

/// The test half: the frozen model drives every segment of each town.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TestConfig {
    pub towns: Vec<String>,
    pub weather: String,
    /// Test segment whose hood-camera animation goes into the report
    /// (town index, segment index).
    pub animate: Option<(usize, usize)>,
    /// Only the first N segments of each town (a smoke-size run; `None`: all).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segments: Option<usize>,
}

impl Default for TestConfig {
    fn default() -> Self {
        Self { towns: vec!["town2".into(), "town7".into()], weather: "clear".into(), animate: Some((0, 0)), segments: None }
    }
}

/// An experiment: train online, freeze, test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Name of the run folder under `runs/` (default: derived from the strategy and set).
    pub name: Option<String>,
    pub train: TrainConfig,
    pub test: TestConfig,
    /// Model, strategy, feature range and the learner's seed.
    pub learner: LearnerConfig,
    /// The auto-pilot that labels, takes over and is the metrics' reference:
    /// `tuned` (docs/sim.md, "Tuning the auto-pilot"), `tuned-junctions`
    /// (the junction towns' tuning) or `carla-0.9.8`, the untuned one of the
    /// results before the junction towns.
    pub autopilot: sim::world::Autopilot,
}

impl Default for ExperimentConfig {
    /// The main job: siphon as chosen on the validation towns within the
    /// thesis' 300 trained frames (docs/protocol.md, "The choices made"):
    /// K = 9 channels over [-0.5, 0.5], coherence kappa 16, q 5, trained on
    /// 4 x town1, town4, town1, (t_low, t_high) = (0.05, 0.15), one of the
    /// thesis' four pairs.
    fn default() -> Self {
        let mut c = Self::thesis();
        c.learner.strategy = StrategyConfig::siphon(0.05, 0.15);
        let pass = |town: &str, repeats| TownPass { town: town.into(), repeats, segments: None };
        c.train.set = TrainingSet(vec![pass("town1", 4), pass("town4", 1), pass("town1", 1)]);
        c.learner.model.q = 5.0;
        c.learner.model.k_out = 9;
        c.learner.model.steer_range = [-0.5, 0.5];
        c.learner.model.prediction = qhebb::PredictionRule::Coherence { kappa: 16.0 };
        c
    }
}

impl ExperimentConfig {
    /// The thesis' values, the base of the thesis grid: siphon learning
    /// with (t_low, t_high) = (0.05, 0.40), tau = t_low, and docs/learning-impl.md's
    /// model (K = 7 output channels over [-1, 1], gamma 0.05, q 7,
    /// coherence kappa 8), steering in the thesis' units (docs/sim.md).
    pub fn thesis() -> Self {
        let mut learner = LearnerConfig { strategy: StrategyConfig::siphon(0.05, 0.40), ..LearnerConfig::default() };
        learner.model.tau = 0.05;
        learner.feature_range = crate::feature_range::default_range();
        learner.seed = 1;
        Self { name: None, train: TrainConfig::default(), test: TestConfig::default(), learner, autopilot: sim::world::Autopilot::Tuned }
    }
}

/// Lays `over` onto `into`, table by table; a table naming a variant
/// (`kind`, `rule`) replaces the one beneath whole.
fn overlay(into: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (into.get_mut(&key), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above)) if !above.contains_key("kind") && !above.contains_key("rule") => overlay(below, above),
            (_, value) => {
                into.insert(key, value);
            }
        }
    }
}

/// TOML of `value` with its f32 numbers written as given: serde hands an
/// f32 to the TOML writer as f64, so 0.05 would read 0.05000000074505806.
/// A float that is exactly an f32 is written as that f32's shortest
/// decimal, which reads back to the same f32 (f64 fields are left as they
/// are: they are rarely exactly an f32, and then the value is unchanged).
pub fn to_toml<T: Serialize>(value: &T) -> Result<String, toml::ser::Error> {
    fn tidy(v: &mut toml::Value) {
        match v {
            toml::Value::Float(f) => {
                let single = *f as f32;
                if f64::from(single) == *f {
                    *f = single.to_string().parse().unwrap_or(*f);
                }
            }
            toml::Value::Array(a) => a.iter_mut().for_each(tidy),
            toml::Value::Table(t) => t.iter_mut().for_each(|(_, v)| tidy(v)),
            _ => {}
        }
    }
    let mut v = toml::Value::try_from(value)?;
    tidy(&mut v);
    toml::to_string_pretty(&v)
}

impl ExperimentConfig {
    /// Parses and validates a TOML configuration (`path` names it in errors).
    pub fn from_toml(text: &str, path: &str) -> Result<Self, ConfigError> {
        Self::from_toml_over(text, path, &Self::default())
    }

    /// Parses TOML over `base`: what the file leaves out, down to a single
    /// key of a partial table (`[learner]` with only `seed`), is `base`'s,
    /// not the library's defaults. A table that picks a variant (one with a
    /// `kind` or `rule` key: a strategy, a prediction rule) is the file's
    /// whole, since its other keys belong to that variant.
    pub fn from_toml_over(text: &str, path: &str, base: &Self) -> Result<Self, ConfigError> {
        let parse = |e: &dyn std::fmt::Display| ConfigError::Parse { path: path.into(), message: e.to_string() };
        let file: toml::Table = toml::from_str(text).map_err(|e| parse(&e))?;
        let mut merged = toml::Table::try_from(base).map_err(|e| parse(&e))?;
        overlay(&mut merged, file);
        let c: Self = merged.try_into().map_err(|e| parse(&e))?;
        c.validate()?;
        Ok(c)
    }

    /// Reads and validates a TOML file over the main job's defaults.
    pub fn load(path: &std::path::Path) -> Result<Self, ConfigError> {
        Self::load_over(path, &Self::default())
    }

    /// Reads and validates a TOML file over `base` ([`Self::from_toml_over`]).
    pub fn load_over(path: &std::path::Path, base: &Self) -> Result<Self, ConfigError> {
        let text = shm_schemas::input::read_config(path)?;
        Self::from_toml_over(&text, &path.display().to_string(), base)
    }

    /// The configuration as TOML (what `run.toml` holds), numbers as given.
    pub fn to_toml(&self) -> String {
        to_toml(self).unwrap_or_else(|e| format!("# could not serialise: {e}\n"))
    }

    /// Checks every part; errors name what is wrong and list what is valid.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.learner.validate()?;
        // Against the pipeline the learner will meet: the descriptor's length.
        let sent = vision::gist::GistParams::default().n_features();
        if self.learner.model.features != sent {
            return Err(ConfigError::Features { given: self.learner.model.features, sent });
        }
        for town in &self.test.towns {
            sim::town::Town::from_spec(town).map_err(|e| ConfigError::Town { spec: town.clone(), message: e.to_string() })?;
        }
        if let Some(name) = &self.name {
            let mut parts = std::path::Path::new(name).components();
            let one_normal = matches!((parts.next(), parts.next()), (Some(std::path::Component::Normal(_)), None));
            if !one_normal || name.contains('/') {
                return Err(ConfigError::Name(name.clone()));
            }
        }
        for w in [&self.train.weather, &self.test.weather] {
            w.parse::<sim::render::Weather>().map_err(|e| ConfigError::Weather { name: w.clone(), message: e.to_string() })?;
        }
        // The training drives' world, as sim-proc will check it.
        sim::world::WorldConfig { start_offset: self.train.start_offset, ..self.autopilot.world() }.validate()?;
        Ok(())
    }

    /// A folder name that says what ran: `siphon-0.05-0.40_town1`.
    pub fn default_name(&self) -> String {
        let s = match self.learner.strategy {
            StrategyConfig::Autopilot => format!("autopilot-tau{}", self.learner.model.tau),
            StrategyConfig::Noisy { noise, .. } => match noise {
                qhebb::strategy::NoiseKind::Uniform { r } => format!("noisy-u{r}"),
                qhebb::strategy::NoiseKind::Gaussian { sigma } => format!("noisy-n{sigma}"),
            },
            StrategyConfig::GuidedEqual => "guided-equal".into(),
            StrategyConfig::GuidedLogistic { .. } => "guided-logistic".into(),
            StrategyConfig::Manual => format!("manual-tau{}", self.learner.model.tau),
            StrategyConfig::Siphon { t_low, t_high, learning } => format!("{}-{t_low:.2}-{t_high:.2}", learning.spec_name()),
        };
        format!("{s}_{}", self.train.set.to_string().replace(',', "+").replace(':', "-"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_sets_parse() {
        let t: TrainingSet = "4xtown1".parse().unwrap();
        assert_eq!(t.passes().collect::<Vec<_>>(), vec!["town1"; 4]);
        let t: TrainingSet = "town1, town4".parse().unwrap();
        assert_eq!(t.passes().collect::<Vec<_>>(), vec!["town1", "town4"]);
        assert_eq!(t.to_string(), "town1,town4");
        assert!("0xtown1".parse::<TrainingSet>().is_err());
        assert!("town99".parse::<TrainingSet>().is_err());
        assert!("".parse::<TrainingSet>().is_err());
    }

    #[test]
    fn training_sets_select_segments() {
        let t: TrainingSet = "town4@7+1-2, 2xtown1".parse().unwrap();
        assert_eq!(t.0[0].segment_list(10), vec![7, 1, 2]);
        assert_eq!(t.0[1].segment_list(3), vec![0, 1, 2]);
        assert_eq!(t.to_string(), "town4@7+1+2,2xtown1");
        assert_eq!(t.to_string().parse::<TrainingSet>().unwrap(), t);
        for bad in [
            "town4@10",
            "town4@",
            "town4@2-1",
            "town4@x",
            "town4@1+",
            "4294967295xtown1",
            "101xtown1",
            "town1@0-99999999999",
            "town1@0-18446744073709551615",
            "60xtown1,41xtown4",
        ] {
            let e = bad.parse::<TrainingSet>().unwrap_err().to_string();
            assert!(e.contains(bad), "{bad}: {e}");
        }
        assert!("town4@10".parse::<TrainingSet>().unwrap_err().to_string().contains("0..=9"));
    }

    #[test]
    fn a_long_list_of_towns_is_bounded_and_a_config_meets_its_pipeline() {
        assert!(vec!["town1"; MAX_REPEATS as usize + 1].join(",").parse::<TrainingSet>().unwrap_err().to_string().contains("passes"));
        let mut c = ExperimentConfig::default();
        c.learner.model.features = 16;
        assert!(matches!(c.validate(), Err(ConfigError::Features { given: 16, sent: 2048 })));
        let mut c = ExperimentConfig::default();
        c.learner.feature_range = qhebb::FeatureRange::Shared([0.0, 1e-45]);
        assert!(c.validate().is_err(), "a range no feature falls into");
    }

    /// A partial table fills from the main job's defaults (the documented
    /// ones), not from the library's (strategy autopilot, K 7, range [0, 1]).
    #[test]
    fn a_partial_table_fills_from_the_main_job() {
        let c = ExperimentConfig::from_toml("[learner]\nseed = 2\n", "x.toml").unwrap();
        let mut main = ExperimentConfig::default();
        main.learner.seed = 2;
        assert_eq!(c, main);
        let c = ExperimentConfig::from_toml("[learner.model]\nk_out = 11\n[learner.strategy]\nkind = \"autopilot\"\n", "x.toml").unwrap();
        assert_eq!((c.learner.model.k_out, c.learner.model.steer_range, c.learner.strategy), (11, [-0.5, 0.5], StrategyConfig::Autopilot));
        // A file over the thesis' base (the suite's) fills from the thesis.
        let c = ExperimentConfig::from_toml_over("[learner]\nseed = 2\n", "x.toml", &ExperimentConfig::thesis()).unwrap();
        assert_eq!(c.learner.model.k_out, 7);
        assert!(ExperimentConfig::from_toml("[learner]\nsede = 2\n", "x.toml").is_err(), "a misspelt key is still refused");
    }

    /// The shipped configurations are complete: read over the defaults or
    /// alone, they are the same experiment.
    #[test]
    fn shipped_configs_do_not_depend_on_the_defaults() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/experiments");
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&path).unwrap();
                let alone: ExperimentConfig = toml::from_str(&text).unwrap();
                assert_eq!(ExperimentConfig::load(&path).unwrap(), alone, "{}", path.display());
                assert_eq!(ExperimentConfig::load_over(&path, &ExperimentConfig::thesis()).unwrap(), alone, "{}", path.display());
            }
        }
    }

    #[test]
    fn shipped_experiment_configs_load() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/experiments");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let cfg = ExperimentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                cfg.validate().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                // A shipped configuration is a choice being made: it drives
                // validation towns, never test towns (docs/protocol.md).
                let towns = cfg.test.towns.iter().map(String::as_str);
                crate::experiment::protocol::refuse_test_towns("a shipped configuration", towns).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                n += 1;
            }
        }
        assert!(n >= 1, "{n} configs in {}", dir.display());
    }

    /// The thesis grid's base keeps the thesis' model; the main job differs
    /// from it in what was chosen on validation (the output coding, q, the
    /// training set, siphon's t_high), nothing else.
    #[test]
    fn the_main_job_is_the_thesis_with_the_chosen_coding() {
        let (thesis, main) = (ExperimentConfig::thesis(), ExperimentConfig::default());
        assert_eq!((thesis.learner.model.k_out, thesis.learner.model.steer_range), (7, [-1.0, 1.0]));
        assert_eq!(thesis.learner.model.prediction, qhebb::PredictionRule::Coherence { kappa: 8.0 });
        let mut back = main.clone();
        back.learner.model.k_out = 7;
        back.learner.model.steer_range = [-1.0, 1.0];
        back.learner.model.prediction = thesis.learner.model.prediction;
        back.learner.model.q = 7.0;
        back.train = TrainConfig::default();
        back.learner.strategy = StrategyConfig::siphon(0.05, 0.40);
        assert_eq!(back, thesis);
        // The shipped file of the choice is the main job on the validation towns.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/experiments/siphon-chosen.toml");
        let chosen = ExperimentConfig::load(&path).unwrap();
        assert_eq!((&chosen.learner, &chosen.train), (&main.learner, &main.train));
    }

    /// The auto-pilot is part of an experiment: the tuned one unless the
    /// TOML names the untuned CARLA 0.9.8 one; any other name is refused.
    #[test]
    fn the_autopilot_is_chosen_by_name() {
        assert_eq!(ExperimentConfig::default().autopilot, sim::world::Autopilot::Tuned);
        let old = ExperimentConfig::from_toml("autopilot = \"carla-0.9.8\"\n", "x.toml").unwrap();
        assert_eq!(old.autopilot, sim::world::Autopilot::Carla098);
        assert!(old.to_toml().contains("autopilot = \"carla-0.9.8\""));
        let err = ExperimentConfig::from_toml("autopilot = \"carla\"\n", "x.toml").unwrap_err().to_string();
        assert!(err.contains("carla-0.9.8") && err.contains("tuned"), "{err}");
    }

    #[test]
    fn default_round_trips_through_toml() {
        let c = ExperimentConfig::default();
        let text = c.to_toml();
        let back = ExperimentConfig::from_toml(&text, "run.toml").unwrap();
        assert_eq!(c, back);
        assert_eq!(c.default_name(), "siphon-0.05-0.15_4xtown1+town4+town1");
        // Numbers as given, f32 and f64 alike, and still bit-exact on the way back.
        assert!(text.contains("t_low = 0.05\n") && text.contains("gamma = 0.05\n"), "{text}");
        assert!(!text.contains("0000000"), "{text}");
        let mut odd = ExperimentConfig::default();
        odd.learner.model.gamma = 0.1 + 0.2; // an f64 that no f32 equals
        odd.learner.model.tau = 1.0 / 3.0;
        let back = ExperimentConfig::from_toml(&odd.to_toml(), "run.toml").unwrap();
        assert_eq!(back.learner.model.gamma.to_bits(), odd.learner.model.gamma.to_bits());
        assert_eq!(back.learner.model.tau.to_bits(), odd.learner.model.tau.to_bits());
    }

    #[test]
    fn bad_values_are_refused() {
        let mut c = ExperimentConfig::default();
        c.test.towns.push("town3".into());
        assert!(matches!(c.validate(), Err(ConfigError::Town { .. })));
        let mut c = ExperimentConfig::default();
        c.train.weather = "snow".into();
        assert!(matches!(c.validate(), Err(ConfigError::Weather { .. })));
        for bad in ["../x", "/tmp/x", "a/b", "..", "."] {
            let c = ExperimentConfig { name: Some(bad.into()), ..ExperimentConfig::default() };
            assert!(matches!(c.validate(), Err(ConfigError::Name(_))), "{bad}");
        }
        let c = ExperimentConfig { name: Some("my-run".into()), ..ExperimentConfig::default() };
        c.validate().unwrap();
        // The learner's own checks, before a folder or a process exists.
        let mut c = ExperimentConfig::default();
        c.learner.feature_range = qhebb::FeatureRange::Shared([0.14, 0.0]);
        assert!(matches!(c.validate(), Err(ConfigError::Learner(_))));
        let mut c = ExperimentConfig::default();
        c.learner.decoder = qhebb::params::Decoder::Blend { ratio: 0.0 };
        assert!(matches!(c.validate(), Err(ConfigError::Learner(_))));
        let mut c = ExperimentConfig::default();
        c.learner.model.k_out = 100_000_000;
        assert!(matches!(c.validate(), Err(ConfigError::Learner(_))));
        assert!(ExperimentConfig::from_toml("nonsense = 1", "x.toml").is_err());
        for (lateral_m, yaw_deg) in [(-0.1, 3.0), (3.0, 3.0), (f32::NAN, 3.0), (0.5, 45.0), (0.5, f32::NAN)] {
            let mut c = ExperimentConfig::default();
            c.train.start_offset = sim::world::StartOffset { lateral_m, yaw_deg };
            assert!(matches!(c.validate(), Err(ConfigError::World(_))), "{lateral_m} m, {yaw_deg} deg");
        }
    }

    #[test]
    fn start_offset_is_read_and_written_only_when_set() {
        let text = "[train]\nstart_jitter = 7\nstart_offset = { lateral_m = 1.5, yaw_deg = 10.0 }\n";
        let c = ExperimentConfig::from_toml(text, "x.toml").unwrap();
        assert_eq!(c.train.start_offset, sim::world::StartOffset { lateral_m: 1.5, yaw_deg: 10.0 });
        c.validate().unwrap();
        assert!(to_toml(&c).unwrap().contains("start_offset"));
        // Configurations without it write what they wrote before.
        assert!(!to_toml(&ExperimentConfig::default()).unwrap().contains("start_offset"));
        assert!(ExperimentConfig::from_toml("[train]\nstart_offset = { lateral_m = 1.5 }\n", "x.toml").is_err());
    }
}
