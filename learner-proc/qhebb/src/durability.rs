//! The learner loses nothing (docs/durability.md): every frame it processes
//! is appended to a write-ahead log *before* the control that acknowledges
//! it is published; every `checkpoint_every` frames the model (and what the
//! strategy has seen) is checkpointed by temp file + rename and the log is
//! emptied. A restarted learner loads the checkpoint and replays the log's
//! suffix: the matrix is then bit for bit that of an uninterrupted run,
//! because replaying the same updates in the same order repeats the same
//! arithmetic (the model has no other input, see `model.rs`).
//!
//! The strategy's state (RNG, driver mode, counters) is not serialised: it
//! is rebuilt by feeding the strategy the same `(autopilot, prediction)`
//! inputs again, kept in the checkpoint (13 bytes a frame).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::channel::{Decoded, SparseChannels};

use crate::learner::{ConfigError, FrameOutput, Learner, LearnerConfig};
use crate::model::QHebbModel;
use crate::persist::{self, PersistError};
use crate::strategy::DriverMode;

const WAL_MAGIC: [u8; 8] = *b"QHEBBWL\0";
const CKPT_MAGIC: [u8; 8] = *b"QHEBBCK\0";
const FORMAT: u32 = 1;
/// Magic, format, run id.
const WAL_HEADER: usize = 8 + 4 + 8;
/// Log file name in the state directory.
pub const WAL_FILE: &str = "learner.wal";
/// Checkpoint file name in the state directory.
pub const CHECKPOINT_FILE: &str = "learner.ckpt";

/// Why the learner's state cannot be logged or recovered.
#[derive(Debug, thiserror::Error)]
pub enum DurabilityError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {what}")]
    Format { path: PathBuf, what: String },
    #[error("{path}: belongs to run {found:x}, this is run {expected:x} (give every run its own state directory)")]
    ForeignRun { path: PathBuf, found: u64, expected: u64 },
    #[error("checkpoint model: {0}")]
    Model(#[from] PersistError),
    #[error("rebuilding the learner from the checkpoint: {0}")]
    Config(#[from] ConfigError),
}

/// What the learner did with a logged frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Training mode: the strategy decided, the model maybe trained.
    Training = 0,
    /// Test mode: predicted only.
    Frozen = 1,
    /// Refused (non-finite input); counted by the model, no control published.
    Rejected = 2,
}

/// One frame of the log.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub frame_id: u64,
    pub kind: Kind,
    pub autopilot: f32,
    /// What was published (`None` for a rejected frame).
    pub output: Option<FrameOutput>,
    /// The coded input the update applied (empty unless trained).
    pub update: Vec<SparseChannels>,
}

/// How a frame that arrives relates to the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seen {
    /// Not processed yet.
    New,
    /// The last logged frame: its control may never have gone out; publish this again.
    Logged(FrameOutput),
    /// Already processed (or refused): drop it.
    Old,
}

/// What recovery found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Recovery {
    /// Last frame in the checkpoint, if one was loaded.
    pub checkpoint_frame: Option<u64>,
    /// Log records replayed after it.
    pub replayed: u64,
    /// Bytes of a torn last record cut off (a kill during the append).
    pub torn_bytes: u64,
    /// Replayed strategy decisions that differed from the logged ones (must be 0).
    pub diverged: u64,
}

/// The write-ahead log and checkpoints of one learner, in its state directory.
pub struct Durable {
    dir: PathBuf,
    run_id: u64,
    wal: File,
    buf: Vec<u8>,
    last: Last,
    /// The strategy's inputs since the learner was built (replayed on recovery).
    history: Vec<(f32, Option<Decoded>)>,
    frozen: bool,
    since_checkpoint: u64,
    every: u64,
    pub recovery: Recovery,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DurabilityError + '_ {
    move |source| DurabilityError::Io { path: path.to_path_buf(), source }
}

fn prediction(out: &FrameOutput) -> Option<Decoded> {
    out.predicted.map(|value| Decoded { value, certainty: out.certainty })
}

fn put_prediction(b: &mut Vec<u8>, p: Option<Decoded>) {
    b.push(p.is_some() as u8);
    let d = p.unwrap_or(Decoded { value: 0.0, certainty: 0.0 });
    b.extend_from_slice(&d.value.to_le_bytes());
    b.extend_from_slice(&d.certainty.to_le_bytes());
}

/// `applied f32 | prediction (u8, f32, f32) | mode u8 | trained u8`.
fn put_output(b: &mut Vec<u8>, out: &FrameOutput) {
    b.extend_from_slice(&out.applied.to_le_bytes());
    put_prediction(b, prediction(out));
    b.push(DriverMode::code(out.mode));
    b.push(out.trained as u8);
}

/// Reads little-endian fields; `None` past the end.
struct Cursor<'a>(&'a [u8]);

impl Cursor<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.0.split_first_chunk::<N>()?;
        self.0 = rest;
        Some(*head)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|b| b[0])
    }
    fn u16(&mut self) -> Option<u16> {
        self.take().map(u16::from_le_bytes)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> Option<f32> {
        self.take().map(f32::from_le_bytes)
    }
    fn prediction(&mut self) -> Option<Option<Decoded>> {
        let has = self.u8()? != 0;
        let d = Decoded { value: self.f32()?, certainty: self.f32()? };
        Some(has.then_some(d))
    }
    fn output(&mut self) -> Option<FrameOutput> {
        let applied = self.f32()?;
        let p = self.prediction()?;
        let mode = DriverMode::from_code(self.u8()?)?;
        let trained = self.u8()? != 0;
        Some(FrameOutput { applied, predicted: p.map(|d| d.value), certainty: p.map_or(0.0, |d| d.certainty), trained, mode })
    }
}

impl Record {
    /// Body: `frame_id u64 | kind u8 | autopilot f32 | [applied f32 | prediction
    /// (u8, f32, f32) | mode u8 | trained u8] | [n u32 | n x (first u16, 3 x f32)]`.
    fn encode(&self, b: &mut Vec<u8>) {
        b.extend_from_slice(&self.frame_id.to_le_bytes());
        b.push(self.kind as u8);
        b.extend_from_slice(&self.autopilot.to_le_bytes());
        let Some(out) = &self.output else { return };
        put_output(b, out);
        if !out.trained {
            return;
        }
        b.extend_from_slice(&(self.update.len() as u32).to_le_bytes());
        for sc in &self.update {
            b.extend_from_slice(&(sc.first as u16).to_le_bytes());
            for v in sc.values {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
    }

    fn decode(body: &[u8]) -> Option<Record> {
        let mut c = Cursor(body);
        let frame_id = c.u64()?;
        let kind = [Kind::Training, Kind::Frozen, Kind::Rejected].get(c.u8()? as usize).copied()?;
        let autopilot = c.f32()?;
        let mut rec = Record { frame_id, kind, autopilot, output: None, update: Vec::new() };
        if kind == Kind::Rejected {
            return c.0.is_empty().then_some(rec);
        }
        let out = c.output()?;
        rec.output = Some(out);
        if out.trained {
            let n = c.u32()? as usize;
            rec.update.reserve(n);
            for _ in 0..n {
                let first = u32::from(c.u16()?);
                rec.update.push(SparseChannels { first, values: [c.f32()?, c.f32()?, c.f32()?] });
            }
        }
        c.0.is_empty().then_some(rec)
    }
}

/// The last logged frame and what was published for it.
type Last = Option<(u64, Option<FrameOutput>)>;

/// The checkpoint: `magic | format u32 | run_id u64 | has_last u8 | last u64 |
/// has_output u8 | [output] | frozen u8 | n u64 | n x (autopilot f32,
/// prediction) | model_len u64 | model file bytes (persist.rs) | crc32 of all before`.
struct Checkpoint {
    last: Last,
    frozen: bool,
    history: Vec<(f32, Option<Decoded>)>,
    model: QHebbModel,
}

fn encode_checkpoint(run_id: u64, last: Last, frozen: bool, history: &[(f32, Option<Decoded>)], model: &QHebbModel) -> Vec<u8> {
    let model = persist::to_bytes(model);
    let mut b = Vec::with_capacity(64 + 13 * history.len() + model.len());
    b.extend_from_slice(&CKPT_MAGIC);
    b.extend_from_slice(&FORMAT.to_le_bytes());
    b.extend_from_slice(&run_id.to_le_bytes());
    b.push(last.is_some() as u8);
    b.extend_from_slice(&last.map_or(0, |(id, _)| id).to_le_bytes());
    let out = last.and_then(|(_, o)| o);
    b.push(out.is_some() as u8);
    if let Some(out) = &out {
        put_output(&mut b, out);
    }
    b.push(frozen as u8);
    b.extend_from_slice(&(history.len() as u64).to_le_bytes());
    for (a, p) in history {
        b.extend_from_slice(&a.to_le_bytes());
        put_prediction(&mut b, *p);
    }
    b.extend_from_slice(&(model.len() as u64).to_le_bytes());
    b.extend_from_slice(&model);
    let crc = crc32fast::hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

fn decode_checkpoint(bytes: &[u8], path: &Path, run_id: u64) -> Result<Checkpoint, DurabilityError> {
    let bad = |what: &str| DurabilityError::Format { path: path.to_path_buf(), what: what.to_string() };
    let (body, crc) = bytes.split_last_chunk::<4>().ok_or_else(|| bad("truncated checkpoint"))?;
    if crc32fast::hash(body) != u32::from_le_bytes(*crc) {
        return Err(bad("checkpoint checksum mismatch"));
    }
    let mut c = Cursor(body);
    let short = || bad("truncated checkpoint");
    if c.take::<8>() != Some(CKPT_MAGIC) || c.u32() != Some(FORMAT) {
        return Err(bad("not a learner checkpoint of format 1"));
    }
    let found = c.u64().ok_or_else(short)?;
    if found != run_id {
        return Err(DurabilityError::ForeignRun { path: path.to_path_buf(), found, expected: run_id });
    }
    let has_last = c.u8().ok_or_else(short)? != 0;
    let last = c.u64().ok_or_else(short)?;
    let out = match c.u8().ok_or_else(short)? {
        0 => None,
        _ => Some(c.output().ok_or_else(short)?),
    };
    let frozen = c.u8().ok_or_else(short)? != 0;
    let n = c.u64().ok_or_else(short)?;
    let mut history = Vec::with_capacity(n.min(1 << 24) as usize);
    for _ in 0..n {
        history.push((c.f32().ok_or_else(short)?, c.prediction().ok_or_else(short)?));
    }
    let len = c.u64().ok_or_else(short)? as usize;
    if c.0.len() != len {
        return Err(bad("checkpoint model length does not match"));
    }
    let model = persist::from_bytes(c.0, path)?;
    Ok(Checkpoint { last: has_last.then_some((last, out)), frozen, history, model })
}

/// Writes `bytes` to `path` atomically (temp file beside it, synced, renamed).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DurabilityError> {
    let tmp = path.with_extension("tmp");
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io(path))
}

/// The log's records; a torn or corrupt tail (a kill during an append) ends
/// it and its length is returned as the second value.
fn read_wal(bytes: &[u8], path: &Path, run_id: u64) -> Result<(Vec<Record>, usize), DurabilityError> {
    let bad = |what: &str| DurabilityError::Format { path: path.to_path_buf(), what: what.to_string() };
    if bytes.len() < WAL_HEADER {
        return Ok((Vec::new(), bytes.len())); // killed while creating it
    }
    let mut c = Cursor(bytes);
    if c.take::<8>() != Some(WAL_MAGIC) || c.u32() != Some(FORMAT) {
        return Err(bad("not a learner write-ahead log of format 1"));
    }
    let found = c.u64().unwrap_or(0);
    if found != run_id {
        return Err(DurabilityError::ForeignRun { path: path.to_path_buf(), found, expected: run_id });
    }
    let mut out = Vec::new();
    let mut at = WAL_HEADER;
    while let Some(rec) = (|| {
        let mut c = Cursor(&bytes[at..]);
        let len = c.u32()? as usize;
        let crc = c.u32()?;
        let body = c.0.get(..len)?;
        (crc32fast::hash(body) == crc).then_some(())?;
        let rec = Record::decode(body)?;
        at += 8 + len;
        Some(rec)
    })() {
        out.push(rec);
    }
    Ok((out, bytes.len() - at))
}

impl Durable {
    /// Opens (or creates) the state in `dir` for run `run_id`. With a
    /// checkpoint, the learner is rebuilt from it with `config` (a `--model`
    /// given to the process is superseded: the checkpoint is later);
    /// otherwise `initial` is the starting point. The log's suffix is then
    /// replayed and a fresh checkpoint written.
    pub fn open(dir: &Path, run_id: u64, checkpoint_every: u64, config: &LearnerConfig, initial: Learner) -> Result<(Self, Learner), DurabilityError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let ckpt_path = dir.join(CHECKPOINT_FILE);
        let wal_path = dir.join(WAL_FILE);
        let mut recovery = Recovery::default();
        let (mut learner, mut history, mut last, mut frozen) = match std::fs::read(&ckpt_path) {
            Ok(bytes) => {
                let ck = decode_checkpoint(&bytes, &ckpt_path, run_id)?;
                let mut l = Learner::with_model(ck.model, config)?;
                if ck.frozen {
                    l.freeze();
                }
                for (a, p) in &ck.history {
                    l.replay_strategy(*a, *p);
                }
                recovery.checkpoint_frame = ck.last.map(|(id, _)| id);
                (l, ck.history, ck.last, ck.frozen)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let frozen = initial.is_frozen();
                (initial, Vec::new(), None, frozen)
            }
            Err(e) => return Err(io(&ckpt_path)(e)),
        };
        let bytes = match std::fs::read(&wal_path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(io(&wal_path)(e)),
        };
        let (records, torn) = read_wal(&bytes, &wal_path, run_id)?;
        recovery.torn_bytes = torn as u64;
        let from = last.map(|(id, _)| id);
        for rec in records.iter().filter(|r| from.is_none_or(|id| r.frame_id > id)) {
            recovery.diverged += u64::from(!replay(&mut learner, rec));
            if rec.kind == Kind::Training {
                if let Some(out) = &rec.output {
                    history.push((rec.autopilot, prediction(out)));
                }
            }
            frozen |= rec.kind == Kind::Frozen;
            last = Some((rec.frame_id, rec.output));
            recovery.replayed += 1;
        }
        let wal = OpenOptions::new().create(true).append(true).open(&wal_path).map_err(io(&wal_path))?;
        let mut d =
            Self { dir: dir.to_path_buf(), run_id, wal, buf: Vec::new(), last, history, frozen, since_checkpoint: 0, every: checkpoint_every.max(1), recovery };
        // Folds the replayed suffix (and any torn tail) into a checkpoint, and
        // gives the log its header.
        d.checkpoint(&learner)?;
        Ok((d, learner))
    }

    /// Whether the frame `frame_id` is new, the last logged one, or older.
    pub fn seen(&self, frame_id: u64) -> Seen {
        match self.last {
            None => Seen::New,
            Some((id, _)) if frame_id > id => Seen::New,
            Some((id, Some(out))) if id == frame_id => Seen::Logged(out),
            Some(_) => Seen::Old,
        }
    }

    /// Appends a processed frame; returns once the bytes are in the kernel
    /// (they survive the process: publish the control after this).
    pub fn log(&mut self, rec: &Record) -> Result<(), DurabilityError> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        buf.extend_from_slice(&[0; 8]);
        rec.encode(&mut buf);
        let len = (buf.len() - 8) as u32;
        let crc = crc32fast::hash(&buf[8..]);
        buf[..4].copy_from_slice(&len.to_le_bytes());
        buf[4..8].copy_from_slice(&crc.to_le_bytes());
        let written = self.wal.write_all(&buf);
        self.buf = buf;
        written.map_err(io(&self.dir.join(WAL_FILE)))?;
        if rec.kind == Kind::Training {
            if let Some(out) = &rec.output {
                self.history.push((rec.autopilot, prediction(out)));
            }
        }
        self.frozen |= rec.kind == Kind::Frozen;
        self.last = Some((rec.frame_id, rec.output));
        self.since_checkpoint += 1;
        Ok(())
    }

    /// Checkpoints when `checkpoint_every` frames were logged since the last one.
    pub fn maybe_checkpoint(&mut self, learner: &Learner) -> Result<(), DurabilityError> {
        if self.since_checkpoint >= self.every {
            self.checkpoint(learner)?;
        }
        Ok(())
    }

    /// The learner was rebuilt (model loaded or reset): what the strategy
    /// saw is forgotten and the new state checkpointed at once.
    pub fn rebuilt(&mut self, learner: &Learner) -> Result<(), DurabilityError> {
        self.history.clear();
        self.frozen = learner.is_frozen();
        self.checkpoint(learner)
    }

    /// Writes the checkpoint (atomically), then empties the log. A kill in
    /// between leaves log records the checkpoint already holds: recovery
    /// skips them by frame id.
    pub fn checkpoint(&mut self, learner: &Learner) -> Result<(), DurabilityError> {
        self.frozen |= learner.is_frozen();
        let bytes = encode_checkpoint(self.run_id, self.last, self.frozen, &self.history, learner.model());
        write_atomic(&self.dir.join(CHECKPOINT_FILE), &bytes)?;
        let path = self.dir.join(WAL_FILE);
        let mut header = Vec::with_capacity(WAL_HEADER);
        header.extend_from_slice(&WAL_MAGIC);
        header.extend_from_slice(&FORMAT.to_le_bytes());
        header.extend_from_slice(&self.run_id.to_le_bytes());
        self.wal.set_len(0).map_err(io(&path))?;
        self.wal.write_all(&header).map_err(io(&path))?;
        self.since_checkpoint = 0;
        Ok(())
    }
}

/// Applies one logged frame to the learner; false when the strategy, fed
/// the logged inputs again, decided otherwise than logged (non-determinism).
fn replay(learner: &mut Learner, rec: &Record) -> bool {
    match (rec.kind, &rec.output) {
        (Kind::Rejected, _) | (_, None) => {
            learner.model_mut().count_rejected();
            true
        }
        (Kind::Frozen, Some(_)) => {
            learner.freeze();
            learner.model_mut().count_seen();
            true
        }
        (Kind::Training, Some(out)) => {
            let logged = crate::strategy::Decision { applied: out.applied, train: out.trained, mode: out.mode };
            let same = learner
                .replay_logged(rec.autopilot, prediction(out), logged)
                .is_some_and(|d| d.train == out.trained && d.applied.to_bits() == out.applied.to_bits());
            if out.trained {
                // The logged input was checked when it was first applied.
                let r = learner.model_mut().train_decided(&rec.update, rec.autopilot, |_| true);
                return same && r.is_ok();
            }
            learner.model_mut().count_seen();
            same
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ModelParams;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const RUN: u64 = 0xabc;

    fn config() -> LearnerConfig {
        LearnerConfig {
            model: ModelParams { features: 16, tau: 0.01, ..ModelParams::default() },
            feature_range: crate::input::FeatureRange::default(),
            ..LearnerConfig::default()
        }
    }

    /// gamma 0.4: the lazy scale renormalises every ~135 updates.
    fn fast_forgetting() -> LearnerConfig {
        let mut c = config();
        c.model.gamma = 0.4;
        c.model.q = 3.0;
        c
    }

    fn frames(n: usize, seed: u64) -> Vec<(Vec<f32>, f32)> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| ((0..16).map(|_| rng.random::<f32>() * 0.3).collect(), rng.random::<f32>() * 2.0 - 1.0)).collect()
    }

    /// One frame as the node does it: step, log.
    fn process(learner: &mut Learner, d: &mut Durable, id: u64, (x, a): &(Vec<f32>, f32)) {
        let out = learner.step(x, *a).expect("finite input");
        let update = if out.trained { learner.last_coded().to_vec() } else { Vec::new() };
        d.log(&Record { frame_id: id, kind: Kind::Training, autopilot: *a, output: Some(out), update }).unwrap();
        d.maybe_checkpoint(learner).unwrap();
    }

    #[test]
    fn recovery_matches_an_uninterrupted_run_bit_for_bit() {
        recovery_matches(&config(), 300);
    }

    #[test]
    fn recovery_matches_across_renormalisations() {
        recovery_matches(&fast_forgetting(), 500);
    }

    fn recovery_matches(c: &LearnerConfig, n: usize) {
        let c = c.clone();
        let data = frames(n, 1);
        let mut reference = Learner::from_config(&c).unwrap();
        for (x, a) in &data {
            reference.step(x, *a).unwrap();
        }
        let dir = tempfile::tempdir().unwrap();
        let fresh = || Learner::from_config(&c).unwrap();
        let (mut d, mut l) = Durable::open(dir.path(), RUN, 64, &c, fresh()).unwrap();
        for (id, f) in data.iter().enumerate() {
            process(&mut l, &mut d, id as u64, f);
            if id % 37 == 11 {
                // "Killed": the process state is lost, only the files remain.
                drop((d, l));
                (d, l) = Durable::open(dir.path(), RUN, 64, &c, fresh()).unwrap();
                assert_eq!(d.recovery.diverged, 0);
                assert_eq!(d.seen(id as u64), Seen::Logged(d.last.unwrap().1.unwrap()));
                assert_eq!(d.seen(id as u64 + 1), Seen::New);
            }
        }
        assert!(reference.model().counters().frames_trained > n as u64 / 2);
        assert_eq!(persist::to_bytes(l.model()), persist::to_bytes(reference.model()));
        assert_eq!(l.strategy_counters(), reference.strategy_counters());
    }

    #[test]
    fn a_torn_tail_is_cut_and_the_rest_replayed() {
        let c = config();
        let data = frames(20, 2);
        let dir = tempfile::tempdir().unwrap();
        let (mut d, mut l) = Durable::open(dir.path(), RUN, 1000, &c, Learner::from_config(&c).unwrap()).unwrap();
        for (id, f) in data.iter().enumerate() {
            process(&mut l, &mut d, id as u64, f);
        }
        let wal = dir.path().join(WAL_FILE);
        let len = std::fs::metadata(&wal).unwrap().len();
        // The last append was cut short by a kill.
        OpenOptions::new().write(true).open(&wal).unwrap().set_len(len - 5).unwrap();
        let (d2, l2) = Durable::open(dir.path(), RUN, 1000, &c, Learner::from_config(&c).unwrap()).unwrap();
        assert_eq!(d2.recovery.replayed, 19);
        assert!(d2.recovery.torn_bytes > 0);
        assert_eq!(d2.seen(19), Seen::New, "the torn frame was never acknowledged: process it again");
        assert_eq!(l2.model().counters().frames_seen, 19);
    }

    #[test]
    fn another_runs_state_is_refused() {
        let c = config();
        let dir = tempfile::tempdir().unwrap();
        drop(Durable::open(dir.path(), RUN, 10, &c, Learner::from_config(&c).unwrap()).unwrap());
        let e = Durable::open(dir.path(), RUN + 1, 10, &c, Learner::from_config(&c).unwrap()).err().unwrap();
        assert!(matches!(e, DurabilityError::ForeignRun { .. }), "{e}");
    }
}
