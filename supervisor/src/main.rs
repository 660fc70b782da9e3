//! `supervisor`: the one entry point, a thin command line over the
//! `runtime` library (the pipeline) and the `lab` (experiments and the rest).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};
use runtime::{Flow, Mode, Pipeline, RunSpec, SuperviseError};
use shm_schemas::Stage;

mod dataset_cli;
mod experiment_cli;
mod ops_cli;
mod slurm_cli;
mod teach_cli;

#[derive(Parser)]
#[command(name = "supervisor", version, about = "Launches and watches the car stack's processes")]
struct Cli {
    /// No progress lines, and only warnings and errors in the log (RUST_LOG still decides when set).
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Cmd,
}

/// `--quiet` of this invocation, for the commands' progress lines.
static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

#[derive(Subcommand)]
enum Cmd {
    /// Runs the pipeline over a town's segments and prints the run summary.
    Drive(DriveArgs),
    /// The main job: train online (default: siphon 0.05/0.15 on town4 then 4 x town1),
    /// freeze the model, test it on town2 and town7, write the report.
    Run(experiment_cli::RunArgs),
    /// The training half of an experiment; saves the model in the run folder.
    Train(experiment_cli::TrainArgs),
    /// The test half: a saved model drives every segment of the test towns.
    Test(experiment_cli::TestArgs),
    /// The thesis grid: every strategy on town1, 4 x town1 and town4, tested on the validation or test towns; resumable.
    Suite(experiment_cli::SuiteArgs),
    /// Records an auto-pilot drive (frames, GIST, steering, state) in MCAP, one pass per weather.
    Record(dataset_cli::RecordArgs),
    /// Feeds a recording back through vision and learner; prints the learner's steering error.
    Replay(dataset_cli::ReplayArgs),
    /// Offline tuning on recordings: the thesis' grid ranked by test error, and the feature range.
    Tune(dataset_cli::TuneArgs),
    /// Lockstep on and on, optionally with faults (--chaos SEED); fails on growth, lost frames, no recovery.
    Soak(ops_cli::SoakArgs),
    /// Real-time run measured per stage, sub-stage and IPC hop; JSON, PNG and SVG plots, Perfetto trace.
    Profile(ops_cli::ProfileArgs),
    /// A person at the wheel: a 20 Hz run with the viewer window; the person drives, corrects the model or hands over (docs/teach.md).
    Teach(teach_cli::TeachArgs),
}

/// The runtime's modes as a parser whose help lists them (the runtime
/// itself knows no command line).
fn mode_parser() -> impl clap::builder::TypedValueParser<Value = Mode> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(Mode::NAMES).map(|s| s.parse::<Mode>().expect("one of Mode::NAMES"))
}

#[derive(clap::Args)]
struct DriveArgs {
    /// lockstep: every frame waits for its control; realtime: a 20 Hz clock, late controls replaced by the auto-pilot's.
    #[arg(long, default_value = "lockstep", value_parser = mode_parser())]
    mode: Mode,
    #[arg(long, default_value = "town1", help = sim::town::TOWN_HELP)]
    town: String,
    /// Frames to drive (segments in order, restarted as they end).
    #[arg(long, default_value_t = 200)]
    frames: u64,
    #[arg(long, default_value = "autopilot", help = concat!("Learner strategy: ", qhebb::strategy_forms!(), "."))]
    strategy: String,
    /// Learner configuration (TOML) for learner-proc.
    #[arg(long)]
    learner_config: Option<PathBuf>,
    /// Write the summary as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Real-time cycle period (ms); 50 = 20 Hz. Longer periods let slow builds keep up.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
    period_ms: u64,
    /// Lockstep deadline of one frame's control (ms).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
    deadline_ms: u64,
    /// A stage with input but no output for this long is killed and restarted (ms).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..))]
    hang_ms: u64,
    /// Directory of the child binaries (default: next to this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Extra argument for a child, as STAGE=ARG (repeatable), e.g. vision=--threads=1.
    #[arg(long = "child-arg", value_parser = parse_child_arg)]
    child_args: Vec<(Stage, String)>,
    /// At the end, have the learner save its model here (SaveModel command).
    #[arg(long)]
    save_model: Option<PathBuf>,
    /// Watch the run in the viewer window (needs a display; Esc ends the run).
    #[arg(long)]
    viewer: bool,
    #[command(flatten)]
    live: crate::teach_cli::FoxgloveArg,
}

fn parse_child_arg(s: &str) -> Result<(Stage, String), String> {
    let (stage, arg) = s.split_once('=').ok_or("expected STAGE=ARG")?;
    let stage = Stage::ALL.into_iter().find(|st| st.name() == stage).ok_or(format!("unknown stage {stage:?}"))?;
    Ok((stage, arg.to_string()))
}

/// Prints the error and picks docs/runtime.md's exit code from its causes:
/// 130 interrupted (SIGINT, SIGTERM), 3 schema mismatch, 1 anything else.
fn fail(e: &anyhow::Error) -> ExitCode {
    eprintln!("supervisor: error: {}", shm_schemas::logging::chain(e.as_ref()));
    exit_code(runtime::error::fault_of(e.as_ref()))
}

/// docs/runtime.md's exit code of a run's fault (`None`: no fault, an ordinary error).
fn exit_code(fault: Option<&SuperviseError>) -> ExitCode {
    match fault {
        Some(SuperviseError::Interrupted) => ExitCode::from(130),
        Some(SuperviseError::SchemaMismatch { .. }) => ExitCode::from(3),
        _ => ExitCode::from(1),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    shm_schemas::node::private_files();
    shm_schemas::node::hangup_as_termination();
    QUIET.store(cli.quiet, std::sync::atomic::Ordering::Relaxed);
    if cli.quiet && std::env::var_os("RUST_LOG").is_none() {
        // The children (the stages, the Foxglove bridge, the window) inherit
        // the environment: --quiet quiets them too. Set before any thread.
        std::env::set_var("RUST_LOG", "warn");
    }
    shm_schemas::logging::init(if cli.quiet { "warn" } else { "info" });
    lab::provenance::set_build(env!("QHEBB_COMMIT"), env!("QHEBB_RUSTC"));
    let done = |r: anyhow::Result<()>| r.map(|()| ExitCode::SUCCESS);
    // A bad override is an error before anything starts, not a warning
    // followed by a run on the built-in range.
    if let Err(e) = lab::feature_range::check_override() {
        return fail(&anyhow::Error::from(e));
    }
    let result = match cli.command {
        Cmd::Drive(a) => drive(a),
        Cmd::Run(a) => done(experiment_cli::run(&a)),
        Cmd::Train(a) => done(experiment_cli::train(&a)),
        Cmd::Test(a) => done(experiment_cli::test(&a)),
        Cmd::Suite(a) => done(experiment_cli::suite(&a)),
        Cmd::Record(a) => done(dataset_cli::record(&a)),
        Cmd::Replay(a) => done(dataset_cli::replay(&a)),
        Cmd::Tune(a) => done(dataset_cli::tune(&a)),
        Cmd::Soak(a) => ops_cli::soak(&a),
        Cmd::Profile(a) => ops_cli::profile(&a),
        Cmd::Teach(a) => teach_cli::teach(&a),
    };
    result.unwrap_or_else(|e| fail(&e))
}

fn drive(a: DriveArgs) -> anyhow::Result<ExitCode> {
    if a.viewer {
        teach_cli::check_display()?;
    }
    let mut spec = RunSpec {
        mode: a.mode,
        town: a.town,
        strategy: a.strategy,
        learner_config: a.learner_config,
        period: Duration::from_millis(a.period_ms.max(1)),
        lockstep_deadline: Duration::from_millis(a.deadline_ms),
        hang_timeout: Duration::from_millis(a.hang_ms),
        bin_dir: a.bin_dir,
        viewer: a.viewer.then(|| runtime::ViewerSpec { driver: "watch".into(), paused: false }),
        foxglove: a.live.foxglove.clone(),
        ..RunSpec::default()
    };
    for (stage, arg) in a.child_args {
        spec.child_args.entry(stage).or_default().push(arg);
    }
    let mut pipeline = Pipeline::start(spec).context("starting the pipeline")?;
    let run = pipeline.run();
    eprintln!("supervisor: run {:x} prefix {} root {}", run.run_id, run.prefix(), run.root.display());
    eprintln!("supervisor: iox2: {}", run.iox2_command());
    let pids: Vec<String> = pipeline.pids().iter().map(|(s, p)| format!("{s}={p}")).collect();
    eprintln!("supervisor: running pids {}", pids.join(" "));
    // With the viewer, Esc (or closing the window) ends the run.
    let mut quits = None;
    let outcome = pipeline.drive(a.frames, &mut |r| {
        let q = r.wheel.map(|w| w.presses[shm_schemas::action::QUIT]);
        let first = *quits.get_or_insert(q);
        if q > first || (a.viewer && q.is_none()) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    let code = match &outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if matches!(e, SuperviseError::Interrupted) {
                pipeline.set_interrupted();
            }
            exit_code(Some(e))
        }
    };
    if let Err(e) = &outcome {
        eprintln!("supervisor: {e}");
    }
    // A failed save is reported after the run's report is written.
    let saved = match (&outcome, &a.save_model) {
        (Ok(()), Some(path)) => pipeline.save_model(path, Duration::from_secs(10)),
        _ => Ok(()),
    };
    let report = pipeline.finish();
    println!("{report}");
    println!("provenance: {}", lab::provenance::Provenance::current());
    if let Some(path) = a.json {
        let text = lab::provenance::stamped_json(&report)?;
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    saved?;
    Ok(code)
}
