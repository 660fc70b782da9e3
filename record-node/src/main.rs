//! `record-node`: records a running pipeline (docs/datasets.md, "The record
//! node"). An ordinary node of the run, as the Foxglove bridge is: it reads
//! the camera frames, features and controls from shared memory, chooses the
//! frames ([`select`]) and hands them to a writer thread
//! ([`recording::RecordingWriter`]). In lockstep it tells the supervisor
//! which frames it is done with, and the next step waits for it; in real
//! time (`--lossy`) a frame the writer cannot take is dropped and counted.
//! SIGTERM finishes the file.

mod select;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use recording::schema::PersonMsg;
use recording::{NodeReport, RecordedFrame, RecordingMeta, RecordingWriter};
use select::{Choice, FrameCopy, Selector};
use shm_schemas::node::{wait, Wake};
use shm_schemas::{CameraFrame, Control, Endpoint, Features, Recorded, RunIdentity, Services};

#[derive(Parser)]
#[command(name = "record-node", version, about = "Records a running pipeline into an MCAP recording")]
struct Args {
    /// The recording to write (replaced).
    #[arg(long)]
    out: PathBuf,
    /// The run's town (the recording's metadata and scene).
    #[arg(long)]
    town: String,
    /// The recording's weathers, in pass order (metadata).
    #[arg(long, value_delimiter = ',', default_value = "clear")]
    weathers: Vec<String>,
    /// This run's pass (its frames' `pass`).
    #[arg(long, default_value_t = 0)]
    pass: u32,
    /// Recorded index of this run's first frame.
    #[arg(long, default_value_t = 0)]
    first_index: u64,
    /// Record every n-th frame.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    stride: u32,
    /// Record from the frame that starts this segment on (a drive asks for its first segment).
    #[arg(long)]
    first_segment: Option<u32>,
    /// Record every controlled frame with the person at the wheel (a taught run).
    #[arg(long)]
    person: bool,
    /// Drop frames the writer cannot take instead of waiting (real-time runs).
    #[arg(long)]
    lossy: bool,
    /// Wall-clock ns of recorded frame 0 (default: now).
    #[arg(long)]
    start_unix_ns: Option<u64>,
    /// zstd-compressed chunks.
    #[arg(long)]
    zstd: bool,
    /// Where to write what was recorded (JSON), once the file is complete.
    #[arg(long)]
    summary: Option<PathBuf>,
}

/// Frames queued for the writer.
const QUEUE: usize = 64;

/// A frame for the writer, with the person at the wheel (taught runs).
type Item = (RecordedFrame, Option<PersonMsg>);

/// The writer thread has stopped (on an error its join gives).
struct WriterStopped;

/// The writer thread's queue, and the frames it could not take.
struct Queue {
    tx: crossbeam::channel::Sender<Item>,
    /// Drop a frame the writer cannot take instead of waiting (real time).
    lossy: bool,
    dropped: u64,
}

impl Queue {
    /// Hands `item`, the frame `selector` recorded last, to the writer. A
    /// frame dropped (lossy, the writer behind) gives its index back, so
    /// that the recorded indices stay consecutive.
    fn hand(&mut self, item: Item, selector: &mut Selector) -> Result<(), WriterStopped> {
        if !self.lossy {
            return self.tx.send(item).map_err(|_| WriterStopped);
        }
        if self.tx.try_send(item).is_err() {
            selector.unrecord();
            self.dropped += 1;
        }
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    shm_schemas::logging::init("info");
    shm_schemas::logging::exit_on_error("record-node", run(&args))
}

fn run(args: &Args) -> anyhow::Result<()> {
    let meta = RecordingMeta {
        town: args.town.clone(),
        weathers: args.weathers.clone(),
        stride: args.stride,
        schema_version: shm_schemas::SCHEMA_VERSION,
        start_unix_ns: args.start_unix_ns.unwrap_or_else(RecordingMeta::now_unix_ns),
    };
    let writer = RecordingWriter::with_options(&args.out, &meta, recording::writer::CHUNK_BYTES, args.zstd)?;
    let run = RunIdentity::from_env()?;
    let endpoint = Endpoint::new(&run, &format!("record-node-{}", std::process::id()), shm_schemas::SCHEMA_VERSION)?;
    let frames = endpoint.receiver::<CameraFrame>(&Services::FRAME)?;
    let features = endpoint.receiver::<Features>(&Services::FEATURES)?;
    let controls = if args.person { Some(endpoint.receiver::<Control>(&Services::CONTROL)?) } else { None };
    let acks = endpoint.sender::<Recorded>(&Services::RECORDED)?;
    let ack = |id| acks.send_value(Recorded::new(shm_schemas::SCHEMA_VERSION, run.run_id, id));
    let choice = if args.person { Choice::Person } else { Choice::Drive { stride: args.stride.into(), first_segment: args.first_segment } };
    let mut selector = Selector::new(choice, args.pass, args.first_index);
    let (tx, rx) = crossbeam::channel::bounded::<Item>(QUEUE);
    let writing = std::thread::Builder::new().name("record-writer".into()).spawn(move || -> Result<u64, recording::RecordingError> {
        let mut writer = writer;
        for (frame, person) in rx {
            writer.write(&frame, None)?;
            if let Some(p) = person {
                writer.write_person(&p)?;
            }
        }
        writer.finish()
    })?;
    let ws = endpoint.waitset()?;
    let attach = |l| ws.attach_notification(l).map_err(|e| anyhow::anyhow!("waitset: {e:?}"));
    let mut guards = vec![attach(frames.listener())?, attach(features.listener())?];
    if let Some(c) = &controls {
        guards.push(attach(c.listener())?);
    }
    ack(Recorded::HELLO)?;
    let mut queue = Queue { tx, lossy: args.lossy, dropped: 0 };
    // Only a lockstep run waits for the acknowledgements: a real-time one
    // (--lossy) gets none but the hello.
    let done = |id| if args.lossy { Ok(()) } else { ack(id) };
    let mut stopped = false;
    while !stopped && wait(&ws, Duration::from_secs(1))? == Wake::Work {
        frames.drain_events();
        features.drain_events();
        while let Some(f) = frames.receive()? {
            let Ok(f) = f else { continue };
            let copy = FrameCopy { id: f.header.frame_id, sim_time_ns: f.header.sim_time_ns, info: f.info, pixels: f.pixels.to_vec() };
            for id in selector.frame(copy) {
                done(id)?;
            }
        }
        while let Some(g) = features.receive()? {
            let Ok(g) = g else { continue };
            let id = g.header.frame_id;
            if let Some(r) = selector.features(id, &g.gist) {
                if queue.hand((r, None), &mut selector).is_err() {
                    stopped = true;
                    break;
                }
                done(id)?;
            }
        }
        if let Some(controls) = &controls {
            controls.drain_events();
            while let Some(c) = controls.receive()? {
                let Ok(c) = c else { continue };
                if let Some((r, p)) = selector.control(&c) {
                    if queue.hand((r, Some(p)), &mut selector).is_err() {
                        stopped = true;
                        break;
                    }
                }
                // Done with the frame, recorded or not.
                done(c.header.frame_id)?;
            }
        }
    }
    drop(guards);
    let dropped = queue.dropped;
    // The writer ends with the queue's sender.
    drop(queue);
    let frames_written =
        writing.join().map_err(|_| anyhow::anyhow!("the recording's writer panicked"))?.with_context(|| format!("writing {}", args.out.display()))?;
    let report = NodeReport { frames: frames_written, skipped: selector.skipped, dropped, next_index: selector.next_index() };
    tracing::info!(frames = report.frames, skipped = report.skipped, dropped = report.dropped, "recorded {}", args.out.display());
    if let Some(path) = &args.summary {
        std::fs::write(path, serde_json::to_vec_pretty(&report)?).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
