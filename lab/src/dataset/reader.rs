//! Reads a recording record by record, knowing the byte offset of each, so
//! that a truncated or corrupt file gives an error that says where, and the
//! complete frames before the damage stay usable. Chunk CRCs are checked
//! before a chunk's messages are used.

use std::collections::{BTreeMap, VecDeque};
use std::fmt;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use mcap::records::{op, Record};
use shm_schemas::{FRAME_BYTES, FRAME_HEIGHT, FRAME_WIDTH};

use super::schema::{self, GistMsg, ImageMsg, StateMsg, SteeringMsg};
use super::{DatasetError, RecordedFrame, RecordingMeta};

/// Where and how a recording is damaged.
#[derive(Debug, Clone, PartialEq)]
pub struct Damage {
    /// Byte offset of the record (chunk) where reading stopped.
    pub offset: u64,
    /// Messages read before it.
    pub messages: u64,
    /// Complete frames read before it.
    pub frames: usize,
    pub kind: DamageKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum DamageKind {
    /// The file ends inside a record.
    Truncated { record: &'static str, needed: u64, available: u64 },
    /// The file ends between records, before the footer.
    NoFooter,
    /// A chunk's data does not match its CRC.
    ChunkCrc { saved: u32, calculated: u32 },
    /// A record that cannot be parsed.
    BadRecord { record: &'static str, detail: String },
    /// A message whose payload cannot be decoded.
    BadPayload { message: u64, topic: String, detail: String },
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = self.offset;
        match &self.kind {
            DamageKind::Truncated { record, needed, available } => write!(
                f,
                "truncated at byte {at}: the {record} record there needs {needed} bytes, the file has {available} left"
            )?,
            DamageKind::NoFooter => write!(f, "truncated at byte {at}: the file ends there without an MCAP footer")?,
            DamageKind::ChunkCrc { saved, calculated } => {
                write!(f, "corrupt chunk at byte {at}: CRC {calculated:08x}, recorded {saved:08x}")?
            }
            DamageKind::BadRecord { record, detail } => write!(f, "corrupt {record} record at byte {at}: {detail}")?,
            DamageKind::BadPayload { message, topic, detail } => {
                write!(f, "corrupt message {message} ({topic}) in the chunk at byte {at}: {detail}")?
            }
        }
        write!(f, " (after {} messages, {} complete frames)", self.messages, self.frames)
    }
}

/// A recording read into memory.
#[derive(Debug, Clone)]
pub struct Recording {
    pub path: PathBuf,
    pub meta: RecordingMeta,
    pub frames: Vec<RecordedFrame>,
    /// Set when reading stopped early; `frames` are those before it.
    pub damage: Option<Damage>,
}

impl Recording {
    /// The frames as offline training samples.
    pub fn samples(&self) -> Vec<qhebb::offline::Sample> {
        self.frames.iter().map(RecordedFrame::sample).collect()
    }
}

/// Reads the whole recording (`images`: decode the camera frames too).
/// Damage is not an error as long as a complete frame came before it: it is
/// returned in [`Recording::damage`] and logged.
pub fn read(path: &Path, images: bool) -> Result<Recording, DatasetError> {
    let bytes = std::fs::read(path).map_err(|source| DatasetError::Io { path: path.to_path_buf(), source })?;
    let mut stream = FrameStream::new(&bytes, path, images)?;
    let mut frames = Vec::new();
    let mut damage = None;
    for f in stream.by_ref() {
        match f {
            Ok(f) => frames.push(f),
            Err(d) => damage = Some(d),
        }
    }
    let meta = stream.meta.clone().ok_or(DatasetError::NoMetadata { path: path.to_path_buf() })?;
    match (frames.is_empty(), damage) {
        (true, Some(damage)) => Err(DatasetError::Unusable { path: path.to_path_buf(), damage }),
        (true, None) => Err(DatasetError::Empty { path: path.to_path_buf() }),
        (false, damage) => {
            if let Some(d) = &damage {
                tracing::warn!("{}: {d}; using the {} frames before it", path.display(), frames.len());
            }
            Ok(Recording { path: path.to_path_buf(), meta, frames, damage })
        }
    }
}

/// A message taken out of the file, with the offset of its record or chunk.
struct Pending {
    offset: u64,
    channel: u16,
    data: Vec<u8>,
}

#[derive(Default)]
struct Partial {
    state: Option<StateMsg>,
    steering: Option<SteeringMsg>,
    gist: Option<Vec<f32>>,
    image: Option<Option<Vec<u8>>>,
}

/// Iterates a recording's complete frames in order; the first damage ends
/// the iteration as `Some(Err(damage))`.
pub struct FrameStream<'a> {
    buf: &'a [u8],
    pos: usize,
    images: bool,
    done: bool,
    topics: BTreeMap<u16, String>,
    pending: VecDeque<Pending>,
    partial: Partial,
    messages: u64,
    frames: usize,
    /// The recording's metadata, once its record has been read.
    pub meta: Option<RecordingMeta>,
}

fn record_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::METADATA => "metadata",
        op::DATA_END => "data end",
        op::STATISTICS => "statistics",
        _ => "unknown",
    }
}

fn decode_png(png: &[u8]) -> Result<Vec<u8>, String> {
    let img = image::load_from_memory_with_format(png, image::ImageFormat::Png).map_err(|e| e.to_string())?;
    let rgb = img.to_rgb8();
    if rgb.width() as usize != FRAME_WIDTH || rgb.height() as usize != FRAME_HEIGHT {
        return Err(format!("image is {}x{}, frames are {FRAME_WIDTH}x{FRAME_HEIGHT}", rgb.width(), rgb.height()));
    }
    let raw = rgb.into_raw();
    debug_assert_eq!(raw.len(), FRAME_BYTES);
    Ok(raw)
}

impl<'a> FrameStream<'a> {
    /// A stream over the bytes of a recording (`path` names it in errors).
    pub fn new(buf: &'a [u8], path: &Path, images: bool) -> Result<Self, DatasetError> {
        if buf.len() < mcap::MAGIC.len() || &buf[..mcap::MAGIC.len()] != mcap::MAGIC {
            return Err(DatasetError::NotMcap { path: path.to_path_buf() });
        }
        Ok(Self {
            buf,
            pos: mcap::MAGIC.len(),
            images,
            done: false,
            topics: BTreeMap::new(),
            pending: VecDeque::new(),
            partial: Partial::default(),
            messages: 0,
            frames: 0,
            meta: None,
        })
    }

    fn damage(&mut self, offset: usize, kind: DamageKind) -> Damage {
        self.done = true;
        Damage { offset: offset as u64, messages: self.messages, frames: self.frames, kind }
    }

    /// Reads one top-level record; messages go to `pending`.
    fn next_record(&mut self) -> Result<(), Damage> {
        let len = self.buf.len();
        let at = self.pos;
        if at == len {
            return Err(self.damage(at, DamageKind::NoFooter));
        }
        let left = (len - at) as u64;
        if left < 9 {
            return Err(self.damage(at, DamageKind::Truncated { record: "next", needed: 9, available: left }));
        }
        let opcode = self.buf[at];
        let mut size = [0u8; 8];
        size.copy_from_slice(&self.buf[at + 1..at + 9]);
        let body_len = u64::from_le_bytes(size);
        let record = record_name(opcode);
        if body_len > left - 9 {
            return Err(self.damage(at, DamageKind::Truncated { record, needed: body_len + 9, available: left }));
        }
        let body = &self.buf[at + 9..at + 9 + body_len as usize];
        self.pos = at + 9 + body_len as usize;
        let parsed = mcap::parse_record(opcode, body);
        let rec = match parsed {
            Ok(r) => r,
            Err(e) => return Err(self.damage(at, DamageKind::BadRecord { record, detail: e.to_string() })),
        };
        match rec {
            Record::Footer(_) => {
                let rest = &self.buf[self.pos..];
                if rest != mcap::MAGIC {
                    let kind = DamageKind::Truncated { record: "end magic", needed: mcap::MAGIC.len() as u64, available: rest.len() as u64 };
                    return Err(self.damage(self.pos, kind));
                }
                self.done = true;
            }
            Record::Channel(c) => {
                self.topics.insert(c.id, c.topic);
            }
            Record::Metadata(m) if m.name == schema::METADATA_NAME => self.meta = RecordingMeta::from_map(&m.metadata),
            Record::Message { header, data } => {
                self.pending.push_back(Pending { offset: at as u64, channel: header.channel_id, data: data.into_owned() })
            }
            Record::Chunk { header, data } => self.read_chunk(at, header, &data)?,
            _ => {}
        }
        Ok(())
    }

    fn read_chunk(&mut self, at: usize, header: mcap::records::ChunkHeader, data: &[u8]) -> Result<(), Damage> {
        if !header.compression.is_empty() {
            let detail = format!("compression `{}` (recordings are written uncompressed)", header.compression);
            return Err(self.damage(at, DamageKind::BadRecord { record: "chunk", detail }));
        }
        let calculated = crc32fast::hash(data);
        if header.uncompressed_crc != 0 && calculated != header.uncompressed_crc {
            return Err(self.damage(at, DamageKind::ChunkCrc { saved: header.uncompressed_crc, calculated }));
        }
        let reader = match mcap::read::ChunkReader::new(header, data) {
            Ok(r) => r,
            Err(e) => return Err(self.damage(at, DamageKind::BadRecord { record: "chunk", detail: e.to_string() })),
        };
        for rec in reader {
            match rec {
                Ok(Record::Channel(c)) => {
                    self.topics.insert(c.id, c.topic);
                }
                Ok(Record::Message { header, data }) => {
                    self.pending.push_back(Pending { offset: at as u64, channel: header.channel_id, data: data.into_owned() })
                }
                Ok(_) => {}
                Err(e) => return Err(self.damage(at, DamageKind::BadRecord { record: "chunk", detail: e.to_string() })),
            }
        }
        Ok(())
    }

    /// Decodes one message into the frame being assembled; returns the frame once complete.
    fn take(&mut self, m: Pending) -> Result<Option<RecordedFrame>, Damage> {
        let index = self.messages;
        let topic = self.topics.get(&m.channel).cloned();
        let bad = |s: &mut Self, topic: &str, detail: String| {
            s.damage(m.offset as usize, DamageKind::BadPayload { message: index, topic: topic.to_string(), detail })
        };
        let Some(topic) = topic else {
            return Err(bad(self, "?", format!("unknown channel {}", m.channel)));
        };
        let json = |s: &mut Self| -> Result<(), String> {
            let e = |e: serde_json::Error| e.to_string();
            let p = &mut s.partial;
            match topic.as_str() {
                t if t == schema::STATE.topic => {
                    *p = Partial { state: Some(serde_json::from_slice(&m.data).map_err(e)?), ..Partial::default() }
                }
                t if t == schema::STEERING.topic => p.steering = Some(serde_json::from_slice(&m.data).map_err(e)?),
                t if t == schema::GIST.topic => p.gist = Some(serde_json::from_slice::<GistMsg>(&m.data).map_err(e)?.gist),
                t if t == schema::IMAGE.topic => {
                    p.image = Some(if s.images {
                        let msg: ImageMsg = serde_json::from_slice(&m.data).map_err(e)?;
                        let png = base64::engine::general_purpose::STANDARD.decode(msg.data).map_err(|e| e.to_string())?;
                        Some(decode_png(&png)?)
                    } else {
                        None
                    })
                }
                _ => {}
            }
            Ok(())
        };
        if let Err(detail) = json(self) {
            return Err(bad(self, &topic, detail));
        }
        self.messages += 1;
        let p = &mut self.partial;
        if p.state.is_some() && p.steering.is_some() && p.gist.is_some() && p.image.is_some() {
            let p = std::mem::take(p);
            let (Some(state), Some(steering), Some(gist), Some(image)) = (p.state, p.steering, p.gist, p.image) else {
                return Ok(None);
            };
            if steering.frame != state.frame {
                let detail = format!("steering of frame {} with the state of frame {}", steering.frame, state.frame);
                return Err(bad(self, &topic, detail));
            }
            self.frames += 1;
            return Ok(Some(RecordedFrame { state, steering, gist, image }));
        }
        Ok(None)
    }
}

impl Iterator for FrameStream<'_> {
    type Item = Result<RecordedFrame, Damage>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(m) = self.pending.pop_front() {
                match self.take(m) {
                    Ok(Some(f)) => return Some(Ok(f)),
                    Ok(None) => continue,
                    Err(d) => return Some(Err(d)),
                }
            }
            if self.done {
                return None;
            }
            if let Err(d) = self.next_record() {
                return Some(Err(d));
            }
        }
    }
}
