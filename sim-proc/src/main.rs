//! sim-proc: the simulated world (towns, physics, auto-pilot, hood camera).
//! Thin binary: parse, dispatch to `cli` (the world itself is the `sim` library), report errors.

mod cli;
mod node;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(name = "sim-proc", version, about = "Simulated towns, car physics, auto-pilot and hood camera")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// One variant per subcommand; each body lives in `cli`.
#[derive(Debug, Subcommand)]
enum Command {
    /// Write a town's bird's-eye map (roads, props, numbered segments) as PNG.
    Map(cli::MapArgs),
    /// Let the auto-pilot drive segments (physics only) and write a per-frame CSV.
    Drive(cli::DriveArgs),
    /// Render the hood-camera frame at a segment's start (PNG).
    Render(cli::RenderArgs),
    /// Drive the grid of auto-pilot controllers over the training towns and choose one.
    TuneAutopilot(cli::TuneArgs),
    /// Run as the pipeline's simulator node (started by the supervisor).
    Serve(node::ServeArgs),
}

fn main() -> std::process::ExitCode {
    shm_schemas::logging::init("warn");
    shm_schemas::logging::exit_on_error("sim-proc", run(&Cli::parse()))
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Map(a) => cli::run_map(a)?,
        Command::Drive(a) => cli::run_drive(a)?,
        Command::Render(a) => cli::run_render(a)?,
        Command::TuneAutopilot(a) => cli::run_tune(a)?,
        Command::Serve(a) => {
            if let Err(e) = node::serve(a) {
                eprintln!("sim-proc: error: {e}");
                std::process::exit(e.exit_code());
            }
        }
    }
    Ok(())
}
