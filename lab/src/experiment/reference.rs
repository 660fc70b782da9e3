//! The auto-pilot's own drive of a town (in-process physics, no
//! pipeline): the reference every suite and protocol check compares with.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::ExperimentError;

/// The auto-pilot driving a test town itself (physics only): the reference
/// for completion and steering jumps.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct AutopilotRow {
    pub town: String,
    pub completed: usize,
    pub segments: usize,
    pub jumps_per_100: Option<f64>,
    pub frames: usize,
}

/// Drives every segment of `town` (the first `limit`, if given) with the
/// auto-pilot (in-process physics).
pub fn autopilot_reference(town: &str, limit: Option<usize>, autopilot: sim::world::Autopilot) -> Result<AutopilotRow, ExperimentError> {
    let t = Arc::new(sim::town::Town::from_spec(town).map_err(|e| super::config::ConfigError::Town { spec: town.into(), message: e.to_string() })?);
    let config = autopilot.world();
    let (mut completed, mut steering) = (0, Vec::new());
    let count = limit.map_or(t.segments.len(), |n| n.min(t.segments.len()));
    for i in 0..count {
        let mut seg = Vec::new();
        let r = sim::drive::drive_segment(Arc::clone(&t), i, &config, |o| seg.push(o.state.steer))
            .map_err(|source| ExperimentError::Autopilot { town: town.to_string(), source })?;
        completed += usize::from(r.completed());
        steering.push(seg);
    }
    Ok(AutopilotRow {
        town: town.into(),
        completed,
        segments: count,
        jumps_per_100: crate::metrics::jumps_per_100(steering.iter().map(Vec::as_slice)),
        frames: steering.iter().map(Vec::len).sum(),
    })
}
