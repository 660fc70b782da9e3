//! Perception for the learner: the exact GIST descriptor of a camera frame
//! (gist.md) and the channel coding of its features (learning.md).

pub mod channel;
