//! sim-proc
