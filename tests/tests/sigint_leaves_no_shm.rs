//! SIGINT to the supervisor mid-run: children stopped in time, nothing of the
//! run left in /dev/shm. SIGHUP (a closed terminal) is the same as SIGTERM.

use std::time::Duration;

use e2e_tests::{assert_no_shm_left, shm_files, signal, Drive};

#[test]
fn sigint_leaves_no_shm() {
    interrupted_by(libc::SIGINT);
}

#[test]
fn sighup_stops_like_sigterm() {
    interrupted_by(libc::SIGHUP);
}

fn interrupted_by(sig: i32) {
    let drive = Drive::start(&["--mode", "realtime", "--frames", "100000"]);
    let run_id = drive.run_id();
    let pids = drive.pids();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(!shm_files(&run_id).is_empty(), "the run must be using shared memory");
    signal(drive.pid(), sig);
    let run = drive.finish();
    assert_eq!(run.status.code(), Some(130), "{}", run.stderr);
    let r = run.report();
    assert_eq!(r.run_id, run_id);
    assert!(r.interrupted);
    // The time the interrupted run lasted is counted (it ran 1.5 s at least).
    let wall = r.wall_s;
    assert!(wall >= 1.0, "wall_s {wall}: {}", run.stderr);
    assert!(r.frames_per_s > 0.0, "{r}");
    assert!(r.cleanup.killed_at_stop.is_empty(), "{}", run.stderr);
    assert_no_shm_left(r);
    for (stage, pid) in pids {
        // SAFETY: kill(pid, 0) only probes.
        let alive = unsafe { libc::kill(pid, 0) } == 0;
        assert!(!alive, "{stage} (pid {pid}) outlived the run");
    }
}
