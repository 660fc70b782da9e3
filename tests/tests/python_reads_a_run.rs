//! The Python example (`examples/python/read_run.py`: numpy, mcap and the
//! official `mcap-protobuf-support` from pip) reads a real run folder, its
//! exported model and a real recording, and gives the figures the Rust
//! tools give: the run's trained frames, the matrix's shape and non-zeros
//! (`learner-proc inspect`), the recording's frames per channel (`supervisor
//! record`), and the Foxglove messages decoded by the official decoder from
//! the descriptors the file carries: the camera, its calibration, the town
//! and the trail.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use e2e_tests::{bin_dir, SHORT_EXPERIMENT};

fn run(program: &Path, args: &[&str]) -> String {
    let out = Command::new(program).args(args).output().unwrap_or_else(|e| panic!("{}: {e}", program.display()));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{} {args:?} failed ({}):\n{stdout}\n{stderr}", program.display(), out.status);
    stdout.into_owned()
}

/// `key value...` lines as a map (the first word is the key).
fn figures(text: &str) -> BTreeMap<String, String> {
    text.lines().filter_map(|l| l.split_once(' ')).map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

#[test]
fn python_reads_a_run() {
    let bins = bin_dir();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("short.toml"), SHORT_EXPERIMENT).unwrap();
    let s = |p: &Path| p.display().to_string();
    let run_dir = d.join("py");
    run(&bins.join("supervisor"), &["run", "--config", &s(&d.join("short.toml")), "--out", &s(&run_dir), "--name", "py"]);
    let model = run_dir.join("model.qhebb");
    run(&bins.join("learner-proc"), &["export", &s(&model), "--npy", &s(&d.join("export"))]);
    let rec_dir = d.join("drive");
    let recorded =
        run(&bins.join("supervisor"), &["record", "--town", "town1", "--segments", "0", "--max-frames-per-segment", "30", "--out", &s(&rec_dir), "--quiet"]);

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/python/read_run.py");
    let out = Command::new("python3")
        .arg(&script)
        .args([&run_dir, &d.join("export"), &rec_dir])
        .output()
        .expect("python3 (with `pip install numpy mcap mcap-protobuf-support`, as .ci/setup does)");
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "read_run.py failed:\n{stdout}\n{stderr}");
    eprintln!("{stdout}");
    let py = figures(&stdout);

    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(py["trained_frames"], summary["trained_frames"].to_string());
    assert_eq!(py["run"], "py");
    let inspect = run(&bins.join("learner-proc"), &["inspect", &s(&model)]);
    let nonzeros = inspect.lines().find_map(|l| l.strip_prefix("non-zeros")).expect("non-zeros line").split_whitespace().next().unwrap();
    assert_eq!(py["linkage_nonzeros"], nonzeros, "{inspect}");
    // inspect: "output channels K" and "input F features x K_IN channels = N".
    let field = |prefix: &str| inspect.lines().find_map(|l| l.strip_prefix(prefix)).unwrap_or_else(|| panic!("no {prefix}: {inspect}")).trim().to_string();
    let inputs = field("input").rsplit(' ').next().unwrap().to_string();
    assert_eq!(py["linkage_shape"], format!("{}x{inputs}", field("output channels")), "{inspect}");
    assert!(py["frames_trained"].parse::<u64>().unwrap() > 0);
    // One message per channel and recorded frame ("recording: FILE (N frames, ...").
    let frames = recorded
        .lines()
        .find_map(|l| l.strip_prefix("recording: ")?.split_once(" (")?.1.split_once(" frames").map(|(n, _)| n.to_string()))
        .unwrap_or_else(|| panic!("no frame count: {recorded}"));
    assert!(frames.parse::<u64>().unwrap() > 0);
    for topic in ["/camera/image", "/vehicle/state", "/autopilot/steering", "/vision/gist", "/tf"] {
        let line = stdout.lines().find(|l| l.starts_with(&format!("messages {topic} "))).unwrap_or_else(|| panic!("no {topic}: {stdout}"));
        assert_eq!(line, format!("messages {topic} {frames}"));
    }
    assert_eq!(py["gist_length"], "2048");
    // Real log times: within a day of now.
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs();
    let first: u64 = py["first_log_time_s"].parse().unwrap();
    assert!(first.abs_diff(now) < 86_400, "first log time {first} s, now {now} s");
    assert_eq!(py["first_frame_png"], "yes");
    assert_eq!(py["camera"], "500x350 fx 250.0");
    assert!(stdout.lines().any(|l| l == "messages /camera/calibration 1"), "{stdout}");
    assert_eq!(py["town_entities"], "town/roads town/solids");
    // Every recorded frame of the one segment is on its complete trail.
    assert_eq!(py["longest_trail"], frames);
}
