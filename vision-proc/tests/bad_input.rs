//! Bad input through the library and the binary: clear errors, never NaN.

use std::process::Command;
use vision::gist::{Gist, GistError, GistParams};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vision-proc"))
}

#[test]
fn constant_frame_gives_all_zero_features() {
    let params = GistParams::default();
    let mut gist = Gist::new(&params, 60, 80).expect("plan");
    let mut out = vec![f32::NAN; gist.n_features()];
    gist.compute_rgb(&vec![77u8; 60 * 80 * 3], &mut out).expect("gist");
    assert!(out.iter().all(|&v| v == 0.0), "constant frame must give zeros");
}

#[test]
fn sizes_are_checked() {
    let params = GistParams::default();
    assert!(matches!(Gist::new(&params, 0, 10), Err(GistError::EmptyImage { .. })));
    assert!(matches!(Gist::new(&params, 4, 100), Err(GistError::TooSmall { .. })));
    let bad = GistParams { orientations_per_scale: vec![], ..GistParams::default() };
    assert!(matches!(Gist::new(&bad, 64, 64), Err(GistError::InvalidParams(_))));
    let mut gist = Gist::new(&params, 32, 32).expect("plan");
    let mut out = vec![0.0; gist.n_features()];
    assert!(matches!(gist.compute_rgb(&[0u8; 10], &mut out), Err(GistError::InputSize { .. })));
    assert!(matches!(gist.compute_rgb(&[0u8; 32 * 32 * 3], &mut out[..5]), Err(GistError::OutputSize { .. })));
}

#[test]
fn any_size_works_and_is_finite() {
    let params = GistParams { orientations_per_scale: vec![8, 4], blocks: 4, ..GistParams::default() };
    let (rows, cols) = (97, 61);
    let frame = vision::testimage::noise(rows, cols, 5);
    let mut gist = Gist::new(&params, rows, cols).expect("plan");
    let mut out = vec![0.0; gist.n_features()];
    gist.compute_rgb(&frame, &mut out).expect("gist");
    let want = vision::gist::reference::gist(&params, &frame, rows, cols).expect("reference");
    let num: f32 = out.iter().zip(&want).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f32 = want.iter().map(|b| b * b).sum();
    assert!(out.iter().all(|v| v.is_finite()));
    assert!((num / den).sqrt() <= 1e-3, "rel L2 {}", (num / den).sqrt());
}

#[test]
fn cli_refuses_missing_and_non_image_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = bin().args(["gist", dir.path().join("nope.png").to_str().expect("utf-8")]).output().expect("run");
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read image"));
    let text = dir.path().join("text.png");
    std::fs::write(&text, "not an image").expect("write");
    let out = bin().args(["gist", text.to_str().expect("utf-8")]).output().expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read image"));
}

#[test]
fn cli_prints_lines_and_json() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("road.png");
    let (rows, cols) = (120, 160);
    let rgb = vision::testimage::road_scene(rows, cols, 0.2, 1);
    image::RgbImage::from_raw(cols as u32, rows as u32, rgb).expect("buffer").save(&path).expect("save");
    let p = path.to_str().expect("utf-8");
    let lines = bin().args(["gist", p]).output().expect("run");
    assert!(lines.status.success(), "{}", String::from_utf8_lossy(&lines.stderr));
    let values: Vec<f32> = String::from_utf8_lossy(&lines.stdout).lines().map(|l| l.parse().expect("number")).collect();
    assert_eq!(values.len(), 2048);
    let json = bin().args(["gist", "--json", p]).output().expect("run");
    let parsed: Vec<f32> = serde_json::from_slice(&json.stdout).expect("json array");
    assert_eq!(parsed, values);
    let stats = bin().args(["feature-stats", p, p]).output().expect("run");
    assert!(stats.status.success());
    assert!(String::from_utf8_lossy(&stats.stdout).contains("suggested range"));
}
