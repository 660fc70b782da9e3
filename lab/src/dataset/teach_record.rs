//! The recording of a taught run (`supervisor teach --record`): every frame
//! the controls report, with its pixels and features from a tap on the run,
//! written by a thread beside the 20 Hz loop with the person at the wheel as
//! its own channel (datasets.md). A frame the writer cannot take in time is
//! dropped and counted, never waited for.

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

use shm_schemas::{driver, Control, RunIdentity};

use super::schema::PersonMsg;
use super::tap::Tap;
use super::{DatasetError, RecordedFrame, RecordingMeta, RecordingWriter};

/// Frames queued for the writer before new ones are dropped.
const QUEUE: usize = 64;

/// A recording in progress.
pub struct TeachRecorder {
    tap: Tap,
    tx: Option<crossbeam::channel::Sender<(RecordedFrame, PersonMsg)>>,
    writer: Option<JoinHandle<Result<u64, DatasetError>>>,
    index: u64,
    dropped: u64,
    path: PathBuf,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TeachRecording {
    pub path: PathBuf,
    pub frames: u64,
    /// Frames left out: no features in time, or the writer behind.
    pub dropped: u64,
}

impl TeachRecorder {
    /// Starts recording `run` (of `town`, first in `weather`) into `path`.
    pub fn start(run: &RunIdentity, town: &str, weather: &str, path: &Path) -> Result<Self, DatasetError> {
        let meta = RecordingMeta {
            town: town.to_string(),
            weathers: vec![weather.to_string()],
            stride: 1,
            schema_version: shm_schemas::SCHEMA_VERSION,
            start_unix_ns: RecordingMeta::now_unix_ns(),
        };
        let mut writer = RecordingWriter::create(path, &meta)?;
        let tap = Tap::open(run)?;
        let (tx, rx) = crossbeam::channel::bounded::<(RecordedFrame, PersonMsg)>(QUEUE);
        let handle = std::thread::Builder::new()
            .name("teach-record".into())
            .spawn(move || -> Result<u64, DatasetError> {
                for (frame, person) in rx {
                    writer.write(&frame, None)?;
                    writer.write_person(&person)?;
                }
                Ok(writer.finish()?)
            })
            .map_err(|source| DatasetError::Io { path: path.to_path_buf(), source })?;
        Ok(Self { tap, tx: Some(tx), writer: Some(handle), index: 0, dropped: 0, path: path.to_path_buf() })
    }

    /// Records the frame of control `c`.
    pub fn frame(&mut self, c: &Control) -> Result<(), DatasetError> {
        let Some((frame, gist)) = self.tap.take(c.header.frame_id)? else {
            self.dropped += 1;
            return Ok(());
        };
        let info = frame.info;
        let weather = sim::render::Weather::NAMES.get(info.weather as usize).copied().unwrap_or("clear");
        let index = self.index;
        let recorded = super::from_tap(index, 0, weather, frame, gist);
        let person = PersonMsg {
            frame: index,
            steer: info.hands.steer,
            touched: info.hands.touched != 0,
            driver: driver::name(info.hands.driver).into(),
            applied: c.applied,
            label: c.label,
            trained: c.trained != 0,
        };
        let Some(tx) = &self.tx else { return Ok(()) };
        match tx.try_send((recorded, person)) {
            Ok(()) => self.index += 1,
            Err(crossbeam::channel::TrySendError::Full(_)) => self.dropped += 1,
            // The writer stopped on an error: finish() reports it.
            Err(crossbeam::channel::TrySendError::Disconnected(_)) => self.dropped += 1,
        }
        Ok(())
    }

    /// Waits for the writer and closes the file.
    pub fn finish(mut self) -> Result<TeachRecording, DatasetError> {
        drop(self.tx.take());
        let frames = match self.writer.take().map(JoinHandle::join) {
            Some(Ok(r)) => r?,
            _ => return Err(DatasetError::WriterPanicked),
        };
        Ok(TeachRecording { path: self.path.clone(), frames, dropped: self.dropped })
    }
}
