//! The feature coding range online runs use unless their configuration
//! says otherwise (thesis 4.2.1): `config/feature-range.toml`, written by
//! `supervisor tune` and embedded at build time (cargo rebuilds when it
//! changes); `QHEBB_FEATURE_RANGE=FILE` overrides it at run time.

use std::path::Path;

use qhebb::channel::ChannelCoder;
use qhebb::input::FeatureRange;
use serde::{Deserialize, Serialize};

/// The committed file, relative to the repository root.
pub const REPO_PATH: &str = "config/feature-range.toml";
/// Environment variable naming a file that replaces the committed one.
pub const OVERRIDE_ENV: &str = "QHEBB_FEATURE_RANGE";

const EMBEDDED: &str = include_str!("../../config/feature-range.toml");

/// The file's content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureRangeFile {
    pub feature_range: FeatureRange,
    /// Where the range came from (recording, rule, errors).
    #[serde(default)]
    pub source: String,
}

#[derive(Debug, thiserror::Error)]
pub enum FeatureRangeError {
    #[error("feature range file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("feature range file {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("feature range file: {0}")]
    Read(#[from] shm_schemas::input::ReadConfigError),
}

impl FeatureRangeFile {
    pub fn parse(text: &str, path: &str) -> Result<Self, FeatureRangeError> {
        let f: Self = toml::from_str(text).map_err(|e| FeatureRangeError::Parse { path: path.into(), message: e.to_string() })?;
        // Refuse a range the channel coder refuses now, not in learner-proc.
        let ranges = match &f.feature_range {
            FeatureRange::Shared(r) => std::slice::from_ref(r),
            FeatureRange::PerFeature(r) => r.as_slice(),
        };
        if ranges.is_empty() {
            return Err(FeatureRangeError::Parse { path: path.into(), message: "no range".into() });
        }
        for &[lo, hi] in ranges {
            ChannelCoder::new(7, lo, hi).map_err(|e| FeatureRangeError::Parse { path: path.into(), message: e.to_string() })?;
        }
        Ok(f)
    }

    pub fn load(path: &Path) -> Result<Self, FeatureRangeError> {
        let p = path.display().to_string();
        let text = shm_schemas::input::read_config(path)?;
        Self::parse(&text, &p)
    }

    /// The committed file as built into this binary.
    pub fn embedded() -> Result<Self, FeatureRangeError> {
        Self::parse(EMBEDDED, REPO_PATH)
    }

    /// Writes the file with a header saying what it is.
    pub fn write(&self, path: &Path) -> Result<(), FeatureRangeError> {
        let p = path.display().to_string();
        let body = toml::to_string(self).map_err(|e| FeatureRangeError::Parse { path: p.clone(), message: e.to_string() })?;
        let header = "# Coding range of the GIST features (thesis 4.2.1) that online runs use by\n\
                      # default. `supervisor tune` rewrites this file (docs/tuning.md); the build\n\
                      # embeds it, and QHEBB_FEATURE_RANGE=FILE overrides it at run time.\n";
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| FeatureRangeError::Io { path: p.clone(), source })?;
        }
        std::fs::write(path, format!("{header}{body}")).map_err(|source| FeatureRangeError::Io { path: p, source })
    }
}

/// Used only if the embedded file were unreadable (a unit test parses it).
const FALLBACK: FeatureRange = FeatureRange::Shared([0.0, 0.14]);

/// Refuses a `QHEBB_FEATURE_RANGE` that names no valid range file: the
/// supervisor calls it before any command, so [`default_range`] never falls
/// back in a run.
pub fn check_override() -> Result<(), FeatureRangeError> {
    match std::env::var_os(OVERRIDE_ENV) {
        Some(p) => FeatureRangeFile::load(Path::new(&p)).map(|_| ()),
        None => Ok(()),
    }
}

/// The default range: the file named by `QHEBB_FEATURE_RANGE` if set and
/// valid, else the embedded file. A bad override is logged here and
/// refused by [`check_override`] first.
pub fn default_range() -> FeatureRange {
    if let Some(p) = std::env::var_os(OVERRIDE_ENV) {
        match FeatureRangeFile::load(Path::new(&p)) {
            Ok(f) => return f.feature_range,
            Err(e) => tracing::error!("{OVERRIDE_ENV}: {e}; using the built-in {REPO_PATH}"),
        }
    }
    FeatureRangeFile::embedded().map(|f| f.feature_range).unwrap_or_else(|e| {
        tracing::error!("{e}");
        FALLBACK
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_file_parses_and_round_trips() {
        let f = FeatureRangeFile::embedded().unwrap();
        assert!(matches!(f.feature_range, FeatureRange::Shared([lo, hi]) if lo < hi));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.toml");
        let g = FeatureRangeFile { feature_range: FeatureRange::PerFeature(vec![[0.0, 0.1], [0.01, 0.2]]), source: "t".into() };
        g.write(&p).unwrap();
        assert_eq!(FeatureRangeFile::load(&p).unwrap(), g);
    }

    #[test]
    fn bad_files_are_refused() {
        assert!(FeatureRangeFile::parse("feature_range = [0.2, 0.1]", "x").is_err());
        assert!(FeatureRangeFile::parse("range = [0.0, 0.1]", "x").is_err());
        assert!(FeatureRangeFile::load(Path::new("/nonexistent/r.toml")).is_err());
    }
}
