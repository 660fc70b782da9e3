//! `supervisor soak` and `supervisor profile`: command lines over
//! `lab::soak` and `lab::profile` (docs/soak.md, docs/profile.md).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use lab::profile;
use lab::soak::{self, SoakOptions};
use runtime::RunSpec;

/// A soak that ran but failed its checks: apart from 1 (an error) and 2
/// (clap's usage errors), README's table of exit codes.
const SOAK_FAILED: u8 = 4;

/// What both commands run.
#[derive(clap::Args)]
pub struct PipelineArgs {
    #[arg(long, default_value = "town1", help = sim::town::TOWN_HELP)]
    town: String,
    #[arg(long, default_value = "autopilot", help = concat!("Learner strategy: ", qhebb::strategy_forms!(), "."))]
    strategy: String,
    /// Learner configuration (TOML) for learner-proc.
    #[arg(long)]
    learner_config: Option<PathBuf>,
    /// Directory of the child binaries (default: next to this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// The folder of this run's outputs (default runs/soak, runs/profile).
    /// Its layout: docs/outputs.md.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace an earlier run of the command in --out.
    #[arg(long)]
    force: bool,
}

impl PipelineArgs {
    fn spec(&self) -> RunSpec {
        RunSpec {
            town: self.town.clone(),
            strategy: self.strategy.clone(),
            learner_config: self.learner_config.clone(),
            bin_dir: self.bin_dir.clone(),
            ..RunSpec::default()
        }
    }

    /// `--out`, or runs/COMMAND.
    fn out(&self, command: &str) -> PathBuf {
        self.out.clone().unwrap_or_else(|| lab::out_dir::default_dir(command))
    }
}

#[derive(clap::Args)]
pub struct SoakArgs {
    /// How long to soak (minutes).
    #[arg(long, conflicts_with = "seconds", required_unless_present = "seconds", value_parser = positive)]
    minutes: Option<f64>,
    /// How long to soak (seconds; for short runs).
    #[arg(long, value_parser = positive)]
    seconds: Option<f64>,
    /// Inject faults (SIGKILL, SIGSTOP/SIGCONT of random children) with this seed.
    #[arg(long)]
    chaos: Option<u64>,
    /// Seconds from a fault's recovery to the next fault, as MIN,MAX.
    #[arg(long, default_value = "3,8", value_parser = parse_range)]
    interval_s: (f64, f64),
    /// Seconds a stopped child stays stopped, as MIN,MAX (below the 2 s hang timeout).
    #[arg(long, default_value = "0.3,1.2", value_parser = parse_range)]
    pause_s: (f64, f64),
    /// Share of the faults that are SIGKILLs (the rest SIGSTOP/SIGCONT).
    #[arg(long, default_value_t = 0.5)]
    kill_share: f64,
    /// With every fault, start an impostor node with the run's id and root
    /// (a key of its own, or none), killed at the next fault (runtime.md, "Trust").
    #[arg(long, requires = "chaos")]
    impostors: bool,
    #[command(flatten)]
    pipeline: PipelineArgs,
}

fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once(',').ok_or("expected MIN,MAX")?;
    let (a, b): (f64, f64) = (a.trim().parse().map_err(|e| format!("{a}: {e}"))?, b.trim().parse().map_err(|e| format!("{b}: {e}"))?);
    if !(a >= 0.0 && b >= a && b.is_finite()) {
        return Err(format!("need 0 <= MIN <= MAX, got {a},{b}"));
    }
    Ok((a, b))
}

pub fn soak(a: &SoakArgs) -> anyhow::Result<ExitCode> {
    let secs = a.seconds.or(a.minutes.map(|m| m * 60.0)).context("give --minutes or --seconds")?;
    anyhow::ensure!(secs.is_finite() && secs > 0.0, "the soak needs a positive duration");
    let duration = Duration::from_secs_f64(secs);
    let out = a.pipeline.out("soak");
    let opts = SoakOptions {
        duration,
        chaos: a.chaos,
        interval_s: a.interval_s,
        pause_s: a.pause_s,
        kill_share: a.kill_share,
        restart: runtime::RestartPolicy::default(),
        quiet_tail: (duration / 4).min(Duration::from_secs(10)),
        sample_every: Duration::from_millis(500),
        out: out.clone(),
        replace: a.pipeline.force,
        impostors: a.impostors,
    };
    let report = soak::soak(a.pipeline.spec(), &opts).context("soak")?;
    print!("{}", report.summary());
    println!("report: {}", out.join("soak.json").display());
    Ok(if report.passed() { ExitCode::SUCCESS } else { ExitCode::from(SOAK_FAILED) })
}

#[derive(clap::Args)]
pub struct ProfileArgs {
    /// How long to run (seconds).
    #[arg(long, default_value_t = 30.0, value_parser = positive)]
    seconds: f64,
    /// Cycle period (ms); 50 = 20 Hz.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
    period_ms: u64,
    /// Give the learner a write-ahead log (in OUT/learner-state), to measure its cost.
    #[arg(long)]
    durable: bool,
    /// Open the teach window beside the run (needs a display), to measure its cost.
    #[arg(long)]
    viewer: bool,
    #[command(flatten)]
    live: crate::teach_cli::FoxgloveArg,

    #[command(flatten)]
    pipeline: PipelineArgs,
}

pub fn profile(a: &ProfileArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(a.seconds.is_finite() && a.seconds > 0.0, "--seconds must be positive");
    let out = a.pipeline.out("profile");
    let _claim = lab::out_dir::claim(&out, lab::out_dir::RunKind::Profile, a.pipeline.force)?;
    let mut spec = a.pipeline.spec();
    spec.period = Duration::from_millis(a.period_ms.max(1));
    if a.viewer {
        crate::teach_cli::check_display()?;
        spec.viewer = Some(runtime::ViewerSpec { driver: "watch".into(), paused: false });
    }
    spec.foxglove = a.live.foxglove.clone();
    // A previous profile's learner state (with --durable) is not this run's.
    let state = out.join("learner-state");
    let _ = std::fs::remove_dir_all(&state);
    if a.durable {
        spec.child_args.entry(shm_schemas::Stage::Learner).or_default().push(format!("--state-dir={}", state.display()));
    }
    let report = profile::profile(spec, a.seconds, &out).context("profile")?;
    print!("{}", report.table());
    println!("report: {} (trace.json opens in ui.perfetto.dev)", out.join("profile.json").display());
    Ok(ExitCode::SUCCESS)
}

/// A finite number above 0 (durations): 0, negatives and NaN are refused.
fn positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is not a finite number above 0")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}
