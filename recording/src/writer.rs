//! Writes a recording: the channels of datasets.md, one message each per
//! recorded frame, in chunks with CRCs (a damaged chunk is detected and the
//! chunks before it stay readable).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use shm_schemas::{FRAME_BYTES, FRAME_HEIGHT, FRAME_WIDTH};

use crate::foxglove::{self as fg, timestamp};
use crate::proto;
use crate::schema::{self, ChannelDef, PersonMsg, CHANNELS};
use crate::{RecordedFrame, RecordingError, RecordingMeta};

/// Simulated nanoseconds between two trail updates in the scene.
const TRAIL_EVERY_NS: u64 = 1_000_000_000;

/// Chunk size: a few frames per chunk, so damage costs a few frames.
pub const CHUNK_BYTES: u64 = 1 << 20;

/// An open recording.
pub struct RecordingWriter {
    writer: mcap::Writer<BufWriter<File>>,
    /// Channel ids in the order of [`CHANNELS`].
    channels: [u16; CHANNELS.len()],
    /// The [`schema::PERSON`] channel, added by the first person message.
    person: Option<u16>,
    /// The [`schema::SCENE`] channel.
    scene: u16,
    /// The recording's town, whose segments' routes the scene shows.
    town: sim::town::Town,
    trail: Trail,
    meta: RecordingMeta,
    path: PathBuf,
    frames: u64,
}

/// Encodes RGB pixels (`FRAME_WIDTH` x `FRAME_HEIGHT`) as PNG.
pub fn encode_png(rgb: &[u8]) -> Result<Vec<u8>, RecordingError> {
    if rgb.len() != FRAME_BYTES {
        return Err(RecordingError::FrameSize { got: rgb.len() });
    }
    let mut png = Vec::with_capacity(FRAME_BYTES / 3);
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, FilterType::Adaptive).write_image(
        rgb,
        FRAME_WIDTH as u32,
        FRAME_HEIGHT as u32,
        ExtendedColorType::Rgb8,
    )?;
    Ok(png)
}

/// The car's trail through the segment being recorded: what the 3D panel
/// shows behind the car.
#[derive(Default)]
struct Trail {
    points: Vec<[f32; 2]>,
    /// (pass, segment) of the points.
    segment: Option<(u32, u32)>,
    /// Log time of the last frame added and of the last trail written.
    last: u64,
    sent: u64,
    /// Points added since the trail was last written.
    unsent: bool,
}

/// Adds `def`'s schema record and channel; the channel's id.
fn add_channel<W: Write + Seek>(writer: &mut mcap::Writer<W>, def: &ChannelDef) -> Result<u16, mcap::McapError> {
    let encoding = def.encoding();
    let schema = writer.add_schema(def.schema_name, encoding.schema_encoding(), &def.schema_data())?;
    writer.add_channel(schema, def.topic, encoding.message_encoding(), &BTreeMap::new())
}

/// A Foxglove message in protobuf. Encoding into a `Vec` cannot fail:
/// prost's one error is a buffer without room, and a `Vec` grows.
fn protobuf(message: &impl ::foxglove::Encode) -> Vec<u8> {
    let mut out = Vec::with_capacity(message.encoded_len().unwrap_or(64));
    message.encode(&mut out).expect("a Vec grows to fit a protobuf message");
    out
}

impl RecordingWriter {
    /// Creates `path` (replacing it) with the metadata record and the channels.
    pub fn create(path: &Path, meta: &RecordingMeta) -> Result<Self, RecordingError> {
        Self::with_options(path, meta, CHUNK_BYTES, false)
    }

    /// As [`RecordingWriter::create`], with chunks of about `chunk_bytes`.
    pub fn with_chunk_size(path: &Path, meta: &RecordingMeta, chunk_bytes: u64) -> Result<Self, RecordingError> {
        Self::with_options(path, meta, chunk_bytes, false)
    }

    /// As [`RecordingWriter::create`], with chunks of about `chunk_bytes`,
    /// zstd-compressed when `zstd` (the PNG frames gain little; the JSON
    /// channels shrink). The recording starts with the camera's calibration
    /// and the town (`meta.town`) as a scene.
    pub fn with_options(path: &Path, meta: &RecordingMeta, chunk_bytes: u64, zstd: bool) -> Result<Self, RecordingError> {
        let io = |source| RecordingError::Io { path: path.to_path_buf(), source };
        let file = File::create(path).map_err(io)?;
        let wr = |source: mcap::McapError| RecordingError::Write { path: path.to_path_buf(), source };
        let mut writer = mcap::WriteOptions::new()
            .compression(zstd.then_some(mcap::Compression::Zstd))
            .chunk_size(Some(chunk_bytes))
            .create(BufWriter::new(file))
            .map_err(wr)?;
        writer.write_metadata(&mcap::records::Metadata { name: schema::METADATA_NAME.into(), metadata: meta.to_map() }).map_err(wr)?;
        let mut channels = [0u16; CHANNELS.len()];
        for (id, def) in channels.iter_mut().zip(CHANNELS) {
            *id = add_channel(&mut writer, &def).map_err(wr)?;
        }
        let calibration = add_channel(&mut writer, &schema::CALIBRATION).map_err(wr)?;
        let scene = add_channel(&mut writer, &schema::SCENE).map_err(wr)?;
        let town = sim::town::Town::from_spec(&meta.town)?;
        let start = meta.log_time_ns(0);
        let header = |channel_id| mcap::records::MessageHeader { channel_id, sequence: 0, log_time: start, publish_time: start };
        let camera = fg::calibration(FRAME_WIDTH as u32, FRAME_HEIGHT as u32, timestamp(start));
        writer.write_to_known_channel(&header(calibration), &protobuf(&camera)).map_err(wr)?;
        writer.write_to_known_channel(&header(scene), &protobuf(&fg::town(&town, timestamp(start)))).map_err(wr)?;
        Ok(Self { writer, channels, person: None, scene, town, trail: Trail::default(), meta: meta.clone(), path: path.to_path_buf(), frames: 0 })
    }

    /// Writes the trail as it is now, at log time `time`.
    fn send_trail(&mut self, time: u64) -> Result<(), RecordingError> {
        let segment = self.trail.segment.map_or(0, |(_, s)| s);
        let data = protobuf(&fg::drive(Some(&self.town), segment, &self.trail.points, timestamp(time)));
        let sequence = u32::try_from(self.frames).unwrap_or(u32::MAX);
        let header = mcap::records::MessageHeader { channel_id: self.scene, sequence, log_time: time, publish_time: time };
        self.writer.write_to_known_channel(&header, &data).map_err(|e| self.err(e))?;
        self.trail.sent = time;
        self.trail.unsent = false;
        Ok(())
    }

    /// Adds the frame's position to the trail: a new segment (or pass)
    /// first completes the old trail and starts a new one.
    fn extend_trail(&mut self, frame: &RecordedFrame, time: u64) -> Result<(), RecordingError> {
        let s = &frame.state;
        let segment = Some((s.pass, s.segment));
        let starts = s.events & shm_schemas::event::SEGMENT_START != 0;
        if (segment != self.trail.segment || starts) && !self.trail.points.is_empty() {
            if self.trail.unsent {
                self.send_trail(self.trail.last)?;
            }
            self.trail.points.clear();
        }
        self.trail.segment = segment;
        self.trail.points.push([s.x, s.y]);
        self.trail.last = time;
        self.trail.unsent = true;
        if self.trail.points.len() == 1 || time >= self.trail.sent + TRAIL_EVERY_NS {
            self.send_trail(time)?;
        }
        Ok(())
    }

    fn err(&self, source: mcap::McapError) -> RecordingError {
        RecordingError::Write { path: self.path.clone(), source }
    }

    fn encode_err(&self, source: serde_json::Error) -> RecordingError {
        RecordingError::Encode { path: self.path.clone(), source }
    }

    /// Appends one frame (its `image` must be set); `png` is its PNG when
    /// already encoded (e.g. by another thread).
    pub fn write(&mut self, frame: &RecordedFrame, png: Option<Vec<u8>>) -> Result<(), RecordingError> {
        let png = match (png, &frame.image) {
            (Some(p), _) => p,
            (None, Some(rgb)) => encode_png(rgb)?,
            (None, None) => return Err(RecordingError::NoImage(frame.index())),
        };
        let index = frame.index();
        let time = self.meta.log_time_ns(index);
        let s = &frame.state;
        let payloads = [
            serde_json::to_vec(s),
            serde_json::to_vec(&frame.steering),
            Ok(proto::encode_gist(index, &frame.gist)),
            Ok(protobuf(&fg::png_image(png, timestamp(time)))),
            Ok(protobuf(&fg::car_pose(s.x, s.y, s.heading, timestamp(time)))),
        ];
        let sequence = u32::try_from(index).map_err(|_| RecordingError::TooManyFrames)?;
        for (&channel_id, payload) in self.channels.iter().zip(payloads) {
            let data = payload.map_err(|e| self.encode_err(e))?;
            let header = mcap::records::MessageHeader { channel_id, sequence, log_time: time, publish_time: time };
            self.writer.write_to_known_channel(&header, &data).map_err(|e| self.err(e))?;
        }
        self.extend_trail(frame, time)?;
        self.frames += 1;
        Ok(())
    }

    /// Appends the person at the wheel of the frame last written (teach).
    pub fn write_person(&mut self, person: &PersonMsg) -> Result<(), RecordingError> {
        let channel_id = match self.person {
            Some(id) => id,
            None => *self.person.insert(add_channel(&mut self.writer, &schema::PERSON).map_err(|e| self.err(e))?),
        };
        let time = self.meta.log_time_ns(person.frame);
        let sequence = u32::try_from(person.frame).map_err(|_| RecordingError::TooManyFrames)?;
        let data = serde_json::to_vec(person).map_err(|e| self.encode_err(e))?;
        let header = mcap::records::MessageHeader { channel_id, sequence, log_time: time, publish_time: time };
        self.writer.write_to_known_channel(&header, &data).map_err(|e| self.err(e))
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Writes the summary and closes the file; returns the frames written.
    pub fn finish(mut self) -> Result<u64, RecordingError> {
        if self.trail.unsent {
            self.send_trail(self.trail.last)?;
        }
        self.writer.finish().map_err(|e| self.err(e))?;
        Ok(self.frames)
    }
}

/// Writes the frames of `parts` (recordings of one pass each, in pass
/// order) into one recording at `out` with `meta`: the messages are those a
/// single writer gives the same frames (a multi-weather recording is driven
/// one pass per pipeline). A damaged part is an error: nothing is lost
/// silently.
pub fn concatenate(parts: &[PathBuf], out: &Path, meta: &RecordingMeta, zstd: bool) -> Result<u64, RecordingError> {
    let mut writer = RecordingWriter::with_options(out, meta, CHUNK_BYTES, zstd)?;
    for part in parts {
        for frame in crate::reader::FrameStream::open(part, true)? {
            let frame = frame.map_err(|damage| RecordingError::Damaged { path: part.clone(), damage })?;
            writer.write(&frame, None)?;
        }
    }
    writer.finish()
}
