//! The messages: `#[repr(C)]`, fixed size, plain old data.
//!
//! Every message starts with a [`Header`]. Big messages (frames, features)
//! are written in place in the loaned shared memory by their producer; all
//! fields are numbers or arrays of numbers, so any bit pattern is a valid
//! value and a loaned chunk can be used before every field is written
//! (see [`Message`]).

use core::fmt;

use bytemuck::AnyBitPattern;

use iceoryx2::prelude::ZeroCopySend;

use crate::error::SchemaError;

/// Hood-camera image width in pixels.
pub const FRAME_WIDTH: usize = 500;
/// Hood-camera image height in pixels.
pub const FRAME_HEIGHT: usize = 350;
/// RGB bytes of one frame (row-major, 3 bytes per pixel): 525 000.
pub const FRAME_BYTES: usize = FRAME_WIDTH * FRAME_HEIGHT * 3;
/// GIST features per frame (4 scales x 8 orientations x 8 x 8 blocks).
pub const GIST_LEN: usize = 2048;
/// Length of the free-text fields (status messages, model paths).
pub const TEXT_LEN: usize = 256;
/// How a `Running` status text begins when a `SaveModel` command failed;
/// the cause follows. The child goes on; the supervisor reports the cause.
pub const SAVE_FAILED: &str = "save failed: ";

/// What a message is; stored in [`Header::kind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum MessageKind {
    Frame = 1,
    Features = 2,
    Control = 3,
    Command = 4,
    Status = 5,
    Wheel = 6,
    Recorded = 7,
}

/// A pipeline stage (a child process of the supervisor).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Stage {
    Sim = 0,
    Vision = 1,
    Learner = 2,
}

impl Stage {
    pub const ALL: [Stage; 3] = [Stage::Sim, Stage::Vision, Stage::Learner];

    /// Bit of this stage in [`Command::target`].
    pub const fn bit(self) -> u32 {
        1 << self as u32
    }

    /// Name of the stage's executable.
    pub const fn binary(self) -> &'static str {
        match self {
            Stage::Sim => "sim-proc",
            Stage::Vision => "vision-proc",
            Stage::Learner => "learner-proc",
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Stage::Sim => "sim",
            Stage::Vision => "vision",
            Stage::Learner => "learner",
        }
    }

    pub fn from_u32(v: u32) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| *s as u32 == v)
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Indices into [`Header::stamps`]: the monotonic time (ns) at which each
/// stage touched frame n. A stamp of 0 means "not reached".
pub mod stamp {
    /// Supervisor sent the step command of frame n.
    pub const STEP_SENT: usize = 0;
    /// sim-proc received the step command.
    pub const SIM_RECEIVED: usize = 1;
    /// sim-proc published the rendered frame.
    pub const FRAME_PUBLISHED: usize = 2;
    /// vision-proc received the frame.
    pub const VISION_RECEIVED: usize = 3;
    /// vision-proc published the features.
    pub const FEATURES_PUBLISHED: usize = 4;
    /// learner-proc received the features.
    pub const LEARNER_RECEIVED: usize = 5;
    /// learner-proc published the control.
    pub const CONTROL_PUBLISHED: usize = 6;
    /// Supervisor received the control.
    pub const CONTROL_RECEIVED: usize = 7;
    /// sim-proc stepped the physics (or started the segment).
    pub const PHYSICS_DONE: usize = 8;
    /// sim-proc computed the auto-pilot's steering (then it renders).
    pub const AUTOPILOT_DONE: usize = 9;
    /// vision-proc computed the GIST descriptor (then it publishes the features).
    pub const GIST_DONE: usize = 10;
    /// learner-proc predicted (then the strategy decides and it trains).
    pub const PREDICT_DONE: usize = 11;
    /// learner-proc applied the training update (or decided not to train).
    pub const TRAIN_DONE: usize = 12;
    /// learner-proc wrote the frame to its write-ahead log (durability.md).
    pub const LOGGED: usize = 13;
    /// Number of stamps.
    pub const COUNT: usize = 14;
}

/// Common header of every message.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, AnyBitPattern, bytemuck::NoUninit)]
#[type_name("qhebb::Header")]
#[repr(C)]
pub struct Header {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub version: u32,
    /// [`MessageKind`] as u32.
    pub kind: u32,
    /// Run the message belongs to.
    pub run_id: u64,
    /// Frame the message is about (commands and status: the frame they refer to).
    pub frame_id: u64,
    /// Simulated time of the frame in ns since the segment start.
    pub sim_time_ns: u64,
    /// Monotonic ns per [`stamp`] index (schema version 2 added indices 8..14).
    pub stamps: [u64; stamp::COUNT],
    /// The run key's tag of the fields above ([`crate::key::RunKey::tag`]),
    /// written by the sending port: proof that a process the run's
    /// supervisor started sent it.
    pub tag: u64,
}

impl Header {
    pub fn new(version: u32, kind: MessageKind, run_id: u64, frame_id: u64) -> Self {
        Self { version, kind: kind as u32, run_id, frame_id, sim_time_ns: 0, stamps: [0; stamp::COUNT], tag: 0 }
    }

    /// Refuses a header of another schema version, kind or run.
    pub fn check(&self, kind: MessageKind, version: u32, run_id: u64) -> Result<(), SchemaError> {
        if self.version != version {
            return Err(SchemaError::VersionMismatch { kind, got: self.version, expected: version });
        }
        if self.kind != kind as u32 {
            return Err(SchemaError::WrongKind { got: self.kind, expected: kind });
        }
        if self.run_id != run_id {
            return Err(SchemaError::WrongRun { kind, got: self.run_id, expected: run_id });
        }
        Ok(())
    }

    /// Nanoseconds from stamp `from` to stamp `to`, if both are set and ordered.
    pub fn span_ns(&self, from: usize, to: usize) -> Option<u64> {
        let (a, b) = (self.stamps[from], self.stamps[to]);
        (a != 0 && b >= a).then(|| b - a)
    }
}

/// A shared-memory message.
///
/// [`AnyBitPattern`] (derived, so the compiler checks that every field is an
/// integer, a float or an array of them) makes every bit pattern a valid
/// value: a loaned chunk of shared memory (mapped, hence initialised bytes)
/// may be viewed as `Self` before the producer has written each field.
pub trait Message: ZeroCopySend + AnyBitPattern + fmt::Debug {
    const KIND: MessageKind;
    /// Whether a loaned chunk is zeroed before the producer writes it. The
    /// two big messages are written completely by their producers and skip it.
    const ZERO_ON_LOAN: bool = true;

    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
    /// Rejects values a consumer must never use (NaN, infinities, bad indices).
    fn check_values(&self) -> Result<(), SchemaError>;

    /// Header check, then value check.
    fn validate(&self, version: u32, run_id: u64) -> Result<(), SchemaError> {
        self.header().check(Self::KIND, version, run_id)?;
        self.check_values()
    }
}

fn finite(kind: MessageKind, frame_id: u64, field: &'static str, v: f32) -> Result<(), SchemaError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SchemaError::NonFinite { kind, frame_id, field })
    }
}

/// Vehicle state at the frame's time.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::VehicleState")]
#[repr(C)]
pub struct VehicleState {
    /// Position in the town plane (m).
    pub x: f32,
    pub y: f32,
    /// Heading (rad, counter-clockwise from +x).
    pub heading: f32,
    /// Forward speed (m/s).
    pub speed: f32,
    /// Signed distance to the auto-pilot's route (m).
    pub lateral_offset: f32,
    /// Distance travelled along the route (m).
    pub progress: f32,
}

impl VehicleState {
    fn check(&self, kind: MessageKind, id: u64) -> Result<(), SchemaError> {
        for (field, v) in [
            ("state.x", self.x),
            ("state.y", self.y),
            ("state.heading", self.heading),
            ("state.speed", self.speed),
            ("state.lateral_offset", self.lateral_offset),
            ("state.progress", self.progress),
        ] {
            finite(kind, id, field, v)?;
        }
        Ok(())
    }
}

/// Bits of [`FrameInfo::events`].
pub mod event {
    /// First frame of a segment.
    pub const SEGMENT_START: u32 = 1;
    /// The car reached the end of the route.
    pub const COMPLETED: u32 = 2;
    pub const COLLISION: u32 = 4;
    pub const OFF_ROAD: u32 = 8;
    pub const TIMEOUT: u32 = 16;
    /// Any of the events that end a segment.
    pub const SEGMENT_END: u32 = COMPLETED | COLLISION | OFF_ROAD | TIMEOUT;

    /// The event that ended the segment, when `events` holds several: a
    /// collision over leaving the road over a time-out over completing it
    /// (the outcome the reports count).
    pub fn ending(events: u32) -> Option<u32> {
        [COLLISION, OFF_ROAD, TIMEOUT, COMPLETED].into_iter().find(|&bit| events & bit != 0)
    }
}

/// Where the control applied to reach a frame came from (`Command::control_source`).
pub mod source {
    /// The learner's control arrived in time.
    pub const LEARNER: u32 = 0;
    /// Missed deadline: the auto-pilot's steering of the frame (the fallback).
    pub const FALLBACK_AUTOPILOT: u32 = 1;
}

/// What every downstream message repeats about its frame, so that no stage
/// needs an older message to interpret a newer one.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::FrameInfo")]
#[repr(C)]
pub struct FrameInfo {
    pub state: VehicleState,
    /// The auto-pilot's steering for this state (the training label), in [-1, 1].
    pub autopilot: f32,
    /// The steering applied during the step that led to this frame.
    pub applied: f32,
    /// [`source`] of `applied`.
    pub applied_source: u32,
    /// Segment index in the town.
    pub segment: u32,
    /// [`event`] bits.
    pub events: u32,
    /// Weather/lighting preset of the segment.
    pub weather: u32,
    /// The person at the wheel as the step was sent (all 0 without one).
    pub hands: Hands,
}

impl FrameInfo {
    fn check(&self, kind: MessageKind, id: u64) -> Result<(), SchemaError> {
        self.state.check(kind, id)?;
        finite(kind, id, "autopilot", self.autopilot)?;
        finite(kind, id, "applied", self.applied)?;
        self.hands.check(kind, id)
    }
}

/// Who drives while a person teaches ([`Hands::driver`]).
pub mod driver {
    /// No person: the learner's strategy decides (every experiment).
    pub const STRATEGY: u32 = 0;
    /// The person steers, and is the label.
    pub const PERSON: u32 = 1;
    /// The model steers; a person who touches the wheel overrides it and is learned (person-siphon).
    pub const MODEL: u32 = 2;
    /// The auto-pilot steers, and is the label.
    pub const AUTOPILOT: u32 = 3;
    /// Number of drivers.
    pub const COUNT: u32 = 4;

    /// The drivers' names, by code, in every file that writes one
    /// (teach's frames.csv, the recordings' `/person/steering`).
    pub const NAMES: [&str; COUNT as usize] = ["strategy", "person", "model", "autopilot"];

    /// The name of a driver code; `?` for a code no driver has.
    pub fn name(code: u32) -> &'static str {
        NAMES.get(code as usize).copied().unwrap_or("?")
    }
}

/// A person's hands on the wheel (`supervisor teach`, docs/teach.md): what
/// the viewer's wheel said when the supervisor sent the step, carried by the
/// step command into the frame so that the learner labels the frame it saw.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Hands")]
#[repr(C)]
pub struct Hands {
    /// The person's steering, in [-1, 1].
    pub steer: f32,
    /// 1 while the person holds a steering key or the wheel is off centre.
    pub touched: u32,
    /// [`driver`] code.
    pub driver: u32,
}

impl Hands {
    fn check(&self, kind: MessageKind, id: u64) -> Result<(), SchemaError> {
        finite(kind, id, "hands.steer", self.steer)?;
        if self.driver >= driver::COUNT {
            return Err(SchemaError::OutOfRange { kind, frame_id: id, field: "hands.driver", value: self.driver as u64 });
        }
        Ok(())
    }
}

/// sim-proc -> vision-proc (and the supervisor): the hood-camera frame.
#[derive(Clone, Copy, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::CameraFrame")]
#[repr(C)]
pub struct CameraFrame {
    pub header: Header,
    pub info: FrameInfo,
    pub width: u32,
    pub height: u32,
    /// RGB, row-major, `height` rows of `width` pixels.
    pub pixels: [u8; FRAME_BYTES],
}

impl fmt::Debug for CameraFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CameraFrame").field("header", &self.header).field("info", &self.info).field("size", &(self.width, self.height)).finish_non_exhaustive()
    }
}

impl Message for CameraFrame {
    const KIND: MessageKind = MessageKind::Frame;
    const ZERO_ON_LOAN: bool = false;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        let id = self.header.frame_id;
        if self.width as usize != FRAME_WIDTH || self.height as usize != FRAME_HEIGHT {
            return Err(SchemaError::OutOfRange {
                kind: Self::KIND,
                frame_id: id,
                field: "width x height",
                value: (self.width as u64) << 32 | self.height as u64,
            });
        }
        self.info.check(Self::KIND, id)
    }
}

/// vision-proc -> learner-proc: the GIST features of a frame.
#[derive(Clone, Copy, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Features")]
#[repr(C)]
pub struct Features {
    pub header: Header,
    pub info: FrameInfo,
    /// The 2048 GIST values. Their channel coding is the learner's (its
    /// K and feature range belong to the model it trains; docs/runtime.md).
    pub gist: [f32; GIST_LEN],
}

impl fmt::Debug for Features {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Features").field("header", &self.header).field("info", &self.info).finish_non_exhaustive()
    }
}

impl Message for Features {
    const KIND: MessageKind = MessageKind::Features;
    const ZERO_ON_LOAN: bool = false;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        let id = self.header.frame_id;
        self.info.check(Self::KIND, id)?;
        if self.gist.iter().any(|v| !v.is_finite()) {
            return Err(SchemaError::NonFinite { kind: Self::KIND, frame_id: id, field: "gist" });
        }
        Ok(())
    }
}

/// learner-proc -> supervisor: the control for frame n.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Control")]
#[repr(C)]
pub struct Control {
    pub header: Header,
    pub info: FrameInfo,
    /// The control `u` the strategy chose, in [-1, 1].
    pub applied: f32,
    /// The model's prediction `p` (0 when `has_prediction` is 0).
    pub predicted: f32,
    /// Certainty of the prediction.
    pub certainty: f32,
    /// 1 when the model had a valid mode to decode.
    pub has_prediction: u32,
    /// The training label (the auto-pilot's steering `a`).
    pub label: f32,
    /// Strategy-specific mode (e.g. who drives under siphon).
    pub mode: u32,
    /// 1 when the sample was trained on.
    pub trained: u32,
}

impl Message for Control {
    const KIND: MessageKind = MessageKind::Control;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        let id = self.header.frame_id;
        self.info.check(Self::KIND, id)?;
        finite(Self::KIND, id, "applied", self.applied)?;
        finite(Self::KIND, id, "predicted", self.predicted)?;
        finite(Self::KIND, id, "certainty", self.certainty)?;
        finite(Self::KIND, id, "label", self.label)
    }
}

/// What a [`Command`] asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandKind {
    /// sim: apply `control` (when `apply` is 1), step to frame `frame_id` of
    /// `segment` (starting the segment when it is not the current one) and publish it.
    Step = 1,
    /// all targets: exit cleanly.
    Stop = 2,
    /// learner: save the model to `text`.
    SaveModel = 3,
    /// learner: load the model from `text`.
    LoadModel = 4,
    /// learner: forget the model.
    ResetModel = 5,
    /// learner: `value` 1 = train, 0 = frozen (test).
    SetLearning = 6,
}

impl CommandKind {
    pub fn from_u32(v: u32) -> Option<Self> {
        use CommandKind::*;
        [Step, Stop, SaveModel, LoadModel, ResetModel, SetLearning].into_iter().find(|k| *k as u32 == v)
    }
}

/// supervisor -> children.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Command")]
#[repr(C)]
pub struct Command {
    pub header: Header,
    /// [`CommandKind`] as u32.
    pub kind: u32,
    /// [`Stage::bit`]s of the addressed children.
    pub target: u32,
    pub segment: u32,
    /// 1: apply `control` before stepping (0 on the first frame of a segment).
    pub apply: u32,
    pub control: f32,
    /// [`source`] of `control`.
    pub control_source: u32,
    pub value: u32,
    /// Step: the person at the wheel, copied into the frame's [`FrameInfo::hands`].
    pub hands: Hands,
    /// Step: weather code + 1 of the frame (0: the simulator's own).
    pub weather: u32,
    pub text: [u8; TEXT_LEN],
}

impl Command {
    pub fn new(version: u32, run_id: u64, kind: CommandKind, target: u32) -> Self {
        Self {
            header: Header::new(version, MessageKind::Command, run_id, 0),
            kind: kind as u32,
            target,
            segment: 0,
            apply: 0,
            control: 0.0,
            control_source: source::LEARNER,
            value: 0,
            hands: Hands::default(),
            weather: 0,
            text: [0; TEXT_LEN],
        }
    }

    pub fn is_for(&self, stage: Stage) -> bool {
        self.target & stage.bit() != 0
    }
}

impl Message for Command {
    const KIND: MessageKind = MessageKind::Command;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        if CommandKind::from_u32(self.kind).is_none() {
            return Err(SchemaError::OutOfRange { kind: Self::KIND, frame_id: self.header.frame_id, field: "kind", value: self.kind as u64 });
        }
        finite(Self::KIND, self.header.frame_id, "control", self.control)?;
        self.hands.check(Self::KIND, self.header.frame_id)
    }
}

/// Keys of the viewer that ask the supervisor for something ([`Wheel::presses`]).
pub mod action {
    /// Next segment (N).
    pub const NEXT: usize = 0;
    /// Previous segment (P).
    pub const PREVIOUS: usize = 1;
    /// Restart the segment (R).
    pub const RESTART: usize = 2;
    /// Save the model (S).
    pub const SAVE: usize = 3;
    /// Save and quit (Esc, or the window closed).
    pub const QUIT: usize = 4;
    /// Pause or resume the drive (Pause or F2).
    pub const PAUSE: usize = 5;
    /// Number of actions.
    pub const COUNT: usize = 6;
}

/// viewer-proc -> supervisor: the person's wheel and keys, published on
/// every change and at the viewer's frame rate (`supervisor teach`).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Wheel")]
#[repr(C)]
pub struct Wheel {
    /// `frame_id` is the viewer's sequence number.
    pub header: Header,
    pub hands: Hands,
    /// Weather code + 1 the person asked for (W cycles; 0: the simulator's own).
    pub weather: u32,
    /// How often each [`action`] key was pressed since the viewer started:
    /// counts rather than flags, so that no press is lost or doubled when
    /// samples are overwritten.
    pub presses: [u32; action::COUNT],
}

impl Wheel {
    pub fn new(version: u32, run_id: u64) -> Self {
        Self { header: Header::new(version, MessageKind::Wheel, run_id, 0), hands: Hands::default(), weather: 0, presses: [0; action::COUNT] }
    }
}

impl Message for Wheel {
    const KIND: MessageKind = MessageKind::Wheel;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        self.hands.check(Self::KIND, self.header.frame_id)?;
        if !(-1.0..=1.0).contains(&self.hands.steer) {
            return Err(SchemaError::OutOfRange {
                kind: Self::KIND,
                frame_id: self.header.frame_id,
                field: "hands.steer",
                value: self.hands.steer.to_bits() as u64,
            });
        }
        Ok(())
    }
}

/// record-node -> supervisor: every frame up to `header.frame_id` is done
/// with (copied out of shared memory, or not due for the recording). In
/// lockstep the supervisor sends the next step only after the recorder is
/// done with the last one, so that a recording holds every frame it is due
/// (docs/datasets.md, "The record node").
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Recorded")]
#[repr(C)]
pub struct Recorded {
    /// `frame_id`: the frame done with; [`Recorded::HELLO`] once the
    /// recorder is subscribed, before any frame.
    pub header: Header,
}

impl Recorded {
    /// The frame id of the recorder's hello.
    pub const HELLO: u64 = u64::MAX;

    pub fn new(version: u32, run_id: u64, frame_id: u64) -> Self {
        Self { header: Header::new(version, MessageKind::Recorded, run_id, frame_id) }
    }
}

impl Message for Recorded {
    const KIND: MessageKind = MessageKind::Recorded;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        Ok(())
    }
}

/// State reported in a [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[repr(u32)]
pub enum StageState {
    /// All ports are up; the child takes commands and data.
    Ready = 1,
    /// Periodic report while running.
    Running = 2,
    /// Exiting on a stop command or a signal.
    Stopping = 3,
    /// A fatal error (e.g. schema mismatch); `text` says what.
    Failed = 4,
}

impl StageState {
    pub fn from_u32(v: u32) -> Option<Self> {
        use StageState::*;
        [Ready, Running, Stopping, Failed].into_iter().find(|k| *k as u32 == v)
    }
}

/// children -> supervisor: readiness, counters, fatal errors.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, AnyBitPattern)]
#[type_name("qhebb::Status")]
#[repr(C)]
pub struct Status {
    pub header: Header,
    /// [`Stage`] as u32.
    pub stage: u32,
    /// [`StageState`] as u32.
    pub state: u32,
    pub pid: u32,
    /// sim: number of segments of the town (0 for the others).
    pub segments: u32,
    /// Messages processed.
    pub processed: u64,
    /// Messages rejected because of non-finite values.
    pub rejected_nan: u64,
    /// Messages rejected because of another schema version, kind or run.
    pub rejected_header: u64,
    /// Messages refused for want of the run key's tag: sent by a process
    /// the run's supervisor did not start.
    pub rejected_foreign: u64,
    /// UTF-8, NUL-padded.
    pub text: [u8; TEXT_LEN],
}

impl Status {
    pub fn new(version: u32, run_id: u64, stage: Stage, state: StageState) -> Self {
        Self {
            header: Header::new(version, MessageKind::Status, run_id, 0),
            stage: stage as u32,
            state: state as u32,
            pid: std::process::id(),
            segments: 0,
            processed: 0,
            rejected_nan: 0,
            rejected_header: 0,
            rejected_foreign: 0,
            text: [0; TEXT_LEN],
        }
    }
}

impl Message for Status {
    const KIND: MessageKind = MessageKind::Status;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn check_values(&self) -> Result<(), SchemaError> {
        if Stage::from_u32(self.stage).is_none() || StageState::from_u32(self.state).is_none() {
            return Err(SchemaError::OutOfRange { kind: Self::KIND, frame_id: 0, field: "stage/state", value: (self.stage as u64) << 32 | self.state as u64 });
        }
        Ok(())
    }
}

/// Writes `s` into a NUL-padded text field (truncated at a char boundary).
pub fn set_text(field: &mut [u8; TEXT_LEN], s: &str) {
    field.fill(0);
    let mut end = s.len().min(TEXT_LEN - 1);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    field[..end].copy_from_slice(&s.as_bytes()[..end]);
}

/// Reads a NUL-padded text field.
pub fn text(field: &[u8; TEXT_LEN]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(TEXT_LEN);
    String::from_utf8_lossy(&field[..end]).into_owned()
}

/// Tallies of rejected messages, kept by every receiver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rejections {
    pub nan: u64,
    pub header: u64,
    /// Without the run key's tag (crate::key); absent in reports written
    /// before the tag.
    #[serde(default)]
    pub foreign: u64,
}

impl Rejections {
    /// Counts `e` in its class.
    pub fn count(&mut self, e: &SchemaError) {
        match e {
            SchemaError::NonFinite { .. } | SchemaError::OutOfRange { .. } => self.nan += 1,
            SchemaError::Foreign { .. } => self.foreign += 1,
            _ => self.header += 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn control() -> Control {
        Control {
            header: Header::new(7, MessageKind::Control, 9, 3),
            info: FrameInfo::default(),
            applied: 0.1,
            predicted: 0.0,
            certainty: 0.0,
            has_prediction: 0,
            label: 0.2,
            mode: 0,
            trained: 0,
        }
    }

    #[test]
    fn version_mismatch_is_refused_with_both_versions() {
        let e = control().validate(8, 9).unwrap_err();
        assert_eq!(e, SchemaError::VersionMismatch { kind: MessageKind::Control, got: 7, expected: 8 });
        let s = e.to_string();
        assert!(s.contains("version 7") && s.contains("version 8"), "{s}");
    }

    #[test]
    fn nan_is_rejected_and_named() {
        let mut c = control();
        c.predicted = f32::NAN;
        let e = c.validate(7, 9).unwrap_err();
        assert!(matches!(e, SchemaError::NonFinite { field: "predicted", .. }), "{e}");
        let mut r = Rejections::default();
        r.count(&e);
        assert_eq!(r, Rejections { nan: 1, header: 0, foreign: 0 });
        c.predicted = 0.0;
        assert!(c.validate(7, 9).is_ok());
    }

    #[test]
    fn other_run_is_refused() {
        assert!(matches!(control().validate(7, 10), Err(SchemaError::WrongRun { .. })));
    }

    #[test]
    fn text_round_trip_truncates() {
        let mut f = [0u8; TEXT_LEN];
        set_text(&mut f, "hello");
        assert_eq!(text(&f), "hello");
        set_text(&mut f, &"é".repeat(300));
        assert!(text(&f).len() < TEXT_LEN);
    }

    #[test]
    fn frame_is_the_expected_size() {
        assert!(core::mem::size_of::<CameraFrame>() >= FRAME_BYTES);
        assert!(core::mem::size_of::<CameraFrame>() < FRAME_BYTES + 512);
    }
}
