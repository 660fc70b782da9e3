//! Inputs that cannot make a run are refused before anything starts, with
//! an error that names them, in bounded memory: a configuration that is a
//! device or a FIFO (`/dev/zero` once read 2 GB); a bad
//! `QHEBB_FEATURE_RANGE` (once a warning, and the run went on); a training
//! set naming billions of segments; a model whose feature count is not the
//! GIST length the vision stage sends; training starts beyond the off-road
//! limit.

use std::process::{Command, Output};

use e2e_tests::bin_dir;

fn supervisor(cwd: &std::path::Path, env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut c = Command::new(bin_dir().join("supervisor"));
    c.current_dir(cwd).args(args).env("NO_COLOR", "1");
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().unwrap();
    eprintln!("+ supervisor {}\n{}{}", args.join(" "), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    out
}

fn refused(out: &Output, says: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(says), "expected {says:?} in:\n{stderr}");
}

#[test]
fn bad_inputs_are_refused_up_front() {
    let d = tempfile::tempdir().unwrap();
    let cwd = d.path();
    refused(&supervisor(cwd, &[], &["--quiet", "train", "--config", "/dev/zero"]), "/dev/zero is a device, not a regular file");
    refused(&supervisor(cwd, &[("QHEBB_FEATURE_RANGE", "/dev/zero")], &["--quiet", "drive", "--frames", "5"]), "/dev/zero is a device");
    let big = cwd.join("big.toml");
    std::fs::write(&big, vec![b'#'; 2 << 20]).unwrap();
    refused(&supervisor(cwd, &[], &["--quiet", "train", "--config", big.to_str().unwrap()]), "too large for a configuration file");
    refused(&supervisor(cwd, &[], &["--quiet", "train", "--train-set", "town1@0-99999999999"]), "more than 1000 segments in one list");
    refused(&supervisor(cwd, &[], &["--quiet", "train", "--train-set", "town1@0-18446744073709551615"]), "more than 1000 segments in one list");
    let cfg = cwd.join("f16.toml");
    std::fs::write(&cfg, "[learner.model]\nfeatures = 16\n").unwrap();
    refused(&supervisor(cwd, &[], &["--quiet", "train", "--config", cfg.to_str().unwrap()]), "learner.model.features = 16");
    let far = cwd.join("far.toml");
    std::fs::write(&far, "[train]\nstart_jitter = 1\nstart_offset = { lateral_m = 3.0, yaw_deg = 10.0 }\n").unwrap();
    refused(&supervisor(cwd, &[], &["--quiet", "train", "--config", far.to_str().unwrap()]), "start_offset must be");
    assert!(!cwd.join("runs").exists(), "a refused run left a folder");
}
