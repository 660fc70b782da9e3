//! The GIST implementations against the reference vectors of
//! `vision-proc/vision/tests/data/gist-reference/` (every `NAME.png` with its `NAME.gist.txt`).

use std::path::PathBuf;
use vision::gist::straightforward::Straightforward;
use vision::gist::{reference, Gist, GistParams};
use vision::image_io::load_rgb;
use vision::testimage;

fn reference_dir() -> PathBuf {
    match std::env::var_os("GIST_REFERENCE_DIR") {
        Some(dir) => PathBuf::from(dir),
        // Cargo sets CARGO_MANIFEST_DIR when it runs the test too: prefer it,
        // since a binary reused from a shared target dir of another checkout
        // carries that checkout's compile-time path.
        None => {
            std::env::var_os("CARGO_MANIFEST_DIR").map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from).join("tests/data/gist-reference")
        }
    }
}

/// (name, image path, expected vector) for every reference pair.
fn cases() -> Vec<(String, PathBuf, Vec<f64>)> {
    let dir = reference_dir();
    let mut out = Vec::new();
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("reference dir {}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("dir entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("png") {
            continue;
        }
        let name = path.file_stem().and_then(|s| s.to_str()).expect("utf-8 name").to_string();
        let txt = dir.join(format!("{name}.gist.txt"));
        let text = std::fs::read_to_string(&txt).unwrap_or_else(|e| panic!("{}: {e}", txt.display()));
        let values = text.lines().filter(|l| !l.trim().is_empty()).map(|l| l.trim().parse::<f64>().expect("number")).collect();
        out.push((name, path, values));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(!out.is_empty(), "no reference images in {}", dir.display());
    out
}

fn rel_l2(got: &[f32], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "descriptor length");
    let num: f64 = got.iter().zip(want).map(|(g, w)| (*g as f64 - w).powi(2)).sum();
    let den: f64 = want.iter().map(|w| w * w).sum();
    (num / den).sqrt()
}

#[test]
fn reference_implementation_matches_vectors() {
    for (name, path, want) in cases() {
        let frame = load_rgb(&path).expect("load");
        let got = reference::gist(&GistParams::default(), &frame.data, frame.rows, frame.cols).expect("gist");
        let err = rel_l2(&got, &want);
        eprintln!("reference {name}: rel L2 {err:.3e}");
        assert!(err <= 1e-3, "{name}: relative L2 error {err:.3e} > 1e-3");
    }
}

#[test]
fn fast_implementation_matches_vectors_and_reference() {
    for (name, path, want) in cases() {
        let frame = load_rgb(&path).expect("load");
        let params = GistParams::default();
        let mut out = vec![0f32; params.n_features()];
        for threads in [1, 2] {
            let mut gist = Gist::new(&params, frame.rows, frame.cols).expect("plan").with_threads(threads);
            gist.compute_rgb(&frame.data, &mut out).expect("gist");
            let err = rel_l2(&out, &want);
            eprintln!("fast ({threads} thread) {name}: rel L2 vs vector {err:.3e}");
            assert!(err <= 1e-3, "{name}: relative L2 error {err:.3e} > 1e-3");
        }
    }
}

#[test]
fn straightforward_implementation_matches_vectors() {
    for (name, path, want) in cases() {
        let frame = load_rgb(&path).expect("load");
        let params = GistParams::default();
        let mut plain = Straightforward::new(&params, frame.rows, frame.cols).expect("plan");
        let mut out = vec![0f32; params.n_features()];
        plain.compute_rgb(&frame.data, &mut out).expect("gist");
        let err = rel_l2(&out, &want);
        eprintln!("straightforward {name}: rel L2 vs vector {err:.3e}");
        assert!(err <= 1e-3, "{name}: relative L2 error {err:.3e} > 1e-3");
    }
}

/// Synthetic road frames (curves both ways) and noise: fast path against
/// the f64 reference implementation.
#[test]
fn fast_implementation_matches_reference_on_synthetic_frames() {
    let params = GistParams::default();
    let (rows, cols) = (350, 500);
    let frames = [
        ("road +0.3", testimage::road_scene(rows, cols, 0.3, 7)),
        ("road -0.6", testimage::road_scene(rows, cols, -0.6, 11)),
        ("noise", testimage::noise(rows, cols, 3)),
    ];
    let mut gist = Gist::new(&params, rows, cols).expect("plan").with_threads(2);
    let mut out = vec![0f32; params.n_features()];
    for (name, frame) in frames {
        let want: Vec<f64> = reference::gist(&params, &frame, rows, cols).expect("gist").iter().map(|&v| v as f64).collect();
        gist.compute_rgb(&frame, &mut out).expect("gist");
        let err = rel_l2(&out, &want);
        eprintln!("fast {name}: rel L2 vs reference {err:.3e}");
        assert!(err <= 1e-3, "{name}: relative L2 error {err:.3e} > 1e-3");
    }
}

/// Threads and pinning change where each filter and each share of the
/// serial stages runs, never its result: 1, 2 and 3 threads and 2 pinned
/// threads give the same bits.
#[test]
fn thread_count_and_pinning_leave_the_descriptor_unchanged() {
    let params = GistParams::default();
    let (rows, cols) = (350, 500);
    let frame = testimage::road_scene(rows, cols, 0.3, 7);
    let run = |threads: usize, pinned: bool| {
        let mut gist = Gist::new(&params, rows, cols).expect("plan").with_threads(threads);
        gist.set_pinned(pinned);
        let mut out = vec![0f32; params.n_features()];
        gist.compute_rgb(&frame, &mut out).expect("gist");
        out
    };
    let one = run(1, false);
    assert!(one.iter().any(|&v| v > 0.0));
    assert_eq!(one, run(2, false));
    // Three parts split rows and columns unevenly.
    assert_eq!(one, run(3, false));
    // Pinning changes this test thread's affinity: run it on its own thread.
    let pinned = std::thread::scope(|s| s.spawn(|| run(2, true)).join().expect("pinned run"));
    assert_eq!(one, pinned);
}

/// Nothing of one frame leaks into the next: a frame computed after
/// another gives the bits it gives on a fresh instance.
#[test]
fn a_frame_after_another_gives_the_same_descriptor() {
    let params = GistParams::default();
    let (rows, cols) = (350, 500);
    let (a, b) = (testimage::road_scene(rows, cols, 0.3, 7), testimage::noise(rows, cols, 3));
    let mut fresh = vec![0f32; params.n_features()];
    Gist::new(&params, rows, cols).expect("plan").with_threads(2).compute_rgb(&a, &mut fresh).expect("gist");
    let mut gist = Gist::new(&params, rows, cols).expect("plan").with_threads(2);
    let mut out = vec![0f32; params.n_features()];
    gist.compute_rgb(&b, &mut out).expect("gist");
    gist.compute_rgb(&a, &mut out).expect("gist");
    assert_eq!(out, fresh);
}
