//! `supervisor teach` in a real window under Xvfb, driven by real key
//! presses (xdotool, through XTEST) and read back from screenshots
//! (ImageMagick's `import`), as a person would use it (docs/teach.md):
//! - paused on the first frame, the window's camera shows the frame
//!   `sim-proc render` gives for the same pose;
//! - F1 lays the key list over the camera panel only (the gap and the map
//!   stay as they were), and closing it leaves the camera panel exactly as
//!   before (no stray glyph);
//! - holding Left turns the applied steering and grows the car's trail on the map;
//! - Space hands the wheel to the model: trained frames rise while the
//!   person drives and not while the model drives unaided;
//! - the viewer stopped with SIGSTOP and its window moved cost the pipeline
//!   no deadline (none missed by sim or the learner, which a blocking window
//!   would stall; vision, which only shares the CPU, may miss once or twice);
//! - Esc saves a model that `learner-proc inspect` reads.
//!
//! Without Xvfb, xdotool or ImageMagick it says so and passes; CI installs them.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use e2e_tests::xvfb::{missing, Xvfb};
use e2e_tests::{bin_dir, signal, RunReport};

/// The window's layout (viewer::Layout): the camera at (10, 10), 1:1; the map beside it.
const CAMERA: (u32, u32, u32, u32) = (10, 10, 500, 350);
const MAP: (u32, u32, u32, u32) = (520, 10, 470, 350);
/// viewer::map_panel::TRAIL.
const TRAIL: [u8; 3] = [0, 230, 255];

fn crop(img: &image::RgbImage, (x, y, w, h): (u32, u32, u32, u32)) -> image::RgbImage {
    image::imageops::crop_imm(img, x, y, w, h).to_image()
}

/// Pixels of `a` and `b` inside `rect` that differ.
fn differing(a: &image::RgbImage, b: &image::RgbImage, rect: (u32, u32, u32, u32)) -> usize {
    crop(a, rect).pixels().zip(crop(b, rect).pixels()).filter(|(p, q)| p != q).count()
}

fn count(img: &image::RgbImage, c: [u8; 3]) -> usize {
    img.pixels().filter(|p| p.0 == c).count()
}

/// One row of frames.csv.
#[derive(Debug)]
struct Row {
    frame: u64,
    driver: String,
    touched: bool,
    applied: f32,
    trained: bool,
    missed: bool,
}

fn journal(path: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(path).expect("frames.csv");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let (n, d, t, a, tr, m) = (col("frame"), col("driver"), col("touched"), col("applied"), col("trained"), col("missed"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Row {
                frame: f[n].parse().unwrap(),
                driver: f[d].into(),
                touched: f[t] == "1",
                applied: f[a].parse().unwrap(),
                trained: f[tr] == "1",
                missed: f[m] == "1",
            }
        })
        .collect()
}

#[test]
fn teach_under_xvfb() {
    if missing("teach_under_xvfb") {
        return;
    }
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("teach");
    let log = std::fs::File::create(dir.path().join("teach.log")).unwrap();
    let mut teach = x
        .cmd(bin_dir().join("supervisor").to_str().unwrap())
        // 10 Hz: a blocked pipeline misses every deadline at any rate, while the
        // spare time keeps the X server, xdotool and the screenshots (none of
        // which a person's desktop runs at 20 Hz) from costing one on 2 cores.
        .args(["teach", "--town", "town1", "--paused", "--period-ms", "100", "--out"])
        .arg(&out)
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .spawn()
        .expect("start supervisor teach");
    let log_text = || std::fs::read_to_string(dir.path().join("teach.log")).unwrap_or_default();

    // The window.
    let deadline = Instant::now() + Duration::from_secs(120);
    let window = loop {
        let w = x.xdotool(&["search", "--name", "qhebb teach"]);
        if let Some(id) = w.lines().next().filter(|s| !s.is_empty()) {
            break id.to_string();
        }
        assert!(teach.try_wait().unwrap().is_none(), "teach ended early:\n{}", log_text());
        assert!(Instant::now() < deadline, "no window within 120 s:\n{}", log_text());
        std::thread::sleep(Duration::from_millis(200));
    };
    std::thread::sleep(Duration::from_millis(1500));

    // Paused on the first frame: the camera is the start pose of segment 0.
    let first = x.screenshot(&window, &dir.path().join("first.png"));
    let reference = dir.path().join("reference.png");
    let ok = Command::new(bin_dir().join("sim-proc")).args(["render", "--town", "town1", "--segment", "0", "--png"]).arg(&reference).status().unwrap();
    assert!(ok.success());
    let want = image::open(&reference).unwrap().to_rgb8();
    let got = crop(&first, CAMERA);
    let diffs: Vec<u32> = got.pixels().zip(want.pixels()).map(|(a, b)| (0..3).map(|i| a.0[i].abs_diff(b.0[i]) as u32).max().unwrap()).collect();
    let mean = diffs.iter().sum::<u32>() as f64 / diffs.len() as f64;
    let close = diffs.iter().filter(|&&d| d <= 16).count() as f64 / diffs.len() as f64;
    assert!(mean < 2.0 && close > 0.98, "the window's camera differs from sim-proc render: mean {mean:.2}, within 16: {close:.3}");

    // Still paused: F1 opens the help over the camera and nowhere else,
    // and F1 again closes it without a trace.
    x.xdotool(&["windowfocus", "--sync", &window]);
    x.xdotool(&["key", "F1"]);
    std::thread::sleep(Duration::from_millis(800));
    let help = x.screenshot(&window, &dir.path().join("help.png"));
    // The gap right of the camera and the map: what the help must not touch.
    let beside = (CAMERA.0 + CAMERA.2, CAMERA.1, MAP.0 + MAP.2 - CAMERA.0 - CAMERA.2, CAMERA.3);
    assert!(differing(&first, &help, CAMERA) > 50_000, "F1 showed no help over the camera");
    assert_eq!(differing(&first, &help, beside), 0, "the help drew outside the camera panel");
    x.xdotool(&["key", "F1"]);
    std::thread::sleep(Duration::from_millis(800));
    let closed = x.screenshot(&window, &dir.path().join("closed.png"));
    assert_eq!(differing(&first, &closed, CAMERA), 0, "closing the help left pixels on the camera");
    assert_eq!(differing(&first, &closed, beside), 0, "closing the help left pixels beside the camera");

    // Resume; the person drives straight, then holds Left.
    x.xdotool(&["key", "F2"]);
    std::thread::sleep(Duration::from_millis(1500));
    let before = count(&crop(&x.screenshot(&window, &dir.path().join("before.png")), MAP), TRAIL);
    x.xdotool(&["keydown", "Left"]);
    std::thread::sleep(Duration::from_millis(1500));
    x.xdotool(&["keyup", "Left"]);
    std::thread::sleep(Duration::from_millis(500));
    let after = count(&crop(&x.screenshot(&window, &dir.path().join("after.png")), MAP), TRAIL);
    assert!(after > before, "the trail did not grow on the map: {before} -> {after} pixels");

    // The model drives; paused and resumed (F2, F2); the viewer is
    // stopped, then its window moved.
    x.xdotool(&["key", "space"]);
    std::thread::sleep(Duration::from_millis(1000));
    x.xdotool(&["key", "F2"]);
    std::thread::sleep(Duration::from_millis(500));
    x.xdotool(&["key", "F2"]);
    std::thread::sleep(Duration::from_millis(1000));
    let viewer: i32 =
        log_text().lines().find_map(|l| l.split("viewer-proc pid ").nth(1).and_then(|p| p.trim().parse().ok())).expect("teach names the viewer's pid");
    signal(viewer, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(1500));
    signal(viewer, libc::SIGCONT);
    x.xdotool(&["windowmove", &window, "200", "150"]);
    std::thread::sleep(Duration::from_millis(1000));
    x.xdotool(&["windowfocus", "--sync", &window]);
    x.xdotool(&["key", "Escape"]);
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = teach.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "teach did not end after Esc:\n{}", log_text());
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "teach failed:\n{}", log_text());

    let rows = journal(&out.join("frames.csv"));
    // One numbering across every pause: strictly increasing, and no jump
    // beyond a frame whose row is missing (a frame without sim's info).
    let jumps: Vec<(u64, u64)> = rows.windows(2).map(|w| (w[0].frame, w[1].frame)).filter(|(a, b)| *b <= *a || *b > a + 5).collect();
    assert!(rows.first().is_some_and(|r| r.frame <= 5) && jumps.is_empty(), "frame numbers jump: {jumps:?}");
    let person: Vec<&Row> = rows.iter().filter(|r| r.driver == "person").collect();
    let model: Vec<&Row> = rows.iter().filter(|r| r.driver == "model").collect();
    let held: Vec<&Row> = person.iter().copied().filter(|r| r.touched).collect();
    assert!(held.len() >= 10, "{} frames with Left held", held.len());
    let most = held.iter().map(|r| r.applied).fold(f32::MIN, f32::max);
    assert!(most > 0.5, "holding Left steered at most {most}");
    let first_model = rows.iter().position(|r| r.driver == "model").expect("Space handed the wheel to the model");
    assert!(rows[..first_model].iter().all(|r| r.driver == "person"), "the person drove until Space");
    assert!(person.iter().any(|r| r.trained), "nothing trained while the person drove");
    assert!(model.len() >= 20, "{} frames driven by the model", model.len());
    assert!(model.iter().all(|r| !r.trained), "frames trained while the model drove unaided");
    let report: RunReport = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).expect("a run report");
    // The window publishes nothing the stages wait for, and every topic
    // overwrites what a stopped subscriber has not read: a viewer that
    // blocked the pipeline would make sim (publishing frames) or the learner
    // (publishing controls) miss every frame of the 1.5 s stop. Vision
    // shares the window's CPU only; on 2 cores it can miss once in a while
    // with or without a window (docs/teach.md, "Cost"), so a stray vision
    // miss is noise, not the window.
    let late: Vec<(u64, &str)> = report.miss_events.iter().map(|e| (e.frame_id, e.stage.as_str())).collect();
    let blocked = late.iter().filter(|(_, stage)| *stage != "vision").count();
    assert!(blocked == 0 && report.misses <= 2, "deadline misses (frame, late stage) {late:?} of {} frames:\n{}", rows.len(), log_text());
    assert!(rows.iter().filter(|r| r.missed).count() as u64 <= report.misses);

    let inspect = Command::new(bin_dir().join("learner-proc")).arg("inspect").arg(out.join("model.qhebb")).output().unwrap();
    assert!(inspect.status.success(), "learner-proc inspect: {}", String::from_utf8_lossy(&inspect.stderr));
    // The closing line names the command that opens the model (it once
    // printed the frame count there).
    let closing = format!("(learner-proc inspect {})", out.join("model.qhebb").display());
    assert!(log_text().contains(&closing), "no {closing:?} in:\n{}", log_text());
}
