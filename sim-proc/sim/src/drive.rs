//! Driving segments with the auto-pilot (physics only), for the `drive`
//! command, the tests and the benchmark.

use std::io::Write;
use std::sync::Arc;

use crate::town::Town;
use crate::world::{Event, SimError, StepOutcome, World, WorldConfig};

/// How one segment ended.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentResult {
    pub segment: usize,
    pub frames: u64,
    /// The events of the final step.
    pub end_events: Vec<Event>,
    /// Largest distance from the route seen (metres).
    pub max_route_distance: f32,
}

impl SegmentResult {
    /// Completed without a collision or leaving the road on the way.
    pub fn completed(&self) -> bool {
        self.end_events == [Event::Completed]
    }
}

/// Drives `segment` with the auto-pilot until it ends; `on_frame` sees
/// every step.
pub fn drive_segment(town: Arc<Town>, segment: usize, config: &WorldConfig, mut on_frame: impl FnMut(&StepOutcome)) -> Result<SegmentResult, SimError> {
    let mut world = World::with_shared_town(town, segment, config)?;
    let mut max_route_distance = 0.0f32;
    loop {
        let out = world.step(world.autopilot_steer())?;
        max_route_distance = max_route_distance.max(out.state.route_distance);
        on_frame(&out);
        if out.done {
            return Ok(SegmentResult { segment, frames: out.state.frame, end_events: out.events, max_route_distance });
        }
    }
}

/// Percentiles of the auto-pilot's steering magnitude over a set of frames,
/// the figures docs/sim.md sets beside the thesis' description.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SteeringStats {
    pub frames: usize,
    /// |steering| at the 50th, 90th, 99th percentile and the maximum.
    pub p50: f32,
    pub p90: f32,
    pub p99: f32,
    pub max: f32,
    /// Share of frames with |steering| above 0.4 (siphon's t_high) and 0.9.
    pub above_0_4: f64,
    pub above_0_9: f64,
}

impl SteeringStats {
    /// Statistics of `steering` (any order; NaNs are not expected).
    pub fn of(steering: &[f32]) -> Self {
        if steering.is_empty() {
            return Self::default();
        }
        let mut a: Vec<f32> = steering.iter().map(|v| v.abs()).collect();
        a.sort_by(f32::total_cmp);
        let q = |p: f64| a[((p * (a.len() - 1) as f64).round() as usize).min(a.len() - 1)];
        let share = |t: f32| a.iter().filter(|&&v| v > t).count() as f64 / a.len() as f64;
        Self { frames: a.len(), p50: q(0.5), p90: q(0.9), p99: q(0.99), max: a[a.len() - 1], above_0_4: share(0.4), above_0_9: share(0.9) }
    }
}

impl std::fmt::Display for SteeringStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames, |steering| p50 {:.3} p90 {:.3} p99 {:.3} max {:.3}, above 0.4 {:.1} %, above 0.9 {:.1} %",
            self.frames,
            self.p50,
            self.p90,
            self.p99,
            self.max,
            100.0 * self.above_0_4,
            100.0 * self.above_0_9
        )
    }
}

/// CSV header of [`write_csv_row`].
pub const CSV_HEADER: &str = "time,segment,x,y,yaw,speed,steering,events";

/// One CSV line: time (s), segment, x, y (m), yaw (rad), speed (m/s),
/// steering (applied, [-1, 1]), events joined by `;`.
pub fn write_csv_row(out: &mut impl Write, segment: usize, o: &StepOutcome) -> std::io::Result<()> {
    let s = &o.state;
    let events: Vec<&str> = o.events.iter().map(Event::name).collect();
    writeln!(out, "{:.2},{},{:.3},{:.3},{:.4},{:.3},{:.4},{}", s.time, segment, s.pose.x, s.pose.y, s.pose.yaw, s.speed, s.steer, events.join(";"))
}
