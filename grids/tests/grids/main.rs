//! The grids' integration tests, one binary (each links the whole stack).
mod dataset_pipeline;
mod tune_refuses_test_towns;
