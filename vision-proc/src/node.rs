//! The vision-proc IPC node (`vision-proc serve`): for each camera frame in
//! shared memory it computes the GIST descriptor and its channel coding
//! directly into a loaned features message and publishes it (runtime.md).

use shm_schemas::clock::monotonic_ns;
use shm_schemas::node::{NodeError, NodeLink};
use shm_schemas::{stamp, CameraFrame, Features, MessageKind, Services, Stage, StageState, FRAME_HEIGHT, FRAME_WIDTH};

use vision::gist::{Gist, GistParams};

/// `vision-proc serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// GIST threads (the caller plus workers); 0: one per core. The result
    /// does not depend on it: each filter is computed whole by one thread.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Pin the node's thread and each GIST worker to its own CPU when GIST
    /// runs on more than one (default; `--pin-threads=false` leaves them to
    /// the scheduler). After the idle of a real-time period, a scheduler
    /// that packs a lightly loaded machine's threads onto fewer CPUs runs
    /// both GIST threads on one; pinned, a frame after idle is about as fast
    /// as back to back (vision.md).
    #[arg(long, default_value_t = true, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set)]
    pub pin_threads: bool,
    /// Speak this schema version instead of the built one (tests of the schema check).
    #[arg(long, hide = true)]
    pub schema_version: Option<u32>,
}

fn err(e: impl std::error::Error + Send + Sync + 'static) -> NodeError {
    NodeError::stage(Stage::Vision, e)
}

/// Runs the node until a stop command or SIGINT/SIGTERM.
pub fn serve(args: &ServeArgs, params: &GistParams) -> Result<(), NodeError> {
    let link = NodeLink::join(Stage::Vision, args.schema_version)?;
    let frames = link.endpoint.receiver::<CameraFrame>(&Services::FRAME)?;
    let features = link.endpoint.sender::<Features>(&Services::FEATURES)?;
    let threads = match args.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let mut gist = Gist::new(params, FRAME_HEIGHT, FRAME_WIDTH).map_err(err)?.with_threads(threads);
    // Pinning keeps the threads apart; one thread is left to the scheduler
    // (several one-thread nodes would otherwise all land on the first CPU).
    if args.pin_threads && gist.threads() > 1 {
        gist.set_pinned(true);
    }
    tracing::debug!("GIST on {} threads", gist.threads());
    // Warm-up before Ready (caches, page faults, the workers' first wake-up):
    // the first real-time frame missed its deadline without it. GIST keeps
    // no state between frames, so this changes no result.
    let warm = vision::testimage::road_scene(FRAME_HEIGHT, FRAME_WIDTH, 0.0, 1);
    let mut scratch = vec![0f32; gist.n_features()];
    for _ in 0..2 {
        gist.compute_rgb(&warm, &mut scratch).map_err(err)?;
    }
    let ws = link.endpoint.waitset()?;
    let _g = [link.attach(&ws, link.commands.listener())?, link.attach(&ws, frames.listener())?];
    link.report(StageState::Ready, "")?;
    // Vision takes no commands but Stop.
    while link.next_turn(&ws, |_| Ok(()))? {
        frames.drain_events();
        while let Some(frame) = frames.receive()? {
            let frame = match frame {
                Ok(f) => f,
                Err(r) => {
                    link.refused("sim-proc", r)?;
                    continue;
                }
            };
            let received = monotonic_ns();
            let mut loan = features.loan()?;
            let msg = loan.msg();
            let mut header = link.header_after(MessageKind::Features, &frame.header);
            header.stamps[stamp::VISION_RECEIVED] = received;
            msg.header = header;
            msg.info = frame.info;
            gist.compute_rgb(&frame.pixels, &mut msg.gist).map_err(err)?;
            msg.header.stamps[stamp::GIST_DONE] = monotonic_ns();
            drop(frame);
            msg.header.stamps[stamp::FEATURES_PUBLISHED] = monotonic_ns();
            loan.send()?;
            link.count_processed();
        }
    }
    let _ = link.report(StageState::Stopping, "");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::ServeArgs;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        serve: ServeArgs,
    }

    fn pinned(args: &[&str]) -> bool {
        Cli::try_parse_from(std::iter::once("serve").chain(args.iter().copied())).map(|c| c.serve.pin_threads).unwrap()
    }

    #[test]
    fn threads_are_pinned_unless_turned_off() {
        assert!(pinned(&[]));
        assert!(pinned(&["--pin-threads"]));
        assert!(pinned(&["--pin-threads=true"]));
        assert!(!pinned(&["--pin-threads=false"]));
        assert!(Cli::try_parse_from(["serve", "--pin-threads=maybe"]).is_err());
    }
}
