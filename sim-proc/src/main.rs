//! sim-proc: the simulated world (towns, physics, auto-pilot, hood camera).
//! Thin binary: parse, dispatch to `sim_proc::cli`, report errors.

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(name = "sim-proc", version, about = "Simulated towns, car physics, auto-pilot and hood camera")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// One variant per subcommand; each body lives in `sim_proc::cli`.
#[derive(Debug, Subcommand)]
enum Command {
    /// Write a town's bird's-eye map (roads, props, numbered segments) as PNG.
    Map(sim_proc::cli::MapArgs),
    /// Let the auto-pilot drive segments (physics only) and write a per-frame CSV.
    Drive(sim_proc::cli::DriveArgs),
    /// Render the hood-camera frame at a segment's start (PNG).
    Render(sim_proc::render::RenderArgs),
    /// Run as the pipeline's simulator node (started by the supervisor).
    Serve(sim_proc::node::ServeArgs),
}

fn main() -> std::process::ExitCode {
    shm_schemas::logging::init("warn");
    shm_schemas::logging::exit_on_error("sim-proc", run(&Cli::parse()))
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Map(a) => sim_proc::cli::run_map(a)?,
        Command::Drive(a) => sim_proc::cli::run_drive(a)?,
        Command::Render(a) => sim_proc::render::run_render(a)?,
        Command::Serve(a) => {
            if let Err(e) = sim_proc::node::serve(a) {
                eprintln!("sim-proc: error: {e}");
                std::process::exit(e.exit_code());
            }
        }
    }
    Ok(())
}
