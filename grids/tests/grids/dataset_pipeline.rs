//! A short drive recorded through the real pipeline, replayed through
//! vision and learner, and tuned on a small grid. Needs the workspace's
//! binaries: `cargo build --workspace --bins` first.

use std::path::PathBuf;

use grids::tune::grid::{Grid, GridSize, OrderKind};
use grids::tune::{ranked, tune, Phase, Shard, TuneError, TuneJob, TuneSpec, Tuned};
use lab::dataset::record::{record, RecordSpec};
use lab::dataset::replay::{replay, ReplaySpec};
use lab::dataset::{read, SIM_HZ};
use qhebb::learner::LearnerConfig;

/// Simulated frames of the drive (segment 0, cut short).
const SIMULATED: u64 = 48;

fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let dir = exe.parent().and_then(|d| d.parent()).expect("target dir").to_path_buf();
    for b in ["sim-proc", "vision-proc", "learner-proc", "replay-source", "record-node"] {
        assert!(dir.join(b).is_file(), "{} missing: run `cargo build --workspace --bins` first", dir.join(b).display());
    }
    dir
}

#[test]
fn record_replay_and_tune_a_short_drive() {
    let bins = bin_dir();
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("drive.mcap");

    // Record: two weathers, 10 Hz of the simulated 20 Hz.
    let mut spec = RecordSpec::new("town1", vec!["clear".into(), "wet".into()], 10.0, &data);
    spec.segments = Some(vec![0]);
    spec.max_frames_per_segment = SIMULATED;
    spec.bin_dir = Some(bins.clone());
    let summary = record(&spec).unwrap();
    let per_pass = SIMULATED / (u64::from(SIM_HZ) / 10);
    assert_eq!(summary.passes.len(), 2);
    for p in &summary.passes {
        assert_eq!(p.simulated_frames, SIMULATED, "{p:?}");
        assert_eq!(p.recorded_frames + p.skipped_frames, per_pass, "{p:?}");
    }
    // A frame whose deadline was missed (a loaded machine) is skipped, not recorded.
    let recorded: u64 = summary.passes.iter().map(|p| p.recorded_frames).sum();
    assert!(recorded >= 2 * per_pass - 2, "{summary:?}");
    let rec = read(&data, true).unwrap();
    assert!(rec.damage.is_none());
    assert_eq!(rec.frames.len() as u64, recorded);
    assert_eq!(rec.meta.weathers, vec!["clear", "wet"]);
    assert!(rec.frames.iter().enumerate().all(|(i, f)| f.index() == i as u64));
    assert!(rec.frames.iter().all(|f| f.gist.len() == 2048 && f.image.as_ref().is_some_and(|i| i.len() == shm_schemas::FRAME_BYTES)));
    // The weathers differ in the pixels, hence in the features.
    let wet = rec.frames.iter().find(|f| f.state.pass == 1).expect("a frame of the second pass");
    assert_ne!(rec.frames[0].gist, wet.gist);
    // Every 2nd simulated frame: 0.1 s of simulated time apart within a pass.
    let dt = rec.frames[2].state.sim_time_ns - rec.frames[1].state.sim_time_ns;
    assert!(dt % 100_000_000 < 1_000 || dt % 100_000_000 > 99_999_000, "{dt}");

    // Replay: every frame through vision and learner; vision reproduces the features.
    let work = dir.path().join("replay");
    let r = replay(&ReplaySpec { data: data.clone(), learner: LearnerConfig::default(), model: None, bin_dir: Some(bins), out: work }).unwrap();
    assert_eq!(r.frames, recorded);
    assert_eq!(r.controlled + r.misses, r.frames);
    assert_eq!(r.errors.n as u64, r.controlled);
    assert!(r.errors.mae.is_some());
    // Every controlled frame's features were published before its control.
    assert!(r.gist_compared >= r.controlled && r.gist_compared > 0, "{r:?}");
    assert!(r.gist_max_abs_diff < 1e-6, "replayed GIST differs by {}", r.gist_max_abs_diff);

    // Tune on the small grid, chronological 75/25 split; the range goes to a file.
    let out = dir.path().join("tune");
    let range_file = dir.path().join("feature-range.toml");
    let job = TuneJob {
        data: vec![data],
        test: vec![],
        train_fraction: 0.75,
        spec: TuneSpec {
            grid: Grid::new(GridSize::Small),
            tau: 0.01,
            steer_range: [-0.2, 0.2],
            seed: 3,
            threads: 2,
            range: Default::default(),
            progress: false,
            shard: None,
        },
        top: 5,
        plots: 1,
        out: out.clone(),
        range_file: Some(range_file.clone()),
        phase: Phase::Whole,
    };
    let report = whole(tune(&job).unwrap());
    assert_eq!(report.results.len(), Grid::new(GridSize::Small).len());
    assert_eq!((report.train_frames + report.test_frames) as u64, recorded);
    let best = ranked(&report.results, OrderKind::Random);
    assert!(best.windows(2).all(|w| w[0].key() <= w[1].key()));
    assert_eq!(report.range_comparison.len(), 3);
    let written = lab::feature_range::FeatureRangeFile::load(&range_file).unwrap();
    assert_eq!(written.feature_range, qhebb::input::FeatureRange::Shared(report.range.shared));
    for f in ["tune.json", "tune.md", "top1-random.png", "top1-chronological.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let md = std::fs::read_to_string(out.join("tune.md")).unwrap();
    assert!(md.contains("thesis table 5.3") && md.contains("thesis table 5.4"), "{md}");
    // Same seed, same grid: the same results, whatever the thread scheduling.
    let again = whole(tune(&TuneJob { out: dir.path().join("tune2"), range_file: None, ..job.clone() }).unwrap());
    let maes = |r: &grids::tune::report::TuneReport| r.results.iter().map(|x| x.errors.mae).collect::<Vec<_>>();
    assert_eq!(maes(&report), maes(&again));

    // The grid in 3 shards (as 3 tasks of a job array would run it), then
    // the collect step: the same tables as the whole run, line for line
    // (the wall time and thread count aside). A missing shard is named.
    let sharded = TuneJob { out: dir.path().join("tune-sharded"), range_file: None, ..job };
    let shard = |index| TuneJob { phase: Phase::Shard(Shard { index, count: 3 }), ..sharded.clone() };
    for index in [0, 2] {
        assert!(matches!(tune(&shard(index)).unwrap(), Tuned::Shard(p) if p.is_file()));
    }
    let collect = TuneJob { phase: Phase::Collect { shards: 3 }, ..sharded.clone() };
    match tune(&collect) {
        Err(TuneError::MissingShards { missing, .. }) => assert_eq!(missing, [1]),
        other => panic!("collect with shard 1 missing: {other:?}"),
    }
    tune(&shard(1)).unwrap();
    let collected = whole(tune(&collect).unwrap());
    assert_eq!(maes(&report), maes(&collected));
    let tables = |dir: &std::path::Path| {
        let md = std::fs::read_to_string(dir.join("tune.md")).unwrap();
        md.lines()
            .filter(|l| !l.is_empty() && !l.contains("wall") && !l.contains("threads") && !l.contains("range was written"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(tables(&out), tables(&sharded.out));
}

fn whole(t: Tuned) -> grids::tune::report::TuneReport {
    match t {
        Tuned::Report(r) => *r,
        Tuned::Shard(p) => panic!("a whole run wrote only a shard: {}", p.display()),
    }
}
