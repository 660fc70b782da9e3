//! Driving a town's segments through the pipeline, one after the other,
//! and recording what happened on each (positions, steering, outcome).

use serde::{Deserialize, Serialize};
use shm_schemas::{event, FrameInfo};

use crate::metrics::{Outcome, Point, SegmentTrace};
use runtime::pipeline::{Flow, FrameRecord, Outcome as FrameOutcome, Pipeline};
use runtime::report::RunReport;
use runtime::SuperviseError;

/// One frame of a driven segment.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Sample {
    pub frame_id: u64,
    pub x: f32,
    pub y: f32,
    pub heading: f32,
    /// The auto-pilot's steering (the label).
    pub autopilot: f32,
    /// The model's prediction (`None`: no valid mode).
    pub predicted: Option<f32>,
    /// The control the strategy applied.
    pub applied: f32,
    pub trained: bool,
    /// Who drove: 0 auto-pilot, 1 model, 2 blend; 255 a missed deadline (fallback).
    pub mode: u8,
}

/// Mode value of a frame whose control missed its deadline.
pub const MODE_MISSED: u8 = 255;

/// A driven segment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SegmentDrive {
    pub town: String,
    pub segment: usize,
    pub outcome: Outcome,
    pub samples: Vec<Sample>,
}

impl SegmentDrive {
    /// Take-overs: frames where the auto-pilot took the wheel from the model.
    pub fn takeovers(&self) -> usize {
        self.samples.windows(2).filter(|w| w[0].mode != 0 && w[1].mode == 0).count()
    }

    /// The trace for the metrics: the segment's lane-centre route and the
    /// auto-pilot's own driven positions on it.
    pub fn trace(&self, route: &[Point], autopilot: Vec<Point>) -> SegmentTrace {
        SegmentTrace {
            segment: self.segment,
            model: self.samples.iter().map(|s| [s.x, s.y]).collect(),
            autopilot,
            route: route.to_vec(),
            outcome: self.outcome,
        }
    }
}

/// Everything one pipeline did over a town.
#[derive(Debug, Clone, Serialize)]
pub struct TownDrive {
    pub town: String,
    pub segments: Vec<SegmentDrive>,
    pub run: RunReport,
}

fn outcome_of(events: u32) -> Option<Outcome> {
    event::ending(events).map(|bit| match bit {
        event::COLLISION => Outcome::Collision,
        event::OFF_ROAD => Outcome::OffRoad,
        event::TIMEOUT => Outcome::TimeOut,
        _ => Outcome::Completed,
    })
}

fn sample(frame_id: u64, info: &FrameInfo, r: &FrameRecord) -> Sample {
    let base = Sample {
        frame_id,
        x: info.state.x,
        y: info.state.y,
        heading: info.state.heading,
        autopilot: info.autopilot,
        predicted: None,
        applied: info.autopilot,
        trained: false,
        mode: MODE_MISSED,
    };
    match r.outcome {
        FrameOutcome::Controlled(c) => Sample {
            predicted: (c.has_prediction != 0).then_some(c.predicted),
            applied: c.applied,
            trained: c.trained != 0,
            mode: c.mode.min(254) as u8,
            ..base
        },
        FrameOutcome::Missed { .. } => base,
    }
}

/// Drives `passes` passes over `segments` of the pipeline's town, each
/// segment until it ends (completed, collision, off road, time-out) or
/// `max_frames_per_segment` frames, in order. `on_frame` sees every sample
/// (progress display).
pub fn drive_segments(
    pipeline: &mut Pipeline,
    town: &str,
    segments: &[usize],
    passes: u32,
    max_frames_per_segment: u64,
    on_frame: &mut dyn FnMut(&Sample),
) -> Result<Vec<SegmentDrive>, SuperviseError> {
    let order: Vec<usize> = (0..passes).flat_map(|_| segments.iter().copied()).collect();
    let mut done: Vec<SegmentDrive> = Vec::with_capacity(order.len());
    let Some(&first) = order.first() else { return Ok(done) };
    // The pipeline starts on segment 0; ask for the first one explicitly.
    let mut current = SegmentDrive { town: town.into(), segment: first, outcome: Outcome::TimeOut, samples: Vec::new() };
    let mut started = false;
    let mut finished = false;
    let budget = max_frames_per_segment.saturating_mul(order.len() as u64 + 1) + 2;
    let mut observer = |r: &FrameRecord| -> Flow {
        if finished {
            return Flow::Stop;
        }
        let Some(info) = r.info else { return Flow::Continue };
        if !started {
            // Frames before the first requested segment started are not counted.
            if info.segment as usize == current.segment && info.events & event::SEGMENT_START != 0 {
                started = true;
            } else {
                return Flow::StartSegment(current.segment as u32);
            }
        }
        if info.segment as usize != current.segment {
            return Flow::Continue;
        }
        let s = sample(r.frame_id, &info, r);
        on_frame(&s);
        current.samples.push(s);
        let ended = outcome_of(info.events);
        let over = current.samples.len() as u64 >= max_frames_per_segment;
        if ended.is_none() && !over {
            return Flow::Continue;
        }
        current.outcome = ended.unwrap_or(Outcome::TimeOut);
        let next_index = done.len() + 1;
        let next = order.get(next_index).copied();
        let finished_one =
            std::mem::replace(&mut current, SegmentDrive { town: town.into(), segment: next.unwrap_or(0), outcome: Outcome::TimeOut, samples: Vec::new() });
        done.push(finished_one);
        match next {
            Some(n) => {
                started = false;
                Flow::StartSegment(n as u32)
            }
            None => {
                finished = true;
                Flow::Stop
            }
        }
    };
    pipeline.drive(budget, &mut observer)?;
    if !finished && !current.samples.is_empty() {
        done.push(current);
    }
    Ok(done)
}
