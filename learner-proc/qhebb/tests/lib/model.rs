//! Learning a synthetic mapping, bad input and save/load.

use super::common;

use qhebb::offline::{self, Order, Sample, TrainOptions};
use qhebb::persist::{self, PersistError};
use qhebb::{FeatureRange, InputCoder, LearnError, Learner, LearnerConfig, ModelParams, PredictionRule, QHebbModel, StrategyConfig};
use rand::Rng;

const FEATURES: usize = 128;

/// Features that encode the steering: each a noisy affine map of `a` (some
/// increasing, some decreasing), plus pure-noise features.
fn synthetic(n: usize, seed: u64) -> Vec<Sample> {
    let mut rng = common::rng(seed);
    let gains: Vec<f32> = (0..FEATURES).map(|i| if i % 4 == 3 { 0.0 } else { rng.random_range(-0.5..0.5) }).collect();
    let mut rng = common::rng(seed + 1000);
    (0..n)
        .map(|_| {
            let a: f32 = rng.random_range(-1.0..1.0);
            let features = gains
                .iter()
                .map(|&g| (0.5 + g * a + rng.random_range(-0.03..0.03) + if g == 0.0 { rng.random_range(-0.4..0.4) } else { 0.0 }).clamp(0.0, 1.0))
                .collect();
            Sample { features, steering: a }
        })
        .collect()
}

fn params(rule: PredictionRule) -> ModelParams {
    ModelParams { k_out: 7, k_in: 7, features: FEATURES, gamma: 0.05, q: 7.0, tau: 0.01, prediction: rule, ..ModelParams::default() }
}

#[test]
fn a_synthetic_mapping_is_learned() {
    // Same gains (seed) for train and test: different draws of a and noise.
    let samples = synthetic(1500, 11);
    let (train, test) = samples.split_at(1000);
    let coder = InputCoder::new(7, FEATURES, &FeatureRange::Shared([0.0, 1.0])).unwrap();
    let untrained = QHebbModel::new(params(PredictionRule::default())).unwrap();
    let before = offline::evaluate(&untrained, &coder, test, &Default::default()).unwrap();
    // The plain rule learns too, but less well (docs/learning-impl.md).
    for (rule, limit) in [(PredictionRule::Coherence { kappa: 8.0 }, 0.1), (PredictionRule::Plain, 0.25)] {
        let mut model = QHebbModel::new(params(rule)).unwrap();
        let report = offline::train(&mut model, &coder, train, &TrainOptions { epochs: 2, order: Order::Random { seed: 5 } });
        assert_eq!(report.presented, 2000);
        assert!(report.trained > 100);
        let eval = offline::evaluate(&model, &coder, test, &Default::default()).unwrap();
        let mae = eval.stats.mae.unwrap();
        assert!(mae < limit, "{rule:?}: mae {mae} (untrained {:?})", before.stats.mae);
        assert!(eval.stats.n_left > 0 && eval.stats.n_right > 0);
        // The batched faer evaluation agrees with per-frame prediction.
        let mut coded = Vec::new();
        for (s, p) in test.iter().zip(&eval.predictions) {
            coder.encode_into(&s.features, &mut coded).unwrap();
            let single = model.predict(&coded).map(|d| d.value);
            assert!(match (single, p) {
                (Some(a), Some(b)) => (a - b).abs() < 1e-5,
                (None, None) => true,
                _ => false,
            });
        }
    }
    assert!(before.stats.mae.unwrap() > 0.3);

    // Online, through the learner with the auto-pilot strategy, then frozen.
    let config = LearnerConfig { model: params(PredictionRule::default()), feature_range: FeatureRange::Shared([0.0, 1.0]), ..Default::default() };
    let mut learner = Learner::from_config(&config).unwrap();
    for s in train {
        let out = learner.step(&s.features, s.steering).unwrap();
        assert_eq!(out.applied, s.steering);
    }
    learner.freeze();
    let mut err = 0.0;
    for s in test {
        let out = learner.step(&s.features, f32::NAN).unwrap();
        assert!(!out.trained);
        assert_eq!(Some(out.applied), out.predicted);
        err += (out.applied - s.steering).abs();
    }
    assert!(err / (test.len() as f32) < 0.1, "frozen mae {}", err / test.len() as f32);
}

#[test]
fn bad_input_is_rejected_counted_and_leaves_the_matrix() {
    let samples = synthetic(50, 3);
    let config = LearnerConfig { model: params(PredictionRule::default()), strategy: StrategyConfig::Autopilot, ..Default::default() };
    let mut learner = Learner::from_config(&config).unwrap();
    for s in &samples[..20] {
        learner.step(&s.features, s.steering).unwrap();
    }
    let before = learner.model().clone();
    let mut nan = samples[20].features.clone();
    nan[7] = f32::NAN;
    let mut inf = samples[20].features.clone();
    inf[0] = f32::INFINITY;
    assert!(matches!(learner.step(&nan, 0.5), Err(LearnError::NonFiniteFeature { index: 7, .. })));
    assert!(matches!(learner.step(&inf, 0.5), Err(LearnError::NonFiniteFeature { index: 0, .. })));
    assert!(matches!(learner.step(&samples[20].features, f32::NAN), Err(LearnError::NonFiniteAutopilot(_))));
    assert!(matches!(learner.step(&samples[20].features[..5], 0.1), Err(LearnError::InputLength { .. })));
    let after = learner.model();
    assert_eq!(after.to_dense(), before.to_dense());
    assert_eq!(after.counters().frames_rejected, 4);
    assert_eq!(after.counters().frames_seen, 24);
    assert_eq!(after.counters().frames_trained, before.counters().frames_trained);

    // Directly on the model: a NaN label or a malformed coded input.
    let mut model = before.clone();
    let coder = InputCoder::new(7, FEATURES, &FeatureRange::default()).unwrap();
    let mut x = Vec::new();
    coder.encode_into(&samples[21].features, &mut x).unwrap();
    assert!(matches!(model.train(&x, f32::INFINITY), Err(LearnError::NonFiniteLabel(_))));
    x[3].values[1] = f32::NAN;
    assert!(matches!(model.train(&x, 0.2), Err(LearnError::ChannelValue { index: 3, .. })));
    x[3].values[1] = 0.5;
    x[3].first = 5;
    assert!(matches!(model.train(&x, 0.2), Err(LearnError::ChannelIndex { index: 3, .. })));
    assert_eq!(model.to_dense(), before.to_dense());
    assert_eq!(model.counters().frames_rejected, before.counters().frames_rejected + 3);
}

#[test]
fn a_steering_range_matched_to_small_labels_predicts_them_better() {
    // Labels within ±0.15, like our auto-pilot's: over [-1, 1] they fall
    // inside one channel of the centre and predictions shrink to 0.
    let small: Vec<Sample> = synthetic(1500, 21).into_iter().map(|s| Sample { steering: 0.15 * s.steering, ..s }).collect();
    let (train, test) = small.split_at(1000);
    let coder = InputCoder::new(7, FEATURES, &FeatureRange::Shared([0.0, 1.0])).unwrap();
    let mae = |range: [f32; 2]| {
        let mut model = QHebbModel::new(ModelParams { steer_range: range, tau: 0.002, ..params(PredictionRule::default()) }).unwrap();
        offline::train(&mut model, &coder, train, &TrainOptions { epochs: 2, order: Order::Random { seed: 5 } });
        let eval = offline::evaluate(&model, &coder, test, &Default::default()).unwrap();
        assert!(eval.predictions.iter().flatten().all(|p| (range[0]..=range[1]).contains(p)));
        (model, eval.stats.mae.unwrap())
    };
    let (_, wide) = mae([-1.0, 1.0]);
    let (matched, narrow) = mae([-0.2, 0.2]);
    assert!(narrow < 0.5 * wide, "matched range mae {narrow} vs [-1, 1] {wide}");
    // The range is part of the model file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.qhebb");
    matched.save(&path).unwrap();
    assert_eq!(QHebbModel::load(&path).unwrap().params().steer_range, [-0.2, 0.2]);
}

fn trained_model(rule: PredictionRule, n: usize) -> (QHebbModel, Vec<Sample>) {
    let samples = synthetic(n + 20, 8);
    let coder = InputCoder::new(7, FEATURES, &FeatureRange::default()).unwrap();
    let mut model = QHebbModel::new(ModelParams { gamma: 0.4, q: 3.0, ..params(rule) }).unwrap();
    offline::train(&mut model, &coder, &samples[..n], &TrainOptions::default());
    (model, samples)
}

#[test]
fn save_load_round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    for rule in [PredictionRule::Coherence { kappa: 4.0 }, PredictionRule::Plain] {
        // 600 frames at gamma 0.4, q 3: the scale has been renormalised.
        let (mut model, samples) = trained_model(rule, 600);
        let path = dir.path().join("model.qhebb");
        model.save(&path).unwrap();
        let mut loaded = QHebbModel::load(&path).unwrap();
        assert_eq!(loaded, model, "every field, the coherence cache included");
        assert_eq!(persist::to_bytes(&loaded), std::fs::read(&path).unwrap());
        // Both continue identically, bit for bit.
        let coder = InputCoder::new(7, FEATURES, &FeatureRange::default()).unwrap();
        offline::train(&mut model, &coder, &samples[600..], &TrainOptions::default());
        offline::train(&mut loaded, &coder, &samples[600..], &TrainOptions::default());
        let (a, b) = (model.to_dense(), loaded.to_dense());
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert_eq!(model.counters(), loaded.counters());
    }
}

#[test]
fn corrupt_truncated_and_foreign_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (model, _) = trained_model(PredictionRule::default(), 30);
    let good = persist::to_bytes(&model);
    let check = |bytes: &[u8], name: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        QHebbModel::load(&path).unwrap_err()
    };
    let mut flipped = good.clone();
    flipped[good.len() / 2] ^= 0x10;
    assert!(matches!(check(&flipped, "flip"), PersistError::Checksum { .. }));
    let mut header = good.clone();
    header[30] ^= 1; // inside gamma
    assert!(matches!(check(&header, "hdr"), PersistError::Checksum { .. }));
    for cut in [0, 5, 11, 40, good.len() - 1, good.len() / 2] {
        assert!(matches!(check(&good[..cut], "cut"), PersistError::Truncated { .. }), "cut at {cut}");
    }
    let mut longer = good.clone();
    longer.push(0);
    assert!(matches!(check(&longer, "long"), PersistError::Trailing { .. }));
    // The next version and the older one (which stored C, not C^q) alike.
    for other in [persist::VERSION + 1, persist::VERSION - 1] {
        let mut version = good.clone();
        version[8..12].copy_from_slice(&other.to_le_bytes());
        let err = check(&version, "ver");
        assert!(matches!(err, PersistError::Version { found, .. } if found == other));
        assert!(err.to_string().contains(&format!("version {other}")));
    }
    let mut magic = good.clone();
    magic[0] = b'X';
    assert!(matches!(check(&magic, "magic"), PersistError::Magic { .. }));
    assert!(matches!(QHebbModel::load(&dir.path().join("missing")), Err(PersistError::Io { .. })));
}

/// Sizes a file announces are bounded before anything is allocated: 2^31
/// channels with an empty matrix and a valid checksum (`k_out * inputs`
/// would wrap), a device that never ends, oversized parameters in a config.
#[test]
fn oversized_models_and_devices_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (model, _) = trained_model(PredictionRule::default(), 30);
    let mut crafted = persist::to_bytes(&model)[..persist::HEADER].to_vec();
    crafted[12..16].copy_from_slice(&(1u32 << 31).to_le_bytes());
    crafted[16..20].copy_from_slice(&(1u32 << 31).to_le_bytes());
    crafted[persist::HEADER - 8..].copy_from_slice(&0u64.to_le_bytes());
    let crc = crc32fast::hash(&crafted);
    crafted.extend_from_slice(&crc.to_le_bytes());
    let path = dir.path().join("huge.qhebb");
    std::fs::write(&path, &crafted).unwrap();
    let err = QHebbModel::load(&path).unwrap_err();
    assert!(matches!(&err, PersistError::Params { source: qhebb::ParamError::TooLarge { .. }, .. }), "{err}");
    assert!(err.to_string().contains("above the limit"), "{err}");
    let err = QHebbModel::load(std::path::Path::new("/dev/zero")).unwrap_err();
    assert!(err.to_string().contains("not a regular file"), "{err}");
    for p in [
        ModelParams { k_out: 100_000_000, ..ModelParams::default() },
        ModelParams { k_in: 1_000_000, ..ModelParams::default() },
        ModelParams { features: 4_000_000_000, ..ModelParams::default() },
        ModelParams { k_out: 1024, k_in: 1024, features: 2048, ..ModelParams::default() },
    ] {
        assert!(matches!(p.validate(), Err(qhebb::ParamError::TooLarge { .. })), "{p:?}");
    }
    assert!(ModelParams { k_out: 21, ..ModelParams::default() }.validate().is_ok());
}
