//! A real `supervisor profile` writes a `trace.json` whose slices all nest
//! in their parents on their track (what Perfetto's importer checks), with
//! a span of every stage in it.

use std::collections::BTreeMap;
use std::process::Command;

use e2e_tests::bin_dir;
use serde_json::Value;

/// A complete event on its track: start, end (µs), name, frame.
type Slice = (u64, u64, String, u64);

/// `(name, frame)` of the complete events that stick out of the slice they
/// overlap on their track: the same rule as `lab::profile::misnested`,
/// written again here so that the test does not trust the code it checks.
fn misnested(trace: &Value) -> Vec<(String, u64)> {
    let mut tracks: BTreeMap<(u64, u64), Vec<Slice>> = BTreeMap::new();
    for e in trace["traceEvents"].as_array().expect("traceEvents").iter().filter(|e| e["ph"] == "X") {
        let ts = e["ts"].as_u64().unwrap_or_else(|| panic!("ts not whole microseconds: {e}"));
        let dur = e["dur"].as_u64().unwrap_or_else(|| panic!("dur not whole microseconds: {e}"));
        let key = (e["pid"].as_u64().expect("pid"), e["tid"].as_u64().expect("tid"));
        tracks.entry(key).or_default().push((ts, ts + dur, e["name"].as_str().expect("name").into(), e["args"]["frame"].as_u64().expect("frame")));
    }
    let mut bad = Vec::new();
    for slices in tracks.values_mut() {
        slices.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));
        let mut open: Vec<u64> = Vec::new();
        for (start, end, name, frame) in slices.iter() {
            while open.last().is_some_and(|&e| e <= *start) {
                open.pop();
            }
            if open.last().is_some_and(|&e| *end > e) {
                bad.push((name.clone(), *frame));
            } else {
                open.push(*end);
            }
        }
    }
    bad
}

#[test]
fn profile_trace_nests() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(bin_dir().join("supervisor"))
        .args(["profile", "--seconds", "8", "--period-ms", "300", "--out"])
        .arg(dir.path())
        .output()
        .expect("run supervisor profile");
    assert!(out.status.success(), "profile failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let trace: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("trace.json")).unwrap()).unwrap();
    let names: Vec<&str> = trace["traceEvents"].as_array().unwrap().iter().filter_map(|e| e["name"].as_str()).collect();
    for span in ["cycle", "sim", "render", "vision", "gist", "learner", "predict", "hop_frame"] {
        assert!(names.contains(&span), "no {span} slice in the trace");
    }
    let bad = misnested(&trace);
    assert!(bad.is_empty(), "{} slices stick out of their parents, e.g. {:?}", bad.len(), &bad[..bad.len().min(5)]);
}
