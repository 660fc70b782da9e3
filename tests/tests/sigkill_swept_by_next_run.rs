//! A supervisor killed with SIGKILL: its children follow it (parent-death
//! signal), and the next run, started at once, sweeps what is left of it
//! (the node registry in /dev/shm and the root folder).

use std::time::Duration;

use e2e_tests::{assert_run_swept, drive, signal, wait_gone, Drive};

#[test]
fn sigkill_swept_by_next_run() {
    let killed = Drive::start(&["--mode", "realtime", "--frames", "100000"]);
    let id = killed.run_id();
    let pids = killed.pids();
    std::thread::sleep(Duration::from_millis(1000));
    signal(killed.pid(), libc::SIGKILL);
    let gone = killed.finish();
    assert!(!gone.status.success());
    let children: Vec<i32> = pids.values().copied().collect();
    assert!(wait_gone(&children, Duration::from_secs(10)).is_some(), "children {pids:?} outlived their supervisor");
    let next = drive(&["--mode", "lockstep", "--frames", "5"]);
    next.assert_success();
    assert_run_swept(&id);
}
