//! Command-line front of the experiments: `run` (the main job), `train`,
//! `test` and `suite`. Flags override the TOML configuration.

use std::path::{Path, PathBuf};

use anyhow::Context;
use grids::suite;
use lab::experiment::config::{ExperimentConfig, TrainingSet};
use lab::experiment::protocol::Split;
use lab::experiment::{self, report::Report, Launch};
use qhebb::strategy::StrategyConfig;

/// Options every experiment command takes.
#[derive(clap::Args, Debug, Clone)]
pub struct CommonArgs {
    /// Experiment configuration (TOML); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Seed of the learner's random draws.
    #[arg(long)]
    seed: Option<u64>,
    /// The folder of this run's outputs (default: runs/NAME; for `suite`,
    /// runs/suite or runs/suite-validation). Its layout: docs/outputs.md.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Directory of the child binaries (default: next to this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Replace an earlier run in the run folder (without it, a folder that
    /// holds a run.toml is refused; `suite` reruns only unfinished runs).
    #[arg(long)]
    force: bool,
}

/// How the model learns: the commands that train.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct CodingArgs {
    /// Steering range the output channels cover, LO,HI (e.g. -0.3,0.3).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true)]
    steer_range: Option<[f32; 2]>,
    /// Weather of the training drives: clear, cloudy, wet, wet-cloudy, rain, sunset or fog.
    #[arg(long)]
    train_weather: Option<String>,
}

/// What one experiment trains on and how: `run` and `train` (the suite's
/// grid names its own).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MethodArgs {
    /// Training set: TOWN, NxTOWN or TOWN@SEGMENTS, comma separated (town1, 4xtown1, rural:7, town4@7+1-2; `sim-proc map` lists the segments).
    #[arg(long)]
    train_set: Option<String>,
    #[arg(long, help = concat!("Learner strategy: ", qhebb::strategy_forms!(), "."))]
    strategy: Option<String>,
    /// Training threshold tau (siphon: t_low unless given).
    #[arg(long)]
    tau: Option<f32>,
    /// Name of the run, in its report and its default folder runs/NAME
    /// (default: from strategy and training set).
    #[arg(long)]
    name: Option<String>,
}

/// Where a frozen model is tested: `run` and `test` (the suite's split
/// names its towns).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TestTownArgs {
    /// Test towns, comma separated: town1, town2, town4, town7, urban:SEED, rural:SEED, town2:SEED, town7:SEED.
    #[arg(long, value_delimiter = ',', value_parser = town_name)]
    test_towns: Vec<String>,
}

/// Weather of the test drives: `run`, `test` and `suite`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TestWeatherArg {
    /// Weather of the test drives: clear, cloudy, wet, wet-cloudy, rain, sunset or fog.
    #[arg(long)]
    test_weather: Option<String>,
}

/// `supervisor train`: the training half's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct TrainArgs {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    method: MethodArgs,
    #[command(flatten)]
    coding: CodingArgs,
}

/// `supervisor run`: every flag of an experiment, the training half's and
/// the test towns'.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    train: TrainArgs,
    #[command(flatten)]
    towns: TestTownArgs,
    #[command(flatten)]
    weather: TestWeatherArg,
}

/// `supervisor test`: the test half's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct TestArgs {
    /// The model file (from `supervisor train`).
    #[arg(long)]
    model: PathBuf,
    /// Name of the run, in its report and its default folder runs/NAME
    /// (default: test-MODEL).
    #[arg(long)]
    name: Option<String>,
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    towns: TestTownArgs,
    #[command(flatten)]
    weather: TestWeatherArg,
}

/// The experiment a command's flags describe, over a base configuration.
struct Flags<'a> {
    common: &'a CommonArgs,
    method: Option<&'a MethodArgs>,
    coding: Option<&'a CodingArgs>,
    towns: Option<&'a TestTownArgs>,
    weather: Option<&'a TestWeatherArg>,
    name: Option<&'a String>,
}

impl<'a> Flags<'a> {
    /// The flags of the training half (`train`, and `run` before its test towns).
    fn training(t: &'a TrainArgs) -> Self {
        Flags { common: &t.common, method: Some(&t.method), coding: Some(&t.coding), towns: None, weather: None, name: t.method.name.as_ref() }
    }

    /// The configuration: file (or `base`), then the flags.
    fn config_over(&self, base: ExperimentConfig) -> anyhow::Result<ExperimentConfig> {
        let mut cfg = match &self.common.config {
            Some(p) => ExperimentConfig::load_over(p, &base)?,
            None => base,
        };
        if let Some(m) = self.method {
            if let Some(s) = &m.train_set {
                cfg.train.set = s.parse::<TrainingSet>()?;
            }
            if let Some(s) = &m.strategy {
                cfg.learner.strategy = s.parse::<StrategyConfig>()?;
                if let StrategyConfig::Siphon { t_low, .. } = cfg.learner.strategy {
                    cfg.learner.model.tau = t_low;
                }
            }
            if let Some(t) = m.tau {
                cfg.learner.model.tau = t;
            }
        }
        if let Some(c) = self.coding {
            if let Some(r) = c.steer_range {
                cfg.learner.model.steer_range = r;
            }
            if let Some(w) = &c.train_weather {
                cfg.train.weather = w.clone();
            }
        }
        if let Some(t) = self.towns.filter(|t| !t.test_towns.is_empty()) {
            cfg.test.towns = t.test_towns.clone();
        }
        if let Some(w) = self.weather.and_then(|w| w.test_weather.as_ref()) {
            cfg.test.weather = w.clone();
        }
        if let Some(s) = self.common.seed {
            cfg.learner.seed = s;
        }
        if let Some(n) = self.name {
            cfg.name = Some(n.clone());
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// The configuration: file (or the main job's defaults), then the flags.
    fn config(&self) -> anyhow::Result<ExperimentConfig> {
        self.config_over(ExperimentConfig::default())
    }
}

impl CommonArgs {
    /// The run folder: `--out`, or runs/NAME.
    fn run_dir(&self, cfg: &ExperimentConfig) -> PathBuf {
        self.out.clone().unwrap_or_else(|| experiment::run_dir(cfg, Path::new(lab::out_dir::RUNS)))
    }

    fn launch(&self) -> Launch {
        Launch { bin_dir: self.bin_dir.clone(), progress: !crate::quiet(), replace: self.force }
    }
}

/// One name of a comma-separated town list: an empty one (`--test-towns ""`,
/// `town2,,town7`) names no town and would give an empty table.
fn town_name(s: &str) -> Result<String, String> {
    let s = s.trim();
    if s.is_empty() {
        return Err(format!("an empty town name; valid: {}", sim::town::VALID_TOWNS));
    }
    Ok(s.to_string())
}

/// A comma-separated list of method names.
#[derive(Debug, Clone)]
pub struct Names(Vec<String>);

/// Splits `siphon,noisy N(0,0.251^2)` at the commas outside parentheses,
/// so that a label with a comma in it can be named.
fn parse_names(s: &str) -> Result<Names, String> {
    let (mut out, mut cur, mut depth) = (Vec::new(), String::new(), 0i32);
    for c in s.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur.trim().to_string());
    out.retain(|n| !n.is_empty());
    if depth != 0 || out.is_empty() {
        return Err(format!("{s:?}: expected names separated by commas, with balanced parentheses"));
    }
    Ok(Names(out))
}

/// `--sets`: names split as `parse_names` does, a set of several towns in
/// parentheses (`4xtown1,(town1,town4)`), the parentheses dropped.
fn parse_sets(s: &str) -> Result<Names, String> {
    let unwrap = |n: String| match n.strip_prefix('(').and_then(|m| m.strip_suffix(')')) {
        Some(inner) => inner.trim().to_string(),
        None => n,
    };
    Ok(Names(parse_names(s)?.0.into_iter().map(unwrap).collect()))
}

/// `LO,HI` (e.g. `-0.2,0.2`): the steering range of `--steer-range`.
pub fn parse_range(s: &str) -> Result<[f32; 2], String> {
    let (lo, hi) = s.split_once(',').ok_or("expected LO,HI")?;
    let num = |v: &str| v.trim().parse::<f32>().map_err(|e| format!("{v:?}: {e}"));
    Ok([num(lo)?, num(hi)?])
}

fn print_results(report: &Report, dir: &std::path::Path) {
    println!("{}", report.training_line());
    if let Some(line) = report.disagreement_line() {
        println!("{line}");
    }
    println!();
    print!("{}", report.table());
    println!();
    println!("report: {}", dir.join("report.md").display());
}

/// `supervisor run`: train, freeze, test, report.
pub fn run(a: &RunArgs) -> anyhow::Result<()> {
    let t = &a.train;
    let flags = Flags { towns: Some(&a.towns), weather: Some(&a.weather), ..Flags::training(t) };
    let cfg = flags.config()?;
    let args = &t.common;
    let dir = args.run_dir(&cfg);
    let report = experiment::run(&cfg, &dir, &args.launch()).context("running the experiment")?;
    print_results(&report, &dir);
    Ok(())
}

/// `supervisor train`: the training half; the model is saved in the run folder.
pub fn train(a: &TrainArgs) -> anyhow::Result<()> {
    let cfg = Flags::training(a).config()?;
    let args = &a.common;
    let dir = args.run_dir(&cfg);
    let _lock = experiment::prepare_dir(&cfg, &dir, args.force)?;
    let t = experiment::train(&cfg, &dir, &args.launch()).context("training")?;
    println!("trained on {}: {} frames driven, {} trained, {} take-overs, {} deadline misses", cfg.train.set, t.frames, t.trained, t.takeovers, t.misses);
    println!("model: {}", t.model.display());
    Ok(())
}

/// `supervisor test --model FILE`: the test half of a saved model.
pub fn test(a: &TestArgs) -> anyhow::Result<()> {
    let flags = Flags { common: &a.common, method: None, coding: None, towns: Some(&a.towns), weather: Some(&a.weather), name: a.name.as_ref() };
    let mut cfg = flags.config()?;
    let (args, model) = (&a.common, a.model.as_path());
    if cfg.name.is_none() {
        let stem = model.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "model".into());
        cfg.name = Some(format!("test-{stem}"));
    }
    let dir = args.run_dir(&cfg);
    let made = lab::out_dir::missing(&dir);
    let lock = experiment::prepare_dir(&cfg, &dir, args.force)?;
    let result = match experiment::test(&cfg, model, &dir, &args.launch()) {
        Ok(r) => r,
        Err(e) => {
            // A test that could not run leaves no folder it made.
            if !made.is_empty() {
                drop(lock);
                let _ = std::fs::remove_dir_all(&dir);
                lab::out_dir::remove_empty(&made[1..]);
            }
            return Err(e).context("testing");
        }
    };
    let report = experiment::write_report(&cfg, None, result, &dir)?;
    print_results(&report, &dir);
    Ok(())
}

/// Options of `supervisor suite`.
#[derive(clap::Args, Debug, Clone)]
pub struct SuiteArgs {
    /// Whose towns the frozen models drive: `test` (town2, town7 and the
    /// generated test towns; default folder runs/suite) or `validation` (the
    /// generated validation towns; runs/suite-validation). docs/protocol.md.
    #[arg(long, default_value = "test")]
    split: Split,
    /// Runs per method and training set: variation 0 is the plain run,
    /// v > 0 changes the learner seed (noisy) or the start-pose jitter (others).
    #[arg(long, default_value_t = 1)]
    variations: u32,
    /// Run nothing: rewrite suite.md, suite.json and the figure from the
    /// experiments that finished, and print the tables (safe while the
    /// suite itself runs).
    #[arg(long)]
    status: bool,
    /// Run only the grid's experiment of this index (0-based; one task of
    /// a job array, e.g. Slurm's $SLURM_ARRAY_TASK_ID); `--status` then
    /// collects the tables. `--tasks` prints how many there are.
    #[arg(long, conflicts_with = "status")]
    task: Option<usize>,
    /// Print the number of experiments in the grid and exit.
    #[arg(long)]
    tasks: bool,
    /// Only these methods get the variations beyond the plain run: families
    /// (autopilot, noisy, guided, siphon, siphon-corrections) or method
    /// labels as in suite.md, comma separated (default: all).
    #[arg(long, value_parser = parse_names)]
    vary: Option<Names>,
    /// Run only these methods: families or labels, comma separated (default:
    /// all 13), e.g. the siphon rows of a configuration chosen on validation.
    #[arg(long, value_parser = parse_names)]
    methods: Option<Names>,
    /// Run only these training sets, in this order, comma separated
    /// (default: the thesis' town1, 4xtown1, town4); a set of several
    /// towns in parentheses: `4xtown1,(town1,town4)`
    #[arg(long, value_parser = parse_sets)]
    sets: Option<Names>,
    /// Only the first N segments of every training and test town: a
    /// smoke-size grid (e.g. to try a cluster); its tables count N per town.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    segments: Option<u64>,
    #[command(flatten)]
    slurm: crate::slurm_cli::SlurmArgs,
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    coding: CodingArgs,
    #[command(flatten)]
    weather: TestWeatherArg,
}

/// `supervisor suite`: the thesis grid on one split, resumable.
pub fn suite(a: &SuiteArgs) -> anyhow::Result<()> {
    // The thesis grid: the thesis' values unless a --config says otherwise.
    // The test towns, training sets, strategies and names are the grid's
    // and the split's: suite takes no flag for them.
    let flags = Flags { common: &a.common, method: None, coding: Some(&a.coding), towns: None, weather: Some(&a.weather), name: None };
    let cfg = flags.config_over(ExperimentConfig::thesis())?;
    let root = a.common.out.clone().unwrap_or_else(|| suite::suite_dir(a.split));
    let opts = suite::SuiteOptions {
        split: a.split,
        variations: a.variations,
        status_only: a.status,
        task: a.task,
        vary: a.vary.clone().map(|n| n.0),
        methods: a.methods.clone().map(|n| n.0),
        sets: a.sets.clone().map(|n| n.0),
        segments: a.segments.map(|n| n as usize),
    };
    if a.tasks {
        println!("{}", suite::grid(&cfg, &opts)?.len());
        return Ok(());
    }
    if a.slurm.slurm {
        anyhow::ensure!(!a.status && a.task.is_none(), "--slurm submits the grid's unfinished experiments: not with --status or --task");
        // What has finished, from the folders (the tables are rewritten too).
        let status = suite::SuiteOptions { status_only: true, ..opts };
        let results = suite::run_suite(&cfg, &root, &a.common.launch(), &status).context("reading the suite")?;
        let c = results.counts();
        anyhow::ensure!(c.running == 0, "{} experiments of {} are running; submit once they end", c.running, root.display());
        let name = format!("qhebb-suite-{}", a.split);
        return a.slurm.submit(&name, &root.join("slurm"), results.unfinished(), &[], &["--task", grids::slurm::TASK], &["--status"]);
    }
    let results = suite::run_suite(&cfg, &root, &a.common.launch(), &opts).context("running the suite")?;
    if let Some(t) = a.task {
        let row = &results.rows[t];
        return match (&row.summary, &row.error) {
            (Some(_), _) => {
                println!("suite: task {t} ({}) done", row.name);
                Ok(())
            }
            (None, _) if row.running => Err(anyhow::anyhow!("task {t} ({}) is running in another process (its folder is locked); nothing done", row.name)),
            (None, e) => Err(anyhow::anyhow!("task {t} ({}) failed: {}", row.name, e.as_deref().unwrap_or("no summary"))),
        };
    }
    let c = results.counts();
    println!("{}", suite::markdown(&results));
    println!("suite: {}", root.join("suite.md").display());
    println!("suite: {} done, {} running, {} failed, {} not started, of {}", c.done, c.running, c.failed, c.pending, results.rows.len());
    anyhow::ensure!(a.status || c.failed == 0, "{} experiments failed; rerun the same command to retry them", c.failed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_names;

    #[test]
    fn a_label_with_commas_is_one_name() {
        let n = parse_names("siphon, noisy N(0,0.251^2),guided equal").unwrap().0;
        assert_eq!(n, ["siphon", "noisy N(0,0.251^2)", "guided equal"]);
        assert!(parse_names("noisy N(0,0.251^2").is_err());
        assert!(parse_names(" , ").is_err());
        assert_eq!(super::parse_sets("4xtown1, ( town1,town4 ),town4").unwrap().0, ["4xtown1", "town1,town4", "town4"]);
    }
}
