//! 200 frames in lockstep: every frame id has an outcome, all controlled, 0 misses, nothing left in /dev/shm;
//! the report names the adapter the frames were rendered with.

use e2e_tests::{assert_all_accounted, assert_no_shm_left, drive};

#[test]
fn lockstep_accounts_for_every_frame() {
    let run = drive(&["--mode", "lockstep", "--frames", "200"]);
    run.assert_success();
    let r = run.report();
    assert_all_accounted(r, 200);
    assert_eq!(r.controlled, 200);
    assert_eq!(r.misses, 0);
    assert!(r.outcomes.as_str().chars().all(|c| c == 'c'), "{}", r.outcomes.as_str());
    assert_eq!(r.latency_us["cycle"].count, 200);
    let adapter = r.render_adapter.as_str();
    assert!(adapter.contains('(') && adapter.len() > 4, "render adapter {adapter:?}");
    assert_no_shm_left(r);
}
