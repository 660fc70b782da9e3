//! The binary: map written, drive summary, bad inputs rejected.

use std::process::Command;

fn sim_proc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim-proc"))
}

#[test]
fn map_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("town2.png");
    let r = sim_proc().args(["map", "--town", "town2", "--png"]).arg(&out).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    assert!(img.width() > 200 && img.height() > 200);
    // Route colour 0 (red) appears: segments are drawn.
    assert!(img.pixels().any(|p| p.0 == [230, 40, 40]));
    // One line per segment, numbered as on the map.
    let stdout = String::from_utf8_lossy(&r.stdout);
    let listed: Vec<&str> = stdout.lines().filter(|l| l.trim_start().starts_with("segment ")).collect();
    assert_eq!(listed.len(), 10, "{stdout}");
    assert!(listed[0].contains("segment 0: straight 0°, 29 m, lane 1 of 1"), "{stdout}");
    assert!(!stdout.contains("through junction"), "{stdout}");
    // With +junctions the same town's turns go through its junctions.
    let r = sim_proc().args(["map", "--town", "town2+junctions", "--png"]).arg(&out).output().unwrap();
    let stdout_j = String::from_utf8_lossy(&r.stdout);
    assert!(stdout_j.contains("segment 0: left 90° through junction"), "{stdout_j}");
    // And the junction figures docs/sim.md sets beside Town01's.
    assert!(stdout.lines().any(|l| l.contains("junctions (") && l.contains(" T, ") && l.contains("median")), "{stdout}");
}

#[test]
fn drive_one_segment_writes_csv_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let r = sim_proc().args(["drive", "--town", "town2", "--segment", "0", "--csv"]).arg(&out).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(stdout.lines().last(), Some("completed 1 of 1 segments"), "{stdout}");
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(sim::drive::CSV_HEADER));
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() > 50);
    assert!(rows.last().unwrap().ends_with("completed"));
}

#[test]
fn bad_inputs_fail_with_the_valid_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let cases: [(&[&str], &str); 3] = [
        (&["map", "--town", "town9", "--png"], "town1, town2, town4, town7"),
        (&["drive", "--town", "nowhere:3", "--csv"], "urban:SEED"),
        (&["drive", "--town", "town2", "--segment", "500", "--csv"], "valid 0..="),
    ];
    for (args, want) in cases {
        let r = sim_proc().args(args).arg(&out).output().unwrap();
        assert!(!r.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn render_refuses_a_distance_that_is_not_a_finite_non_negative_number() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["nan", "-1", "inf"] {
        let r = sim_proc().args(["render", "--town", "town2", &format!("--ahead={bad}"), "--png"]).arg(dir.path().join("f.png")).output().unwrap();
        assert!(!r.status.success(), "--ahead {bad} accepted");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains("--ahead"), "{bad}: {err}");
    }
}
