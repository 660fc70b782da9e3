//! `supervisor teach --record` under Xvfb: the run's record node records the
//! taught run (docs/teach.md). Every recorded frame has its person message
//! (here the auto-pilot at the wheel), the closing line's count is the
//! file's, and every control the run accepted is either recorded or counted
//! as left out. Deadline misses are reported, not asserted: the window test
//! (teach_under_xvfb) measures what the window costs the pipeline.
//! Without Xvfb it says so and passes; CI installs it.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use e2e_tests::xvfb::{missing, Xvfb};
use e2e_tests::{bin_dir, RunReport};

const FRAMES: u64 = 60;

#[test]
fn teach_records_the_taught_run() {
    if missing("teach_records_the_taught_run") {
        return;
    }
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("teach");
    let mut teach = x
        .cmd(bin_dir().join("supervisor").to_str().unwrap())
        .args(["teach", "--town", "town1", "--driver", "autopilot", "--period-ms", "100", "--record"])
        .arg(format!("--frames={FRAMES}"))
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start supervisor teach");
    let deadline = Instant::now() + Duration::from_secs(180);
    while teach.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "teach did not end after {FRAMES} frames");
        std::thread::sleep(Duration::from_millis(100));
    }
    let done = teach.wait_with_output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&done.stdout), String::from_utf8_lossy(&done.stderr));
    assert!(done.status.success(), "teach failed:\n{stdout}\n{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("recorded ")).unwrap_or_else(|| panic!("no `recorded` line in:\n{stdout}"));
    let numbers: Vec<u64> = line.split(|c: char| !c.is_ascii_digit()).filter_map(|w| w.parse().ok()).collect();
    let (said, left_out) = (numbers[0], numbers[1]);

    let bytes = std::fs::read(out.join("recording.mcap")).expect("teach --record writes recording.mcap");
    let mut by_topic = BTreeMap::<String, Vec<serde_json::Value>>::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let json = if m.channel.message_encoding == "json" { serde_json::from_slice(&m.data).unwrap() } else { serde_json::Value::Null };
        by_topic.entry(m.channel.topic.clone()).or_default().push(json);
    }
    let frames = by_topic.get(lab::dataset::schema::STATE.topic).map_or(0, Vec::len) as u64;
    let persons = by_topic.get(lab::dataset::schema::PERSON.topic).cloned().unwrap_or_default();
    assert_eq!(frames, said, "the closing line says {said} frames, the file holds {frames}");
    assert_eq!(persons.len() as u64, frames, "one person message per recorded frame");
    assert!(persons.iter().all(|p| p["driver"] == "autopilot"), "{:?}", persons.first());
    let indices: Vec<u64> = persons.iter().map(|p| p["frame"].as_u64().unwrap()).collect();
    assert!(indices.iter().enumerate().all(|(i, f)| *f == i as u64), "recorded indices are consecutive");

    let report: RunReport = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).expect("a run report");
    eprintln!("{frames} recorded, {left_out} left out, of {} controlled; {} deadline misses", report.controlled, report.misses);
    assert!(frames >= FRAMES / 2, "{frames} of {FRAMES} frames recorded");
    assert!(frames + left_out >= report.controlled, "{frames} recorded + {left_out} left out < {} controlled", report.controlled);
    // The replay reads it like any recording.
    let rec = lab::dataset::read(&out.join("recording.mcap"), false).unwrap();
    assert_eq!(rec.frames.len() as u64, frames);
    assert!(rec.frames.iter().all(|f| f.gist.len() == 2048));
}
