//! 200 frames in lockstep: every frame id has an outcome, all controlled, 0 misses, nothing left in /dev/shm.

#[test]
fn lockstep_accounts_for_every_frame() {
    let (out, report) = e2e_tests::drive(&["--mode", "lockstep", "--frames", "200"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "supervisor failed: {stderr}");
    let r = report.expect("report written");
    assert_eq!(r["frames_accounted"], 200);
    assert_eq!(r["controlled"], 200);
    assert_eq!(r["misses"], 0);
    let outcomes = r["outcomes"].as_str().unwrap();
    assert_eq!(outcomes.len(), 200);
    assert!(outcomes.chars().all(|c| c == 'c'), "{outcomes}");
    assert_eq!(r["latency_us"]["cycle"]["count"], 200);
    let run_id = r["run_id"].as_str().unwrap();
    assert!(e2e_tests::shm_files(run_id).is_empty());
    assert_eq!(r["cleanup"]["root_removed"], true);
}
