//! Reads a recording record by record from the file (streaming: one record
//! in memory at a time), knowing the byte offset of each, so that a
//! truncated or corrupt file gives an error that says where, and the
//! complete frames before the damage stay usable. Chunks may be compressed
//! (zstd, as other MCAP tools re-save a file); the `mcap` crate decompresses
//! them and checks their CRCs, and a chunk's messages are used only once the
//! whole chunk checked out.

use std::collections::{BTreeMap, VecDeque};
use std::fmt;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use base64::Engine as _;
use mcap::records::{op, Record};
use shm_schemas::{FRAME_BYTES, FRAME_HEIGHT, FRAME_WIDTH};

use crate::lengths;
use crate::schema::{self, GistMsg, StateMsg, SteeringMsg};
use crate::{RecordedFrame, RecordingError, RecordingMeta};

/// The most a chunk may hold uncompressed (a recording's chunks hold a
/// few frames, about 1 MiB): the decompressor allocates what the header
/// declares, so a corrupt size must not reach it.
const MAX_CHUNK_BYTES: u64 = 256 << 20;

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
            DamageKind::Truncated { record, needed, available } => {
                write!(f, "truncated at byte {at}: the {record} record there needs {needed} bytes, the file has {available} left")?
            }
            DamageKind::NoFooter => write!(f, "truncated at byte {at}: the file ends there without an MCAP footer")?,
            DamageKind::ChunkCrc { saved, calculated } => write!(f, "corrupt chunk at byte {at}: CRC {calculated:08x}, recorded {saved:08x}")?,
            DamageKind::BadRecord { record, detail } => write!(f, "corrupt {record} record at byte {at}: {detail}")?,
            DamageKind::BadPayload { message, topic, detail } => write!(f, "corrupt message {message} ({topic}) in the chunk at byte {at}: {detail}")?,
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

/// Reads the whole recording (`images`: decode the camera frames too).
/// Damage is not an error as long as a complete frame came before it: it is
/// returned in [`Recording::damage`] and logged.
pub fn read(path: &Path, images: bool) -> Result<Recording, RecordingError> {
    let mut stream = FrameStream::open(path, images)?;
    let mut frames = Vec::new();
    let mut damage = None;
    for f in stream.by_ref() {
        match f {
            Ok(f) => frames.push(f),
            Err(d) => damage = Some(d),
        }
    }
    let meta = stream.meta.clone().ok_or(RecordingError::NoMetadata { path: path.to_path_buf() })?;
    match (frames.is_empty(), damage) {
        (true, Some(damage)) => Err(RecordingError::Unusable { path: path.to_path_buf(), damage }),
        (true, None) => Err(RecordingError::Empty { path: path.to_path_buf() }),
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
pub struct FrameStream {
    file: BufReader<File>,
    path: PathBuf,
    /// The file's length and the offset of the next record.
    len: u64,
    pos: u64,
    images: bool,
    done: bool,
    /// Channel id to (topic, message encoding).
    topics: BTreeMap<u16, (String, String)>,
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

/// The PNG of an image message: `foxglove.CompressedImage` in protobuf, or
/// the JSON form (base64) of older recordings.
fn image_png(encoding: &str, data: &[u8]) -> Result<Vec<u8>, String> {
    if encoding == schema::Encoding::Protobuf.message_encoding() {
        let image = <::foxglove::messages::CompressedImage as ::foxglove::Decode>::decode(data).map_err(|e| e.to_string())?;
        if image.format != "png" {
            return Err(format!("an image in `{}`, recordings hold png", image.format));
        }
        return Ok(image.data.to_vec());
    }
    let msg: serde_json::Value = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    let text = msg["data"].as_str().ok_or("an image message without `data`")?;
    base64::engine::general_purpose::STANDARD.decode(text).map_err(|e| e.to_string())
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

impl FrameStream {
    /// A stream over the recording at `path`.
    pub fn open(path: &Path, images: bool) -> Result<Self, RecordingError> {
        let io = |source| RecordingError::Io { path: path.to_path_buf(), source };
        let file = File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        let mut file = BufReader::with_capacity(1 << 20, file);
        let mut magic = [0u8; 8];
        if len < magic.len() as u64 || file.read_exact(&mut magic).is_err() || magic != *mcap::MAGIC {
            return Err(RecordingError::NotMcap { path: path.to_path_buf() });
        }
        Ok(Self {
            file,
            path: path.to_path_buf(),
            len,
            pos: mcap::MAGIC.len() as u64,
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

    fn damage(&mut self, offset: u64, kind: DamageKind) -> Damage {
        self.done = true;
        Damage { offset, messages: self.messages, frames: self.frames, kind }
    }

    /// `n` bytes from the file; a read error (the file changed under us) is
    /// reported as a truncation where it happened.
    fn bytes(&mut self, at: u64, record: &'static str, n: u64) -> Result<Vec<u8>, Damage> {
        let mut buf = vec![0u8; n as usize];
        if let Err(e) = self.file.read_exact(&mut buf) {
            tracing::warn!("{}: reading {n} bytes at {at}: {e}", self.path.display());
            let available = self.len.saturating_sub(at);
            return Err(self.damage(at, DamageKind::Truncated { record, needed: n, available }));
        }
        Ok(buf)
    }

    /// Reads one top-level record; messages go to `pending`.
    fn next_record(&mut self) -> Result<(), Damage> {
        let at = self.pos;
        if at == self.len {
            return Err(self.damage(at, DamageKind::NoFooter));
        }
        let left = self.len - at;
        if left < 9 {
            return Err(self.damage(at, DamageKind::Truncated { record: "next", needed: 9, available: left }));
        }
        let head = self.bytes(at, "next", 9)?;
        let opcode = head[0];
        let body_len = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
        let record = record_name(opcode);
        if body_len > left - 9 {
            return Err(self.damage(at, DamageKind::Truncated { record, needed: body_len + 9, available: left }));
        }
        let body = self.bytes(at, record, body_len)?;
        self.pos = at + 9 + body_len;
        if let Err(e) = lengths::check(opcode, &body) {
            return Err(self.damage(at, DamageKind::BadRecord { record, detail: e.to_string() }));
        }
        let parsed = mcap::parse_record(opcode, &body);
        let rec = match parsed {
            Ok(r) => r,
            Err(e) => return Err(self.damage(at, DamageKind::BadRecord { record, detail: e.to_string() })),
        };
        match rec {
            Record::Footer(_) => {
                let (pos, rest) = (self.pos, self.len - self.pos);
                let magic = if rest == mcap::MAGIC.len() as u64 { self.bytes(pos, "end magic", rest).ok() } else { None };
                if magic.as_deref() != Some(mcap::MAGIC) {
                    let kind = DamageKind::Truncated { record: "end magic", needed: mcap::MAGIC.len() as u64, available: rest };
                    return Err(self.damage(pos, kind));
                }
                self.done = true;
            }
            Record::Channel(c) => {
                self.topics.insert(c.id, (c.topic, c.message_encoding));
            }
            Record::Metadata(m) if m.name == schema::METADATA_NAME => self.meta = RecordingMeta::from_map(&m.metadata),
            Record::Message { header, data } => self.pending.push_back(Pending { offset: at, channel: header.channel_id, data: data.into_owned() }),
            Record::Chunk { header, data } => self.read_chunk(at, header, &data)?,
            _ => {}
        }
        Ok(())
    }

    /// The chunk's records, decompressed and CRC-checked by the `mcap`
    /// crate; its messages are queued only once the whole chunk checked out.
    fn read_chunk(&mut self, at: u64, header: mcap::records::ChunkHeader, data: &[u8]) -> Result<(), Damage> {
        let bad = |detail: String| DamageKind::BadRecord { record: "chunk", detail };
        if header.uncompressed_size > MAX_CHUNK_BYTES {
            let detail = format!("{} bytes uncompressed, more than the {MAX_CHUNK_BYTES} a chunk may hold", header.uncompressed_size);
            return Err(self.damage(at, bad(detail)));
        }
        if header.compression.is_empty() {
            if let Err(e) = lengths::check_records(data) {
                return Err(self.damage(at, bad(format!("in its records: {e}"))));
            }
        }
        let reader = match mcap::read::ChunkReader::new(header, data) {
            Ok(r) => r,
            Err(e) => return Err(self.chunk_damage(at, e)),
        };
        let mut messages = Vec::new();
        for rec in reader {
            match rec {
                Ok(Record::Channel(c)) => {
                    self.topics.insert(c.id, (c.topic, c.message_encoding));
                }
                Ok(Record::Message { header, data }) => messages.push(Pending { offset: at, channel: header.channel_id, data: data.into_owned() }),
                Ok(_) => {}
                Err(e) => return Err(self.chunk_damage(at, e)),
            }
        }
        self.pending.extend(messages);
        Ok(())
    }

    fn chunk_damage(&mut self, at: u64, e: mcap::McapError) -> Damage {
        let kind = match e {
            mcap::McapError::BadChunkCrc { saved, calculated } => DamageKind::ChunkCrc { saved, calculated },
            mcap::McapError::UnsupportedCompression(c) => {
                DamageKind::BadRecord { record: "chunk", detail: format!("compression `{c}` (readable: none, zstd)") }
            }
            e => DamageKind::BadRecord { record: "chunk", detail: e.to_string() },
        };
        self.damage(at, kind)
    }

    /// Decodes one message into the frame being assembled; returns the frame once complete.
    fn take(&mut self, m: Pending) -> Result<Option<RecordedFrame>, Damage> {
        let index = self.messages;
        let topic = self.topics.get(&m.channel).cloned();
        let bad = |s: &mut Self, topic: &str, detail: String| s.damage(m.offset, DamageKind::BadPayload { message: index, topic: topic.to_string(), detail });
        let Some((topic, encoding)) = topic else {
            return Err(bad(self, "?", format!("unknown channel {}", m.channel)));
        };
        let json = |s: &mut Self| -> Result<(), String> {
            let e = |e: serde_json::Error| e.to_string();
            let p = &mut s.partial;
            match topic.as_str() {
                t if t == schema::STATE.topic => *p = Partial { state: Some(serde_json::from_slice(&m.data).map_err(e)?), ..Partial::default() },
                t if t == schema::STEERING.topic => p.steering = Some(serde_json::from_slice(&m.data).map_err(e)?),
                t if t == schema::GIST.topic && encoding == schema::Encoding::Protobuf.message_encoding() => {
                    p.gist = Some(crate::proto::decode_gist(&m.data).map_err(|e| e.to_string())?.1)
                }
                t if t == schema::GIST.topic => p.gist = Some(serde_json::from_slice::<GistMsg>(&m.data).map_err(e)?.gist),
                t if t == schema::IMAGE.topic => p.image = Some(if s.images { Some(decode_png(&image_png(&encoding, &m.data)?)?) } else { None }),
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

impl Iterator for FrameStream {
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
