//! `learner-proc inspect` prints a model file's parameters and statistics,
//! and refuses a corrupt or missing file with one line.

use qhebb::offline::{self, Sample, TrainOptions};
use qhebb::{FeatureRange, InputCoder, ModelParams, PredictionRule, QHebbModel};

/// A model trained on `n` frames whose 16 features are affine maps of the steering.
fn trained_model(n: usize) -> QHebbModel {
    let samples: Vec<Sample> = (0..n)
        .map(|i| {
            let a = (i as f32 * 0.37).sin();
            Sample { features: (0..16).map(|j| (0.5 + a * (j as f32 - 7.5) / 16.0).clamp(0.0, 1.0)).collect(), steering: a }
        })
        .collect();
    let params =
        ModelParams { k_out: 7, k_in: 7, features: 16, gamma: 0.4, q: 3.0, tau: 0.01, prediction: PredictionRule::default(), ..ModelParams::default() };
    let coder = InputCoder::new(7, 16, &FeatureRange::default()).unwrap();
    let mut model = QHebbModel::new(params).unwrap();
    offline::train(&mut model, &coder, &samples, &TrainOptions::default());
    model
}

#[test]
fn inspect_prints_parameters_and_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let model = trained_model(30);
    let path = dir.path().join("m.qhebb");
    model.save(&path).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_learner-proc")).arg("inspect").arg(&path).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("frames seen     30"), "{text}");
    assert!(text.contains(&format!("frames trained  {}", model.counters().frames_trained)), "{text}");
    assert!(text.contains(&format!("non-zeros       {}", model.stats().nonzeros)), "{text}");
    assert!(text.contains("gamma           0.4"), "{text}");
    std::fs::write(&path, b"garbage").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_learner-proc")).arg("inspect").arg(&path).output().unwrap();
    assert!(!out.status.success());
    // An ordinary error: one line, its cause once, no backtrace even when asked for.
    let missing = dir.path().join("missing.qhebb");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_learner-proc")).arg("inspect").arg(&missing).env("RUST_BACKTRACE", "1").output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.starts_with("learner-proc: error: "), "{err}");
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(!err.contains("backtrace") && !err.contains("Caused by"), "{err}");
}
