//! A supervisor stopped and continued (SIGSTOP/SIGCONT, what Ctrl-Z and `fg`
//! do) kills no healthy stage: the answers that waited unread while it was
//! stopped are not a hang. The stop is longer than the hang timeout.

use std::time::Duration;

use e2e_tests::{assert_no_shm_left, signal, Drive};

#[test]
fn stopped_supervisor_kills_nothing() {
    let drive = Drive::start(&["--hang-ms", "1000", "--frames", "100000"]);
    drive.wait_containing("running pids");
    std::thread::sleep(Duration::from_millis(1000));
    signal(drive.pid(), libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(3000));
    signal(drive.pid(), libc::SIGCONT);
    std::thread::sleep(Duration::from_millis(2000));
    signal(drive.pid(), libc::SIGINT);
    let run = drive.finish();
    assert_eq!(run.status.code(), Some(130), "{}", run.stderr);
    let r = run.report();
    assert!(r.hang_kills.values().all(|&k| k == 0), "hang kills {:?}:\n{}", r.hang_kills, run.stderr);
    assert!(r.restarts.values().all(|&k| k == 0), "restarts {:?}:\n{}", r.restarts, run.stderr);
    assert!(r.controlled > 0, "{r}");
    assert!(run.stderr.contains("the supervisor did not run"), "{}", run.stderr);
    assert_no_shm_left(r);
}

/// A whole lockstep run stopped (every process, as a pause of the machine's
/// experiments does) for longer than the frame deadline, and continued with
/// the supervisor first: the frame in flight is not a miss, since lockstep
/// waits for the stages and nobody ran. (It was: the fallback steered it.)
#[test]
fn paused_lockstep_run_misses_nothing() {
    let drive = Drive::start(&["--mode", "lockstep", "--deadline-ms", "700", "--hang-ms", "1000", "--frames", "100000"]);
    let stages: Vec<i32> = drive.pids().into_values().collect();
    std::thread::sleep(Duration::from_millis(1000));
    for &p in &stages {
        signal(p, libc::SIGSTOP);
    }
    signal(drive.pid(), libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(2000));
    signal(drive.pid(), libc::SIGCONT);
    std::thread::sleep(Duration::from_millis(300));
    for &p in &stages {
        signal(p, libc::SIGCONT);
    }
    std::thread::sleep(Duration::from_millis(1500));
    signal(drive.pid(), libc::SIGINT);
    let run = drive.finish();
    assert_eq!(run.status.code(), Some(130), "{}", run.stderr);
    let r = run.report();
    assert_eq!(r.misses, 0, "misses {:?}:\n{}", r.miss_events, run.stderr);
    assert!(r.hang_kills.values().all(|&k| k == 0), "hang kills {:?}:\n{}", r.hang_kills, run.stderr);
    assert!(r.controlled > 0, "{r}");
    assert!(run.stderr.contains("the supervisor did not run"), "{}", run.stderr);
    assert_no_shm_left(r);
}
