//! The channels of a recording and their messages (JSON, each with a JSON
//! schema so that Foxglove can show and plot them; datasets.md).

use serde::{Deserialize, Serialize};
use shm_schemas::FrameInfo;

/// How a channel's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// JSON messages with a JSON schema (`schema` is its text).
    Json,
    /// Protobuf messages; the MCAP schema is a `FileDescriptorSet`
    /// (`super::proto`), `schema` the `.proto` text it describes.
    Protobuf,
}

impl Encoding {
    /// The MCAP schema encoding of the channel's schema record.
    pub fn schema_encoding(self) -> &'static str {
        match self {
            Encoding::Json => "jsonschema",
            Encoding::Protobuf => "protobuf",
        }
    }

    /// The MCAP message encoding of the channel.
    pub fn message_encoding(self) -> &'static str {
        match self {
            Encoding::Json => "json",
            Encoding::Protobuf => "protobuf",
        }
    }
}

/// One channel: topic, schema name, schema text and encoding.
#[derive(Debug, Clone, Copy)]
pub struct ChannelDef {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema: &'static str,
    pub encoding: Encoding,
}

/// The hood camera, as Foxglove's `foxglove.CompressedImage` (PNG: lossless,
/// so a replay feeds vision exactly the recorded pixels).
pub const IMAGE: ChannelDef = ChannelDef {
    topic: "/camera/image",
    schema_name: "foxglove.CompressedImage",
    schema: r#"{"title":"foxglove.CompressedImage","type":"object","properties":{
"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},
"frame_id":{"type":"string"},
"data":{"type":"string","contentEncoding":"base64"},
"format":{"type":"string"}}}"#,
    encoding: Encoding::Json,
};

/// Vehicle state and the frame's place in the drive.
pub const STATE: ChannelDef = ChannelDef {
    topic: "/vehicle/state",
    schema_name: "qhebb.VehicleState",
    schema: r#"{"title":"qhebb.VehicleState","type":"object","properties":{
"frame":{"type":"integer","description":"recorded frame index"},
"pass":{"type":"integer","description":"recording pass (one per weather)"},
"weather":{"type":"string"},
"segment":{"type":"integer"},
"events":{"type":"integer","description":"shm_schemas::event bits"},
"sim_time_ns":{"type":"integer","description":"since the segment's start"},
"x":{"type":"number"},"y":{"type":"number"},"heading":{"type":"number"},
"speed":{"type":"number"},"lateral_offset":{"type":"number"},"progress":{"type":"number"}}}"#,
    encoding: Encoding::Json,
};

/// The auto-pilot's steering (the label) and the control applied before the frame.
pub const STEERING: ChannelDef = ChannelDef {
    topic: "/autopilot/steering",
    schema_name: "qhebb.Steering",
    schema: r#"{"title":"qhebb.Steering","type":"object","properties":{
"frame":{"type":"integer"},
"autopilot":{"type":"number","minimum":-1,"maximum":1},
"applied":{"type":"number","minimum":-1,"maximum":1},
"applied_source":{"type":"integer","description":"0 learner, 1 fallback auto-pilot"}}}"#,
    encoding: Encoding::Json,
};

/// The 2048 GIST features as vision-proc computed them, in protobuf
/// (`qhebb.Gist`, super::proto): 8.2 KB a frame instead of about 20 KB of
/// JSON numbers. Recordings from before it have the JSON form
/// (`{"frame", "gist": [...]}`), which readers still take.
pub const GIST: ChannelDef = ChannelDef {
    topic: "/vision/gist",
    schema_name: super::proto::GIST_MESSAGE,
    schema: "syntax = \"proto3\"; package qhebb; message Gist { uint64 frame = 1; repeated float gist = 2; }",
    encoding: Encoding::Protobuf,
};

/// The car in the world, as Foxglove's `foxglove.FrameTransform` (frame
/// `car` in `world`, z up, yaw about z), so that the 3D panel follows the
/// drive. Derived from the state; a replay does not need it.
pub const POSE: ChannelDef = ChannelDef {
    topic: "/tf",
    schema_name: "foxglove.FrameTransform",
    schema: r#"{"title":"foxglove.FrameTransform","type":"object","properties":{
"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},
"parent_frame_id":{"type":"string"},
"child_frame_id":{"type":"string"},
"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},
"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#,
    encoding: Encoding::Json,
};

/// A person at the wheel (`supervisor teach --record`): their steering, who
/// drove and what the learner applied and learned. Only taught recordings
/// have it; readers that do not know it skip it.
pub const PERSON: ChannelDef = ChannelDef {
    topic: "/person/steering",
    schema_name: "qhebb.Person",
    schema: r#"{"title":"qhebb.Person","type":"object","properties":{
"frame":{"type":"integer"},
"steer":{"type":"number","minimum":-1,"maximum":1},
"touched":{"type":"boolean","description":"a steering key was held"},
"driver":{"type":"string","enum":["strategy","person","model","autopilot"]},
"applied":{"type":"number","minimum":-1,"maximum":1},
"label":{"type":"number"},
"trained":{"type":"boolean"}}}"#,
    encoding: Encoding::Json,
};

/// Every channel, in the order a frame's messages are written.
pub const CHANNELS: [ChannelDef; 5] = [STATE, STEERING, GIST, IMAGE, POSE];

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseMsg {
    pub timestamp: Timestamp,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

impl PoseMsg {
    /// The car at `(x, y)` heading `yaw` (radians from +x, counter-clockwise).
    pub fn car(time_ns: u64, x: f32, y: f32, yaw: f32) -> Self {
        let half = f64::from(yaw) / 2.0;
        Self {
            timestamp: Timestamp::from_ns(time_ns),
            parent_frame_id: "world".into(),
            child_frame_id: "car".into(),
            translation: Vector3 { x: f64::from(x), y: f64::from(y), z: 0.0 },
            rotation: Quaternion { x: 0.0, y: 0.0, z: half.sin(), w: half.cos() },
        }
    }
}

/// Name of the metadata record describing the recording.
pub const METADATA_NAME: &str = "qhebb.recording";

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Timestamp {
    pub sec: u64,
    pub nsec: u32,
}

impl Timestamp {
    pub fn from_ns(ns: u64) -> Self {
        Self { sec: ns / 1_000_000_000, nsec: (ns % 1_000_000_000) as u32 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImageMsg {
    pub timestamp: Timestamp,
    pub frame_id: String,
    /// Base64 of the PNG file.
    pub data: String,
    pub format: String,
}

/// serde_json parses floats best-effort (within an ulp of f64); an f32
/// written as the f64 it equals therefore still reads back bit-exactly.
mod exact {
    use serde::Serializer;

    pub fn f32<S: Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(f64::from(*v))
    }

    pub fn f32s<S: Serializer>(v: &[f32], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|&x| f64::from(x)))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateMsg {
    pub frame: u64,
    pub pass: u32,
    pub weather: String,
    pub segment: u32,
    pub events: u32,
    pub sim_time_ns: u64,
    #[serde(serialize_with = "exact::f32")]
    pub x: f32,
    #[serde(serialize_with = "exact::f32")]
    pub y: f32,
    #[serde(serialize_with = "exact::f32")]
    pub heading: f32,
    #[serde(serialize_with = "exact::f32")]
    pub speed: f32,
    #[serde(serialize_with = "exact::f32")]
    pub lateral_offset: f32,
    #[serde(serialize_with = "exact::f32")]
    pub progress: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteeringMsg {
    pub frame: u64,
    #[serde(serialize_with = "exact::f32")]
    pub autopilot: f32,
    #[serde(serialize_with = "exact::f32")]
    pub applied: f32,
    pub applied_source: u32,
}

/// One frame of [`PERSON`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PersonMsg {
    pub frame: u64,
    #[serde(serialize_with = "exact::f32")]
    pub steer: f32,
    pub touched: bool,
    pub driver: String,
    #[serde(serialize_with = "exact::f32")]
    pub applied: f32,
    #[serde(serialize_with = "exact::f32")]
    pub label: f32,
    pub trained: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GistMsg {
    pub frame: u64,
    #[serde(serialize_with = "exact::f32s")]
    pub gist: Vec<f32>,
}

impl StateMsg {
    /// The state part of a frame's information.
    pub fn new(frame: u64, pass: u32, weather: &str, sim_time_ns: u64, info: &FrameInfo) -> Self {
        let s = info.state;
        Self {
            frame,
            pass,
            weather: weather.to_string(),
            segment: info.segment,
            events: info.events,
            sim_time_ns,
            x: s.x,
            y: s.y,
            heading: s.heading,
            speed: s.speed,
            lateral_offset: s.lateral_offset,
            progress: s.progress,
        }
    }
}
