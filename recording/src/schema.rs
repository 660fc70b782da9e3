//! The channels of a recording and their messages (JSON, each with a JSON
//! schema so that Foxglove can show and plot them; datasets.md).

use serde::{Deserialize, Serialize};
use shm_schemas::FrameInfo;

/// How a channel's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// JSON messages with a JSON schema.
    Json,
    /// Protobuf messages; the MCAP schema is a `FileDescriptorSet`.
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

/// A channel's schema, as the MCAP schema record carries it.
#[derive(Debug, Clone, Copy)]
pub enum Schema {
    /// A JSON schema (its text).
    Json(&'static str),
    /// A protobuf message: the `FileDescriptorSet` that describes it.
    Protobuf(fn() -> Vec<u8>),
}

/// One channel: topic, schema name and schema.
#[derive(Debug, Clone, Copy)]
pub struct ChannelDef {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema: Schema,
}

impl ChannelDef {
    pub fn encoding(&self) -> Encoding {
        match self.schema {
            Schema::Json(_) => Encoding::Json,
            Schema::Protobuf(_) => Encoding::Protobuf,
        }
    }

    /// The bytes of the channel's schema record.
    pub fn schema_data(&self) -> Vec<u8> {
        match self.schema {
            Schema::Json(text) => text.as_bytes().to_vec(),
            Schema::Protobuf(descriptor) => descriptor(),
        }
    }
}

/// The descriptor of one of Foxglove's own messages, as the official SDK
/// ships it (the schema the live bridge serves).
fn foxglove_descriptor<T: ::foxglove::Encode>() -> Vec<u8> {
    T::get_schema().map(|s| s.data.into_owned()).unwrap_or_default()
}

/// The hood camera, as Foxglove's `foxglove.CompressedImage` in protobuf
/// (PNG: lossless, so a replay feeds vision exactly the recorded pixels).
/// Recordings from before it have the JSON form (base64 PNG), which readers
/// still take.
pub const IMAGE: ChannelDef = ChannelDef {
    topic: "/camera/image",
    schema_name: "foxglove.CompressedImage",
    schema: Schema::Protobuf(foxglove_descriptor::<::foxglove::messages::CompressedImage>),
};

/// The hood camera's pinhole model (`foxglove.CameraCalibration`), once at
/// the start, so that the image panel can project the 3D scene onto it.
pub const CALIBRATION: ChannelDef = ChannelDef {
    topic: "/camera/calibration",
    schema_name: "foxglove.CameraCalibration",
    schema: Schema::Protobuf(foxglove_descriptor::<::foxglove::messages::CameraCalibration>),
};

/// The town (once at the start) and the car's trail through the current
/// segment (about once a second, and complete at each segment's end) as
/// `foxglove.SceneUpdate`, for the 3D panel.
pub const SCENE: ChannelDef =
    ChannelDef { topic: "/scene", schema_name: "foxglove.SceneUpdate", schema: Schema::Protobuf(foxglove_descriptor::<::foxglove::messages::SceneUpdate>) };

/// Vehicle state and the frame's place in the drive.
pub const STATE: ChannelDef = ChannelDef {
    topic: "/vehicle/state",
    schema_name: "qhebb.VehicleState",
    schema: Schema::Json(
        r#"{"title":"qhebb.VehicleState","type":"object","properties":{
"frame":{"type":"integer","description":"recorded frame index"},
"pass":{"type":"integer","description":"recording pass (one per weather)"},
"weather":{"type":"string"},
"segment":{"type":"integer"},
"events":{"type":"integer","description":"shm_schemas::event bits"},
"sim_time_ns":{"type":"integer","description":"since the segment's start"},
"x":{"type":"number"},"y":{"type":"number"},"heading":{"type":"number"},
"speed":{"type":"number"},"lateral_offset":{"type":"number"},"progress":{"type":"number"}}}"#,
    ),
};

/// The auto-pilot's steering (the label) and the control applied before the frame.
pub const STEERING: ChannelDef = ChannelDef {
    topic: "/autopilot/steering",
    schema_name: "qhebb.Steering",
    schema: Schema::Json(
        r#"{"title":"qhebb.Steering","type":"object","properties":{
"frame":{"type":"integer"},
"autopilot":{"type":"number","minimum":-1,"maximum":1},
"applied":{"type":"number","minimum":-1,"maximum":1},
"applied_source":{"type":"integer","description":"0 learner, 1 fallback auto-pilot"}}}"#,
    ),
};

/// The 2048 GIST features as vision-proc computed them, in protobuf
/// (`qhebb.Gist`, super::proto): 8.2 KB a frame instead of about 20 KB of
/// JSON numbers. Recordings from before it have the JSON form
/// (`{"frame", "gist": [...]}`), which readers still take.
pub const GIST: ChannelDef =
    ChannelDef { topic: "/vision/gist", schema_name: super::proto::GIST_MESSAGE, schema: Schema::Protobuf(super::proto::descriptor_set) };

/// The car in the world, as Foxglove's `foxglove.FrameTransform` in
/// protobuf (frame `car` in `world`, z up, yaw about z), so that the 3D
/// panel follows the drive. Derived from the state; a replay does not need it.
pub const POSE: ChannelDef =
    ChannelDef { topic: "/tf", schema_name: "foxglove.FrameTransform", schema: Schema::Protobuf(foxglove_descriptor::<::foxglove::messages::FrameTransform>) };

/// A person at the wheel (`supervisor teach --record`): their steering, who
/// drove and what the learner applied and learned. Only taught recordings
/// have it; readers that do not know it skip it.
pub const PERSON: ChannelDef = ChannelDef {
    topic: "/person/steering",
    schema_name: "qhebb.Person",
    schema: Schema::Json(
        r#"{"title":"qhebb.Person","type":"object","properties":{
"frame":{"type":"integer"},
"steer":{"type":"number","minimum":-1,"maximum":1},
"touched":{"type":"boolean","description":"a steering key was held"},
"driver":{"type":"string","enum":["strategy","person","model","autopilot"]},
"applied":{"type":"number","minimum":-1,"maximum":1},
"label":{"type":"number"},
"trained":{"type":"boolean"}}}"#,
    ),
};

/// The channels of every frame, in the order a frame's messages are written.
pub const CHANNELS: [ChannelDef; 5] = [STATE, STEERING, GIST, IMAGE, POSE];

/// Name of the metadata record describing the recording.
pub const METADATA_NAME: &str = "qhebb.recording";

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
