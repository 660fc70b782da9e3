//! The sim-proc IPC node (`sim-proc serve`): on each step command from the
//! supervisor it applies the control, steps the world, renders the hood
//! camera straight into a loaned shared-memory frame and publishes it
//! (runtime.md). Sleeps in a WaitSet between commands.

use std::sync::Arc;

use shm_schemas::clock::monotonic_ns;
use shm_schemas::node::{NodeError, NodeLink};
use shm_schemas::{
    event, source, stamp, CameraFrame, Command, CommandKind, FrameInfo, MessageKind, Services, Stage, StageState, VehicleState, FRAME_HEIGHT, FRAME_WIDTH,
};

use sim::render::{Renderer, VehiclePose, Weather};
use sim::town::Town;
use sim::world::{Event, World, WorldConfig};

// The renderer's frame (the library's default, the thesis' size) is the
// bus's frame: two constants in two crates that must not drift apart.
const _: () = assert!(sim::render::FRAME_WIDTH as usize == FRAME_WIDTH && sim::render::FRAME_HEIGHT as usize == FRAME_HEIGHT);

/// `sim-proc serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// Town spec (e.g. town1).
    #[arg(long, default_value = "town1")]
    pub town: String,
    /// Weather preset of the rendered frames.
    #[arg(long, default_value = "clear")]
    pub weather: Weather,
    /// Seed of a random offset of every segment's start pose (0: none;
    /// docs/sim.md, "Start-pose jitter").
    #[arg(long, default_value_t = 0)]
    pub start_jitter: u64,
    /// Largest sideways offset of a jittered start (metres).
    #[arg(long, default_value_t = sim::world::StartOffset::default().lateral_m)]
    pub start_offset_m: f32,
    /// Largest heading offset of a jittered start (degrees).
    #[arg(long, default_value_t = sim::world::StartOffset::default().yaw_deg)]
    pub start_offset_deg: f32,
    /// Auto-pilot preset: tuned or carla-0.9.8 (docs/sim.md).
    #[arg(long, default_value_t = sim::world::Autopilot::Tuned)]
    pub autopilot: sim::world::Autopilot,
    /// Speak this schema version instead of the built one (tests of the schema check).
    #[arg(long, hide = true)]
    pub schema_version: Option<u32>,
}

fn err(e: impl std::error::Error + Send + Sync + 'static) -> NodeError {
    NodeError::stage(Stage::Sim, e)
}

fn event_bits(events: &[Event]) -> u32 {
    events.iter().fold(0, |b, e| {
        b | match e {
            Event::Completed => event::COMPLETED,
            Event::Collision { .. } => event::COLLISION,
            Event::OffRoad { .. } => event::OFF_ROAD,
            Event::Timeout => event::TIMEOUT,
        }
    })
}

/// Runs the node until a stop command or SIGINT/SIGTERM.
pub fn serve(args: &ServeArgs) -> Result<(), NodeError> {
    let mut link = NodeLink::join(Stage::Sim, args.schema_version)?;
    let frames = link.endpoint.sender::<CameraFrame>(&Services::FRAME)?;
    let town = Arc::new(Town::from_spec(&args.town).map_err(err)?);
    let mut renderer = Renderer::new(FRAME_WIDTH as u32, FRAME_HEIGHT as u32, &town).map_err(err)?;
    let start_offset = sim::world::StartOffset { lateral_m: args.start_offset_m, yaw_deg: args.start_offset_deg };
    let config = WorldConfig { start_jitter: args.start_jitter, start_offset, ..args.autopilot.world() };
    config.validate().map_err(err)?;
    link.segments = town.segments.len() as u32;
    let ws = link.endpoint.waitset()?;
    let _guard = link.attach(&ws, link.commands.listener())?;
    // Warm-up before Ready: llvmpipe compiles each pipeline on its first
    // draw, which made the first real-time frame miss its deadline. A frame
    // does not depend on what was rendered before (tested), so this changes
    // no frame.
    if let Some(seg) = town.segments.first() {
        let pose = VehiclePose::new(f64::from(seg.start.x), f64::from(seg.start.y), f64::from(seg.start.yaw));
        let mut scratch = vec![0u8; renderer.frame_len()];
        renderer.render(&pose, args.weather, &mut scratch).map_err(err)?;
    }
    // Frames (and so every learning result) depend on the adapter: sim-proc's
    // Ready text is its description, which the supervisor records in its run
    // report.
    let info = renderer.adapter_info();
    link.report(StageState::Ready, &format!("{} ({:?})", info.name, info.backend))?;
    let mut world: Option<World> = None;
    let mut last_events = 0u32;
    let mut step = |cmd: &Command| -> Result<(), NodeError> {
        if cmd.kind != CommandKind::Step as u32 {
            return Ok(());
        }
        let received = monotonic_ns();
        // A person's hands ride along to the learner (teach); a step may ask for another weather.
        let mut info = FrameInfo { hands: cmd.hands, ..FrameInfo::default() };
        let weather = cmd.weather.checked_sub(1).and_then(|i| Weather::ALL.get(i as usize).copied()).unwrap_or(args.weather);
        let same = world.as_ref().is_some_and(|w| w.segment_index() == cmd.segment as usize);
        if !same || cmd.apply == 0 {
            world = Some(World::with_shared_town(Arc::clone(&town), cmd.segment as usize, &config).map_err(err)?);
            info.events |= event::SEGMENT_START;
            last_events = 0;
        }
        let w = world.as_mut().expect("world was just created");
        if info.events & event::SEGMENT_START == 0 {
            if w.is_done() {
                // Repeat the end of the segment until the supervisor moves on.
                info.events = last_events;
            } else {
                let steer = if cmd.control_source == source::FALLBACK_AUTOPILOT { w.autopilot_steer() } else { cmd.control };
                let out = w.step(steer).map_err(err)?;
                info.applied = steer;
                info.applied_source = cmd.control_source;
                info.events = event_bits(&out.events);
                last_events = info.events;
            }
        }
        publish(&frames, &link, (&mut renderer, weather), w, cmd, info, received)?;
        link.count_processed();
        Ok(())
    };
    // All of the simulator's work is driven by step commands.
    while link.next_turn(&ws, &mut step)? {}
    let _ = link.report(StageState::Stopping, "");
    Ok(())
}

/// Renders the world's state into a loaned frame and sends it.
fn publish(
    frames: &shm_schemas::Sender<CameraFrame>,
    link: &NodeLink,
    (renderer, weather): (&mut Renderer, Weather),
    w: &World,
    cmd: &Command,
    mut info: FrameInfo,
    received: u64,
) -> Result<(), NodeError> {
    let physics_done = monotonic_ns();
    let s = w.state();
    info.state = VehicleState { x: s.pose.x, y: s.pose.y, heading: s.pose.yaw, speed: s.speed, lateral_offset: s.route_distance, progress: s.progress };
    info.autopilot = w.autopilot_steer();
    let autopilot_done = monotonic_ns();
    info.segment = w.segment_index() as u32;
    info.weather = weather as u32;
    let mut loan = frames.loan()?;
    let msg = loan.msg();
    let mut header = link.header_after(MessageKind::Frame, &cmd.header);
    header.sim_time_ns = (s.time * 1e9) as u64;
    header.stamps[stamp::SIM_RECEIVED] = received;
    header.stamps[stamp::PHYSICS_DONE] = physics_done;
    header.stamps[stamp::AUTOPILOT_DONE] = autopilot_done;
    msg.header = header;
    msg.info = info;
    msg.width = FRAME_WIDTH as u32;
    msg.height = FRAME_HEIGHT as u32;
    let pose = VehiclePose::new(f64::from(s.pose.x), f64::from(s.pose.y), f64::from(s.pose.yaw));
    renderer.render(&pose, weather, &mut msg.pixels).map_err(err)?;
    msg.header.stamps[stamp::FRAME_PUBLISHED] = monotonic_ns();
    loan.send()?;
    Ok(())
}
