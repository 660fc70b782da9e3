//! Offline parameter tuning on recordings (thesis 4.2, 5.1; tuning.md):
//! every configuration of the grid is trained with learner-proc's offline
//! API on the training frames and scored on the test frames; configurations
//! are ranked by the mean absolute steering error.

pub mod grid;
pub mod range;
pub mod report;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use qhebb::input::{FeatureRange, InputCoder, InputError};
use qhebb::offline::{self, ErrorStats, EvalOptions, Order, Sample, TrainOptions};
use qhebb::params::{ModelParams, ParamError};
use qhebb::{LearnError, QHebbModel};
use serde::{Deserialize, Serialize};

use grid::{Config, Grid, Group, OrderKind};

/// Channels per input feature (docs/tuning.md: always 7).
pub const K_IN: usize = 7;

#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    #[error(transparent)]
    Dataset(#[from] lab::dataset::DatasetError),
    #[error("model parameters: {0}")]
    Params(#[from] ParamError),
    #[error("input coding: {0}")]
    Input(#[from] InputError),
    #[error("evaluation: {0}")]
    Learn(#[from] LearnError),
    #[error("feature range: {0}")]
    Range(#[from] lab::feature_range::FeatureRangeError),
    #[error("train fraction {0} must be in (0, 1)")]
    TrainFraction(f64),
    #[error("{name}: {frames} frames, need at least 2 to split")]
    TooFewFrames { name: String, frames: usize },
    #[error("no training frames")]
    NoTrainingFrames,
    #[error("no test frames")]
    NoTestFrames,
    #[error("a tuning thread panicked")]
    ThreadPanicked,
    #[error("no shard holds group {0}")]
    GroupMissing(usize),
    #[error("feature statistics: {0}")]
    FeatureStats(#[from] vision::feature_stats::StatsError),
    #[error("{what} {path}: {source}")]
    Io { what: &'static str, path: String, source: std::io::Error },
    #[error("writing JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Write(#[from] lab::experiment::ExperimentError),
    #[error("figure: {0}")]
    Figure(#[from] lab::plot::PlotError),
    #[error("{path}: {source}")]
    Protocol { path: String, source: lab::experiment::protocol::ProtocolError },
    #[error("{shard} of {count} shards have no results in {dir} (failed or not run: {missing:?}); run those shards again")]
    MissingShards { dir: String, shard: usize, count: usize, missing: Vec<usize> },
    #[error("{path}: a shard of another grid ({why}); every shard must run the collect step's arguments")]
    ForeignShard { path: String, why: String },
}

/// Shard `index` of `count`: the grid's groups `g` with `g % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// Why a shard spec (`K/N`) is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("expected K/N, e.g. 0/8")]
    Form,
    #[error("{part:?}: {source}")]
    Number { part: String, source: std::num::ParseIntError },
    #[error("need 0 <= K < N, got {index}/{count}")]
    Range { index: usize, count: usize },
}

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Self, ShardError> {
        let (k, n) = s.split_once('/').ok_or(ShardError::Form)?;
        let number = |part: &str| part.trim().parse::<usize>().map_err(|source| ShardError::Number { part: part.to_string(), source });
        let (index, count) = (number(k)?, number(n)?);
        if count == 0 || index >= count {
            return Err(ShardError::Range { index, count });
        }
        Ok(Self { index, count })
    }
}

/// What one `tune` invocation does with the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// The whole grid here, then the report.
    #[default]
    Whole,
    /// One shard's groups; their results go to `OUT/shards/K-of-N.json`.
    Shard(Shard),
    /// No training: the shards' results, then the report as `Whole` writes it.
    Collect { shards: usize },
}

/// A shard's results, with what identifies the grid they belong to.
#[derive(Debug, Serialize, Deserialize)]
struct ShardFile {
    index: usize,
    count: usize,
    /// Groups of the whole grid, and its description, to refuse a shard of another grid.
    groups: usize,
    grid: String,
    /// (group index, its results), in grid order.
    results: Vec<(usize, Vec<TuneResult>)>,
}

/// What a shard must share with the collect step: the grid, the
/// training settings and the frames, as JSON (stable across builds,
/// unlike Debug output).
fn identity(spec: &TuneSpec, split: &Split) -> String {
    #[derive(Serialize)]
    struct Identity<'a> {
        grid: &'a Grid,
        tau: f32,
        steer_range: [f32; 2],
        seed: u64,
        range: &'a FeatureRange,
        train_frames: usize,
        test_frames: usize,
        split: &'a str,
    }
    let id = Identity {
        grid: &spec.grid,
        tau: spec.tau,
        steer_range: spec.steer_range,
        seed: spec.seed,
        range: &spec.range,
        train_frames: split.train.len(),
        test_frames: split.test.len(),
        split: &split.description,
    };
    serde_json::to_string(&id).unwrap_or_else(|e| unreachable!("plain data serialises: {e}"))
}

/// Removes what a whole run writes into `out` (the report, the figures,
/// the range file), so that a run replacing it (`--force`) leaves none of
/// the earlier run's beside its own; the shards' results stay (a collect
/// step reads them).
pub fn remove_report(out: &std::path::Path) {
    let Ok(entries) = std::fs::read_dir(out) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let figure = name.starts_with("top") && (name.ends_with(".png") || name.ends_with(".svg"));
        if figure || ["tune.md", "tune.json", "feature-range.toml"].contains(&name.as_str()) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Whether shard `index` of `count` has written its results under `out`.
pub fn shard_done(out: &std::path::Path, index: usize, count: usize) -> bool {
    shard_path(out, index, count).is_file()
}

fn shard_path(out: &std::path::Path, index: usize, count: usize) -> std::path::PathBuf {
    out.join("shards").join(format!("{index}-of-{count}.json"))
}

/// The frames to train and test on.
#[derive(Debug, Clone)]
pub struct Split {
    pub train: Vec<Sample>,
    pub test: Vec<Sample>,
    /// How the split was made (for the report).
    pub description: String,
}

impl Split {
    /// Chronological: the first `fraction` of the frames train, the rest test.
    pub fn chronological(samples: Vec<Sample>, fraction: f64, name: &str) -> Result<Self, TuneError> {
        if !(fraction > 0.0 && fraction < 1.0) {
            return Err(TuneError::TrainFraction(fraction));
        }
        let cut = ((samples.len() as f64 * fraction).round() as usize).clamp(1, samples.len().saturating_sub(1));
        if samples.len() < 2 {
            return Err(TuneError::TooFewFrames { name: name.to_string(), frames: samples.len() });
        }
        let mut train = samples;
        let test = train.split_off(cut);
        let description =
            format!("{name}: chronological split, first {:.0} % ({} frames) train, last {} frames test", fraction * 100.0, train.len(), test.len());
        Ok(Self { train, test, description })
    }
}

/// Everything a grid run needs.
#[derive(Debug, Clone)]
pub struct TuneSpec {
    pub grid: Grid,
    /// Training threshold: a frame trains when `|p - a| > tau`.
    pub tau: f32,
    /// Steering range the output channels cover.
    pub steer_range: [f32; 2],
    /// Seed of the random orders (epoch e: `seed + e`).
    pub seed: u64,
    pub threads: usize,
    pub range: FeatureRange,
    pub progress: bool,
    /// Only this shard's groups (`None`: all).
    pub shard: Option<Shard>,
}

/// One configuration's test error.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TuneResult {
    #[serde(flatten)]
    pub config: Config,
    pub errors: ErrorStats,
    /// Frames that updated the model over all epochs.
    pub trained: u64,
}

impl TuneResult {
    /// Ranking key: the overall mean absolute error (none counts last).
    pub fn key(&self) -> f64 {
        self.errors.mae.unwrap_or(f64::INFINITY)
    }
}

fn params(group: &Group, features: usize, spec: &TuneSpec) -> ModelParams {
    ModelParams { k_out: group.k, k_in: K_IN, features, gamma: group.gamma, q: group.q, tau: spec.tau, prediction: group.rule, steer_range: spec.steer_range }
}

fn epoch_order(order: OrderKind, seed: u64, epoch: usize) -> Order {
    match order {
        OrderKind::Random => Order::Random { seed: seed.wrapping_add(epoch as u64) },
        OrderKind::Chronological => Order::Chronological,
    }
}

/// Trains `group` for each of `epochs` (ascending) and scores the test
/// frames after each; returns one result per epoch count, and the last
/// model's predictions.
pub fn run_group(
    group: &Group,
    epochs: &[usize],
    split: &Split,
    coder: &InputCoder,
    spec: &TuneSpec,
) -> Result<(Vec<TuneResult>, Vec<Option<f32>>), TuneError> {
    let seed = spec.seed;
    let mut model = QHebbModel::new(params(group, coder.features(), spec))?;
    let mut done = 0;
    let mut trained = 0;
    let mut out = Vec::with_capacity(epochs.len());
    let mut predictions = Vec::new();
    for &e in epochs {
        while done < e {
            let opts = TrainOptions { epochs: 1, order: epoch_order(group.order, seed, done) };
            trained += offline::train(&mut model, coder, &split.train, &opts).trained;
            done += 1;
        }
        let eval = offline::evaluate(&model, coder, &split.test, &EvalOptions::default())?;
        out.push(TuneResult { config: Config { group: *group, epochs: e }, errors: eval.stats, trained });
        predictions = eval.predictions;
    }
    Ok((out, predictions))
}

/// Runs the grid on all `spec.threads` (crossbeam scoped threads), with a
/// progress bar on stderr. Results come in the grid's order whatever the
/// scheduling, so a run is reproducible.
pub fn run_grid(spec: &TuneSpec, split: &Split) -> Result<Vec<TuneResult>, TuneError> {
    Ok(run_groups(spec, split)?.into_iter().flat_map(|(_, r)| r).collect())
}

/// The grid's groups of `spec.shard` (all without one), each with its
/// index in the whole grid and its results, in grid order.
fn run_groups(spec: &TuneSpec, split: &Split) -> Result<Vec<(usize, Vec<TuneResult>)>, TuneError> {
    let features = split.train.first().map(|s| s.features.len()).ok_or(TuneError::NoTrainingFrames)?;
    if split.test.is_empty() {
        return Err(TuneError::NoTestFrames);
    }
    let coder = &InputCoder::new(K_IN, features, &spec.range)?;
    let groups: Vec<(usize, Group)> = spec.grid.groups().into_iter().enumerate().filter(|(i, _)| spec.shard.is_none_or(|s| i % s.count == s.index)).collect();
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    // Per group, its results once a thread has run it.
    type Slot = Option<Result<Vec<TuneResult>, TuneError>>;
    let slots: Mutex<Vec<Slot>> = Mutex::new((0..groups.len()).map(|_| None).collect());
    let threads = spec.threads.clamp(1, groups.len().max(1));
    let running = AtomicUsize::new(threads);
    let mut bar = lab::progress::Progress::new("tune", groups.len(), spec.progress);
    crossbeam::scope(|s| {
        for _ in 0..threads {
            s.spawn(|_| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((_, g)) = groups.get(i) else { break };
                    let r = run_group(g, &spec.grid.epochs, split, coder, spec).map(|(r, _)| r);
                    if r.is_err() {
                        // No more groups are handed out; the error is reported below.
                        next.store(groups.len(), Ordering::Relaxed);
                    }
                    if let Ok(mut slots) = slots.lock() {
                        slots[i] = Some(r);
                    }
                    finished.fetch_add(1, Ordering::Relaxed);
                }
                running.fetch_sub(1, Ordering::Relaxed);
            });
        }
        while running.load(Ordering::Relaxed) > 0 {
            bar.show(finished.load(Ordering::Relaxed));
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    })
    .map_err(|_| TuneError::ThreadPanicked)?;
    bar.finish(finished.load(Ordering::Relaxed));
    let slots = slots.into_inner().map_err(|_| TuneError::ThreadPanicked)?;
    let mut results = Vec::with_capacity(groups.len());
    for ((index, _), slot) in groups.iter().zip(slots) {
        match slot {
            Some(Ok(r)) => results.push((*index, r)),
            Some(Err(e)) => return Err(e),
            None => {}
        }
    }
    Ok(results)
}

/// The shards' results, merged in grid order: exactly what [`run_grid`]
/// returns for the whole grid.
fn collect_shards(out: &std::path::Path, count: usize, spec: &TuneSpec, split: &Split) -> Result<Vec<TuneResult>, TuneError> {
    let groups = spec.grid.groups().len();
    let grid = identity(spec, split);
    let mut merged: Vec<Option<Vec<TuneResult>>> = (0..groups).map(|_| None).collect();
    let mut missing = Vec::new();
    for index in 0..count {
        let path = shard_path(out, index, count);
        let Ok(text) = std::fs::read_to_string(&path) else {
            missing.push(index);
            continue;
        };
        let foreign = |why: String| TuneError::ForeignShard { path: path.display().to_string(), why };
        let f: ShardFile = serde_json::from_str(&text).map_err(|e| foreign(e.to_string()))?;
        if f.index != index || f.count != count || f.groups != groups || f.grid != grid {
            return Err(foreign(format!("shard {}/{} of {} groups", f.index, f.count, f.groups)));
        }
        for (g, r) in f.results {
            *merged.get_mut(g).ok_or_else(|| foreign(format!("group {g} past the grid's {groups}")))? = Some(r);
        }
    }
    if !missing.is_empty() {
        return Err(TuneError::MissingShards { dir: out.join("shards").display().to_string(), shard: missing.len(), count, missing });
    }
    merged.into_iter().enumerate().try_fold(Vec::new(), |mut all, (g, r)| {
        all.extend(r.ok_or(TuneError::GroupMissing(g))?);
        Ok(all)
    })
}

/// Results of one order, best first (ties: grid order).
pub fn ranked(results: &[TuneResult], order: OrderKind) -> Vec<&TuneResult> {
    let mut r: Vec<&TuneResult> = results.iter().filter(|r| r.config.group.order == order).collect();
    r.sort_by(|a, b| a.key().total_cmp(&b.key()));
    r
}

/// A whole tuning job, as `supervisor tune` runs it.
#[derive(Debug, Clone)]
pub struct TuneJob {
    /// Training recordings (and test recordings when `test` is empty: split).
    pub data: Vec<std::path::PathBuf>,
    /// Test recordings (e.g. other towns).
    pub test: Vec<std::path::PathBuf>,
    /// Chronological train fraction when there is no test recording.
    pub train_fraction: f64,
    pub spec: TuneSpec,
    /// Rows per table in tune.md.
    pub top: usize,
    /// Configurations per order plotted.
    pub plots: usize,
    pub out: std::path::PathBuf,
    /// Where the chosen feature range is written (`None`: not written).
    pub range_file: Option<std::path::PathBuf>,
    pub phase: Phase,
}

/// What [`tune`] produced.
#[derive(Debug)]
pub enum Tuned {
    /// The whole grid's report (a whole run, or the collect step).
    Report(Box<report::TuneReport>),
    /// One shard's results file.
    Shard(std::path::PathBuf),
}

fn load(paths: &[std::path::PathBuf]) -> Result<(Vec<Sample>, Vec<String>), TuneError> {
    let mut samples = Vec::new();
    let mut names = Vec::new();
    for p in paths {
        let rec = lab::dataset::read(p, false).map_err(lab::dataset::DatasetError::from)?;
        // Tuning is a choice: it never sees a test town (docs/protocol.md).
        lab::experiment::protocol::refuse_test_towns("tune", [rec.meta.town.as_str()])
            .map_err(|source| TuneError::Protocol { path: p.display().to_string(), source })?;
        let mut name = format!("{} ({} frames of {}, {} Hz, {})", p.display(), rec.frames.len(), rec.meta.town, rec.meta.hz(), rec.meta.weathers.join("+"));
        if let Some(d) = &rec.damage {
            name.push_str(&format!("; damaged: {d}"));
        }
        names.push(name);
        samples.extend(lab::dataset::samples(&rec));
    }
    Ok((samples, names))
}

/// Loads the recordings, tunes the feature range, runs the grid (or one
/// shard of it, or collects the shards' results), compares the ranges on
/// the best configuration, plots the top configurations and writes the
/// report (and the chosen range).
pub fn tune(job: &TuneJob) -> Result<Tuned, TuneError> {
    let t0 = std::time::Instant::now();
    let (data, train_data) = load(&job.data)?;
    let (split, test_data) = if job.test.is_empty() {
        let label = train_data.first().cloned().unwrap_or_default();
        (Split::chronological(data, job.train_fraction, &label)?, Vec::new())
    } else {
        let (test, names) = load(&job.test)?;
        let description = format!("train on the --data recordings ({} frames), test on the --test recordings ({} frames)", data.len(), test.len());
        (Split { train: data, test, description }, names)
    };
    let choice = range::RangeChoice::from_samples(&split.train)?;
    let mut spec = job.spec.clone();
    spec.range = FeatureRange::Shared(choice.shared);
    if spec.progress {
        eprintln!(
            "tuning {} configurations on {} training and {} test frames, {} threads; feature range [{:.4}, {:.4}]",
            spec.grid.len(),
            split.train.len(),
            split.test.len(),
            spec.threads,
            choice.shared[0],
            choice.shared[1]
        );
    }
    let results = match job.phase {
        Phase::Whole => run_grid(&spec, &split)?,
        Phase::Shard(shard) => {
            let results = run_groups(&TuneSpec { shard: Some(shard), ..spec.clone() }, &split)?;
            let file = ShardFile { index: shard.index, count: shard.count, groups: spec.grid.groups().len(), grid: identity(&spec, &split), results };
            let path = shard_path(&job.out, shard.index, shard.count);
            let io = |what, source| TuneError::Io { what, path: path.display().to_string(), source };
            std::fs::create_dir_all(path.parent().unwrap_or(&job.out)).map_err(|e| io("creating the folder of", e))?;
            let text = serde_json::to_string(&file)?;
            lab::experiment::write_atomic(&path, text.as_bytes())?;
            return Ok(Tuned::Shard(path));
        }
        Phase::Collect { shards } => collect_shards(&job.out, shards, &spec, &split)?,
    };
    let labels: Vec<f32> = split.test.iter().map(|s| s.steering).collect();
    let zero_baseline = offline::score(&vec![None; labels.len()], &labels, EvalOptions::default().straight_band);
    let order = spec.grid.orders.first().copied().unwrap_or(OrderKind::Random);
    // The first order's best (random when both ran, as in the thesis).
    let best = ranked(&results, order).first().map(|r| r.config);
    let mut range_comparison = Vec::new();
    let mut range_written = None;
    if let Some(best) = best {
        let candidates = vec![
            ("shared (pooled 1st..99th percentile)".to_string(), FeatureRange::Shared(choice.shared)),
            ("per feature (1st..99th percentile of each)".to_string(), FeatureRange::PerFeature(choice.per_feature.clone())),
            ("current default (config/feature-range.toml)".to_string(), lab::feature_range::default_range()),
        ];
        range_comparison = range::compare(&best.group, best.epochs, &split, &candidates, &spec)?;
        if let Some(path) = &job.range_file {
            let mae = range_comparison.first().and_then(|c| c.errors.mae).map_or("-".into(), |m| format!("{m:.4}"));
            let file = lab::feature_range::FeatureRangeFile {
                feature_range: FeatureRange::Shared(choice.shared),
                source: format!(
                    "supervisor tune: pooled 1st..99th percentile of the GIST features of {} training frames ({}); test MAE {mae} with the best configuration",
                    choice.frames,
                    job.data.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
                ),
            };
            file.write(path)?;
            range_written = Some(path.display().to_string());
        }
    }
    let coder = InputCoder::new(K_IN, split.train.first().map_or(0, |s| s.features.len()), &spec.range)?;
    let mut plots = Vec::new();
    std::fs::create_dir_all(&job.out).map_err(|source| TuneError::Io { what: "creating", path: job.out.display().to_string(), source })?;
    for &order in &spec.grid.orders {
        for (rank, r) in ranked(&results, order).into_iter().take(job.plots).enumerate() {
            let (_, predictions) = run_group(&r.config.group, &[r.config.epochs], &split, &coder, &spec)?;
            let g = &r.config.group;
            let title = format!(
                "{} #{}: gamma {} q {} K {} epochs {} {}, MAE {}",
                order.name(),
                rank + 1,
                g.gamma,
                g.q,
                g.k,
                r.config.epochs,
                grid::rule_name(&g.rule),
                r.errors.mae.map_or("-".into(), |m| format!("{m:.4}"))
            );
            let name = format!("top{}-{}.png", rank + 1, order.name());
            let path = job.out.join(&name);
            report::steering_chart(&title, &labels, &predictions).save(&path)?;
            plots.push(name);
        }
    }
    let report = report::TuneReport {
        train_data,
        test_data,
        split: split.description.clone(),
        train_frames: split.train.len(),
        test_frames: split.test.len(),
        tau: spec.tau,
        steer_range: spec.steer_range,
        seed: spec.seed,
        threads: spec.threads,
        grid: spec.grid.clone(),
        zero_baseline,
        range: choice,
        range_comparison,
        range_written,
        wall_s: t0.elapsed().as_secs_f64(),
        results,
        plots,
    };
    report.write(&job.out, job.top)?;
    Ok(Tuned::Report(Box::new(report)))
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_replaced_report_leaves_no_figure_of_the_earlier_run_but_keeps_the_shards() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        for f in ["tune.md", "tune.json", "feature-range.toml", "top1-random.png", "top3-chronological.svg", "notes.txt"] {
            std::fs::write(out.join(f), "x").unwrap();
        }
        std::fs::create_dir(out.join("shards")).unwrap();
        std::fs::write(out.join("shards/0-of-2.json"), "{}").unwrap();
        super::remove_report(out);
        let mut left: Vec<String> = std::fs::read_dir(out).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        left.sort();
        assert_eq!(left, ["notes.txt", "shards"]);
        assert!(out.join("shards/0-of-2.json").is_file());
    }
}
