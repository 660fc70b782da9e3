//! Channel coding with the cos² basis and 3 active channels (docs/learning-impl.md).
//!
//! One implementation shared by vision (the 2048 features) and the learner
//! (the steering label and the prediction).

use std::f32::consts::PI;

/// The three non-zero channels of one encoded value: channels
/// `first, first + 1, first + 2` hold `values`; every other channel is 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct SparseChannels {
    /// Index of the first active channel (0 ..= K - 3).
    pub first: u32,
    /// The three active channel values; they sum to 1.5.
    pub values: [f32; 3],
}

/// A decoded channel vector: the strongest valid mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decoded {
    /// The decoded value in `[lo, hi]`.
    pub value: f32,
    /// Confidence of the mode divided by 1.5 (1 for a single encoded value).
    pub certainty: f32,
}

/// Why a coder cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ChannelError {
    #[error("channel count K = {0} is below the minimum of 3")]
    TooFewChannels(usize),
    #[error("invalid coding range [{lo}, {hi}]: need finite lo < hi, at least {MIN_WIDTH} apart")]
    BadRange { lo: f32, hi: f32 },
    #[error("channel vector has length {got}, the coder has K = {expected}")]
    WrongLength { got: usize, expected: usize },
}

/// Encoder/decoder for K channels over `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelCoder {
    k: usize,
    lo: f32,
    hi: f32,
    /// Channels per unit of value: `(K - 2) / (hi - lo)`.
    scale: f32,
}

const TWO_PI_3: f32 = 2.0 * PI / 3.0;

/// The narrowest coding range: GIST features and steering are of order
/// 0.01 to 1, so a narrower one is a typo.
pub const MIN_WIDTH: f32 = 1e-6;

impl ChannelCoder {
    /// A coder with `k >= 3` channels over the finite range `lo < hi`.
    pub fn new(k: usize, lo: f32, hi: f32) -> Result<Self, ChannelError> {
        if k < 3 {
            return Err(ChannelError::TooFewChannels(k));
        }
        // A range narrower than MIN_WIDTH codes every real value outside it
        // (and [0, 1e-45] makes the scale infinite).
        if !(lo.is_finite() && hi.is_finite() && hi - lo >= MIN_WIDTH) {
            return Err(ChannelError::BadRange { lo, hi });
        }
        Ok(Self { k, lo, hi, scale: (k as f32 - 2.0) / (hi - lo) })
    }

    /// Number of channels K.
    pub fn channels(&self) -> usize {
        self.k
    }

    /// The coding range `(lo, hi)`.
    pub fn range(&self) -> (f32, f32) {
        (self.lo, self.hi)
    }

    /// Encodes `v` (clamped into the range; NaN encodes as `lo`, callers
    /// that must reject NaN check before).
    #[inline]
    pub fn encode(&self, v: f32) -> SparseChannels {
        let v = if v.is_nan() { self.lo } else { v.clamp(self.lo, self.hi) };
        let t = self.scale * (v - self.lo) + 0.5;
        let i = t.round().clamp(1.0, self.k as f32 - 2.0);
        let d = t - i;
        let c = |x: f32| {
            let c = (x * PI / 3.0).cos();
            c * c
        };
        SparseChannels { first: i as u32 - 1, values: [c(1.0 + d), c(d), c(1.0 - d)] }
    }

    /// Encodes `v` into a dense vector of length K (overwritten).
    pub fn encode_dense(&self, v: f32, out: &mut [f32]) -> Result<(), ChannelError> {
        if out.len() != self.k {
            return Err(ChannelError::WrongLength { got: out.len(), expected: self.k });
        }
        out.fill(0.0);
        let s = self.encode(v);
        out[s.first as usize..s.first as usize + 3].copy_from_slice(&s.values);
        Ok(())
    }

    /// Decodes the strongest valid mode of `c`; `None` when no window is
    /// valid (for example an all-zero vector): the decoder never invents a value.
    pub fn decode(&self, c: &[f32]) -> Result<Option<Decoded>, ChannelError> {
        Ok(strongest(self.modes(c)?).map(|m| self.decoded(m.r, m.confidence)))
    }

    /// Beyond docs/learning-impl.md's decoder: like [`ChannelCoder::decode`], but when
    /// a second, separate mode (a window sharing no channel with the
    /// strongest) is at least `ratio` times as strong, the value is the
    /// confidence-weighted mean of the two. Two balanced modes, such as the
    /// left and right corrections a model learns for a straight road, then
    /// give their middle instead of whichever is stronger by a hair.
    pub fn decode_blend(&self, c: &[f32], ratio: f32) -> Result<Option<Decoded>, ChannelError> {
        let Some(best) = strongest(self.modes(c)?) else { return Ok(None) };
        let second = strongest(self.modes(c)?.filter(|m| m.window.abs_diff(best.window) >= 3));
        Ok(Some(match second {
            Some(s) if s.confidence >= ratio * best.confidence => {
                let r = (best.r * best.confidence + s.r * s.confidence) / (best.confidence + s.confidence);
                self.decoded(r, best.confidence)
            }
            _ => self.decoded(best.r, best.confidence),
        }))
    }

    fn decoded(&self, r: f32, confidence: f32) -> Decoded {
        Decoded { value: ((r - 0.5) / self.scale + self.lo).clamp(self.lo, self.hi), certainty: confidence / 1.5 }
    }

    /// The valid windows of `c` (docs/learning-impl.md's decoder), in window order.
    fn modes<'a>(&self, c: &'a [f32]) -> Result<impl Iterator<Item = Mode> + 'a, ChannelError> {
        if c.len() != self.k {
            return Err(ChannelError::WrongLength { got: c.len(), expected: self.k });
        }
        let (cos1, sin1) = (TWO_PI_3.cos(), TWO_PI_3.sin());
        let (cos2, sin2) = ((2.0 * TWO_PI_3).cos(), (2.0 * TWO_PI_3).sin());
        Ok((0..=self.k - 3).filter_map(move |i| {
            let (a, b, d) = (c[i], c[i + 1], c[i + 2]);
            let confidence = a + b + d;
            // Also skips a NaN confidence.
            if confidence.is_nan() || confidence <= 0.0 {
                return None;
            }
            let re = a + b * cos1 + d * cos2;
            let im = b * sin1 + d * sin2;
            let mut phi = im.atan2(re);
            if phi < 0.0 {
                phi += 2.0 * PI;
            }
            let r = i as f32 + phi / TWO_PI_3;
            // Small slack absorbs rounding at the window edges.
            let eps = 1e-5;
            if r < i as f32 + 0.5 - eps || r > i as f32 + 1.5 + eps {
                return None;
            }
            Some(Mode { window: i, confidence, r })
        }))
    }
}

/// A valid decoding window: its first channel, confidence and position.
#[derive(Debug, Clone, Copy)]
struct Mode {
    window: usize,
    confidence: f32,
    r: f32,
}

/// The most confident of `modes` (the first of equals).
fn strongest(modes: impl Iterator<Item = Mode>) -> Option<Mode> {
    let mut best: Option<Mode> = None;
    for m in modes {
        if best.is_none_or(|b| m.confidence > b.confidence) {
            best = Some(m);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_sum() {
        for k in [3usize, 5, 7, 9, 12] {
            let coder = ChannelCoder::new(k, -1.0, 1.0).unwrap();
            let mut dense = vec![0.0; k];
            for n in 0..=2000 {
                let v = -1.0 + 2.0 * n as f32 / 2000.0;
                coder.encode_dense(v, &mut dense).unwrap();
                let sum: f32 = dense.iter().sum();
                assert!((sum - 1.5).abs() < 1e-5, "k={k} v={v} sum={sum}");
                let d = coder.decode(&dense).unwrap().expect("a valid mode");
                assert!((d.value - v).abs() < 1e-5, "k={k} v={v} got {}", d.value);
                assert!((d.certainty - 1.0).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn centre_channel_is_mid_range() {
        let coder = ChannelCoder::new(7, -1.0, 1.0).unwrap();
        let s = coder.encode(0.0);
        assert_eq!(s.first, 2);
        assert!((s.values[1] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn zero_vector_decodes_to_nothing() {
        let coder = ChannelCoder::new(7, -1.0, 1.0).unwrap();
        assert_eq!(coder.decode(&[0.0; 7]).unwrap(), None);
    }

    /// Two encoded values summed: `decode` takes the stronger mode,
    /// `decode_blend` their weighted middle once the weaker is strong enough.
    #[test]
    fn blend_meets_two_balanced_modes_in_the_middle() {
        let coder = ChannelCoder::new(9, -0.2, 0.2).unwrap();
        let (mut a, mut b) = (vec![0.0; 9], vec![0.0; 9]);
        coder.encode_dense(-0.1, &mut a).unwrap();
        coder.encode_dense(0.1, &mut b).unwrap();
        let mix: Vec<f32> = a.iter().zip(&b).map(|(x, y)| 0.45 * x + 0.55 * y).collect();
        let strongest = coder.decode(&mix).unwrap().unwrap();
        assert!((strongest.value - 0.1).abs() < 1e-5, "{strongest:?}");
        let blended = coder.decode_blend(&mix, 0.8).unwrap().unwrap();
        assert!((blended.value - 0.01).abs() < 1e-5, "{blended:?}");
        assert_eq!(blended.certainty, strongest.certainty);
        // The weaker mode below the ratio: the strongest alone.
        assert_eq!(coder.decode_blend(&mix, 0.9).unwrap(), Some(strongest));
        // One mode only: the same as decode.
        assert_eq!(coder.decode_blend(&b, 0.5).unwrap(), coder.decode(&b).unwrap());
        assert_eq!(coder.decode_blend(&[0.0; 9], 0.5).unwrap(), None);
    }

    #[test]
    fn out_of_range_clamps() {
        let coder = ChannelCoder::new(5, 0.0, 2.0).unwrap();
        assert_eq!(coder.encode(7.0), coder.encode(2.0));
        assert_eq!(coder.encode(-3.0), coder.encode(0.0));
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert_eq!(ChannelCoder::new(2, 0.0, 1.0), Err(ChannelError::TooFewChannels(2)));
        assert!(ChannelCoder::new(5, 1.0, 1.0).is_err());
        assert!(ChannelCoder::new(5, f32::NAN, 1.0).is_err());
    }
}
