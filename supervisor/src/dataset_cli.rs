//! Command-line front of the recordings and the offline tuning: `record`,
//! `replay` and `tune` (datasets.md, tuning.md).

use std::path::PathBuf;

use anyhow::Context;
use grids::tune::grid::{Grid, GridSize, OrderKind};
use grids::tune::{self, Phase, TuneJob, TuneSpec, Tuned};
use lab::dataset::record::{record as record_drive, RecordSpec};
use lab::dataset::replay::{self, ReplaySpec};
use lab::out_dir::{self, RunKind};
use qhebb::learner::LearnerConfig;
use qhebb::params::PredictionRule;
use qhebb::strategy::StrategyConfig;

#[derive(clap::Args, Debug, Clone)]
pub struct RecordArgs {
    #[arg(long, default_value = "town1", help = sim::town::TOWN_HELP)]
    town: String,
    /// Weathers, comma separated: one pass over the town per weather.
    #[arg(long, default_value = "clear", value_delimiter = ',')]
    weather: Vec<String>,
    /// Recorded frames per simulated second (20 / hz must be whole).
    #[arg(long, default_value_t = 10.0)]
    hz: f64,
    /// The folder of this recording: recording.mcap and record.json
    /// (default runs/record-TOWN). Its layout: docs/outputs.md.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace an earlier recording in --out.
    #[arg(long)]
    force: bool,
    /// Segments to drive, comma separated (default: all).
    #[arg(long, value_delimiter = ',')]
    segments: Option<Vec<usize>>,
    /// Simulated frames after which a segment is cut short.
    #[arg(long)]
    max_frames_per_segment: Option<u64>,
    /// Directory of the child binaries (default: next to this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Chunk compression: none or zstd (every MCAP reader, and `replay`, reads both).
    #[arg(long, default_value = "none", value_parser = ["none", "zstd"])]
    compression: String,
}

/// `supervisor record`.
pub fn record(a: &RecordArgs) -> anyhow::Result<()> {
    let dir = a.out.clone().unwrap_or_else(|| out_dir::default_dir(&format!("record-{}", a.town.replace(':', "-"))));
    let _claim = out_dir::claim(&dir, RunKind::Record, a.force)?;
    let mut spec = RecordSpec::new(&a.town, a.weather.clone(), a.hz, &dir.join(lab::dataset::RECORDING));
    spec.segments = a.segments.clone();
    if let Some(m) = a.max_frames_per_segment {
        spec.max_frames_per_segment = m;
    }
    spec.bin_dir = a.bin_dir.clone();
    spec.progress = !crate::quiet();
    spec.zstd = a.compression == "zstd";
    let s = record_drive(&spec).context("recording")?;
    let simulated: u64 = s.passes.iter().map(|p| p.simulated_frames).sum();
    for p in &s.passes {
        println!(
            "{} in {} weather: {} frames recorded ({} skipped: deadline missed) of {} simulated in {:.1} s ({:.1} simulated frames/s)",
            a.town,
            p.weather,
            p.recorded_frames,
            p.skipped_frames,
            p.simulated_frames,
            p.wall_s,
            p.simulated_frames as f64 / p.wall_s.max(1e-9)
        );
    }
    println!(
        "recording: {} ({} frames, {:.1} MB, {:.1} s, {:.1} simulated frames/s)",
        s.path.display(),
        s.frames,
        s.bytes as f64 / 1e6,
        s.wall_s,
        simulated as f64 / s.wall_s.max(1e-9)
    );
    let summary = dir.join("record.json");
    std::fs::write(&summary, serde_json::to_string_pretty(&s)?).with_context(|| format!("writing {}", summary.display()))?;
    Ok(())
}

#[derive(clap::Args, Debug, Clone)]
pub struct ReplayArgs {
    /// The recording: an MCAP file, or a run folder that holds one
    /// (recording.mcap, from `record` or `teach --record`).
    data: PathBuf,
    /// Learner configuration (TOML); flags below override it.
    #[arg(long)]
    learner_config: Option<PathBuf>,
    #[arg(long, help = concat!("Strategy of the learner while the recording plays (default: autopilot): ", qhebb::strategy_forms!(), "."))]
    strategy: Option<String>,
    /// Training threshold tau.
    #[arg(long)]
    tau: Option<f32>,
    /// Score this saved model, frozen, instead of training online.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The folder of this replay: learner.toml, replay.json (the result) and
    /// replayed.mcap (the replay, recorded); default runs/replay-NAME, NAME
    /// the recording's. Its layout: docs/outputs.md.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace an earlier replay in --out.
    #[arg(long)]
    force: bool,
    /// Directory of the child binaries (default: next to this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
}

/// `supervisor replay DATA`.
pub fn replay(a: &ReplayArgs) -> anyhow::Result<()> {
    let data = lab::dataset::recording_path(&a.data);
    let dir = a.out.clone().unwrap_or_else(|| replay::default_dir(&a.data));
    let _claim = out_dir::claim(&dir, RunKind::Replay, a.force)?;
    let mut learner = match &a.learner_config {
        Some(p) => {
            let text = shm_schemas::input::read_config(p)?;
            LearnerConfig::from_toml(&text)?
        }
        None => LearnerConfig { feature_range: lab::feature_range::default_range(), ..LearnerConfig::default() },
    };
    if let Some(s) = &a.strategy {
        learner.strategy = s.parse::<StrategyConfig>()?;
    }
    if let Some(t) = a.tau {
        learner.model.tau = t;
    }
    let spec = ReplaySpec { data: data.clone(), learner, model: a.model.clone(), bin_dir: a.bin_dir.clone(), out: dir.clone() };
    let r = replay::replay(&spec).context("replaying")?;
    if let Some(d) = &r.damage {
        println!("recording damaged: {d}; replayed the frames before it");
    }
    let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
    let e = &r.errors;
    println!(
        "replayed {} frames of {} through vision and learner: {} controlled, {} deadline misses, {} trained; {:.1} frames/s",
        r.frames,
        data.display(),
        r.controlled,
        r.misses,
        r.trained,
        r.frames_per_s
    );
    println!(
        "learner's prediction vs auto-pilot (before training on each frame): MAE {} over {} frames; left turns {} ({}), right turns {} ({}), straights {} ({}); {} without a prediction",
        f(e.mae),
        e.n,
        f(e.mae_left),
        e.n_left,
        f(e.mae_right),
        e.n_right,
        f(e.mae_straight),
        e.n_straight,
        e.n_no_prediction
    );
    println!("vision's GIST features against the recorded ones: max |difference| {:.3e} over {} frames", r.gist_max_abs_diff, r.gist_compared);
    let result = dir.join("replay.json");
    std::fs::write(&result, serde_json::to_string_pretty(&r)?).with_context(|| format!("writing {}", result.display()))?;
    println!("result: {}", result.display());
    Ok(())
}

#[derive(clap::Args, Debug, Clone)]
pub struct TuneArgs {
    /// Training recordings (MCAP files or `record` folders), comma separated.
    #[arg(long, required = true, value_delimiter = ',')]
    data: Vec<PathBuf>,
    /// Test recordings (files or folders), comma separated (default: the last part of --data, chronologically).
    #[arg(long, value_delimiter = ',')]
    test: Vec<PathBuf>,
    /// Without --test: the chronological fraction of --data that trains.
    #[arg(long, default_value_t = 0.8)]
    train_fraction: f64,
    /// full: docs/tuning.md's grid (5,250 configurations); small: 32 (16 per order; tests, CI).
    #[arg(long, value_enum, default_value = "full")]
    grid: GridSize,
    /// Only this order of the training frames (default: both).
    #[arg(long, value_enum)]
    order: Option<OrderKind>,
    /// Replace the grid's learning rates, comma separated.
    #[arg(long, value_delimiter = ',')]
    gammas: Option<Vec<f64>>,
    /// Replace the grid's q values.
    #[arg(long, value_delimiter = ',')]
    qs: Option<Vec<f64>>,
    /// Replace the grid's output channel counts K.
    #[arg(long, value_delimiter = ',')]
    ks: Option<Vec<usize>>,
    /// Replace the grid's epoch counts.
    #[arg(long, value_delimiter = ',')]
    epochs: Option<Vec<usize>>,
    /// Replace the grid's prediction rules: `plain` and coherence kappas, e.g. plain,4,8.
    #[arg(long, value_delimiter = ',')]
    rules: Option<Vec<String>>,
    /// Training threshold: a frame trains when |p - a| > tau.
    #[arg(long, default_value_t = 0.05)]
    tau: f32,
    /// Steering range the output channels cover, LO,HI (default: the online experiments').
    #[arg(long, value_parser = crate::experiment_cli::parse_range, allow_hyphen_values = true)]
    steer_range: Option<[f32; 2]>,
    /// Seed of the random orders.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Configurations per table.
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Top configurations plotted per order.
    #[arg(long, default_value_t = 2)]
    plots: usize,
    /// The folder of this tuning run: tune.md, tune.json, figures, the
    /// chosen feature-range.toml, shards/. Its layout: docs/outputs.md.
    #[arg(long, default_value = "runs/tune", value_name = "DIR")]
    out: PathBuf,
    /// Replace an earlier tuning run's report in --out.
    #[arg(long)]
    force: bool,
    /// Where the chosen feature range is written (default: OUT/feature-range.toml).
    /// Adopting it for every later build is an explicit step:
    /// --range-file config/feature-range.toml, or copy the file there.
    #[arg(long)]
    range_file: Option<PathBuf>,
    /// Do not write the feature range.
    #[arg(long)]
    no_write_range: bool,
    /// Run only shard K of N of the grid (its groups g with g % N == K) and
    /// write its results to OUT/shards/K-of-N.json; `--collect N` then
    /// writes the report. One task of a job array.
    #[arg(long, conflicts_with = "collect")]
    shard: Option<grids::tune::Shard>,
    /// Train nothing: merge the N shards' results in OUT/shards and write the
    /// report (and the range) as a whole run does.
    #[arg(long)]
    collect: Option<usize>,
    /// With --slurm: how many shards (array tasks) to split the grid into.
    #[arg(long, requires = "slurm", default_value_t = 8)]
    shards: usize,
    #[command(flatten)]
    slurm: crate::slurm_cli::SlurmArgs,
}

/// `supervisor tune --data DATA.mcap`.
pub fn tune(a: &TuneArgs) -> anyhow::Result<()> {
    let mut grid = Grid::new(a.grid);
    if let Some(o) = a.order {
        grid.orders = vec![o];
    }
    if let Some(v) = &a.gammas {
        grid.gammas = v.clone();
    }
    if let Some(v) = &a.qs {
        grid.qs = v.clone();
    }
    if let Some(v) = &a.ks {
        grid.ks = v.clone();
    }
    if let Some(v) = &a.epochs {
        let mut v = v.clone();
        v.sort_unstable();
        v.dedup();
        grid.epochs = v;
    }
    if let Some(v) = &a.rules {
        grid.rules = v
            .iter()
            .map(|r| match r.trim() {
                "plain" => Ok(PredictionRule::Plain),
                k => k.parse::<f64>().map(|kappa| PredictionRule::Coherence { kappa }),
            })
            .collect::<Result<_, _>>()
            .context("--rules: plain or coherence kappas (numbers)")?;
    }
    anyhow::ensure!(!grid.is_empty(), "the grid is empty");
    // A shard is one of many writers to the folder; the report's step claims it.
    let _claim = match a.shard {
        Some(_) => None,
        None => {
            let claim = out_dir::claim(&a.out, RunKind::Tune, a.force)?;
            if a.force {
                tune::remove_report(&a.out);
            }
            Some(claim)
        }
    };
    let recordings = |v: &[PathBuf]| v.iter().map(|p| lab::dataset::recording_path(p)).collect::<Vec<_>>();
    let steer_range = a.steer_range.unwrap_or_else(|| lab::experiment::config::ExperimentConfig::default().learner.model.steer_range);
    if a.slurm.slurm {
        anyhow::ensure!(a.shard.is_none() && a.collect.is_none(), "--slurm submits the shards and the collect step itself");
        anyhow::ensure!(a.shards >= 1, "--shards must be at least 1");
        let count = a.shards.to_string();
        let pending: Vec<usize> = (0..a.shards).filter(|k| !tune::shard_done(&a.out, *k, a.shards)).collect();
        if pending.is_empty() {
            println!("tune: every shard of {} has its results; collecting here", a.out.display());
        } else {
            let task = format!("{}/{count}", grids::slurm::TASK);
            return a.slurm.submit("qhebb-tune", &a.out.join("slurm"), pending, &["--shards"], &["--shard", &task], &["--collect", &count]);
        }
    }
    let threads = a.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let job = TuneJob {
        data: recordings(&a.data),
        test: recordings(&a.test),
        train_fraction: a.train_fraction,
        spec: TuneSpec { grid, tau: a.tau, steer_range, seed: a.seed, threads, range: Default::default(), progress: !crate::quiet(), shard: None },
        top: a.top,
        plots: a.plots,
        out: a.out.clone(),
        // A shard writes no range: the collect step chooses it, as a whole run does.
        range_file: (!a.no_write_range && a.shard.is_none()).then(|| a.range_file.clone().unwrap_or_else(|| a.out.join("feature-range.toml"))),
        phase: match (a.shard, a.collect, a.slurm.slurm) {
            (Some(s), _, _) => Phase::Shard(s),
            (None, Some(n), _) => Phase::Collect { shards: n },
            (None, None, true) => Phase::Collect { shards: a.shards },
            (None, None, false) => Phase::Whole,
        },
    };
    let report = match tune::tune(&job).context("tuning")? {
        Tuned::Report(r) => r,
        Tuned::Shard(path) => {
            println!("tune: shard results in {}", path.display());
            return Ok(());
        }
    };
    let md = report.markdown(a.top);
    // The summary and the first table on stdout; the rest is in the report.
    let end = md.find("## Best configuration").unwrap_or(md.len());
    print!("{}", &md[..end]);
    println!("report: {}", a.out.join("tune.md").display());
    Ok(())
}
