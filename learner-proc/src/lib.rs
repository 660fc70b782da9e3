//! learner-proc
