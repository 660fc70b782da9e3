//! `supervisor drive --foxglove ADDR` streams the live run with the
//! official Foxglove SDK's WebSocket server, and a real client (Python's
//! `websockets`, speaking the protocol the Foxglove app speaks:
//! examples/python/foxglove_client.py) sees the camera, pose and steering
//! channels advertised (with the town's `/scene` and the camera's
//! calibration), subscribes to the camera and receives a frame, subscribes
//! to the scene and decodes its `foxglove.SceneUpdate`s with the descriptor
//! the server advertised: the town's roads and buildings, the segment's
//! route and the car's trail. Every topic the shipped layout
//! (examples/foxglove/qhebb-layout.json) opens is one of those advertised.
//! Under `--quiet` no child logs an INFO line.
//! Without the `websockets` and `protobuf` packages it says so and passes;
//! CI installs them.

use std::process::{Command, Stdio};

use e2e_tests::{bin_dir, RunReport};

#[test]
fn foxglove_streams_a_live_run() {
    let has_client = Command::new("python3").args(["-c", "import websockets, google.protobuf"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    if !has_client {
        eprintln!("SKIPPED foxglove_streams_a_live_run: python3 -m pip install websockets protobuf");
        return;
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a free port");
    let addr = format!("127.0.0.1:{port}");
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("run.json");
    let mut drive = Command::new(bin_dir().join("supervisor"))
        .args(["--quiet", "drive", "--mode", "realtime", "--frames", "400", "--foxglove", &addr, "--json"])
        .arg(&json)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start supervisor drive");
    let client = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/python/foxglove_client.py");
    let out = Command::new("python3").arg(client).arg(format!("ws://{addr}")).output().expect("run the client");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let status = drive.wait().expect("drive ends");
    let mut err = String::new();
    std::io::Read::read_to_string(drive.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(out.status.success(), "client failed:\n{text}\n{}\nsupervisor:\n{err}", String::from_utf8_lossy(&out.stderr));
    for line in [
        "channel /camera/image foxglove.RawImage protobuf",
        "channel /camera/calibration foxglove.CameraCalibration protobuf",
        "channel /tf foxglove.FrameTransform protobuf",
        "channel /scene foxglove.SceneUpdate protobuf",
        "channel /steering qhebb.LiveSteering json",
    ] {
        assert!(text.contains(line), "{line:?} not in:\n{text}");
    }
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/foxglove/qhebb-layout.json")).unwrap())
            .expect("the layout is JSON");
    let mut topics = Vec::new();
    fn walk(v: &serde_json::Value, key: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => m.iter().for_each(|(k, v)| {
                if k.starts_with('/') {
                    out.push(k.clone());
                }
                walk(v, k, out)
            }),
            serde_json::Value::Array(a) => a.iter().for_each(|v| walk(v, key, out)),
            serde_json::Value::String(s) if s.starts_with('/') && key != "label" => out.push(s.split('.').next().unwrap_or(s).to_string()),
            _ => {}
        }
    }
    walk(&layout, "", &mut topics);
    assert!(topics.len() >= 5, "{topics:?}");
    for t in &topics {
        assert!(text.contains(&format!("channel {t} ")), "the layout opens {t}, which the bridge does not advertise:\n{text}");
    }
    // One RGB frame (500 x 350 x 3 bytes) and its protobuf fields.
    let bytes: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("camera_message 1 "))
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no camera message in:\n{text}"));
    assert!((500 * 350 * 3..500 * 350 * 3 + 200).contains(&bytes), "camera message of {bytes} bytes");
    // The town (roads as lines, junctions and buildings as cubes), then the
    // segment's route and at least ten points of the trail.
    let numbers = |prefix: &str| -> Vec<usize> {
        let line = text.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("no {prefix} in:\n{text}"));
        line.split_whitespace().filter_map(|w| w.parse().ok()).collect()
    };
    let town = numbers("scene_town ");
    assert!(town.len() == 2 && town.iter().all(|&n| n > 10), "{town:?}");
    let drive = numbers("scene_drive ");
    assert!(drive.len() == 2 && drive[0] > 10 && drive[1] >= 10, "{drive:?}");
    assert!(status.success(), "drive failed:\n{err}");
    assert!(!err.contains(" INFO "), "--quiet quiets the bridge too:\n{err}");
    let report: RunReport = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report.frames_accounted, 400);
}
