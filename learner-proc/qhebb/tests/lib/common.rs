//! Shared helpers of the integration tests: random coded inputs.

use qhebb::{ChannelCoder, SparseChannels};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `features` random values in [0, 1] coded with `k_in` channels.
pub fn random_input(rng: &mut ChaCha8Rng, features: usize, k_in: usize) -> Vec<SparseChannels> {
    let coder = ChannelCoder::new(k_in, 0.0, 1.0).expect("valid coder");
    (0..features).map(|_| coder.encode(rng.random::<f32>())).collect()
}

/// `|a - b| <= rel * |b|`, with entries below `floor` treated as zero.
pub fn close(a: f64, b: f64, rel: f64, floor: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(floor)
}
