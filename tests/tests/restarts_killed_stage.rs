//! kill -9 of vision-proc, and separately of learner-proc, mid-run in lockstep:
//! the stage is restarted, the frames it lost are counted as misses (fallback
//! applied), and the run continues to its end with nothing left in /dev/shm.

use std::time::Duration;

use e2e_tests::{assert_all_accounted, assert_no_shm_left, by_stage, signal, Drive};

const FRAMES: u64 = 45;

fn restarts_killed(stage: &str) {
    let drive = Drive::start(&["--mode", "lockstep", "--frames", &FRAMES.to_string()]);
    let pid = drive.stage_pid(stage);
    // About 10 frames in at ~10 frames/s.
    std::thread::sleep(Duration::from_millis(1000));
    signal(pid, libc::SIGKILL);
    let run = drive.finish();
    run.assert_success();
    let r = run.report();
    assert_all_accounted(r, FRAMES);
    assert!(by_stage(&r.restarts, stage) >= 1, "{stage} not restarted: {:?}", r.restarts);
    for other in ["sim", "vision", "learner"].into_iter().filter(|s| *s != stage) {
        assert_eq!(by_stage(&r.restarts, other), 0, "{other} restarted: {:?}", r.restarts);
    }
    let o = r.outcomes.as_str();
    eprintln!("{stage} killed: restarts {:?}, misses {}: {o}", r.restarts, r.misses);
    // Every frame the dead stage cost is counted as a miss. A learner does
    // its work in ~0.2 ms, so it may be killed and back before the next
    // frame's features arrive: then no frame is lost and no miss is due.
    let misses = r.misses;
    assert_eq!(misses, o.matches('m').count() as u64, "misses and outcomes disagree: {o}");
    if stage == "vision" {
        assert!(misses > 0, "vision takes tens of ms a frame: its death must cost a frame: {o}");
    }
    if let Some(last_miss) = o.rfind('m') {
        assert!(o[..o.find('m').unwrap_or(0)].contains('c'), "the kill must land mid-run: {o}");
        assert!(o[last_miss..].contains('c'), "no control after the restart: {o}");
    }
    assert_no_shm_left(r);
}

#[test]
fn restarts_killed_vision() {
    restarts_killed("vision");
}

#[test]
fn restarts_killed_learner() {
    restarts_killed("learner");
}
