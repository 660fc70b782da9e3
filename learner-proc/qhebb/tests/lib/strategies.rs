//! Each strategy's control and training decision on scripted inputs.

use qhebb::strategy::{build, AutopilotStrategy, GuidedEqual, GuidedLogistic, NoiseKind, NoisyStrategy, SiphonLearning, SiphonStrategy, StrategyConfig};
use qhebb::{Decoded, DriverMode, Strategy};

fn p(v: f32) -> Option<Decoded> {
    Some(Decoded { value: v, certainty: 1.0 })
}

#[test]
fn autopilot_applies_a_and_trains_on_disagreement() {
    let mut s = AutopilotStrategy::new(0.1);
    let d = s.decide(0.3, p(0.25));
    assert_eq!((d.applied, d.train, d.mode), (0.3, false, DriverMode::Autopilot));
    let d = s.decide(0.3, p(-0.2));
    assert_eq!((d.applied, d.train), (0.3, true));
    // No prediction counts as p = 0.
    assert!(!s.decide(0.05, None).train);
    assert!(s.decide(0.5, None).train);
    let c = s.counters();
    assert_eq!((c.frames, c.frames_autopilot, c.frames_train, c.takeovers), (4, 4, 2, 0));
}

#[test]
fn noisy_adds_bounded_seeded_noise_and_holds_it() {
    let mut s = NoisyStrategy::new(0.1, NoiseKind::Uniform { r: 0.25 }, 1, 42);
    let mut t = NoisyStrategy::new(0.1, NoiseKind::Uniform { r: 0.25 }, 1, 42);
    let mut distinct = std::collections::HashSet::new();
    for _ in 0..1000 {
        let d = s.decide(0.0, p(0.0));
        assert!(d.applied.abs() <= 0.25 && !d.train && d.mode == DriverMode::Autopilot);
        assert_eq!(d, t.decide(0.0, p(0.0)), "same seed, same draws");
        distinct.insert(d.applied.to_bits());
    }
    assert!(distinct.len() > 900, "a fresh draw every frame");
    // Clipped to [-1, 1]; the label a decides training, not u.
    let d = s.decide(0.95, p(0.95));
    assert!(d.applied <= 1.0 && !d.train);
    // Held for 4 frames.
    let mut h = NoisyStrategy::new(0.1, NoiseKind::Gaussian { sigma: 0.251 }, 4, 1);
    let draws: Vec<f32> = (0..12).map(|_| h.decide(0.0, p(0.0)).applied).collect();
    for block in draws.chunks(4) {
        assert!(block.iter().all(|&v| v == block[0]), "{draws:?}");
    }
    assert!(draws[0] != draws[4] && draws[4] != draws[8]);
    // Gaussian spread is about sigma.
    let mut g = NoisyStrategy::new(0.1, NoiseKind::Gaussian { sigma: 0.2 }, 1, 9);
    let v: Vec<f32> = (0..20000).map(|_| g.decide(0.0, p(0.0)).applied).collect();
    let sd = (v.iter().map(|x| x * x).sum::<f32>() / v.len() as f32).sqrt();
    assert!((sd - 0.2).abs() < 0.01, "sd {sd}");
}

#[test]
fn guided_blends() {
    let mut e = GuidedEqual::new(0.1);
    let d = e.decide(0.4, p(0.0));
    assert!((d.applied - 0.2).abs() < 1e-6 && d.train && d.mode == DriverMode::Blend);
    let mut l = GuidedLogistic::new(0.1, 20.0, 0.2);
    // At |p - a| = e0 the weight is 1/2.
    let d = l.decide(0.5, p(0.3));
    assert!((d.applied - 0.4).abs() < 1e-6 && d.train);
    // Far apart: the auto-pilot dominates; close: the model does.
    let d = l.decide(0.9, p(-0.1));
    let w = 1.0 / (1.0 + (20.0f32 * (1.0 - 0.2)).exp());
    assert!((d.applied - (w * -0.1 + (1.0 - w) * 0.9)).abs() < 1e-6);
    let d = l.decide(0.1, p(0.12));
    let w = 1.0 / (1.0 + (20.0f32 * (0.02 - 0.2)).exp());
    assert!((d.applied - (w * 0.12 + (1.0 - w) * 0.1)).abs() < 1e-6 && !d.train);
    assert_eq!(l.counters().frames_blend, 3);
}

#[test]
fn siphon_hysteresis() {
    let mut s = SiphonStrategy::new(0.05, 0.40, SiphonLearning::Always);
    // (a, p) -> expected driver, applied, train
    let script: [(f32, f32, DriverMode, bool); 8] = [
        (0.0, 0.1, DriverMode::Model, true), // 0.1 < t_high: model keeps driving, trains (> t_low)
        (0.0, 0.3, DriverMode::Model, true),
        (0.0, 0.5, DriverMode::Autopilot, true), // > t_high: take-over
        (0.0, 0.3, DriverMode::Autopilot, true), // between thresholds: auto-pilot keeps control
        (0.0, 0.06, DriverMode::Autopilot, true),
        (0.0, 0.04, DriverMode::Model, false),    // < t_low: back to the model
        (0.0, 0.3, DriverMode::Model, true),      // between: the model keeps driving
        (0.2, -0.3, DriverMode::Autopilot, true), // 0.5 > t_high: second take-over
    ];
    for (i, &(a, pv, mode, train)) in script.iter().enumerate() {
        let d = s.decide(a, p(pv));
        assert_eq!(d.mode, mode, "frame {i}");
        assert_eq!(d.train, train, "frame {i}");
        let want = if mode == DriverMode::Model { pv } else { a };
        assert_eq!(d.applied, want, "frame {i}");
    }
    let c = s.counters();
    assert_eq!((c.takeovers, c.frames_model, c.frames_autopilot, c.frames_train), (2, 4, 4, 7));
}

#[test]
fn siphon_corrections_trains_only_while_the_autopilot_corrects() {
    let mut s = build(&"siphon-corrections:0.05,0.40".parse().unwrap(), 0.1, 0).unwrap();
    // (a, p) -> expected driver, train
    let script: [(f32, f32, DriverMode, bool); 6] = [
        (0.0, 0.3, DriverMode::Model, false),    // off by more than t_low, but the model drives
        (0.0, 0.5, DriverMode::Autopilot, true), // take-over: the correction is learned
        (0.0, 0.2, DriverMode::Autopilot, true),
        (0.0, 0.04, DriverMode::Model, false), // agreement: control back, nothing to learn
        (0.0, 0.2, DriverMode::Model, false),
        (0.6, 0.1, DriverMode::Autopilot, true),
    ];
    for (i, &(a, pv, mode, train)) in script.iter().enumerate() {
        let d = s.decide(a, p(pv));
        assert_eq!((d.mode, d.train), (mode, train), "frame {i}");
    }
    assert_eq!(s.describe(), "siphon-corrections:0.05,0.4");
    assert_eq!(s.counters().frames_train, 3);
}

#[test]
fn build_refuses_bad_parameters() {
    assert!(build(&StrategyConfig::siphon(0.3, 0.1), 0.1, 0).is_err());
    assert!(build(&StrategyConfig::Noisy { noise: NoiseKind::Uniform { r: -0.1 }, hold: 1 }, 0.1, 0).is_err());
    assert!(build(&StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma: -0.1 }, hold: 1 }, 0.1, 0).is_err());
    assert!(build(&StrategyConfig::Noisy { noise: NoiseKind::Gaussian { sigma: 0.1 }, hold: 0 }, 0.1, 0).is_err());
    let mut s = build(&"siphon:0.01,0.15".parse().unwrap(), 0.1, 0).unwrap();
    assert_eq!(s.decide(0.0, p(0.2)).mode, DriverMode::Autopilot);
}

#[test]
fn manual_follows_whoever_the_person_chose() {
    use qhebb::strategy::{Driver, ManualStrategy, Person};
    let mut s = ManualStrategy::new(0.1);
    let person = |steer: f32, touched: bool, driver: Driver| Some(Person { steer, touched, driver });
    // (person, auto-pilot a, prediction p) -> (applied, train, mode)
    let cases = [
        (person(0.6, true, Driver::Person), 0.0, 0.1, (0.6, true, DriverMode::Person)),
        (person(0.15, false, Driver::Person), 0.0, 0.1, (0.15, false, DriverMode::Person)), // |p - label| <= tau
        (person(0.0, false, Driver::Model), 0.5, 0.3, (0.3, false, DriverMode::Model)),     // hands off: never trained
        (person(-0.4, true, Driver::Model), 0.5, 0.3, (-0.4, true, DriverMode::Person)),    // person-siphon
        (person(0.9, false, Driver::Autopilot), -0.2, 0.3, (-0.2, true, DriverMode::Autopilot)),
        (None, -0.2, -0.15, (-0.2, false, DriverMode::Autopilot)), // no viewer
    ];
    for (i, (who, a, pred, want)) in cases.into_iter().enumerate() {
        let label = s.take_person(who, a);
        let want_label = match who {
            Some(x) if x.steers() => x.steer,
            _ => a,
        };
        assert_eq!(label, want_label, "case {i}");
        // The same label without stepping (a re-acknowledged frame's control).
        assert_eq!(s.label(who, a), label, "case {i}");
        let d = s.decide(label, p(pred));
        assert_eq!((d.applied, d.train, d.mode), want, "case {i}");
    }
    let c = s.counters();
    assert_eq!((c.frames, c.frames_person, c.frames_model, c.frames_autopilot, c.frames_train), (6, 3, 1, 2, 3));
    // A replay takes the logged decision: the person is not there to ask.
    let logged = qhebb::strategy::Decision { applied: 0.7, train: true, mode: DriverMode::Person };
    assert_eq!(s.replay(0.7, p(0.0), logged), logged);
    assert!("manual".parse::<StrategyConfig>().is_ok());
    assert_eq!(build(&StrategyConfig::Manual, 0.1, 0).unwrap().describe(), "manual (tau 0.1)");
}
