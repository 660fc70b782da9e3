//! A supervisor killed with SIGKILL: its children follow it (parent-death
//! signal), and the next run, started at once, sweeps what is left of it
//! (the node registry in /dev/shm and the root folder).

use std::path::Path;
use std::time::{Duration, Instant};

use e2e_tests::{drive, shm_files, signal, Drive};

#[test]
fn sigkill_swept_by_next_run() {
    let killed = Drive::start(&["--mode", "realtime", "--frames", "100000"]);
    let id = killed.run_id();
    let pids = killed.pids();
    std::thread::sleep(Duration::from_millis(1000));
    signal(killed.pid(), libc::SIGKILL);
    let gone = killed.finish();
    assert!(!gone.status.success());
    let deadline = Instant::now() + Duration::from_secs(10);
    for (stage, pid) in pids {
        // SAFETY: kill(pid, 0) only probes.
        while unsafe { libc::kill(pid, 0) } == 0 {
            assert!(Instant::now() < deadline, "{stage} (pid {pid}) outlived its supervisor");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let root = std::env::temp_dir().join(format!("qhebb-iox2-{id}"));
    let next = drive(&["--mode", "lockstep", "--frames", "5"]);
    next.assert_success();
    assert!(shm_files(&id).is_empty(), "left of the killed run: {:?}", shm_files(&id));
    assert!(!Path::new(&root).exists(), "{} is still there", root.display());
}
