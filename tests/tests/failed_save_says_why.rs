//! A model that cannot be saved: the learner says why and goes on, the
//! supervisor reports that cause (once) and still writes the run's report.

use e2e_tests::{by_stage, drive};

#[test]
fn failed_save_says_why() {
    // A folder that does not exist (a read-only one would not stop root).
    let model = std::env::temp_dir().join(format!("qhebb-no-such-dir-{}", std::process::id())).join("m.qhebb");
    let run = drive(&["--mode", "lockstep", "--frames", "20", "--save-model", &model.display().to_string()]);
    assert_eq!(run.status.code(), Some(1), "{}", run.stderr);
    assert!(run.stderr.contains("did not save its model"), "{}", run.stderr);
    assert!(run.stderr.contains("No such file or directory"), "the learner's cause is reported: {}", run.stderr);
    assert!(!run.stderr.contains("within 10 s"), "the cause, not a timeout: {}", run.stderr);
    let r = run.report();
    assert_eq!(r.frames_accounted, 20, "{r}");
    assert_eq!(by_stage(&r.restarts, "learner"), 0, "a failed save is not fatal: {}", run.stderr);
    assert!(!model.exists());
}
