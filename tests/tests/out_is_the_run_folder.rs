//! `--out DIR` is the folder of one run's own outputs, for every command
//! (docs/outputs.md):
//! - without it a command writes runs/NAME under the working directory
//!   (record: runs/record-TOWN with recording.mcap and record.json);
//! - a record folder is what replay takes, and the replay's result lands in
//!   its own folder (runs/replay-NAME/replay.json);
//! - a second run into a folder holding an earlier one of its kind is
//!   refused without --force, and the earlier one is left as it was;
//! - a folder holding run folders (somebody's runs/) is refused even with
//!   --force, before anything starts;
//! - a run refused for its input (a recording that is not there) leaves no
//!   folder behind.

use std::path::Path;
use std::process::{Command, Output};

use e2e_tests::bin_dir;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

#[test]
fn out_is_the_run_folder() {
    let dir = tempfile::tempdir().unwrap();
    let supervisor = |args: &[&str]| -> Output {
        let out = Command::new(bin_dir().join("supervisor")).current_dir(dir.path()).args(args).env("NO_COLOR", "1").output().unwrap();
        eprintln!("+ supervisor {}\n{}{}", args.join(" "), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        out
    };
    let record = ["--quiet", "record", "--town", "town1", "--segments", "0", "--max-frames-per-segment", "40"];
    assert!(supervisor(&record).status.success());
    let rec = dir.path().join("runs/record-town1");
    let mcap = rec.join("recording.mcap");
    let recorded = json(&rec.join("record.json"));
    let frames = recorded["frames"].as_u64().unwrap();
    assert!(frames > 0, "{recorded}");
    let bytes = std::fs::metadata(&mcap).unwrap().len();
    assert_eq!(recorded["bytes"].as_u64(), Some(bytes));

    let again = supervisor(&record);
    assert_eq!(again.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(stderr.contains("holds an earlier recording (its recording.mcap); pass --force"), "{stderr}");
    assert_eq!(std::fs::metadata(&mcap).unwrap().len(), bytes, "the earlier recording is untouched");

    assert!(supervisor(&["--quiet", "replay", "runs/record-town1"]).status.success());
    let replayed = json(&dir.path().join("runs/replay-record-town1/replay.json"));
    assert_eq!(replayed["frames"].as_u64(), Some(frames), "{replayed}");

    let missing = supervisor(&["replay", "nothing-here.mcap"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nothing-here.mcap"));
    assert!(!dir.path().join("runs/replay-nothing-here").exists(), "a refused replay left its folder");

    let parent = supervisor(&["profile", "--seconds", "1", "--force", "--out", "runs"]);
    assert_eq!(parent.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&parent.stderr);
    assert!(stderr.contains("holds other runs' folders") && stderr.contains("not their parent"), "{stderr}");
    assert!(!dir.path().join("runs/profile.json").exists() && !dir.path().join("runs/.lock").exists());
}
