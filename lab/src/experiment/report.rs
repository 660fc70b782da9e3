//! The experiment report: `report.json` (everything) and `report.md`
//! (tables like thesis tables 5.5 to 5.14), and the console table.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::ExperimentConfig;
use super::{ExperimentError, TestResult, TrainResult};

/// One row of the results table: a test town.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TownRow {
    pub town: String,
    pub completed: usize,
    pub segments: usize,
    pub mu_delta: Option<f64>,
    pub asld: Option<f64>,
    pub mrdg: Option<f64>,
    /// mu_delta and ASLD against the lane centre (not the thesis' metrics;
    /// absent in summaries written before they were recorded).
    #[serde(default)]
    pub mu_delta_lane: Option<f64>,
    #[serde(default)]
    pub asld_lane: Option<f64>,
    pub frames: usize,
    pub misses: u64,
    /// Outcome per segment, in order (`completed`, `collision`, ...).
    pub outcomes: Vec<String>,
    /// The model's steering jumps (> `metrics::JUMP` between frames) per
    /// 100 frames, and the auto-pilot's commands' on the same frames.
    #[serde(default)]
    pub jumps_per_100: Option<f64>,
    #[serde(default)]
    pub autopilot_jumps_per_100: Option<f64>,
}

/// Summary numbers of the experiment.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    pub name: String,
    pub strategy: String,
    pub training_set: String,
    pub train_frames: u64,
    pub trained_frames: u64,
    pub takeovers: u64,
    pub train_misses: u64,
    pub towns: Vec<TownRow>,
    pub wall_s: f64,
    /// The adapters sim-proc rendered with (one unless a run was moved
    /// between machines); results depend on it.
    #[serde(default)]
    pub render_adapters: Vec<String>,
    /// The build and the machine (absent in summaries written before it was recorded).
    #[serde(default)]
    pub provenance: Option<crate::provenance::Provenance>,
}

/// Everything the experiment produced.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub summary: Summary,
    pub config: ExperimentConfig,
    pub train: Option<TrainResult>,
    pub test: TestResult,
    /// Limits that decide a segment's failure (docs/learning-impl.md: report the limits used).
    pub limits: Limits,
}

/// The thesis' training thresholds on the disagreement (tau, t_low, t_high).
pub const DISAGREEMENT_THRESHOLDS: [f32; 5] = [0.01, 0.05, 0.1, 0.15, 0.4];

/// The failure limits of the simulator, as used.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Limits {
    pub offroad_limit_m: f32,
    pub timeout_factor: f32,
    pub timeout_margin_s: f32,
    pub completion_distance_m: f32,
    pub target_speed_kmh: f32,
}

impl Limits {
    pub fn current() -> Self {
        let w = sim::world::WorldConfig::default();
        Self {
            offroad_limit_m: w.offroad_limit,
            timeout_factor: w.timeout_factor,
            timeout_margin_s: w.timeout_margin_s,
            completion_distance_m: w.completion_distance,
            target_speed_kmh: w.target_speed_kmh,
        }
    }
}

/// Steering jumps per 100 frames of one value of each sample, per segment.
fn steering_jumps(drive: &super::drive::TownDrive, value: impl Fn(&super::drive::Sample) -> f32) -> Option<f64> {
    let per_segment: Vec<Vec<f32>> = drive.segments.iter().map(|s| s.samples.iter().map(&value).collect()).collect();
    crate::metrics::jumps_per_100(per_segment.iter().map(Vec::as_slice))
}

impl Report {
    pub fn new(cfg: &ExperimentConfig, train: Option<TrainResult>, test: TestResult) -> Self {
        let towns = test
            .towns
            .iter()
            .map(|t| TownRow {
                town: t.drive.town.clone(),
                completed: t.metrics.map_or(0, |m| m.completed),
                segments: t.drive.segments.len(),
                mu_delta: t.metrics.map(|m| m.mu_delta),
                asld: t.metrics.map(|m| m.asld),
                mrdg: t.metrics.map(|m| m.mrdg),
                mu_delta_lane: t.metrics.map(|m| m.mu_delta_lane),
                asld_lane: t.metrics.map(|m| m.asld_lane),
                frames: t.drive.segments.iter().map(|s| s.samples.len()).sum(),
                misses: t.drive.run.misses,
                outcomes: t.drive.segments.iter().map(|s| s.outcome.name().to_string()).collect(),
                jumps_per_100: steering_jumps(&t.drive, |s| s.applied),
                autopilot_jumps_per_100: steering_jumps(&t.drive, |s| s.autopilot),
            })
            .collect();
        let mut render_adapters: Vec<String> = Vec::new();
        let runs = train.iter().flat_map(|t| t.towns.iter()).chain(test.towns.iter().map(|t| &t.drive)).map(|d| &d.run);
        for a in runs.map(|r| &r.render_adapter) {
            if !a.is_empty() && !render_adapters.contains(a) {
                render_adapters.push(a.clone());
            }
        }
        let summary = Summary {
            name: cfg.name.clone().unwrap_or_else(|| cfg.default_name()),
            strategy: cfg.learner.strategy.to_string(),
            training_set: cfg.train.set.to_string(),
            train_frames: train.as_ref().map_or(0, |t| t.frames),
            trained_frames: train.as_ref().map_or(0, |t| t.trained),
            takeovers: train.as_ref().map_or(0, |t| t.takeovers),
            train_misses: train.as_ref().map_or(0, |t| t.misses),
            towns,
            wall_s: train.as_ref().map_or(0.0, |t| t.wall_s) + test.wall_s,
            render_adapters,
            provenance: Some(crate::provenance::Provenance::current()),
        };
        Self { summary, config: cfg.clone(), train, test, limits: Limits::current() }
    }

    /// The results table (console and report.md).
    pub fn table(&self) -> String {
        let s = &self.summary;
        let mut out = String::new();
        let _ = writeln!(out, "| test town | completed | mu_delta (m) | ASLD | MRDG | lane dev (m) | lane ASLD | jumps/100 | frames | misses |");
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
        let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
        for t in &s.towns {
            let _ = writeln!(
                out,
                "| {} | {} of {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                t.town,
                t.completed,
                t.segments,
                f(t.mu_delta),
                f(t.asld),
                f(t.mrdg),
                f(t.mu_delta_lane),
                f(t.asld_lane),
                t.jumps_per_100.map_or("-".into(), |v| format!("{v:.1}")),
                t.frames,
                t.misses
            );
        }
        out
    }

    /// One line of training numbers.
    pub fn training_line(&self) -> String {
        let s = &self.summary;
        format!(
            "training on {}: {} frames driven, {} trained, {} take-overs, {} deadline misses; wall time {:.1} s",
            s.training_set, s.train_frames, s.trained_frames, s.takeovers, s.train_misses, s.wall_s
        )
    }

    /// How often the model's prediction disagreed with the auto-pilot by
    /// more than each of the thesis' thresholds during training (tau 0.01
    /// and 0.1, siphon's t_low 0.01 and 0.05, t_high 0.15 and 0.40), over the
    /// frames with a prediction: that every threshold is reached in the
    /// tuned world is a check, not an assumption (docs/sim.md).
    pub fn disagreement_line(&self) -> Option<String> {
        let train = self.train.as_ref()?;
        let gaps: Vec<f32> = train
            .towns
            .iter()
            .flat_map(|t| t.segments.iter().flat_map(|s| s.samples.iter()))
            .filter_map(|s| s.predicted.map(|p| (p - s.autopilot).abs()))
            .collect();
        if gaps.is_empty() {
            return None;
        }
        let cells: Vec<String> = DISAGREEMENT_THRESHOLDS
            .iter()
            .map(|&t| format!("> {t}: {:.1} %", 100.0 * gaps.iter().filter(|&&g| g > t).count() as f64 / gaps.len() as f64))
            .collect();
        Some(format!("training |prediction - auto-pilot| over {} frames: {}", gaps.len(), cells.join(", ")))
    }

    /// report.md.
    pub fn markdown(&self) -> String {
        let s = &self.summary;
        let mut md = String::new();
        let _ = writeln!(md, "# {}\n", s.name);
        let _ = writeln!(md, "Strategy `{}`, training set `{}`.\n", s.strategy, s.training_set);
        let _ = writeln!(md, "{}\n", self.training_line());
        if let Some(line) = self.disagreement_line() {
            let _ = writeln!(md, "{line}\n");
        }
        if !s.render_adapters.is_empty() {
            let _ = writeln!(md, "Frames rendered by `{}`.\n", s.render_adapters.join("`, `"));
        }
        if let Some(p) = &s.provenance {
            let _ = writeln!(md, "Built from {p}.\n");
        }
        let _ = writeln!(md, "## Test results\n\n{}", self.table());
        let _ = writeln!(md, "## Segments\n");
        let _ = writeln!(md, "| test town | segment | road | outcome | frames |\n|---|---|---|---|---|");
        for t in &self.test.towns {
            // The town's own description of each segment (lane 1: next to the centre line).
            let town = sim::town::Town::from_spec(&t.drive.town).ok();
            for seg in &t.drive.segments {
                let road = town.as_ref().and_then(|town| town.segments.get(seg.segment).map(|s| s.summary(&town.roads))).unwrap_or_default();
                let _ = writeln!(md, "| {} | {} | {} | {} | {} |", t.drive.town, seg.segment, road, seg.outcome.name(), seg.samples.len());
            }
        }
        let l = &self.limits;
        let _ = writeln!(
            md,
            "\n## Limits\n\nA segment fails on a collision, on leaving the road (more than {} m from the route), \
             or on a time-out ({} x route length / target speed + {} s); it is completed within {} m of the route's end. \
             Speed {} km/h.\n",
            l.offroad_limit_m, l.timeout_factor, l.timeout_margin_s, l.completion_distance_m, l.target_speed_kmh
        );
        let _ = writeln!(md, "## Figures\n");
        for t in &self.test.towns {
            let _ = writeln!(md, "![{0} routes]({0}-routes.png)\n\n![{0} steering]({0}-steering.png)\n", t.drive.town);
        }
        if self.train.is_some() {
            let _ = writeln!(md, "![training steering](train-steering.png)\n");
        }
        if self.config.test.animate.is_some() {
            let _ = writeln!(md, "![hood camera](test-segment.gif)\n");
        }
        let _ = writeln!(md, "## Configuration\n\n```toml\n{}```", self.config.to_toml());
        md
    }

    /// Writes report.json, report.md and, last, summary.json (the marker
    /// of a finished run) into `dir`, each by temporary file and rename.
    pub fn write(&self, dir: &Path) -> Result<(), ExperimentError> {
        let json = serde_json::to_string_pretty(self)?;
        super::write_atomic(&dir.join("report.json"), json.as_bytes())?;
        super::write_atomic(&dir.join("report.md"), self.markdown().as_bytes())?;
        let json = serde_json::to_string_pretty(&self.summary)?;
        super::write_atomic(&dir.join("summary.json"), json.as_bytes())
    }
}

impl Summary {
    /// Reads the summary.json of a finished run.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(super::io("reading", path))?;
        serde_json::from_str(&text).map_err(|source| ExperimentError::BadJson { path: path.display().to_string(), source })
    }
}
