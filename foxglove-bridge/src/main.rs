//! `foxglove-bridge`: a running pipeline, live in Foxglove (docs/datasets.md,
//! "Live"). An ordinary node of the run, as the recorder is: it reads the
//! camera frames and the learner's controls from shared memory and serves
//! them with the official Foxglove SDK's WebSocket server. Nothing waits for
//! it; a slow client loses messages, never the pipeline a deadline.

use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Parser;
use foxglove::messages::{CameraCalibration, FrameTransform, RawImage, SceneUpdate, Timestamp};
use foxglove::{Channel, ChannelBuilder, Schema, WebSocketServer};
use recording::foxglove as scene;
// The topics a recording has: live and recorded panels open the same ones.
use recording::schema;
use shm_schemas::node::{wait, Wake};
use shm_schemas::{CameraFrame, Control, Endpoint, RunIdentity, Services};

#[derive(Parser)]
#[command(name = "foxglove-bridge", version, about = "Serves a running pipeline to Foxglove (WebSocket)")]
struct Args {
    /// Address to listen on, HOST:PORT.
    #[arg(long, default_value = "127.0.0.1:8765")]
    addr: String,
    /// The run's town, drawn in the 3D panel (`/scene`); without it only the car's pose and trail.
    #[arg(long)]
    town: Option<String>,
    /// Speak this schema version instead of the built one (tests of the schema check).
    #[arg(long, hide = true)]
    schema_version: Option<u32>,
}

/// The `/steering` channel's JSON schema.
const STEERING_SCHEMA: &str = r#"{"title":"qhebb.LiveSteering","type":"object","properties":{
"frame":{"type":"integer"},"segment":{"type":"integer"},
"autopilot":{"type":"number"},"applied":{"type":"number"},"predicted":{"type":["number","null"]},
"person":{"type":"number"},"trained":{"type":"boolean"}}}"#;

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    shm_schemas::logging::init("info");
    shm_schemas::logging::exit_on_error("foxglove-bridge", run(&args))
}

fn run(args: &Args) -> anyhow::Result<()> {
    let (host, port) = args.addr.rsplit_once(':').context("--addr must be HOST:PORT")?;
    let port: u16 = port.parse().with_context(|| format!("port {port:?}"))?;
    let run = RunIdentity::from_env()?;
    let version = args.schema_version.unwrap_or(shm_schemas::SCHEMA_VERSION);
    let endpoint = Endpoint::new(&run, &format!("foxglove-bridge-{}", std::process::id()), version)?;
    let frames = endpoint.receiver::<CameraFrame>(&Services::FRAME)?;
    let controls = endpoint.receiver::<Control>(&Services::CONTROL)?;
    let server = WebSocketServer::new().name("qhebb").bind(host, port).start_blocking().context("starting the WebSocket server")?;
    tracing::info!("foxglove: ws://{}:{port} (Foxglove: Open connection, Foxglove WebSocket)", host);
    let camera = Channel::<RawImage>::new(schema::IMAGE.topic);
    let calibration = Channel::<CameraCalibration>::new(schema::CALIBRATION.topic);
    let pose = Channel::<FrameTransform>::new(schema::POSE.topic);
    let scene = Channel::<SceneUpdate>::new(schema::SCENE.topic);
    let town = args.town.as_deref().map(sim::town::Town::from_spec).transpose()?;
    let town_scene = town.as_ref().map(|t| scene::town(t, Timestamp::now()));
    let mut trail: Vec<[f32; 2]> = Vec::new();
    let mut segment = 0u32;
    // A client that connects later gets the town and the trail within a
    // second or two: they are sent again on a timer (WebSocket has no latching).
    let (mut town_sent, mut trail_sent) = (None::<Instant>, Instant::now());
    let steering = ChannelBuilder::new("/steering")
        .message_encoding("json")
        .schema(Schema::new("qhebb.LiveSteering", "jsonschema", STEERING_SCHEMA.as_bytes()))
        .build_raw()
        .context("the steering channel")?;
    // Live data carries wall-clock timestamps: it is shown as it happens.
    let ws = endpoint.waitset()?;
    let attach = |l| ws.attach_notification(l).map_err(|e| anyhow::anyhow!("waitset: {e:?}"));
    let _guards = [attach(frames.listener())?, attach(controls.listener())?];
    while wait(&ws, Duration::from_secs(1))? == Wake::Work {
        frames.drain_events();
        controls.drain_events();
        // Only the newest frame is worth sending; older ones are dropped here.
        let mut latest = None;
        while let Some(f) = frames.receive()? {
            if let Ok(f) = f {
                latest = Some(f);
            }
        }
        let now = Instant::now();
        if town_sent.is_none_or(|t| now - t > Duration::from_secs(2)) {
            if let Some(s) = &town_scene {
                scene.log(s);
            }
            town_sent = Some(now);
        }
        if now - trail_sent > Duration::from_millis(500) && !trail.is_empty() {
            scene.log(&scene::drive(town.as_ref(), segment, &trail, Timestamp::now()));
            trail_sent = now;
        }
        if let Some(f) = latest {
            calibration.log(&scene::calibration(f.width, f.height, Timestamp::now()));
            camera.log(&RawImage {
                timestamp: Some(Timestamp::now()),
                frame_id: scene::HOOD_CAMERA.into(),
                width: f.width,
                height: f.height,
                encoding: "rgb8".into(),
                step: f.width * 3,
                data: f.pixels.to_vec().into(),
            });
        }
        while let Some(c) = controls.receive()? {
            let Ok(c) = c else { continue };
            let i = &c.info;
            if i.events & shm_schemas::event::SEGMENT_START != 0 {
                trail.clear();
            }
            segment = i.segment;
            if trail.len() < 20_000 {
                trail.push([i.state.x, i.state.y]);
            }
            pose.log(&scene::car_pose(i.state.x, i.state.y, i.state.heading, Timestamp::now()));
            let msg = serde_json::json!({
                "frame": c.header.frame_id,
                "segment": i.segment,
                "autopilot": i.autopilot,
                "applied": c.applied,
                "predicted": (c.has_prediction != 0).then_some(c.predicted),
                "person": i.hands.steer,
                "trained": c.trained != 0,
            });
            steering.log(&serde_json::to_vec(&msg)?);
        }
    }
    server.stop().wait_blocking();
    Ok(())
}
