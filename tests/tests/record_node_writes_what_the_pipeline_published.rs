//! The record node's recording of a drive holds, message for message and
//! byte for byte, what a recorder inside the supervisor makes of the frames
//! and features the pipeline published: a second subscriber in this test
//! takes them from shared memory as the run goes (the in-process tap the
//! node replaced), chooses the frames as a drive does (every 2nd from the
//! start of the first segment asked for) and writes them with the same
//! writer. Needs the workspace's binaries (`cargo build --workspace --bins`).

use std::path::Path;

use lab::dataset::node::NodeRecording;
use lab::dataset::{RecordedFrame, RecordingMeta, RecordingWriter};
use lab::experiment::drive::{drive_segments, Sample};
use runtime::{Mode, Pipeline, RunSpec};
use shm_schemas::{CameraFrame, Endpoint, Features, Receiver, Services};

const STRIDE: u32 = 2;

/// Frames and features of the run, as a subscriber reads them.
struct Tap {
    frames: Receiver<CameraFrame>,
    features: Receiver<Features>,
    _endpoint: Endpoint,
}

impl Tap {
    /// Frame `id` with its features, when both were published.
    fn take(&self, id: u64, index: u64) -> Option<RecordedFrame> {
        let mut frame = None;
        while let Some(Ok(f)) = self.frames.receive().unwrap() {
            if f.header.frame_id == id {
                frame = Some((f.pixels.to_vec(), f.header.sim_time_ns, f.info));
            }
        }
        let mut gist = None;
        while let Some(Ok(f)) = self.features.receive().unwrap() {
            if f.header.frame_id == id {
                gist = Some(f.gist.to_vec());
            }
        }
        let ((pixels, sim_time_ns, info), gist) = frame.zip(gist)?;
        // The weather asked for, by name (the node names the frame's code).
        Some(RecordedFrame::new(index, 0, "wet", sim_time_ns, &info, pixels, gist))
    }
}

/// Every message: (topic, sequence, log time, publish time, payload).
fn messages(path: &Path) -> Vec<(String, u32, u64, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.channel.topic.clone(), m.sequence, m.log_time, m.publish_time, m.data.into_owned())
        })
        .collect()
}

#[test]
fn record_node_writes_what_the_pipeline_published() {
    let dir = tempfile::tempdir().unwrap();
    let meta = RecordingMeta {
        town: "town1".into(),
        weathers: vec!["wet".into()],
        stride: STRIDE,
        schema_version: shm_schemas::SCHEMA_VERSION,
        start_unix_ns: 1_700_000_000_000_000_000,
    };
    let node = NodeRecording {
        out: dir.path().join("node.mcap"),
        town: meta.town.clone(),
        weathers: meta.weathers.clone(),
        pass: 0,
        first_index: 0,
        stride: STRIDE,
        first_segment: Some(1),
        person: false,
        start_unix_ns: meta.start_unix_ns,
        zstd: false,
    };
    let mut run = RunSpec { mode: Mode::Lockstep, town: meta.town.clone(), strategy: "autopilot".into(), ..RunSpec::default() };
    run.child_args.insert(shm_schemas::Stage::Sim, vec!["--weather=wet".into()]);
    run.recorder = Some(node.spec());
    let mut pipeline = Pipeline::start(run).unwrap();
    let endpoint = Endpoint::new(pipeline.run(), "test-tap", shm_schemas::SCHEMA_VERSION).unwrap();
    let tap = Tap { frames: endpoint.receiver(&Services::FRAME).unwrap(), features: endpoint.receiver(&Services::FEATURES).unwrap(), _endpoint: endpoint };

    // The reference: the frames the supervisor's tap sees, chosen as a drive chooses them.
    let reference = dir.path().join("tap.mcap");
    let mut writer = RecordingWriter::create(&reference, &meta).unwrap();
    let (mut simulated, mut index, mut skipped) = (0u64, 0u64, 0u64);
    let mut on_frame = |s: &Sample| {
        let due = simulated.is_multiple_of(u64::from(STRIDE));
        simulated += 1;
        match tap.take(s.frame_id, index) {
            Some(f) if due => {
                writer.write(&f, None).unwrap();
                index += 1;
            }
            None if due => skipped += 1,
            _ => {}
        }
    };
    // Segment 1 asked for: the pipeline's first frame (segment 0's start) is not the drive's.
    drive_segments(&mut pipeline, "town1", &[1, 2], 1, 24, &mut on_frame).unwrap();
    drop(tap);
    pipeline.finish();
    let written = writer.finish().unwrap();
    let report = node.report().expect("the node's report: its file is complete");

    assert_eq!(simulated, 48);
    assert_eq!(skipped, 0, "no deadline is missed in lockstep here");
    assert_eq!((report.frames, report.skipped, report.next_index), (written, 0, written));
    assert_eq!(written, 24);
    let (ours, theirs) = (messages(&node.out), messages(&reference));
    assert_eq!(ours.len(), theirs.len());
    for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
        assert_eq!(a, b, "message {i} ({}) differs", a.0);
    }
    assert!(std::fs::read(&node.out).unwrap() == std::fs::read(&reference).unwrap(), "the files differ in bytes");
}
