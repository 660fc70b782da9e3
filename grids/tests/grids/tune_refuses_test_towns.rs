//! `supervisor tune` is a choice, so it never sees a test town
//! (docs/protocol.md): a recording of one, as training or as test data, is
//! refused before any configuration runs; validation towns are accepted.

use std::path::{Path, PathBuf};

use grids::tune::grid::{Grid, GridSize};
use grids::tune::{tune, Phase, TuneError, TuneJob, TuneSpec, Tuned};
use lab::dataset::schema::{StateMsg, SteeringMsg};
use lab::dataset::{RecordedFrame, RecordingMeta, RecordingWriter};

/// A small recording that claims to come from `town` (GIST and steering
/// only: tuning reads nothing else).
fn recording(dir: &Path, town: &str) -> PathBuf {
    let path = dir.join(format!("{}.mcap", town.replace(':', "-")));
    let meta = RecordingMeta {
        town: town.into(),
        weathers: vec!["clear".into()],
        stride: 2,
        schema_version: shm_schemas::SCHEMA_VERSION,
        start_unix_ns: 1_766_000_000_000_000_000,
    };
    let mut w = RecordingWriter::create(&path, &meta).unwrap();
    for i in 0..40u64 {
        let info = shm_schemas::FrameInfo { autopilot: (i as f32 * 0.37).sin() * 0.3, ..Default::default() };
        let frame = RecordedFrame {
            state: StateMsg::new(i, 0, "clear", i * 100_000_000, &info),
            steering: SteeringMsg { frame: i, autopilot: info.autopilot, applied: info.autopilot, applied_source: 0 },
            gist: (0..2048).map(|j| ((i * 2048 + j) as f32 * 0.001).sin().abs() * 0.1).collect(),
            // The writer stores every frame's image; tuning never reads it.
            image: Some(vec![(i % 251) as u8; shm_schemas::FRAME_BYTES]),
        };
        w.write(&frame, None).unwrap();
    }
    w.finish().unwrap();
    path
}

fn job(dir: &Path, data: PathBuf, test: PathBuf) -> TuneJob {
    TuneJob {
        data: vec![data],
        test: vec![test],
        train_fraction: 0.75,
        spec: TuneSpec {
            grid: Grid::new(GridSize::Small),
            tau: 0.01,
            steer_range: [-1.0, 1.0],
            seed: 3,
            threads: 2,
            range: Default::default(),
            progress: false,
            shard: None,
        },
        top: 3,
        plots: 0,
        out: dir.join("tune"),
        range_file: None,
        phase: Phase::Whole,
    }
}

#[test]
fn tune_refuses_a_test_town_recording_and_accepts_validation_towns() {
    let dir = tempfile::tempdir().unwrap();
    let train = recording(dir.path(), "town1");
    let validation = recording(dir.path(), "urban:101");
    for test_town in ["town2", "rural:401"] {
        let test = recording(dir.path(), test_town);
        for j in [job(dir.path(), train.clone(), test.clone()), job(dir.path(), test.clone(), validation.clone())] {
            match tune(&j) {
                Err(e @ TuneError::Protocol { .. }) => {
                    let text = e.to_string();
                    assert!(text.contains(test_town) && text.contains("validation towns"), "{text}");
                }
                other => panic!("{test_town}: {other:?}"),
            }
            assert!(!dir.path().join("tune").join("tune.md").exists(), "nothing is written for a refused job");
        }
    }
    let Tuned::Report(report) = tune(&job(dir.path(), train, validation)).unwrap() else { panic!("a whole run reports") };
    assert_eq!(report.results.len(), Grid::new(GridSize::Small).len());
}
