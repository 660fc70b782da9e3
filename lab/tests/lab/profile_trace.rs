//! The latency profile's Chrome trace nests, checked with the e2e tests'
//! rule rather than the profile's own code.

use std::collections::BTreeMap;

use lab::profile;
use serde_json::json;
use shm_schemas::{stamp, Header, Stage};

/// A control of frame `id` whose stamps follow the cycle's order, `step` ns apart.
fn in_order(id: u64, start: u64, step: u64) -> Header {
    use stamp::*;
    let order = [
        STEP_SENT,
        SIM_RECEIVED,
        PHYSICS_DONE,
        AUTOPILOT_DONE,
        FRAME_PUBLISHED,
        VISION_RECEIVED,
        GIST_DONE,
        FEATURES_PUBLISHED,
        LEARNER_RECEIVED,
        PREDICT_DONE,
        TRAIN_DONE,
        LOGGED,
        CONTROL_PUBLISHED,
        CONTROL_RECEIVED,
    ];
    let mut h = Header::new(1, shm_schemas::MessageKind::Control, 1, id);
    for (k, &i) in order.iter().enumerate() {
        h.stamps[i] = start + k as u64 * step;
    }
    h
}

/// Stamps that are not whole microseconds, spans that end on the same
/// stamp as their parent, and a late frame overlapping the next one: every
/// slice still nests, by the e2e tests' own rule (what Perfetto checks).
#[test]
fn every_slice_nests_in_its_parent() {
    let frames: Vec<Header> = (1..=49).map(|id| in_order(id, 1_000_777 + id * 50_000_333, 1_234_567)).collect();
    // Frame 50 came in late, its spans overlapping frame 49's.
    let late = in_order(50, 1_000_777 + 49 * 50_000_333 + 7_000_001, 3_456_789);
    let pids = BTreeMap::from([("vision".to_string(), 7), ("supervisor".to_string(), 1)]);
    let trace = profile::trace(&frames, &[(50, Stage::Vision)], &[late], &pids);
    assert!(e2e_tests::misnested(&trace).is_empty(), "{:?}", e2e_tests::misnested(&trace));
    // The check itself finds a slice that sticks out of its parent.
    let mut bad = trace.clone();
    let events = bad["traceEvents"].as_array_mut().unwrap();
    let gist = events.iter_mut().find(|e| e["name"] == "gist").unwrap();
    gist["dur"] = json!(gist["dur"].as_u64().unwrap() + 1_000_000);
    assert!(!e2e_tests::misnested(&bad).is_empty());
}
