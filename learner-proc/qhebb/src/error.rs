//! Why a frame or sample is refused by the model.

/// A frame, sample or label the model refuses; the matrix is left untouched
/// and the frame is counted as rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    #[error("input has {got} features, the model expects {expected}")]
    InputLength { got: usize, expected: usize },
    #[error("feature {index} is not finite ({value})")]
    NonFiniteFeature { index: usize, value: f32 },
    #[error("coded feature {index} starts at channel {first}, beyond K_in - 3 = {max}")]
    ChannelIndex { index: usize, first: u32, max: usize },
    #[error("coded feature {index} has a negative or non-finite channel value ({value})")]
    ChannelValue { index: usize, value: f32 },
    #[error("steering label {0} is not finite")]
    NonFiniteLabel(f32),
    #[error("auto-pilot steering {0} is not finite")]
    NonFiniteAutopilot(f32),
}
