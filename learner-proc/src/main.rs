//! learner-proc: thin command line over the `learner_proc` library.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Parser, Subcommand};
use learner_proc::{PredictionRule, QHebbModel};

#[derive(Parser)]
#[command(name = "learner-proc", version, about = "qHebb steering learner and exploration strategies")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run as the pipeline's learner node (started by the supervisor).
    Serve(learner_proc::node::ServeArgs),
    /// Print a model file's parameters and statistics.
    Inspect {
        /// Model file written by the learner.
        model: PathBuf,
    },
}

fn inspect(path: &Path) -> anyhow::Result<()> {
    let model = QHebbModel::load(path).with_context(|| format!("inspecting {}", path.display()))?;
    let p = model.params();
    let c = model.counters();
    let s = model.stats();
    let rule = match p.prediction {
        PredictionRule::Coherence { kappa } => format!("coherence-weighted, kappa {kappa}"),
        PredictionRule::Plain => "plain (C x)".to_string(),
    };
    println!("model           {}", path.display());
    println!("output channels {}", p.k_out);
    println!("input           {} features x {} channels = {}", p.features, p.k_in, p.inputs());
    println!("gamma           {}", p.gamma);
    println!("q               {}", p.q);
    println!("tau             {}", p.tau);
    println!("prediction      {rule}");
    println!("frames seen     {}", c.frames_seen);
    println!("frames trained  {}", c.frames_trained);
    println!("frames rejected {}", c.frames_rejected);
    println!("non-zeros       {} of {} ({} columns used)", s.nonzeros, s.entries, s.columns_used);
    println!("value range     [{:e}, {:e}] (non-zero entries)", s.min_nonzero, s.max);
    Ok(())
}

fn main() -> std::process::ExitCode {
    shm_schemas::logging::init("info");
    shm_schemas::logging::exit_on_error("learner-proc", run(Cli::parse()))
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Inspect { model } => inspect(&model),
        Command::Serve(a) => {
            if let Err(e) = learner_proc::node::serve(&a) {
                eprintln!("learner-proc: error: {e}");
                std::process::exit(e.exit_code());
            }
            Ok(())
        }
    }
}
