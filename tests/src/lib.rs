//! Helpers shared by the end-to-end tests: locate the workspace's built
//! binaries (build them first: `cargo build --workspace --bins`), run the
//! supervisor, read its JSON report.

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};

/// Directory of the built binaries: `$CARGO_TARGET_DIR/debug` or the one
/// holding this test executable's parent.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let mut dir = exe.parent().expect("deps dir").to_path_buf();
    if dir.ends_with("deps") {
        dir.pop();
    }
    for b in ["supervisor", "sim-proc", "vision-proc", "learner-proc"] {
        assert!(dir.join(b).is_file(), "{} missing: run `cargo build --workspace --bins` first", dir.join(b).display());
    }
    dir
}

/// `supervisor drive <args> --json <tmp>`, spawned.
pub fn spawn_drive(args: &[&str], json: &std::path::Path) -> Child {
    Command::new(bin_dir().join("supervisor"))
        .arg("drive")
        .args(args)
        .arg("--json")
        .arg(json)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start supervisor")
}

/// Runs a drive to its end; returns the output and the parsed report (if written).
pub fn drive(args: &[&str]) -> (Output, Option<serde_json::Value>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let json = dir.path().join("report.json");
    let out = spawn_drive(args, &json).wait_with_output().expect("supervisor output");
    let report = std::fs::read_to_string(&json).ok().and_then(|t| serde_json::from_str(&t).ok());
    (out, report)
}

/// Files of a run's prefix in /dev/shm.
pub fn shm_files(run_id: &str) -> Vec<String> {
    let prefix = format!("qh{run_id}_");
    std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}
