//! The O(nnz(D)) model matches the literal dense formulas (update and both
//! prediction rules) over the whole tuning grid of (gamma, q).

use super::common;

use qhebb::dense_reference::DenseQHebb;
use qhebb::{ModelParams, PredictionRule, QHebbModel};
use rand::Rng;

const REL: f64 = 1e-6;
/// Entries are <= 1; below this they are insignificant (and the dense
/// formula flushes them to zero once `c^q` underflows).
const FLOOR: f64 = 1e-12;

fn assert_matrix_matches(fast: &QHebbModel, dense: &DenseQHebb, what: &str) {
    let got = fast.to_dense();
    for (i, (&g, &w)) in got.iter().zip(&dense.c).enumerate() {
        assert!(common::close(g, w, REL, FLOOR), "{what}: entry {i}: fast {g:e} dense {w:e}");
    }
}

fn assert_prediction_matches(fast: &QHebbModel, dense: &mut DenseQHebb, x: &[qhebb::SparseChannels], what: &str) {
    dense.params.prediction = fast.params().prediction;
    let want = dense.predict_channels(x);
    let mut got = vec![0.0; want.len()];
    fast.predict_channels(x, &mut got).unwrap();
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (k, (&g, &w)) in got.iter().zip(&want).enumerate() {
        assert!(common::close(g, w, REL, FLOOR * scale.max(1e-300)), "{what}: y[{k}] fast {g:e} dense {w:e}");
    }
}

#[test]
fn fast_update_and_predictions_match_dense_over_the_grid() {
    let features = 64;
    let mut config = 0u64;
    for gamma in [0.025, 0.05, 0.1, 0.2, 0.4] {
        for q in 3..=9 {
            config += 1;
            let k_out = [5, 7, 9][(config % 3) as usize];
            let base = ModelParams { k_out, k_in: 7, features, gamma, q: q as f64, tau: 0.0, ..Default::default() };
            let coherence = ModelParams { prediction: PredictionRule::Coherence { kappa: 8.0 }, ..base };
            let plain = ModelParams { prediction: PredictionRule::Plain, ..base };
            let mut fast_coh = QHebbModel::new(coherence).unwrap();
            // Renormalises every few updates, so that path is compared too.
            let mut fast_renorm =
                QHebbModel::new(ModelParams { prediction: PredictionRule::Coherence { kappa: 2.0 }, ..base }).unwrap().with_renorm_threshold(0.5);
            let mut fast_plain = QHebbModel::new(plain).unwrap();
            let mut dense = DenseQHebb::new(base);
            let mut rng = common::rng(config);
            for n in 0..1000 {
                let x = common::random_input(&mut rng, features, 7);
                let a: f32 = rng.random_range(-1.0..=1.0);
                for m in [&mut fast_coh, &mut fast_renorm, &mut fast_plain] {
                    let out = m.train_decided(&x, a, |_| true).unwrap();
                    assert!(out.trained);
                }
                dense.update(&x, a);
                if n % 97 == 0 || n == 999 {
                    let what = format!("gamma {gamma} q {q} K {k_out} after {} updates", n + 1);
                    assert_matrix_matches(&fast_coh, &dense, &what);
                    assert_matrix_matches(&fast_renorm, &dense, &format!("{what} (renormalising)"));
                    assert_matrix_matches(&fast_plain, &dense, &format!("{what} (plain)"));
                    let probe = common::random_input(&mut rng, features, 7);
                    for m in [&fast_coh, &fast_renorm, &fast_plain] {
                        assert_prediction_matches(m, &mut dense, &probe, &what);
                        assert_prediction_matches(m, &mut dense, &x, &what);
                    }
                }
            }
            assert_eq!(fast_coh.counters().frames_trained, 1000);
        }
    }
}

#[test]
fn gamma_one_replaces_the_matrix() {
    let params = ModelParams { k_out: 5, features: 8, gamma: 1.0, q: 3.0, ..Default::default() };
    let mut fast = QHebbModel::new(params).unwrap();
    let mut dense = DenseQHebb::new(params);
    let mut rng = common::rng(7);
    for _ in 0..20 {
        let x = common::random_input(&mut rng, 8, 7);
        let a: f32 = rng.random_range(-1.0..=1.0);
        fast.train_decided(&x, a, |_| true).unwrap();
        dense.update(&x, a);
        assert_matrix_matches(&fast, &dense, "gamma 1");
        assert_prediction_matches(&fast, &mut dense, &x, "gamma 1");
    }
}

#[test]
fn the_test_can_fail_on_a_wrong_update() {
    // A dense reference with another q must not match: the comparison has teeth.
    let params = ModelParams { k_out: 7, features: 16, gamma: 0.1, q: 5.0, ..Default::default() };
    let mut fast = QHebbModel::new(params).unwrap();
    let mut dense = DenseQHebb::new(ModelParams { q: 4.0, ..params });
    let mut rng = common::rng(3);
    for _ in 0..50 {
        let x = common::random_input(&mut rng, 16, 7);
        let a: f32 = rng.random_range(-1.0..=1.0);
        fast.train_decided(&x, a, |_| true).unwrap();
        dense.update(&x, a);
    }
    let got = fast.to_dense();
    assert!(got.iter().zip(&dense.c).any(|(&g, &w)| !common::close(g, w, REL, FLOOR)));
}
