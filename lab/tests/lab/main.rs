//! The lab's integration tests, one binary (each links the whole stack).
mod profile_trace;
