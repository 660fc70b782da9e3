//! Which frames a recording holds, and with what: the record node's choice,
//! apart from its ports. A drive (`supervisor record`) records every
//! `stride`-th frame from the start of its first segment, each with its
//! features; a taught run (`supervisor teach --record`) records every frame
//! whose control came, with the person at the wheel.

use std::collections::VecDeque;

use recording::schema::PersonMsg;
use recording::RecordedFrame;
use shm_schemas::{driver, event, Control, FrameInfo};

/// A camera frame copied out of shared memory.
#[derive(Debug, Clone)]
pub struct FrameCopy {
    pub id: u64,
    pub sim_time_ns: u64,
    pub info: FrameInfo,
    pub pixels: Vec<u8>,
}

/// How frames are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// Every `stride`-th frame, counted from the first frame of
    /// `first_segment` that starts it (from the first frame when `None`).
    Drive { stride: u64, first_segment: Option<u32> },
    /// Every frame whose control came (a taught run).
    Person,
}

/// Frames kept for a control that may still come.
const KEPT: usize = 8;

/// The chooser: fed the run's messages in order, it says which frames are
/// done with (acknowledged) and which are recorded.
#[derive(Debug)]
pub struct Selector {
    choice: Choice,
    pass: u32,
    /// Recorded index of the next frame (over the whole recording).
    index: u64,
    started: bool,
    /// Frames counted since the start.
    seen: u64,
    frames: VecDeque<FrameCopy>,
    features: VecDeque<(u64, Vec<f32>)>,
    /// Frames due that had no features (or, taught, no frame or features) in time.
    pub skipped: u64,
}

impl Selector {
    pub fn new(choice: Choice, pass: u32, first_index: u64) -> Self {
        Self { choice, pass, index: first_index, started: false, seen: 0, frames: VecDeque::new(), features: VecDeque::new(), skipped: 0 }
    }

    /// A camera frame; the frames done with (to acknowledge).
    pub fn frame(&mut self, f: FrameCopy) -> Vec<u64> {
        let mut done = Vec::new();
        match self.choice {
            Choice::Drive { stride, first_segment } => {
                // A frame still waiting for its features when the next one
                // comes had none in time (a missed deadline): left out.
                if let Some(old) = self.frames.pop_front() {
                    self.skipped += 1;
                    tracing::warn!("frame {} has no features (deadline missed): not recorded", old.id);
                    done.push(old.id);
                }
                if !self.started {
                    let i = &f.info;
                    self.started = first_segment.is_none_or(|s| i.segment == s && i.events & event::SEGMENT_START != 0);
                }
                let due = self.started && self.seen.is_multiple_of(stride.max(1));
                if self.started {
                    self.seen += 1;
                }
                if due {
                    self.frames.push_back(f);
                } else {
                    done.push(f.id);
                }
            }
            Choice::Person => {
                self.frames.push_back(f);
                if self.frames.len() > KEPT {
                    self.frames.pop_front();
                }
            }
        }
        done
    }

    /// A frame's features; the frame recorded with them, when it was due.
    pub fn features(&mut self, id: u64, gist: &[f32]) -> Option<RecordedFrame> {
        match self.choice {
            Choice::Drive { .. } => {
                let at = self.frames.iter().position(|f| f.id == id)?;
                let f = self.frames.remove(at)?;
                Some(self.recorded(f, gist.to_vec()))
            }
            Choice::Person => {
                self.features.push_back((id, gist.to_vec()));
                if self.features.len() > KEPT {
                    self.features.pop_front();
                }
                None
            }
        }
    }

    /// A control (taught runs): its frame, recorded with the person at the wheel.
    pub fn control(&mut self, c: &Control) -> Option<(RecordedFrame, PersonMsg)> {
        if self.choice != Choice::Person {
            return None;
        }
        let id = c.header.frame_id;
        let frame = self.frames.iter().position(|f| f.id == id).and_then(|at| self.frames.remove(at));
        let gist = self.features.iter().position(|(g, _)| *g == id).and_then(|at| self.features.remove(at));
        let (Some(frame), Some((_, gist))) = (frame, gist) else {
            self.skipped += 1;
            return None;
        };
        let hands = frame.info.hands;
        let recorded = self.recorded(frame, gist);
        let person = PersonMsg {
            frame: recorded.index(),
            steer: hands.steer,
            touched: hands.touched != 0,
            driver: driver::name(hands.driver).into(),
            applied: c.applied,
            label: c.label,
            trained: c.trained != 0,
        };
        Some((recorded, person))
    }

    /// The frame last recorded was not written after all (dropped): its
    /// index goes to the next one, so that indices stay consecutive.
    pub fn unrecord(&mut self) {
        self.index = self.index.saturating_sub(1);
    }

    /// The recorded index the next frame gets.
    pub fn next_index(&self) -> u64 {
        self.index
    }

    fn recorded(&mut self, f: FrameCopy, gist: Vec<f32>) -> RecordedFrame {
        let weather = sim::render::Weather::NAMES.get(f.info.weather as usize).copied().unwrap_or("clear");
        let r = RecordedFrame::new(self.index, self.pass, weather, f.sim_time_ns, &f.info, f.pixels, gist);
        self.index += 1;
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(id: u64, segment: u32, starts: bool) -> FrameCopy {
        let info = FrameInfo { segment, events: if starts { event::SEGMENT_START } else { 0 }, ..FrameInfo::default() };
        FrameCopy { id, sim_time_ns: id * 50_000_000, info, pixels: vec![0; 3] }
    }

    #[test]
    fn a_drive_records_every_stride_th_frame_from_its_first_segment() {
        let mut s = Selector::new(Choice::Drive { stride: 2, first_segment: Some(3) }, 1, 10);
        // Segment 0's start is not the drive's: done with at once.
        assert_eq!(s.frame(frame(0, 0, true)), vec![0]);
        let mut recorded = Vec::new();
        for id in 1..6 {
            let done = s.frame(frame(id, 3, id == 1));
            if let Some(r) = s.features(id, &[id as f32]) {
                recorded.push((r.index(), r.state.pass, r.gist[0]));
            } else {
                assert_eq!(done, vec![id], "frame {id} not due is done with when it comes");
            }
        }
        assert_eq!(recorded, vec![(10, 1, 1.0), (11, 1, 3.0), (12, 1, 5.0)]);
        assert_eq!(s.next_index(), 13);
        s.unrecord();
        assert_eq!(s.next_index(), 12, "a dropped frame gives its index back");
        assert_eq!(s.skipped, 0);
    }

    #[test]
    fn a_due_frame_without_features_in_time_is_skipped_and_counted() {
        let mut s = Selector::new(Choice::Drive { stride: 1, first_segment: None }, 0, 0);
        assert!(s.frame(frame(0, 0, true)).is_empty());
        // Frame 1 comes before frame 0's features: 0 is given up.
        assert_eq!(s.frame(frame(1, 0, false)), vec![0]);
        assert!(s.features(0, &[0.0]).is_none(), "late features record nothing");
        assert_eq!(s.features(1, &[1.0]).map(|r| r.index()), Some(0));
        assert_eq!(s.skipped, 1);
    }

    #[test]
    fn a_taught_run_records_the_frames_whose_control_came() {
        let mut s = Selector::new(Choice::Person, 0, 0);
        let header = shm_schemas::Header::new(shm_schemas::SCHEMA_VERSION, shm_schemas::MessageKind::Control, 0, 0);
        let mut c =
            Control { header, info: FrameInfo::default(), applied: 0.0, predicted: 0.0, certainty: 0.0, has_prediction: 0, label: 0.0, mode: 0, trained: 0 };
        for id in 0..3 {
            s.frame(frame(id, 0, id == 0));
            s.features(id, &[id as f32]);
        }
        c.header.frame_id = 1;
        c.applied = 0.25;
        let (r, p) = s.control(&c).expect("frame 1 and its features are kept");
        assert_eq!((r.index(), r.gist[0], p.frame, p.applied), (0, 1.0, 0, 0.25));
        c.header.frame_id = 7;
        assert!(s.control(&c).is_none(), "a control of a frame never seen records nothing");
        assert_eq!(s.skipped, 1);
    }
}
