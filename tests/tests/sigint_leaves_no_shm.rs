//! SIGINT to the supervisor mid-run: children stopped, nothing of the run left in /dev/shm.

use std::io::{BufRead, BufReader};

#[test]
fn sigint_leaves_no_shm() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let mut child = e2e_tests::spawn_drive(&["--mode", "realtime", "--frames", "100000"], &json);
    let stderr = child.stderr.take().unwrap();
    let mut run_id = None;
    for line in BufReader::new(stderr).lines() {
        let line = line.unwrap();
        if let Some(rest) = line.strip_prefix("supervisor: run ") {
            run_id = rest.split_whitespace().next().map(String::from);
        }
        if line.starts_with("supervisor: running") {
            break;
        }
    }
    let run_id = run_id.expect("run id line");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(!e2e_tests::shm_files(&run_id).is_empty(), "run must be using shared memory");
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(e2e_tests::shm_files(&run_id).is_empty(), "{:?}", e2e_tests::shm_files(&run_id));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(r["interrupted"], true);
    assert_eq!(r["cleanup"]["killed_at_stop"].as_array().unwrap().len(), 0);
}
