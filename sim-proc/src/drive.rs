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
pub fn drive_segment(
    town: Arc<Town>,
    segment: usize,
    config: &WorldConfig,
    mut on_frame: impl FnMut(&StepOutcome),
) -> Result<SegmentResult, SimError> {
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

/// CSV header of [`write_csv_row`].
pub const CSV_HEADER: &str = "time,segment,x,y,yaw,speed,steering,events";

/// One CSV line: time (s), segment, x, y (m), yaw (rad), speed (m/s),
/// steering (applied, [-1, 1]), events joined by `;`.
pub fn write_csv_row(out: &mut impl Write, segment: usize, o: &StepOutcome) -> std::io::Result<()> {
    let s = &o.state;
    let events: Vec<&str> = o.events.iter().map(Event::name).collect();
    writeln!(
        out,
        "{:.2},{},{:.3},{:.3},{:.4},{:.3},{:.4},{}",
        s.time,
        segment,
        s.pose.x,
        s.pose.y,
        s.pose.yaw,
        s.speed,
        s.steer,
        events.join(";")
    )
}
