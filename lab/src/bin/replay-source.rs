//! `replay-source serve --data FILE`: publishes a recording's camera frames
//! in place of sim-proc, one per step command (datasets.md).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "replay-source", version, about = "Publishes a recording's frames in place of sim-proc")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Joins the supervisor's run as the sim stage.
    Serve(lab::dataset::replay::SourceArgs),
}

fn main() -> ExitCode {
    shm_schemas::logging::init("info");
    let Cli { command: Cmd::Serve(args) } = Cli::parse();
    match lab::dataset::replay::serve_source(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("replay-source: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
