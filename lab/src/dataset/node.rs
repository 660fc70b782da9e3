//! The record node (`record-node`) as the lab starts it: its arguments
//! from what a drive records, and what it says it wrote.

use std::path::{Path, PathBuf};

use recording::NodeReport;
use runtime::RecorderSpec;

use super::DatasetError;

/// What one run of the record node writes.
#[derive(Debug, Clone)]
pub struct NodeRecording {
    /// The recording's file.
    pub out: PathBuf,
    pub town: String,
    /// All of the recording's weathers, in pass order.
    pub weathers: Vec<String>,
    /// This run's pass, and the recorded index of its first frame.
    pub pass: u32,
    pub first_index: u64,
    pub stride: u32,
    /// Frames before this segment's start are not recorded.
    pub first_segment: Option<u32>,
    /// A taught run: every controlled frame, with the person at the wheel,
    /// dropped rather than waited for when the writer is behind.
    pub person: bool,
    pub start_unix_ns: u64,
    pub zstd: bool,
}

impl NodeRecording {
    /// Where the node writes its report, beside the recording.
    pub fn summary_path(&self) -> PathBuf {
        hidden_beside(&self.out, "node.json")
    }

    /// The run's [`runtime::RunSpec::recorder`].
    pub fn spec(&self) -> RecorderSpec {
        let mut args = vec![
            format!("--out={}", self.out.display()),
            format!("--town={}", self.town),
            format!("--weathers={}", self.weathers.join(",")),
            format!("--pass={}", self.pass),
            format!("--first-index={}", self.first_index),
            format!("--stride={}", self.stride),
            format!("--start-unix-ns={}", self.start_unix_ns),
            format!("--summary={}", self.summary_path().display()),
        ];
        if let Some(s) = self.first_segment {
            args.push(format!("--first-segment={s}"));
        }
        if self.person {
            args.extend(["--person".into(), "--lossy".into()]);
        }
        if self.zstd {
            args.push("--zstd".into());
        }
        // An earlier run's report must not stand for this run's.
        let _ = std::fs::remove_file(self.summary_path());
        RecorderSpec { args }
    }

    /// What the node wrote, once the run is over: its report says the file
    /// is complete (a node that failed wrote none; its error is in the log).
    pub fn report(&self) -> Result<NodeReport, DatasetError> {
        let path = self.summary_path();
        let failed = || DatasetError::RecorderFailed { out: self.out.clone() };
        let text = std::fs::read(&path).map_err(|_| failed())?;
        let _ = std::fs::remove_file(&path);
        serde_json::from_slice(&text).map_err(|_| failed())
    }
}

/// A recording path beside `out` for pass `pass` of several.
pub fn part_path(out: &Path, pass: usize) -> PathBuf {
    hidden_beside(out, &format!("pass{pass}"))
}

/// `.NAME.SUFFIX` in `out`'s folder, NAME `out`'s file name.
fn hidden_beside(out: &Path, suffix: &str) -> PathBuf {
    let name = out.file_name().map_or("recording".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!(".{name}.{suffix}"))
}
