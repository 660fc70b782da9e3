//! The running pipeline: the supervisor's iceoryx2 node, the three children,
//! and the cycle (lockstep or real time) with its deadlines, fallback and
//! restarts. See runtime.md for the protocol.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_schemas::clock::monotonic_ns;
use shm_schemas::transport::Refused;
use shm_schemas::{
    event, source, stamp, CameraFrame, Command, CommandKind, Control, Endpoint, Features, FrameInfo, Message, Receiver, Rejections, RunIdentity, SchemaError,
    Sender, Services, Stage, StageState, Status, Wheel,
};

use crate::children::{describe, ChildProc, ChildSpec, EXIT_SCHEMA_MISMATCH};
use crate::cleanup;
use crate::config::{Mode, RunSpec};
use crate::error::RuntimeError;
use crate::latency::LatencyBook;
use crate::report::{CleanupReport, MissEvent, RunReport};
use crate::restart::RestartTracker;
use crate::viewer::ObserverProc;

/// How often exits, hangs, respawns and node liveness are checked.
const HOUSEKEEPING: Duration = Duration::from_millis(10);
/// A gap between two housekeeping passes longer than this is time the
/// supervisor itself did not run (SIGSTOP, Ctrl-Z, a starved machine): the
/// stages' hang clocks do not count it, since their answers waited unread.
const ABSENT: Duration = Duration::from_millis(100);
/// How often the node list of the run is scanned for dead nodes.
const NODE_SCAN: Duration = Duration::from_millis(500);
/// Miss events kept in the report.
const MAX_MISS_EVENTS: usize = 10_000;

/// The outcome of one frame.
// One per frame, moved once into the run's record: boxing the control
// would allocate every frame to save a copy of 224 bytes.
#[expect(clippy::large_enum_variant, reason = "moved once per frame; a box would allocate every frame")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The learner's control arrived before the deadline.
    Controlled(Control),
    /// Deadline missed; the fallback (auto-pilot steering) was applied.
    Missed { late_stage: Stage },
}

/// What the observer of a run sees for every frame.
#[derive(Debug, Clone, Copy)]
pub struct FrameRecord {
    pub frame_id: u64,
    pub segment: u32,
    /// The frame's information (vehicle state, auto-pilot, events), when known.
    pub info: Option<FrameInfo>,
    pub outcome: Outcome,
    /// The viewer's latest wheel (a person at the wheel; [`RunSpec::viewer`]).
    pub wheel: Option<Wheel>,
}

/// What the observer wants next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// Start segment `n` with the next frame.
    StartSegment(u32),
    Stop,
}

/// The current pid of each running child, shared with observers on other
/// threads (fault injection, resource sampling); updated every housekeeping turn.
pub type PidBoard = Arc<Mutex<BTreeMap<Stage, u32>>>;

struct Ports {
    commands: Sender<Command>,
    frames: Receiver<CameraFrame>,
    features: Receiver<Features>,
    /// Re-delivers a frame's features to a restarted learner (durability.md).
    features_out: Sender<Features>,
    controls: Receiver<Control>,
    status: Receiver<Status>,
    /// The viewer's wheel, when a person is at the wheel.
    wheel: Option<Receiver<Wheel>>,
    // Last: the ports above must go before their node.
    endpoint: Endpoint,
}

/// Progress of one stage, for hang detection and miss attribution.
#[derive(Debug, Default)]
struct Progress {
    last_output: Option<u64>,
    latest_input: Option<u64>,
    waiting_since: Option<Instant>,
}

impl Progress {
    fn input(&mut self, now: Instant, id: u64) {
        self.latest_input = Some(id);
        if self.waiting_since.is_none() {
            self.waiting_since = Some(now);
        }
    }

    fn output(&mut self, now: Instant, id: u64) {
        self.last_output = Some(id);
        self.waiting_since = match self.latest_input {
            Some(i) if i > id => Some(now),
            _ => None,
        };
    }
}

struct Slot {
    spec: ChildSpec,
    proc: Option<ChildProc>,
    ready: bool,
    restarts: RestartTracker,
    respawn_at: Option<Instant>,
    progress: Progress,
    /// What each incarnation (by pid) last said it refused.
    rejected: BTreeMap<u32, Rejections>,
    hang_kills: u64,
    segments: u32,
    /// Text of the stage's last Ready status (sim-proc: its render adapter).
    ready_text: String,
    /// Why the last `SaveModel` command failed, as the learner said.
    save_error: Option<String>,
    /// Every process this slot has started (its incarnations).
    pids: Vec<u32>,
}

impl Slot {
    /// Starts the stage's process and remembers its pid among the slot's
    /// incarnations (whose controls are trusted).
    fn start(&mut self, run: &RunIdentity) -> Result<(), RuntimeError> {
        let child = ChildProc::spawn(&self.spec, run)?;
        self.pids.push(child.pid());
        self.proc = Some(child);
        Ok(())
    }
}

struct Pending {
    frame_id: u64,
    deadline: Instant,
    deadline_ns: u64,
}

/// Where the next step stands.
#[derive(Clone, Copy)]
struct Carry {
    apply: bool,
    control: f32,
    source: u32,
    segment: u32,
}

/// Mutable state of the run (split from the ports, which the WaitSet borrows).
struct Core {
    spec: RunSpec,
    run: RunIdentity,
    version: u32,
    slots: Vec<Slot>,
    latency: LatencyBook,
    report: RunReport,
    last_frame: Option<(u64, FrameInfo)>,
    last_node_scan: Instant,
    /// When housekeeping last ran, for [`ABSENT`].
    last_housekeeping: Option<Instant>,
    started: Option<Instant>,
    pid_board: PidBoard,
    redelivery: Redelivery,
    /// The viewer's latest wheel.
    wheel: Option<Wheel>,
    /// Where the last drive stopped, for [`Pipeline::drive_on`].
    carry: Option<Carry>,
    viewer: Option<ObserverProc>,
    /// The Foxglove bridge, when streaming.
    bridge: Option<ObserverProc>,
}

/// A learner killed between its features and its control must not lose
/// that frame: the supervisor keeps a copy of the latest features and, when
/// a restarted learner reports ready, publishes it again if its control
/// never came (the learner's log says whether it was already applied).
#[derive(Default)]
struct Redelivery {
    last_features: Option<Box<Features>>,
    last_control: Option<u64>,
    /// Monotonic ns at which a restarted learner's ready was seen.
    ready_seen_ns: Option<u64>,
    /// Lockstep: the next step waits for the re-delivered frame's control (until then).
    hold: Option<(u64, Instant)>,
}

/// A started pipeline. Drive it with [`Pipeline::drive`], end it with
/// [`Pipeline::finish`] (dropping it also stops the children and cleans up).
pub struct Pipeline {
    ports: Option<Ports>,
    core: Core,
}

impl Pipeline {
    /// Cleans stale runs, creates this run's node and ports, starts the
    /// children and waits until each reports ready.
    pub fn start(spec: RunSpec) -> Result<Self, RuntimeError> {
        Self::start_with_version(spec, shm_schemas::SCHEMA_VERSION)
    }

    /// As [`Pipeline::start`], speaking schema `version`.
    pub fn start_with_version(spec: RunSpec, version: u32) -> Result<Self, RuntimeError> {
        let swept = cleanup::sweep_stale_runs();
        if swept > 0 {
            tracing::info!(swept, "removed resources of stale runs");
        }
        let run = RunIdentity::fresh()?;
        let bin_dir = spec.resolve_bin_dir()?;
        let mut slots = Vec::new();
        for stage in Stage::ALL {
            let mut args = match stage {
                Stage::Sim => vec!["--town".to_string(), spec.town.clone()],
                Stage::Vision => vec![],
                Stage::Learner => {
                    // A learner configuration carries its own strategy.
                    match &spec.learner_config {
                        Some(c) => vec!["--config".to_string(), c.display().to_string()],
                        None => vec!["--strategy".to_string(), spec.strategy.clone()],
                    }
                }
            };
            args.extend(spec.child_args.get(&stage).cloned().unwrap_or_default());
            slots.push(Slot {
                spec: ChildSpec::locate(stage, &bin_dir, spec.binaries.get(&stage).map_or(stage.binary(), String::as_str), args)?,
                proc: None,
                ready: false,
                restarts: RestartTracker::default(),
                respawn_at: None,
                progress: Progress::default(),
                rejected: BTreeMap::new(),
                hang_kills: 0,
                segments: 0,
                ready_text: String::new(),
                save_error: None,
                pids: Vec::new(),
            });
        }
        // The root exists, owner-only, before iceoryx2 puts anything in it
        // (it makes its folders 0750 and its files 0644): nothing under it is
        // reachable by other users from the first byte.
        cleanup::make_private_root(&run)?;
        let endpoint = Endpoint::new(&run, "supervisor", version)?;
        // Who owns the run: a later supervisor sweeps it at once when this
        // process is gone (a SIGKILL leaves no node behind to say so).
        cleanup::claim(&run);
        let ports = Ports {
            commands: endpoint.sender(&Services::COMMAND)?,
            frames: endpoint.receiver(&Services::FRAME)?,
            features: endpoint.receiver(&Services::FEATURES)?,
            controls: endpoint.receiver(&Services::CONTROL)?,
            status: endpoint.receiver(&Services::STATUS)?,
            features_out: endpoint.sender(&Services::FEATURES)?,
            wheel: if spec.viewer.is_some() { Some(endpoint.receiver(&Services::WHEEL)?) } else { None },
            endpoint,
        };
        let report = RunReport {
            run_id: format!("{:x}", run.run_id),
            mode: spec.mode,
            town: spec.town.clone(),
            strategy: spec.strategy.clone(),
            frames_requested: 0,
            frames_accounted: 0,
            controlled: 0,
            misses: 0,
            misses_by_stage: BTreeMap::new(),
            late_controls: 0,
            redelivered: 0,
            restarts: BTreeMap::new(),
            hang_kills: BTreeMap::new(),
            rejected: BTreeMap::new(),
            refused: BTreeMap::new(),
            trained_frames: 0,
            segments_started: 0,
            render_adapter: String::new(),
            wall_s: 0.0,
            frames_per_s: 0.0,
            latency_us: BTreeMap::new(),
            miss_events: Vec::new(),
            outcomes: String::new(),
            interrupted: false,
            cleanup: CleanupReport::default(),
        };
        let core = Core {
            spec,
            run,
            version,
            slots,
            latency: LatencyBook::new(),
            report,
            last_frame: None,
            last_node_scan: Instant::now(),
            last_housekeeping: None,
            started: None,
            pid_board: PidBoard::default(),
            redelivery: Redelivery::default(),
            wheel: None,
            carry: None,
            viewer: None,
            bridge: None,
        };
        let mut p = Self { ports: Some(ports), core };
        for slot in &mut p.core.slots {
            slot.start(&p.core.run)?;
        }
        p.core.post_pids();
        p.wait_ready()?;
        if let Some(addr) = p.core.spec.foxglove.clone() {
            p.core.bridge = Some(ObserverProc::spawn_bridge(&bin_dir, &addr, &p.core.spec.town, &p.core.run)?);
        }
        if let Some(v) = p.core.spec.viewer.clone() {
            let mut viewer = ObserverProc::spawn(&bin_dir, &p.core.spec.town, &v, &p.core.run)?;
            // Once its first wheel is in, the viewer is subscribed and sees every frame.
            let waited = viewer.wait_hello(|| Ok(p.poll_wheel()?.is_some()));
            p.core.viewer = Some(viewer);
            waited?;
        }
        Ok(p)
    }

    /// The viewer's pid, while it runs.
    pub fn viewer_pid(&mut self) -> Option<u32> {
        let v = self.core.viewer.as_mut()?;
        v.exited().is_none().then(|| v.pid())
    }

    /// The run's identity (id, prefix, root).
    pub fn run(&self) -> &RunIdentity {
        &self.core.run
    }

    /// Pids of the children, by stage (for tests and tools).
    pub fn pids(&self) -> BTreeMap<Stage, u32> {
        self.core.slots.iter().filter_map(|s| s.proc.as_ref().map(|p| (s.spec.stage, p.pid()))).collect()
    }

    /// The children's pids, kept current while the pipeline runs.
    pub fn pid_board(&self) -> PidBoard {
        Arc::clone(&self.core.pid_board)
    }

    /// Number of segments of the town (reported by sim-proc).
    pub fn segments(&self) -> u32 {
        self.core.slots[Stage::Sim as usize].segments
    }

    fn ports(&self) -> &Ports {
        self.ports.as_ref().expect("ports live until finish")
    }

    fn wait_ready(&mut self) -> Result<(), RuntimeError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        let core = &mut self.core;
        let ws = ports.endpoint.waitset()?;
        let _g = ws.attach_notification(ports.status.listener())?;
        let t0 = Instant::now();
        while !core.slots.iter().all(|s| s.ready) {
            core.intake(ports, Instant::now())?;
            core.housekeeping(Instant::now(), false)?;
            if let Some(s) = core.slots.iter().find(|s| !s.ready) {
                if t0.elapsed() > core.spec.ready_timeout {
                    return Err(RuntimeError::NotReady { stage: s.spec.stage, waited_ms: t0.elapsed().as_millis() as u64 });
                }
            }
            wait(&ws, HOUSEKEEPING)?;
        }
        tracing::info!(ms = t0.elapsed().as_millis() as u64, "all stages ready");
        Ok(())
    }

    /// Runs `frames` frames (segments cycle through the town unless the
    /// observer picks them), calling `observer` with every frame's outcome.
    pub fn drive(&mut self, frames: u64, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Result<(), RuntimeError> {
        self.core.carry = None;
        self.drive_on(frames, observer)
    }

    /// As [`Pipeline::drive`], but goes on where the last drive stopped (the
    /// same segment, the car where it was) instead of starting segment 0.
    pub fn drive_on(&mut self, frames: u64, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Result<(), RuntimeError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        let core = &mut self.core;
        let ws = ports.endpoint.waitset()?;
        let attach = |l| ws.attach_notification(l).map_err(RuntimeError::WaitSet);
        let _g = [attach(ports.status.listener())?, attach(ports.frames.listener())?, attach(ports.features.listener())?, attach(ports.controls.listener())?];
        let mode = core.spec.mode;
        let period = core.spec.period;
        let first = core.report.frames_requested;
        let end = first + frames;
        core.report.frames_requested = end;
        let t0 = Instant::now();
        core.started.get_or_insert(t0);
        let mut next = first;
        let mut pending: Option<Pending> = None;
        let mut carry = core.carry.take().unwrap_or(Carry { apply: false, control: 0.0, source: source::LEARNER, segment: 0 });
        let mut next_tick = Instant::now();
        // The loop's errors (interruption, a dead child) still count the time
        // it ran: a failed run's report says how long it lasted.
        let mut run = || -> Result<(), RuntimeError> {
            let mut stop = false;
            loop {
                let now = Instant::now();
                core.housekeeping(now, true)?;
                let controls = core.intake(ports, now)?;
                for c in controls {
                    match &pending {
                        Some(p) if p.frame_id == c.header.frame_id => {
                            pending = None;
                            let flow = core.accept(&c, &mut carry, observer);
                            stop |= core.apply_flow(flow, &mut carry);
                        }
                        _ => core.late(&c),
                    }
                }
                let now = Instant::now();
                // Deadline of the pending frame.
                let due = match mode {
                    Mode::Lockstep => pending.as_ref().is_some_and(|p| now >= p.deadline),
                    Mode::Realtime => pending.is_some() && now >= next_tick,
                };
                if due {
                    if let Some(p) = pending.take() {
                        let flow = core.miss(&p, &mut carry, observer);
                        stop |= core.apply_flow(flow, &mut carry);
                    }
                }
                if pending.is_none() && (next >= end || stop) {
                    break;
                }
                // Send the next step.
                let held = core.redelivery.hold.is_some_and(|(_, until)| now < until);
                let send_now = match mode {
                    Mode::Lockstep => pending.is_none() && !held && core.slots.iter().all(|s| s.ready),
                    Mode::Realtime => now >= next_tick,
                };
                if send_now && next < end && !stop {
                    let sent_ns = core.send_step(ports, next, &carry)?;
                    let deadline = match mode {
                        Mode::Lockstep => now + core.spec.lockstep_deadline,
                        Mode::Realtime => next_tick + period,
                    };
                    let deadline_ns = sent_ns + deadline.saturating_duration_since(now).as_nanos() as u64;
                    pending = Some(Pending { frame_id: next, deadline, deadline_ns });
                    carry.apply = true;
                    next += 1;
                    if mode == Mode::Realtime {
                        next_tick += period;
                        // Never try to catch up a backlog of ticks: skip them.
                        if next_tick + period < now {
                            next_tick = now + period;
                        }
                    }
                }
                // Sleep until the next event, deadline, tick or housekeeping.
                let mut wake = Instant::now() + HOUSEKEEPING;
                if let Some(p) = &pending {
                    wake = wake.min(p.deadline);
                }
                if mode == Mode::Realtime {
                    wake = wake.min(next_tick);
                }
                wait(&ws, wake.saturating_duration_since(Instant::now()))?;
            }
            Ok(())
        };
        let result = run();
        // A drive stopped early (a pause, a save, the end of a segment) asked
        // for the frames it sent: the next drive numbers on from there.
        if result.is_ok() {
            core.report.frames_requested = next;
        }
        core.carry = Some(carry);
        let wall = t0.elapsed().as_secs_f64();
        core.report.wall_s += wall;
        core.report.frames_per_s = core.report.frames_accounted as f64 / core.report.wall_s.max(1e-9);
        result
    }

    /// The viewer's latest wheel, read now (between drives; `None` before the
    /// first sample or without a person at the wheel).
    pub fn poll_wheel(&mut self) -> Result<Option<Wheel>, RuntimeError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        self.core.take_wheel(ports)?;
        Ok(self.core.wheel)
    }

    /// Has the learner write its model to `path` (absolute or relative to
    /// the supervisor's folder) and waits until the file is there: the
    /// learner writes a temporary file and renames it. A learner that
    /// cannot write says why, and the error carries its cause.
    pub fn save_model(&mut self, path: &Path, limit: Duration) -> Result<(), RuntimeError> {
        let path = std::path::absolute(path).map_err(|source| RuntimeError::Io { path: path.to_path_buf(), source })?;
        let _ = std::fs::remove_file(&path);
        self.core.slot(Stage::Learner).save_error = None;
        self.command(CommandKind::SaveModel, Stage::Learner.bit(), 0, &path.display().to_string())?;
        let ports = self.ports.as_ref().expect("ports live until finish");
        let core = &mut self.core;
        let t0 = Instant::now();
        while !path.is_file() {
            core.intake(ports, Instant::now())?;
            core.housekeeping(Instant::now(), true)?;
            if let Some(cause) = core.slot(Stage::Learner).save_error.take() {
                return Err(RuntimeError::ModelNotSaved { path, cause });
            }
            if t0.elapsed() > limit {
                return Err(RuntimeError::ModelNotSaved { path, cause: format!("no file and no answer within {} s", limit.as_secs()) });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(())
    }

    /// Sends a command to the children in `target` (bits of [`Stage::bit`]).
    pub fn command(&self, kind: CommandKind, target: u32, value: u32, text: &str) -> Result<(), RuntimeError> {
        let mut c = Command::new(self.core.version, self.core.run.run_id, kind, target);
        c.value = value;
        shm_schemas::set_text(&mut c.text, text);
        self.ports().commands.send_value(c)?;
        Ok(())
    }

    /// The report so far.
    pub fn report(&self) -> RunReport {
        let mut r = self.core.report.clone();
        r.latency_us = self.core.latency.summary();
        r.render_adapter = self.core.slots[Stage::Sim as usize].ready_text.clone();
        for s in &self.core.slots {
            let name = s.spec.stage.name().to_string();
            r.restarts.insert(name.clone(), s.restarts.total());
            r.hang_kills.insert(name.clone(), s.hang_kills);
            let e = r.rejected.entry(name).or_default();
            for each in s.rejected.values() {
                e.nan += each.nan;
                e.header += each.header;
                e.foreign += each.foreign;
            }
        }
        r
    }

    /// Stops the children (stop command, then SIGKILL after the timeout),
    /// removes the run's iceoryx2 resources and returns the report.
    pub fn finish(mut self) -> RunReport {
        self.shutdown();
        self.report()
    }

    /// Marks the report as ended by a signal.
    pub fn set_interrupted(&mut self) {
        self.core.report.interrupted = true;
    }

    fn shutdown(&mut self) {
        let Some(ports) = self.ports.take() else { return };
        let core = &mut self.core;
        for observer in [core.viewer.take(), core.bridge.take()].into_iter().flatten() {
            observer.stop();
        }
        let stop = Command::new(core.version, core.run.run_id, CommandKind::Stop, Stage::ALL.iter().map(|s| s.bit()).sum());
        if let Err(e) = ports.commands.send_value(stop) {
            tracing::warn!("stop command: {e}");
        }
        let t0 = Instant::now();
        loop {
            // The children's last statuses carry their final tallies
            // (refused messages); read them before their exits are seen.
            let exited: Vec<(usize, std::process::ExitStatus)> =
                core.slots.iter_mut().enumerate().filter_map(|(i, s)| s.proc.as_mut().and_then(ChildProc::exited).map(|st| (i, st))).collect();
            while let Ok(Some(s)) = ports.status.receive() {
                if let Ok(s) = s {
                    core.on_status(s.payload());
                }
            }
            let mut alive = 0;
            for (i, s) in core.slots.iter_mut().enumerate() {
                if let Some((_, st)) = exited.iter().find(|(e, _)| *e == i) {
                    tracing::info!(stage = %s.spec.stage, "exited: {}", describe(st));
                    s.proc = None;
                } else if s.proc.is_some() {
                    alive += 1;
                }
            }
            if alive == 0 || t0.elapsed() > core.spec.stop_timeout {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        for s in &mut core.slots {
            if let Some(mut p) = s.proc.take() {
                tracing::warn!(stage = %s.spec.stage, "did not stop in time: killed");
                p.kill();
                core.report.cleanup.killed_at_stop.push(s.spec.stage.name().into());
            }
        }
        core.report.cleanup.dead_nodes_cleaned += cleanup::dead_nodes(&core.run);
        drop(ports);
        let c = cleanup::remove_run(&core.run);
        core.report.cleanup.dead_nodes_cleaned += c.dead_nodes_cleaned;
        core.report.cleanup.shm_files_swept = c.shm_files_swept;
        core.report.cleanup.shm_files_left = c.shm_files_left;
        core.report.cleanup.root_removed = c.root_removed;
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// One wait of the cycle: a termination signal stops the run; anything else,
/// an EINTR included (SIGCONT, a profiler's signal), is a wake-up
/// (`shm_schemas::node::wait`).
fn wait(ws: &WaitSet<ipc::Service>, timeout: Duration) -> Result<(), RuntimeError> {
    match shm_schemas::node::wait(ws, timeout)? {
        shm_schemas::node::Wake::Terminate => Err(RuntimeError::Interrupted),
        shm_schemas::node::Wake::Work => Ok(()),
    }
}

impl Core {
    fn slot(&mut self, stage: Stage) -> &mut Slot {
        &mut self.slots[stage as usize]
    }

    /// A message the supervisor refused on `topic`: a foreign schema
    /// version is fatal, the rest is counted by topic.
    fn refuse<T: Message>(&mut self, topic: &str, from: &str, r: Refused<T>) -> Result<(), RuntimeError> {
        if let SchemaError::VersionMismatch { .. } = r.error {
            return Err(RuntimeError::SchemaMismatch { who: from.to_string(), error: r.error });
        }
        let tally = self.report.refused.entry(topic.to_string()).or_default();
        tally.count(&r.error);
        match r.error {
            SchemaError::Foreign { .. } if tally.foreign > 1 => {}
            SchemaError::Foreign { .. } => tracing::warn!("supervisor refuses {topic} messages from a process it did not start: {}", r.error),
            _ => tracing::warn!("supervisor refused a {topic} message from {from}: {}", r.error),
        }
        Ok(())
    }

    /// Drains every topic; returns the controls, stamped on arrival.
    fn intake(&mut self, ports: &Ports, now: Instant) -> Result<Vec<Control>, RuntimeError> {
        ports.status.drain_events();
        ports.frames.drain_events();
        ports.features.drain_events();
        ports.controls.drain_events();
        while let Some(s) = ports.status.receive()? {
            match s {
                Ok(s) => self.on_status(&s),
                Err(r) => {
                    let pid = r.sample.pid;
                    let who = self
                        .slots
                        .iter()
                        .find(|s| s.proc.as_ref().is_some_and(|p| p.pid() == pid))
                        .map_or(format!("pid {pid}"), |s| format!("{} (pid {pid})", s.spec.stage.binary()));
                    self.refuse("status", &who, r)?;
                }
            }
        }
        while let Some(f) = ports.frames.receive()? {
            match f {
                Ok(f) => {
                    let id = f.header.frame_id;
                    self.last_frame = Some((id, f.info));
                    self.slot(Stage::Sim).progress.output(now, id);
                    self.slot(Stage::Vision).progress.input(now, id);
                    if f.info.events & event::SEGMENT_START != 0 {
                        self.report.segments_started += 1;
                    }
                }
                Err(r) => self.refuse("frame", "sim-proc", r)?,
            }
        }
        while let Some(f) = ports.features.receive()? {
            match f {
                Ok(f) => {
                    let id = f.header.frame_id;
                    self.slot(Stage::Vision).progress.output(now, id);
                    self.slot(Stage::Learner).progress.input(now, id);
                    match &mut self.redelivery.last_features {
                        Some(copy) => **copy = *f.payload(),
                        None => self.redelivery.last_features = Some(Box::new(*f.payload())),
                    }
                }
                Err(r) => self.refuse("features", "vision-proc", r)?,
            }
        }
        let mut out = Vec::new();
        while let Some(c) = ports.controls.receive()? {
            match c {
                Ok(c) => {
                    let mut c = *c.payload();
                    c.header.stamps[stamp::CONTROL_RECEIVED] = monotonic_ns();
                    self.slot(Stage::Learner).progress.output(now, c.header.frame_id);
                    let r = &mut self.redelivery;
                    r.last_control = r.last_control.max(Some(c.header.frame_id));
                    if r.hold.is_some_and(|(id, _)| id <= c.header.frame_id) {
                        r.hold = None;
                    }
                    out.push(c);
                }
                Err(r) => self.refuse("control", "learner-proc", r)?,
            }
        }
        self.take_wheel(ports)?;
        self.redeliver(ports)?;
        Ok(out)
    }

    /// The latest wheel; `None` once a started viewer has exited (nobody is at the wheel).
    fn live_wheel(&mut self) -> Option<Wheel> {
        let gone = self.viewer.as_mut().is_some_and(|v| v.exited().is_some());
        if gone {
            None
        } else {
            self.wheel
        }
    }

    /// Keeps the viewer's latest wheel.
    fn take_wheel(&mut self, ports: &Ports) -> Result<(), RuntimeError> {
        let Some(wheel) = &ports.wheel else { return Ok(()) };
        while let Some(w) = wheel.receive()? {
            match w {
                Ok(w) => self.wheel = Some(*w.payload()),
                Err(r) => self.refuse("wheel", "viewer-proc", r)?,
            }
        }
        Ok(())
    }

    /// After a restarted learner's ready: the latest features again, if they
    /// were published before it (its subscriber may have missed them) and
    /// their control never came.
    fn redeliver(&mut self, ports: &Ports) -> Result<(), RuntimeError> {
        let Some(ready_ns) = self.redelivery.ready_seen_ns.take() else { return Ok(()) };
        let r = &mut self.redelivery;
        let Some(f) = r.last_features.as_deref() else { return Ok(()) };
        let id = f.header.frame_id;
        if r.last_control.is_some_and(|c| c >= id) || f.header.stamps[stamp::FEATURES_PUBLISHED] >= ready_ns {
            return Ok(());
        }
        let mut loan = ports.features_out.loan()?;
        *loan.msg() = *f;
        loan.send()?;
        tracing::info!(frame = id, "re-delivered the features of frame {id} to the restarted learner");
        self.report.redelivered += 1;
        if self.spec.mode == Mode::Lockstep {
            r.hold = Some((id, Instant::now() + self.spec.lockstep_deadline));
        }
        Ok(())
    }

    /// Shares the current pids with [`Pipeline::pid_board`].
    fn post_pids(&self) {
        let pids = self.slots.iter().filter_map(|s| s.proc.as_ref().map(|p| (s.spec.stage, p.pid()))).collect();
        if let Ok(mut board) = self.pid_board.lock() {
            *board = pids;
        }
    }

    fn on_status(&mut self, s: &Status) {
        let Some(stage) = Stage::from_u32(s.stage) else { return };
        let slot = self.slot(stage);
        let current = slot.proc.as_ref().is_some_and(|p| p.pid() == s.pid);
        if !current {
            return; // a previous incarnation's last words
        }
        slot.rejected.insert(s.pid, Rejections { nan: s.rejected_nan, header: s.rejected_header, foreign: s.rejected_foreign });
        match StageState::from_u32(s.state) {
            Some(StageState::Ready) => {
                slot.ready = true;
                slot.segments = s.segments;
                slot.ready_text = shm_schemas::text(&s.text);
                slot.progress = Progress::default();
                tracing::info!(%stage, pid = s.pid, "ready");
                if stage == Stage::Learner && slot.restarts.total() > 0 {
                    self.redelivery.ready_seen_ns = Some(monotonic_ns());
                }
            }
            Some(StageState::Failed) => {
                tracing::error!(%stage, "failed: {}", shm_schemas::text(&s.text));
            }
            Some(StageState::Running) => {
                if let Some(cause) = shm_schemas::text(&s.text).strip_prefix(shm_schemas::SAVE_FAILED) {
                    slot.save_error = Some(cause.to_string());
                }
            }
            _ => {}
        }
    }

    /// Exits, hangs, respawns and dead nodes.
    fn housekeeping(&mut self, now: Instant, running: bool) -> Result<(), RuntimeError> {
        let policy = self.spec.restart;
        let hang = self.spec.hang_timeout;
        let mut need_cleanup = false;
        if let Some(gap) = self.last_housekeeping.map(|t| now.saturating_duration_since(t)).filter(|g| *g > ABSENT) {
            tracing::info!(ms = gap.as_millis(), "the supervisor did not run: the stages' hang clocks skip the gap");
            for slot in &mut self.slots {
                if let Some(t) = &mut slot.progress.waiting_since {
                    *t = (*t + gap).min(now);
                }
            }
        }
        self.last_housekeeping = Some(now);
        for slot in &mut self.slots {
            let stage = slot.spec.stage;
            if let Some(p) = &mut slot.proc {
                if let Some(status) = p.exited() {
                    let what = describe(&status);
                    slot.proc = None;
                    slot.ready = false;
                    if status.code() == Some(EXIT_SCHEMA_MISMATCH) {
                        return Err(RuntimeError::ChildFailed { stage, reason: format!("{what}: it refused a peer's schema version (see its log)") });
                    }
                    if !running {
                        return Err(RuntimeError::ChildFailed { stage, reason: format!("{what} before it was ready") });
                    }
                    tracing::warn!(%stage, "died ({what}); restarting");
                    let delay = slot.restarts.admit(&policy, now).map_err(|b| RuntimeError::RestartBudget {
                        stage,
                        restarts: b.restarts,
                        window_s: policy.window.as_secs(),
                    })?;
                    slot.respawn_at = Some(now + delay);
                    need_cleanup = true;
                } else if running && slot.ready && slot.progress.waiting_since.is_some_and(|t| now.duration_since(t) > hang) {
                    tracing::warn!(%stage, "hung for more than {} ms: killing it", hang.as_millis());
                    slot.hang_kills += 1;
                    p.signal(libc::SIGKILL);
                    slot.progress.waiting_since = None;
                }
            }
        }
        if need_cleanup || now.duration_since(self.last_node_scan) > NODE_SCAN {
            self.last_node_scan = now;
            self.report.cleanup.dead_nodes_cleaned += cleanup::dead_nodes(&self.run);
        }
        for slot in &mut self.slots {
            if slot.proc.is_none() && slot.respawn_at.is_some_and(|t| now >= t) {
                slot.respawn_at = None;
                slot.progress = Progress::default();
                slot.start(&self.run)?;
            }
        }
        self.post_pids();
        Ok(())
    }

    fn send_step(&mut self, ports: &Ports, frame_id: u64, carry: &Carry) -> Result<u64, RuntimeError> {
        let mut loan = ports.commands.loan()?;
        let c = loan.msg();
        *c = Command::new(self.version, self.run.run_id, CommandKind::Step, Stage::Sim.bit());
        c.header.frame_id = frame_id;
        c.segment = carry.segment;
        c.apply = carry.apply as u32;
        c.control = carry.control;
        c.control_source = carry.source;
        if let Some(w) = self.live_wheel() {
            c.hands = w.hands;
            c.weather = w.weather;
        }
        let t = monotonic_ns();
        c.header.stamps[stamp::STEP_SENT] = t;
        loan.send()?;
        self.slot(Stage::Sim).progress.input(Instant::now(), frame_id);
        Ok(t)
    }

    fn record_outcome(&mut self, frame_id: u64, ch: char) {
        let idx = frame_id as usize;
        if self.report.outcomes.len() <= idx && idx < 1_000_000 {
            while self.report.outcomes.len() < idx {
                self.report.outcomes.push('?');
            }
            self.report.outcomes.push(ch);
        }
        self.report.frames_accounted += 1;
    }

    fn accept(&mut self, c: &Control, carry: &mut Carry, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Flow {
        self.latency.record(&c.header);
        self.report.controlled += 1;
        self.report.trained_frames += c.trained as u64;
        self.record_outcome(c.header.frame_id, 'c');
        carry.control = c.applied;
        carry.source = source::LEARNER;
        let flow = observer(&FrameRecord {
            frame_id: c.header.frame_id,
            segment: c.info.segment,
            info: Some(c.info),
            outcome: Outcome::Controlled(*c),
            wheel: self.live_wheel(),
        });
        self.segment_end(c.info.events, carry, flow)
    }

    /// A control after its frame's deadline: counted and discarded; its
    /// spans go to the frame's miss event.
    fn late(&mut self, c: &Control) {
        self.report.late_controls += 1;
        if let Some(e) = self.report.miss_events.iter_mut().rev().find(|e| e.frame_id == c.header.frame_id) {
            e.late_spans_us = Some(crate::latency::spans_us(&c.header));
            e.late_control = Some(c.header);
        }
    }

    fn miss(&mut self, p: &Pending, carry: &mut Carry, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Flow {
        let id = p.frame_id;
        let late_stage = Stage::ALL.into_iter().find(|s| self.slots[*s as usize].progress.last_output.is_none_or(|o| o < id)).unwrap_or(Stage::Learner);
        self.report.misses += 1;
        *self.report.misses_by_stage.entry(late_stage.name().into()).or_default() += 1;
        if self.report.miss_events.len() < MAX_MISS_EVENTS {
            self.report.miss_events.push(MissEvent {
                frame_id: id,
                stage: late_stage.name().into(),
                deadline_ns: p.deadline_ns,
                detected_ns: monotonic_ns(),
                late_spans_us: None,
                late_control: None,
            });
        }
        self.record_outcome(id, 'm');
        let info = self.last_frame.filter(|(fid, _)| *fid == id).map(|(_, i)| i);
        carry.control = info.map_or(0.0, |i| i.autopilot);
        carry.source = source::FALLBACK_AUTOPILOT;
        let flow = observer(&FrameRecord { frame_id: id, segment: carry.segment, info, outcome: Outcome::Missed { late_stage }, wheel: self.live_wheel() });
        self.segment_end(info.map_or(0, |i| i.events), carry, flow)
    }

    /// After a segment-ending event the next frame starts the next segment.
    fn segment_end(&mut self, events: u32, carry: &mut Carry, flow: Flow) -> Flow {
        if flow == Flow::Continue && events & event::SEGMENT_END != 0 {
            let n = self.slots[Stage::Sim as usize].segments.max(1);
            return Flow::StartSegment((carry.segment + 1) % n);
        }
        flow
    }

    /// Returns true when the run must stop.
    fn apply_flow(&mut self, flow: Flow, carry: &mut Carry) -> bool {
        match flow {
            Flow::Continue => false,
            Flow::Stop => true,
            Flow::StartSegment(s) => {
                carry.segment = s;
                carry.apply = false;
                false
            }
        }
    }
}
