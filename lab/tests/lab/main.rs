//! The lab's integration tests, one binary (each links the whole stack).
mod dataset_pipeline;
mod profile_trace;
mod tune_refuses_test_towns;
