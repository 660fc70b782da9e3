//! A configuration file that gives only part of a table (`[learner]` with
//! only `seed`) fills the rest from the main job's defaults, the documented
//! ones (docs/experiments.md), not from the learner library's (strategy
//! autopilot, K 7 over [-1, 1], feature range [0, 1]): the run folder's
//! run.toml and the learner.toml learner-proc was given say so.

use std::process::Command;

use e2e_tests::bin_dir;

fn table(path: &std::path::Path) -> toml::Table {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).parse().unwrap()
}

#[test]
fn partial_config_fills_from_the_main_job() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("partial.toml");
    std::fs::write(&cfg, "[learner]\nseed = 2\n\n[train]\nset = \"town1@0\"\n").unwrap();
    let out = dir.path().join("run");
    let run = Command::new(bin_dir().join("supervisor"))
        .args(["--quiet", "train", "--config", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for file in ["run.toml", "learner.toml"] {
        let t = table(&out.join(file));
        let learner = if file == "run.toml" { t["learner"].as_table().unwrap().clone() } else { t };
        assert_eq!(learner["seed"].as_integer(), Some(2), "{file}");
        let model = learner["model"].as_table().unwrap();
        assert_eq!(model["k_out"].as_integer(), Some(9), "{file}: the main job's K, not the library's 7");
        assert_eq!(model["steer_range"].as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect::<Vec<_>>(), [-0.5, 0.5], "{file}");
        assert_eq!(learner["strategy"]["kind"].as_str(), Some("siphon"), "{file}: the main job's strategy, not autopilot");
        assert_ne!(learner["feature_range"].as_array().unwrap()[1].as_float(), Some(1.0), "{file}: the built-in feature range, not [0, 1]");
    }
}
