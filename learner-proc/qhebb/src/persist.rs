//! Versioned binary model files: parameters, counters and the linkage
//! matrix, CRC32-checked, written atomically (temp file + rename).
//!
//! Layout (little-endian), docs/learning-impl.md:
//! `magic "QHEBBLM\0" | version u32 | k_out u32 | k_in u32 | features u32 |
//! gamma f64 | q f64 | tau f32 | steer_lo f32 | steer_hi f32 |
//! rule u8 (0 plain, 1 coherence) | kappa f64 |
//! frames_seen u64 | frames_trained u64 | frames_rejected u64 | scale f64 |
//! entries u64 | P (entries x f64, column-major) | crc32 u32 of all before`,
//! with `C^q = scale * P` (version 3; version 2 had no steering range,
//! version 1 stored `C = scale * M`).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::model::{ModelCounters, QHebbModel};
use crate::params::{ModelParams, ParamError, PredictionRule};

pub const MAGIC: [u8; 8] = *b"QHEBBLM\0";
pub const VERSION: u32 = 3;
/// Bytes before the matrix entries.
pub const HEADER: usize = 8 + 4 + 4 * 3 + 8 + 8 + 4 + 4 * 2 + 1 + 8 + 8 * 3 + 8 + 8;

/// Why a model file cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum PersistError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a qHebb model file (bad magic)")]
    Magic { path: PathBuf },
    #[error("{path}: model file version {found}, this build reads version {VERSION}")]
    Version { path: PathBuf, found: u32 },
    #[error("{path}: truncated: {got} bytes, the header announces {expected}")]
    Truncated { path: PathBuf, got: usize, expected: usize },
    #[error("{path}: {extra} bytes of trailing data after the model")]
    Trailing { path: PathBuf, extra: usize },
    #[error("{path}: checksum mismatch (stored {stored:08x}, computed {computed:08x}): the file is corrupt")]
    Checksum { path: PathBuf, stored: u32, computed: u32 },
    #[error("{path}: invalid parameters in file: {source}")]
    Params { path: PathBuf, source: ParamError },
    #[error("{path}: {what}")]
    Content { path: PathBuf, what: String },
}

/// Serialises the model into the file format.
pub fn to_bytes(model: &QHebbModel) -> Vec<u8> {
    let p = model.params();
    let c = model.counters();
    let (m, scale) = model.raw(); // P and its scale
    let mut b = Vec::with_capacity(HEADER + 8 * m.len() + 4);
    b.extend_from_slice(&MAGIC);
    b.extend_from_slice(&VERSION.to_le_bytes());
    for v in [p.k_out, p.k_in, p.features] {
        b.extend_from_slice(&(v as u32).to_le_bytes());
    }
    b.extend_from_slice(&p.gamma.to_le_bytes());
    b.extend_from_slice(&p.q.to_le_bytes());
    b.extend_from_slice(&p.tau.to_le_bytes());
    for v in p.steer_range {
        b.extend_from_slice(&v.to_le_bytes());
    }
    let (rule, kappa) = match p.prediction {
        PredictionRule::Plain => (0u8, 0.0f64),
        PredictionRule::Coherence { kappa } => (1u8, kappa),
    };
    b.push(rule);
    b.extend_from_slice(&kappa.to_le_bytes());
    for v in [c.frames_seen, c.frames_trained, c.frames_rejected] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&scale.to_le_bytes());
    b.extend_from_slice(&(m.len() as u64).to_le_bytes());
    for v in m {
        b.extend_from_slice(&v.to_le_bytes());
    }
    let crc = crc32fast::hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// Reads fixed-size little-endian fields in order.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        out.copy_from_slice(&self.b[self.at..self.at + N]);
        self.at += N;
        out
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
}

/// Parses a model file's bytes; `path` names the file in errors.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<QHebbModel, PersistError> {
    let path = || path.to_path_buf();
    if bytes.len() < 12 {
        if bytes.len() >= 8 && bytes[..8] != MAGIC {
            return Err(PersistError::Magic { path: path() });
        }
        return Err(PersistError::Truncated { path: path(), got: bytes.len(), expected: HEADER + 4 });
    }
    if bytes[..8] != MAGIC {
        return Err(PersistError::Magic { path: path() });
    }
    let mut r = Reader { b: bytes, at: 8 };
    let version = r.u32();
    if version != VERSION {
        return Err(PersistError::Version { path: path(), found: version });
    }
    if bytes.len() < HEADER + 4 {
        return Err(PersistError::Truncated { path: path(), got: bytes.len(), expected: HEADER + 4 });
    }
    let (k_out, k_in, features) = (r.u32() as usize, r.u32() as usize, r.u32() as usize);
    let (gamma, q, tau) = (r.f64(), r.f64(), r.f32());
    let steer_range = [r.f32(), r.f32()];
    let rule = r.take::<1>()[0];
    let kappa = r.f64();
    let counters = ModelCounters { frames_seen: r.u64(), frames_trained: r.u64(), frames_rejected: r.u64() };
    let scale = r.f64();
    let entries = r.u64();
    let expected = (entries as u128) * 8 + HEADER as u128 + 4;
    if (bytes.len() as u128) < expected {
        return Err(PersistError::Truncated { path: path(), got: bytes.len(), expected: expected.min(usize::MAX as u128) as usize });
    }
    let expected = expected as usize;
    if bytes.len() > expected {
        return Err(PersistError::Trailing { path: path(), extra: bytes.len() - expected });
    }
    let stored = u32::from_le_bytes(bytes[expected - 4..].try_into().expect("4 bytes"));
    let computed = crc32fast::hash(&bytes[..expected - 4]);
    if stored != computed {
        return Err(PersistError::Checksum { path: path(), stored, computed });
    }
    let prediction = match rule {
        0 => PredictionRule::Plain,
        1 => PredictionRule::Coherence { kappa },
        other => return Err(PersistError::Content { path: path(), what: format!("unknown prediction rule {other}") }),
    };
    let params = ModelParams { k_out, k_in, features, gamma, q, tau, prediction, steer_range };
    params.validate().map_err(|source| PersistError::Params { path: path(), source })?;
    if entries as usize != k_out * params.inputs() {
        return Err(PersistError::Content { path: path(), what: format!("{entries} matrix entries, the parameters need {}", k_out * params.inputs()) });
    }
    if !(scale.is_finite() && scale > 0.0) {
        return Err(PersistError::Content { path: path(), what: format!("matrix scale {scale} is not finite and > 0") });
    }
    let m: Vec<f64> = (0..entries as usize).map(|_| r.f64()).collect();
    if let Some(bad) = m.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(PersistError::Content { path: path(), what: format!("matrix entry {bad} is negative or not finite") });
    }
    QHebbModel::from_parts(params, m, scale, counters).map_err(|source| PersistError::Params { path: path(), source })
}

/// Writes the model atomically: a temp file beside `path`, synced, then renamed.
pub fn save(model: &QHebbModel, path: &Path) -> Result<(), PersistError> {
    let io = |source| PersistError::Io { path: path.to_path_buf(), source };
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(".tmp{}", std::process::id()));
    let tmp = path.with_file_name(name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&to_bytes(model))?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// The largest file a model of `params::MAX_ENTRIES` entries makes.
pub const MAX_FILE: u64 = HEADER as u64 + 8 * crate::params::MAX_ENTRIES as u64 + 4;

/// Reads and checks a model file. Only a regular file of at most
/// `MAX_FILE` bytes is read: `/dev/zero` or a huge file is refused instead
/// of filling the memory.
pub fn load(path: &Path) -> Result<QHebbModel, PersistError> {
    let io = |source| PersistError::Io { path: path.to_path_buf(), source };
    let content = |what: String| PersistError::Content { path: path.to_path_buf(), what };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(content("not a regular file".into()));
    }
    if meta.len() > MAX_FILE {
        return Err(content(format!("{} bytes, larger than any model ({MAX_FILE})", meta.len())));
    }
    let bytes = std::fs::read(path).map_err(io)?;
    from_bytes(&bytes, path)
}

impl QHebbModel {
    /// See [`save`].
    pub fn save(&self, path: &Path) -> Result<(), PersistError> {
        save(self, path)
    }

    /// See [`load`].
    pub fn load(path: &Path) -> Result<Self, PersistError> {
        load(path)
    }
}
