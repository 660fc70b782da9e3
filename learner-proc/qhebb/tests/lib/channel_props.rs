//! Property tests of the channel coder (issue 3): round trip, channel sum,
//! clamping, for any K >= 3 and range.

use proptest::prelude::*;
use qhebb::channel::ChannelCoder;

fn coder() -> impl Strategy<Value = (ChannelCoder, f32, f32)> {
    (3usize..=16, -100.0f32..100.0, 0.01f32..50.0).prop_map(|(k, lo, width)| (ChannelCoder::new(k, lo, lo + width).expect("valid coder"), lo, lo + width))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, rng_seed: proptest::test_runner::RngSeed::Fixed(3), ..ProptestConfig::default() })]

    #[test]
    fn round_trip_over_whole_range((c, lo, hi) in coder(), t in 0.0f32..=1.0) {
        let v = lo + t * (hi - lo);
        let mut dense = vec![0.0; c.channels()];
        c.encode_dense(v, &mut dense).unwrap();
        let d = c.decode(&dense).unwrap().expect("a valid mode");
        // 1e-6 of the range (f32 resolution of the value itself allowed).
        let tol = 1e-6 * (hi - lo) + 2.0 * f32::EPSILON * v.abs().max(lo.abs()).max(hi.abs());
        prop_assert!((d.value - v).abs() <= tol, "v {} got {} tol {}", v, d.value, tol);
        prop_assert!((d.certainty - 1.0).abs() < 1e-5);
    }

    #[test]
    fn three_channels_sum_to_one_and_a_half((c, lo, hi) in coder(), t in -0.5f32..1.5) {
        let s = c.encode(lo + t * (hi - lo));
        prop_assert!(s.first as usize + 3 <= c.channels());
        prop_assert!((s.values.iter().sum::<f32>() - 1.5).abs() < 1e-5);
    }

    #[test]
    fn outside_values_clamp((c, lo, hi) in coder(), over in 0.001f32..1e3) {
        prop_assert_eq!(c.encode(hi + over), c.encode(hi));
        prop_assert_eq!(c.encode(lo - over), c.encode(lo));
    }
}
