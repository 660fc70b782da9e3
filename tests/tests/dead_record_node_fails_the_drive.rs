//! A record node killed in the middle of a lockstep drive fails the drive
//! with `RecorderExited` (its recording would miss frames) instead of
//! hanging or going on without it, and the lab's record says the file was
//! not finished. Needs the workspace's binaries (`cargo build --workspace --bins`).

use lab::dataset::node::NodeRecording;
use lab::dataset::DatasetError;
use runtime::{Flow, FrameRecord, Mode, Pipeline, RunSpec, SuperviseError};

#[test]
fn dead_record_node_fails_the_drive() {
    let dir = tempfile::tempdir().unwrap();
    let node = NodeRecording {
        out: dir.path().join("recording.mcap"),
        town: "town1".into(),
        weathers: vec!["clear".into()],
        pass: 0,
        first_index: 0,
        stride: 1,
        first_segment: None,
        person: false,
        start_unix_ns: 0,
        zstd: false,
    };
    let mut run = RunSpec { mode: Mode::Lockstep, town: "town1".into(), strategy: "autopilot".into(), ..RunSpec::default() };
    run.recorder = Some(node.spec());
    let mut pipeline = Pipeline::start(run).unwrap();
    let pid = pipeline.recorder_pid().expect("the run records") as i32;
    let mut frames = 0u64;
    let driven = pipeline.drive(400, &mut |_: &FrameRecord| {
        frames += 1;
        if frames == 10 {
            // SAFETY: kill only sends a signal to the record node this test started.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
        Flow::Continue
    });
    pipeline.finish();
    assert!(matches!(driven, Err(SuperviseError::RecorderExited { .. })), "{driven:?}");
    assert!((10..400).contains(&frames), "the drive stopped soon after the kill: {frames} frames");
    assert!(matches!(node.report(), Err(DatasetError::RecorderFailed { .. })));
}
