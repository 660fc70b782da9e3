//! A second node in a run (beside the supervisor's) that subscribes to the
//! frames and features topics, so that a recorder or a replay can read what
//! sim and vision published for a frame, from shared memory.

use shm_schemas::{CameraFrame, Endpoint, Features, FrameInfo, Receiver, RunIdentity, Services};

use super::DatasetError;

/// The tap's subscriptions in the run (ports before the node).
pub struct Tap {
    frames: Receiver<CameraFrame>,
    features: Receiver<Features>,
    _endpoint: Endpoint,
}

impl Tap {
    pub fn open(run: &RunIdentity) -> Result<Self, DatasetError> {
        let endpoint = Endpoint::new(run, "supervisor-tap", shm_schemas::SCHEMA_VERSION)?;
        Ok(Self { frames: endpoint.receiver(&Services::FRAME)?, features: endpoint.receiver(&Services::FEATURES)?, _endpoint: endpoint })
    }

    /// Frame `id`'s pixels, simulated time and GIST features, dropping older ones.
    /// In lockstep both were published before the control that reports the frame.
    pub fn take(&self, id: u64) -> Result<Option<(CameraFrameCopy, Vec<f32>)>, DatasetError> {
        let rt = DatasetError::Tap;
        let mut frame = None;
        while let Some(r) = self.frames.receive().map_err(rt)? {
            if let Ok(f) = r {
                if f.header.frame_id == id {
                    frame = Some(CameraFrameCopy { pixels: f.pixels.to_vec(), sim_time_ns: f.header.sim_time_ns, info: f.info });
                }
            }
        }
        let mut gist = None;
        while let Some(r) = self.features.receive().map_err(rt)? {
            if let Ok(f) = r {
                if f.header.frame_id == id {
                    gist = Some(f.gist.to_vec());
                }
            }
        }
        Ok(frame.zip(gist))
    }
}

pub struct CameraFrameCopy {
    pub pixels: Vec<u8>,
    pub sim_time_ns: u64,
    pub info: FrameInfo,
}
