//! A real `supervisor profile` writes a `trace.json` whose slices all nest
//! in their parents on their track (what Perfetto's importer checks), with
//! a span of every stage in it.

use std::process::Command;

use e2e_tests::{bin_dir, misnested};
use serde_json::Value;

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
