//! A second learner-proc with the run's id and iceoryx2 root (any process
//! of the same user can start one) publishes controls during a lockstep
//! drive: every one of them is refused and counted, none is applied, and
//! the run trains exactly what a run without the impostor trains. Other
//! users cannot even open the run: its shared-memory files and its root
//! are private to the user while it runs.

use std::os::unix::fs::PermissionsExt;
use std::process::{Command, Stdio};

use e2e_tests::{assert_all_accounted, bin_dir, drive, shm_files, Drive};

const FRAMES: &str = "600";

#[test]
fn impostor_learner_refused() {
    let args = ["--mode", "lockstep", "--frames", FRAMES, "--strategy", "autopilot"];
    let clean = drive(&args);
    clean.assert_success();

    let run = Drive::start(&args);
    let line = run.wait_line("supervisor: run ");
    let words: Vec<&str> = line.split_whitespace().collect();
    let (id, root) = (words[2], words[6]);
    run.pids();
    let mode = |p: &str| std::fs::metadata(p).map(|m| m.permissions().mode() & 0o777).unwrap_or(0);
    let files = shm_files(id);
    assert!(files.iter().any(|f| f.ends_with(".global_mgmt")), "no node registry among {files:?}");
    for f in &files {
        let m = mode(&format!("/dev/shm/{f}"));
        assert_eq!(m & 0o077, 0, "/dev/shm/{f} is {m:o}: open to other users");
    }
    assert_eq!(mode(root) & 0o077, 0, "the run's root {root} is {:o}", mode(root));
    let mut impostor = Command::new(bin_dir().join("learner-proc"))
        .args(["serve", "--strategy", "noisy-uniform:0.9"])
        .env("QHEBB_RUN_ID", id)
        .env("QHEBB_IOX_ROOT", root)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the impostor");
    let run = run.finish();
    let _ = impostor.kill();
    let _ = impostor.wait();
    run.assert_success();
    let r = run.report();
    assert_all_accounted(r, FRAMES.parse().unwrap());
    assert!(r.impostor_controls > 0, "the impostor never published: {}", run.stderr);
    assert_eq!(r.late_controls, 0, "{r}");
    assert_eq!(r.trained_frames, clean.report().trained_frames, "the impostor's controls changed the run");
    assert!(run.stdout.contains("controls refused: not from the learner"), "{}", run.stdout);
}
