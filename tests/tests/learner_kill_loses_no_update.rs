//! A learner killed at many points of a lockstep run loses no training
//! update: with its write-ahead log (`--state-dir`), the model it saves at
//! the end equals, byte for byte (matrix, scale and counters), the model of
//! an uninterrupted run over the same frames.
//!
//! The strategy is the auto-pilot with tau 0 (every frame whose prediction
//! is not exactly the label trains; on a straight road both are 0): the
//! control applied never depends on the learner (a missed frame's fallback
//! is the auto-pilot's steering too), so both runs drive the same
//! trajectory and see the same frames. The kills: aborts injected at seeded
//! frames at each point of a frame's handling (features received / logged /
//! control published), plus a SIGKILL from outside at a seeded moment; 5 in
//! all, the restart budget of a stage per minute.

use std::time::Duration;

use e2e_tests::{assert_all_accounted, assert_no_shm_left, by_stage, Drive, Finished};

/// town1's first segment is straight up to frame 84: the auto-pilot steers (and the learner trains) from there.
const FRAMES: u64 = 140;
const FIRST_UPDATE: u64 = 84;
const SEED: u64 = 7;
const CONFIG: &str = "[model]\ntau = 0.0\n\n[strategy]\nkind = \"autopilot\"\n";

/// SplitMix64 draws from the seed.
struct Draws(u64);

impl Draws {
    fn next(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }
}

/// The running learner-proc child of the supervisor `sup`, if any.
fn learner_pid(sup: i32) -> Option<i32> {
    let tasks = std::fs::read_dir(format!("/proc/{sup}/task")).ok()?;
    tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("children")).ok())
        .flat_map(|c| c.split_whitespace().filter_map(|p| p.parse::<i32>().ok()).collect::<Vec<_>>())
        .find(|p| std::fs::read_to_string(format!("/proc/{p}/comm")).is_ok_and(|c| c.trim() == "learner-proc"))
}

fn run(dir: &std::path::Path, name: &str, extra: &[String], kill_after: Option<Duration>) -> (Finished, Vec<u8>) {
    let model = dir.join(format!("{name}.qhebb"));
    let config = dir.join("learner.toml");
    let mut args: Vec<String> = ["--mode", "lockstep", "--frames", &FRAMES.to_string()].map(String::from).to_vec();
    args.extend(["--learner-config".into(), config.display().to_string(), "--save-model".into(), model.display().to_string()]);
    args.extend(extra.iter().cloned());
    let drive = Drive::start(&args.iter().map(String::as_str).collect::<Vec<_>>());
    drive.pids(); // running
    if let Some(after) = kill_after {
        std::thread::sleep(after);
        // Mid-run on any machine; a learner being restarted may be missing.
        if let Some(pid) = learner_pid(drive.pid()) {
            // SAFETY: plain kill(2); the process may have died meanwhile.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
    let run = drive.finish();
    run.assert_success();
    let bytes = std::fs::read(&model).unwrap_or_else(|e| panic!("{}: {e}; {}", model.display(), run.stderr));
    (run, bytes)
}

#[test]
fn learner_kill_loses_no_update() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("learner.toml"), CONFIG).expect("config");
    let mut draws = Draws(SEED);
    // Four frames among the updates, one per 12, at points cycling through
    // received / logged / published; the outside kill mid-run (at ~10
    // frames/s before the updates; on a faster machine among them).
    let points = ["received", "logged", "published", "received"];
    let die_at: Vec<String> = points.iter().enumerate().map(|(i, p)| format!("{}@{p}", FIRST_UPDATE + 2 + 12 * i as u64 + draws.next(10))).collect();
    let kill_after = Duration::from_millis(7_000 + 100 * draws.next(20));
    let state = dir.path().join("state");
    let durable = [
        format!("--child-arg=learner=--state-dir={}", state.display()),
        "--child-arg=learner=--checkpoint-every=16".to_string(),
        format!("--child-arg=learner=--die-at={}", die_at.join(",")),
    ];
    eprintln!("die at {die_at:?}, SIGKILL after {kill_after:?}");
    let d = dir.path().to_path_buf();
    let reference = std::thread::spawn(move || run(&d, "reference", &[], None));
    let (killed, killed_model) = run(dir.path(), "killed", &durable, Some(kill_after));
    let (plain, reference_model) = reference.join().expect("reference run");

    for r in [plain.report(), killed.report()] {
        assert_all_accounted(r, FRAMES);
        assert_no_shm_left(r);
    }
    let r = killed.report();
    assert_eq!(by_stage(&plain.report().restarts, "learner"), 0);
    let restarts = by_stage(&r.restarts, "learner");
    assert!(restarts >= 4, "the injected deaths restart the learner: {:?}; {}", r.restarts, killed.stderr);
    eprintln!(
        "killed run: learner restarts {restarts}, misses {}, late controls {}, re-delivered {}: {}",
        r.misses, r.late_controls, r.redelivered, r.outcomes
    );
    assert!(r.redelivered >= 2, "a learner dead between features and control gets them again");
    assert_eq!(killed_model.len(), reference_model.len());
    let differ = killed_model.iter().zip(&reference_model).filter(|(a, b)| a != b).count();
    assert!(differ == 0, "{differ} bytes of the model differ from the uninterrupted run's");
    let trained = plain.report().trained_frames;
    eprintln!("uninterrupted run: {trained} of {FRAMES} frames trained; models equal");
    assert!(trained >= 40, "a model with updates to lose: {trained} trained");
}
