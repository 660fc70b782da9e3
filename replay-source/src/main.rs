//! `replay-source serve --data FILE`: an ordinary node of the run that
//! takes sim-proc's place (`supervisor replay`, docs/datasets.md): on each
//! step command it publishes the next recorded camera frame, with its
//! recorded state and auto-pilot steering, on the frame service. Past the
//! recording's end (or its damage) the last frame is repeated.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use recording::{FrameStream, RecordedFrame};
use shm_schemas::clock::monotonic_ns;
use shm_schemas::node::{NodeError, NodeLink};
use shm_schemas::{stamp, CameraFrame, Command, CommandKind, MessageKind, Services, Stage, StageState};

#[derive(Parser)]
#[command(name = "replay-source", version, about = "Publishes a recording's frames in place of sim-proc")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Joins the supervisor's run as the sim stage.
    Serve(ServeArgs),
}

#[derive(Debug, Clone, clap::Args)]
struct ServeArgs {
    /// The recording to publish.
    #[arg(long)]
    data: PathBuf,
    /// Town of the run (the pipeline passes it; the recording's own is used).
    #[arg(long)]
    town: Option<String>,
    /// Speak this schema version instead of the built one.
    #[arg(long, hide = true)]
    schema_version: Option<u32>,
}

fn main() -> ExitCode {
    shm_schemas::logging::init("info");
    let Cli { command: Cmd::Serve(args) } = Cli::parse();
    match serve(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("replay-source: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn node_err(e: impl std::error::Error + Send + Sync + 'static) -> NodeError {
    NodeError::stage(Stage::Sim, e)
}

/// Runs until a stop command or SIGINT/SIGTERM.
fn serve(args: &ServeArgs) -> Result<(), NodeError> {
    let mut stream = FrameStream::open(&args.data, true).map_err(node_err)?;
    let mut link = NodeLink::join(Stage::Sim, args.schema_version)?;
    let frames = link.endpoint.sender::<CameraFrame>(&Services::FRAME)?;
    // A replay is one sequence: segment requests are not followed.
    link.segments = 1;
    let ws = link.endpoint.waitset()?;
    let _guard = link.attach(&ws, link.commands.listener())?;
    link.report(StageState::Ready, "")?;
    let mut last: Option<RecordedFrame> = None;
    let mut step = |cmd: &Command| -> Result<(), NodeError> {
        if cmd.kind != CommandKind::Step as u32 {
            return Ok(());
        }
        let received = monotonic_ns();
        match stream.next() {
            Some(Ok(f)) => last = Some(f),
            Some(Err(d)) => tracing::warn!("{}: {d}; repeating the last frame", args.data.display()),
            None => {}
        }
        let Some(f) = &last else {
            return Err(node_err(std::io::Error::other("the recording has no complete frame")));
        };
        let mut loan = frames.loan()?;
        let msg = loan.msg();
        let mut header = link.header_after(MessageKind::Frame, &cmd.header);
        header.sim_time_ns = f.state.sim_time_ns;
        header.stamps[stamp::SIM_RECEIVED] = received;
        msg.header = header;
        msg.info = f.info(f.weather().parse::<sim::render::Weather>().map_or(0, |w| w as u32));
        msg.width = shm_schemas::FRAME_WIDTH as u32;
        msg.height = shm_schemas::FRAME_HEIGHT as u32;
        if let Some(px) = &f.image {
            msg.pixels.copy_from_slice(px);
        }
        msg.header.stamps[stamp::FRAME_PUBLISHED] = monotonic_ns();
        loan.send()?;
        link.count_processed();
        Ok(())
    };
    while link.next_turn(&ws, &mut step)? {}
    let _ = link.report(StageState::Stopping, "");
    Ok(())
}
