//! learner-proc: the learner node and a model inspector, a thin command
//! line over the `qhebb` library.

mod die_at;
mod node;

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Parser, Subcommand};
use qhebb::{PredictionRule, QHebbModel};

#[derive(Parser)]
#[command(name = "learner-proc", version, about = "qHebb steering learner and exploration strategies")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run as the pipeline's learner node (started by the supervisor).
    Serve(node::ServeArgs),
    /// Print a model file's parameters and statistics.
    Inspect {
        /// Model file written by the learner.
        model: PathBuf,
    },
    /// Write a model's linkage matrix as NumPy `linkage.npy` and its coding as `coding.json`.
    Export {
        /// Model file written by the learner.
        model: PathBuf,
        /// Folder for `linkage.npy` and `coding.json` (created).
        #[arg(long, value_name = "DIR")]
        npy: PathBuf,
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
        Command::Export { model, npy } => {
            let m = QHebbModel::load(&model).with_context(|| format!("exporting {}", model.display()))?;
            for path in qhebb::export::export_npy(&m, &npy)? {
                println!("{}", path.display());
            }
            Ok(())
        }
        Command::Serve(a) => {
            if let Err(e) = node::serve(&a) {
                eprintln!("learner-proc: error: {e}");
                std::process::exit(e.exit_code());
            }
            Ok(())
        }
    }
}
