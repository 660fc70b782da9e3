//! The running pipeline: the supervisor's iceoryx2 node, the three children,
//! and the cycle (lockstep or real time) with its deadlines, fallback and
//! restarts. See runtime.md for the protocol. This module holds the
//! pipeline's life cycle (start, wait for ready, save, stop, clean up);
//! [`frame_cycle`] the cycle of frames, [`supervision`] the watch over the
//! stages.

mod frame_cycle;
mod supervision;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_schemas::{
    CameraFrame, Command, CommandKind, Control, Endpoint, Features, FrameInfo, Receiver, Recorded, Rejections, RunIdentity, Sender, Services, Stage, Status,
    Wheel,
};

use crate::children::{describe, ChildProc, ChildSpec};
use crate::cleanup;
use crate::config::RunSpec;
use crate::error::{SaveError, SpawnError, StartError, SuperviseError};
use crate::latency::LatencyBook;
use crate::recorder::Recorder;
use crate::report::{CleanupReport, RunReport};
use crate::restart::RestartTracker;
use crate::viewer::ObserverProc;

/// How often exits, hangs, respawns and node liveness are checked.
const HOUSEKEEPING: Duration = Duration::from_millis(10);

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
    /// The record node's acknowledgements, when recording.
    recorded: Option<Receiver<Recorded>>,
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
    fn start(&mut self, run: &RunIdentity) -> Result<(), SpawnError> {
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
    /// The record node, when recording.
    recorder: Option<Recorder>,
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
    pub fn start(spec: RunSpec) -> Result<Self, StartError> {
        Self::start_with_version(spec, shm_schemas::SCHEMA_VERSION)
    }

    /// As [`Pipeline::start`], speaking schema `version`.
    pub fn start_with_version(spec: RunSpec, version: u32) -> Result<Self, StartError> {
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
            recorded: if spec.recorder.is_some() { Some(endpoint.receiver(&Services::RECORDED)?) } else { None },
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
            recorder: None,
        };
        let mut p = Self { ports: Some(ports), core };
        for slot in &mut p.core.slots {
            slot.start(&p.core.run)?;
        }
        p.core.post_pids();
        p.wait_ready()?;
        if let Some(r) = p.core.spec.recorder.clone() {
            let yields = p.core.spec.mode == crate::config::Mode::Realtime;
            p.core.recorder = Some(Recorder::new(ObserverProc::spawn_recorder(&bin_dir, &r.args, &p.core.run, yields)?));
            p.wait_recorder()?;
        }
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

    /// Waits until the recorder is subscribed: from then on it sees every frame.
    fn wait_recorder(&mut self) -> Result<(), StartError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        let t0 = Instant::now();
        loop {
            self.core.take_recorded(ports)?;
            let Some(r) = &mut self.core.recorder else { return Ok(()) };
            if r.ready(t0)? {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The record node's pid, when the run records (for tests and tools).
    pub fn recorder_pid(&self) -> Option<u32> {
        self.core.recorder.as_ref().map(Recorder::pid)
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

    fn wait_ready(&mut self) -> Result<(), StartError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        let core = &mut self.core;
        let ws = ports.endpoint.waitset()?;
        let _g = ws.attach_notification(ports.status.listener()).map_err(SuperviseError::WaitSet)?;
        let t0 = Instant::now();
        while !core.slots.iter().all(|s| s.ready) {
            core.intake(ports, Instant::now())?;
            core.housekeeping(Instant::now(), false)?;
            if let Some(s) = core.slots.iter().find(|s| !s.ready) {
                if t0.elapsed() > core.spec.ready_timeout {
                    return Err(StartError::NotReady { stage: s.spec.stage, waited_ms: t0.elapsed().as_millis() as u64 });
                }
            }
            wait(&ws, HOUSEKEEPING)?;
        }
        tracing::info!(ms = t0.elapsed().as_millis() as u64, "all stages ready");
        Ok(())
    }

    /// The viewer's latest wheel, read now (between drives; `None` before the
    /// first sample or without a person at the wheel).
    pub fn poll_wheel(&mut self) -> Result<Option<Wheel>, SuperviseError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        self.core.take_wheel(ports)?;
        Ok(self.core.wheel)
    }

    /// Has the learner write its model to `path` (absolute or relative to
    /// the supervisor's folder) and waits until the file is there: the
    /// learner writes a temporary file and renames it. A learner that
    /// cannot write says why, and the error carries its cause.
    pub fn save_model(&mut self, path: &Path, limit: Duration) -> Result<(), SaveError> {
        let path = std::path::absolute(path).map_err(|source| SaveError::Path { path: path.to_path_buf(), source })?;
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
                return Err(SaveError::Refused { path, cause });
            }
            if t0.elapsed() > limit {
                return Err(SaveError::TimedOut { path, waited_s: limit.as_secs() });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(())
    }

    /// Sends a command to the children in `target` (bits of [`Stage::bit`]).
    pub fn command(&self, kind: CommandKind, target: u32, value: u32, text: &str) -> Result<(), shm_schemas::TransportError> {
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
        // The recorder has every frame it is due (the cycle waited for it):
        // it finishes its file before the run's resources go.
        if let Some(recorder) = core.recorder.take() {
            match recorder.finish() {
                Some(status) if status.success() => {}
                Some(status) => tracing::error!("record-node failed: {}", describe(&status)),
                None => tracing::error!("record-node did not finish its recording in time: killed"),
            }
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
                match s {
                    Ok(s) => core.on_status(s.payload()),
                    // Refused to the last: an impostor's late status counts
                    // (a version mismatch no longer stops anything).
                    Err(r) => {
                        let _ = core.refuse_status(r);
                    }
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
fn wait(ws: &WaitSet<ipc::Service>, timeout: Duration) -> Result<(), SuperviseError> {
    match shm_schemas::node::wait(ws, timeout)? {
        shm_schemas::node::Wake::Terminate => Err(SuperviseError::Interrupted),
        shm_schemas::node::Wake::Work => Ok(()),
    }
}
