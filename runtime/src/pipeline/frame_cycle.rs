//! The frame cycle: steps sent, every topic drained, each frame's control
//! accepted or its deadline missed (the fallback applied), the observer
//! told, segments chained; lockstep or real time (runtime.md).

use std::time::{Duration, Instant};

use shm_schemas::clock::monotonic_ns;
use shm_schemas::{event, source, stamp, Command, CommandKind, Control, Stage, Wheel};

use super::{wait, Carry, Core, Flow, FrameRecord, Outcome, Pending, Pipeline, Ports, HOUSEKEEPING};
use crate::config::Mode;
use crate::error::SuperviseError;
use crate::report::MissEvent;

/// Miss events kept in the report.
const MAX_MISS_EVENTS: usize = 10_000;

impl Pipeline {
    /// Runs `frames` frames (segments cycle through the town unless the
    /// observer picks them), calling `observer` with every frame's outcome.
    pub fn drive(&mut self, frames: u64, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Result<(), SuperviseError> {
        self.core.carry = None;
        self.drive_on(frames, observer)
    }

    /// As [`Pipeline::drive`], but goes on where the last drive stopped (the
    /// same segment, the car where it was) instead of starting segment 0.
    pub fn drive_on(&mut self, frames: u64, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Result<(), SuperviseError> {
        let ports = self.ports.as_ref().expect("ports live until finish");
        let core = &mut self.core;
        let ws = ports.endpoint.waitset()?;
        let attach = |l| ws.attach_notification(l).map_err(SuperviseError::WaitSet);
        let _g = [attach(ports.status.listener())?, attach(ports.frames.listener())?, attach(ports.features.listener())?, attach(ports.controls.listener())?];
        let _r = ports.recorded.as_ref().map(|r| attach(r.listener())).transpose()?;
        let mode = core.spec.mode;
        let period = core.spec.period;
        let first = core.report.frames_requested;
        let end = first + frames;
        core.report.frames_requested = end;
        let t0 = Instant::now();
        core.started.get_or_insert(t0);
        let mut next = first;
        let mut pending: Option<Pending> = None;
        let mut carry = core.carry.take().unwrap_or(Carry { apply: false, control: 0.0, source: source::LEARNER, segment: 0 });
        let mut next_tick = Instant::now();
        // The loop's errors (interruption, a dead child) still count the time
        // it ran: a failed run's report says how long it lasted.
        let mut run = || -> Result<(), SuperviseError> {
            let mut stop = false;
            loop {
                let now = Instant::now();
                let absent = core.housekeeping(now, true)?;
                // Lockstep waits for the stages, not the clock: time nobody
                // ran (the whole run SIGSTOPped, a starved machine) is not
                // the pending frame's. Real time keeps its ticks.
                if mode == Mode::Lockstep {
                    skip_absent(pending.as_mut(), &mut core.redelivery.hold, absent);
                }
                let controls = core.intake(ports, now)?;
                for c in controls {
                    match &pending {
                        Some(p) if p.frame_id == c.header.frame_id => {
                            pending = None;
                            let flow = core.accept(&c, &mut carry, observer);
                            stop |= core.apply_flow(flow, &mut carry);
                        }
                        _ => core.late(&c),
                    }
                }
                let now = Instant::now();
                // Deadline of the pending frame.
                let due = match mode {
                    Mode::Lockstep => pending.as_ref().is_some_and(|p| now >= p.deadline),
                    Mode::Realtime => pending.is_some() && now >= next_tick,
                };
                if due {
                    if let Some(p) = pending.take() {
                        let flow = core.miss(&p, &mut carry, observer);
                        stop |= core.apply_flow(flow, &mut carry);
                    }
                }
                // Lockstep waits for the recorder to be done with the last frame.
                let recording = match &mut core.recorder {
                    Some(r) => r.holds(now)?,
                    None => false,
                };
                if pending.is_none() && !recording && (next >= end || stop) {
                    break;
                }
                // Send the next step.
                let held = recording || core.redelivery.hold.is_some_and(|(_, until)| now < until);
                let send_now = match mode {
                    Mode::Lockstep => pending.is_none() && !held && core.slots.iter().all(|s| s.ready),
                    Mode::Realtime => now >= next_tick,
                };
                if send_now && next < end && !stop {
                    let sent_ns = core.send_step(ports, next, &carry)?;
                    let deadline = match mode {
                        Mode::Lockstep => now + core.spec.lockstep_deadline,
                        Mode::Realtime => next_tick + period,
                    };
                    let deadline_ns = sent_ns + deadline.saturating_duration_since(now).as_nanos() as u64;
                    pending = Some(Pending { frame_id: next, deadline, deadline_ns });
                    carry.apply = true;
                    next += 1;
                    if mode == Mode::Realtime {
                        next_tick += period;
                        // Never try to catch up a backlog of ticks: skip them.
                        if next_tick + period < now {
                            next_tick = now + period;
                        }
                    }
                }
                // Sleep until the next event, deadline, tick or housekeeping.
                let mut wake = Instant::now() + HOUSEKEEPING;
                if let Some(p) = &pending {
                    wake = wake.min(p.deadline);
                }
                if mode == Mode::Realtime {
                    wake = wake.min(next_tick);
                }
                wait(&ws, wake.saturating_duration_since(Instant::now()))?;
            }
            Ok(())
        };
        let result = run();
        // A drive stopped early (a pause, a save, the end of a segment) asked
        // for the frames it sent: the next drive numbers on from there.
        if result.is_ok() {
            core.report.frames_requested = next;
        }
        core.carry = Some(carry);
        let wall = t0.elapsed().as_secs_f64();
        core.report.wall_s += wall;
        core.report.frames_per_s = core.report.frames_accounted as f64 / core.report.wall_s.max(1e-9);
        result
    }
}

impl Core {
    /// Drains every topic; returns the controls, stamped on arrival.
    pub(super) fn intake(&mut self, ports: &Ports, now: Instant) -> Result<Vec<Control>, SuperviseError> {
        ports.status.drain_events();
        ports.frames.drain_events();
        ports.features.drain_events();
        ports.controls.drain_events();
        while let Some(s) = ports.status.receive()? {
            match s {
                Ok(s) => self.on_status(&s),
                Err(r) => self.refuse_status(r)?,
            }
        }
        while let Some(f) = ports.frames.receive()? {
            match f {
                Ok(f) => {
                    let id = f.header.frame_id;
                    self.last_frame = Some((id, f.info));
                    self.slot(Stage::Sim).progress.output(now, id);
                    self.slot(Stage::Vision).progress.input(now, id);
                    if f.info.events & event::SEGMENT_START != 0 {
                        self.report.segments_started += 1;
                    }
                }
                Err(r) => self.refuse("frame", "sim-proc", r)?,
            }
        }
        while let Some(f) = ports.features.receive()? {
            match f {
                Ok(f) => {
                    let id = f.header.frame_id;
                    self.slot(Stage::Vision).progress.output(now, id);
                    self.slot(Stage::Learner).progress.input(now, id);
                    match &mut self.redelivery.last_features {
                        Some(copy) => **copy = *f.payload(),
                        None => self.redelivery.last_features = Some(Box::new(*f.payload())),
                    }
                }
                Err(r) => self.refuse("features", "vision-proc", r)?,
            }
        }
        let mut out = Vec::new();
        while let Some(c) = ports.controls.receive()? {
            match c {
                Ok(c) => {
                    let mut c = *c.payload();
                    c.header.stamps[stamp::CONTROL_RECEIVED] = monotonic_ns();
                    self.slot(Stage::Learner).progress.output(now, c.header.frame_id);
                    let r = &mut self.redelivery;
                    r.last_control = r.last_control.max(Some(c.header.frame_id));
                    if r.hold.is_some_and(|(id, _)| id <= c.header.frame_id) {
                        r.hold = None;
                    }
                    out.push(c);
                }
                Err(r) => self.refuse("control", "learner-proc", r)?,
            }
        }
        self.take_wheel(ports)?;
        self.take_recorded(ports)?;
        self.redeliver(ports)?;
        Ok(out)
    }

    /// The latest wheel; `None` once a started viewer has exited (nobody is at the wheel).
    pub(super) fn live_wheel(&mut self) -> Option<Wheel> {
        let gone = self.viewer.as_mut().is_some_and(|v| v.exited().is_some());
        if gone {
            None
        } else {
            self.wheel
        }
    }

    /// Keeps the viewer's latest wheel.
    pub(super) fn take_wheel(&mut self, ports: &Ports) -> Result<(), SuperviseError> {
        let Some(wheel) = &ports.wheel else { return Ok(()) };
        while let Some(w) = wheel.receive()? {
            match w {
                Ok(w) => self.wheel = Some(*w.payload()),
                Err(r) => self.refuse("wheel", "viewer-proc", r)?,
            }
        }
        Ok(())
    }

    /// Takes the record node's acknowledgements.
    pub(super) fn take_recorded(&mut self, ports: &Ports) -> Result<(), SuperviseError> {
        let Some(acks) = &ports.recorded else { return Ok(()) };
        while let Some(a) = acks.receive()? {
            match a {
                Ok(a) => {
                    if let Some(r) = &mut self.recorder {
                        r.ack(a.header.frame_id);
                    }
                }
                Err(r) => self.refuse("recorded", "record-node", r)?,
            }
        }
        Ok(())
    }

    /// After a restarted learner's ready: the latest features again, if they
    /// were published before it (its subscriber may have missed them) and
    /// their control never came.
    pub(super) fn redeliver(&mut self, ports: &Ports) -> Result<(), SuperviseError> {
        let Some(ready_ns) = self.redelivery.ready_seen_ns.take() else { return Ok(()) };
        let r = &mut self.redelivery;
        let Some(f) = r.last_features.as_deref() else { return Ok(()) };
        let id = f.header.frame_id;
        if r.last_control.is_some_and(|c| c >= id) || f.header.stamps[stamp::FEATURES_PUBLISHED] >= ready_ns {
            return Ok(());
        }
        let mut loan = ports.features_out.loan()?;
        *loan.msg() = *f;
        loan.send()?;
        tracing::info!(frame = id, "re-delivered the features of frame {id} to the restarted learner");
        self.report.redelivered += 1;
        if self.spec.mode == Mode::Lockstep {
            r.hold = Some((id, Instant::now() + self.spec.lockstep_deadline));
        }
        Ok(())
    }

    pub(super) fn send_step(&mut self, ports: &Ports, frame_id: u64, carry: &Carry) -> Result<u64, SuperviseError> {
        let mut loan = ports.commands.loan()?;
        let c = loan.msg();
        *c = Command::new(self.version, self.run.run_id, CommandKind::Step, Stage::Sim.bit());
        c.header.frame_id = frame_id;
        c.segment = carry.segment;
        c.apply = carry.apply as u32;
        c.control = carry.control;
        c.control_source = carry.source;
        if let Some(w) = self.live_wheel() {
            c.hands = w.hands;
            c.weather = w.weather;
        }
        let t = monotonic_ns();
        c.header.stamps[stamp::STEP_SENT] = t;
        loan.send()?;
        self.slot(Stage::Sim).progress.input(Instant::now(), frame_id);
        Ok(t)
    }

    pub(super) fn record_outcome(&mut self, frame_id: u64, ch: char) {
        let idx = frame_id as usize;
        if self.report.outcomes.len() <= idx && idx < 1_000_000 {
            while self.report.outcomes.len() < idx {
                self.report.outcomes.push('?');
            }
            self.report.outcomes.push(ch);
        }
        self.report.frames_accounted += 1;
    }

    pub(super) fn accept(&mut self, c: &Control, carry: &mut Carry, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Flow {
        self.latency.record(&c.header);
        self.report.controlled += 1;
        self.report.trained_frames += c.trained as u64;
        self.record_outcome(c.header.frame_id, 'c');
        if self.spec.mode == Mode::Lockstep {
            if let Some(r) = &mut self.recorder {
                r.await_frame(c.header.frame_id);
            }
        }
        carry.control = c.applied;
        carry.source = source::LEARNER;
        let flow = observer(&FrameRecord {
            frame_id: c.header.frame_id,
            segment: c.info.segment,
            info: Some(c.info),
            outcome: Outcome::Controlled(*c),
            wheel: self.live_wheel(),
        });
        self.segment_end(c.info.events, carry, flow)
    }

    /// A control after its frame's deadline: counted and discarded; its
    /// spans go to the frame's miss event.
    pub(super) fn late(&mut self, c: &Control) {
        self.report.late_controls += 1;
        if let Some(e) = self.report.miss_events.iter_mut().rev().find(|e| e.frame_id == c.header.frame_id) {
            e.late_spans_us = Some(crate::latency::spans_us(&c.header));
            e.late_control = Some(c.header);
        }
    }

    pub(super) fn miss(&mut self, p: &Pending, carry: &mut Carry, observer: &mut dyn FnMut(&FrameRecord) -> Flow) -> Flow {
        let id = p.frame_id;
        let late_stage = Stage::ALL.into_iter().find(|s| self.slots[*s as usize].progress.last_output.is_none_or(|o| o < id)).unwrap_or(Stage::Learner);
        self.report.misses += 1;
        *self.report.misses_by_stage.entry(late_stage.name().into()).or_default() += 1;
        if self.report.miss_events.len() < MAX_MISS_EVENTS {
            self.report.miss_events.push(MissEvent {
                frame_id: id,
                stage: late_stage.name().into(),
                deadline_ns: p.deadline_ns,
                detected_ns: monotonic_ns(),
                late_spans_us: None,
                late_control: None,
            });
        }
        self.record_outcome(id, 'm');
        let info = self.last_frame.filter(|(fid, _)| *fid == id).map(|(_, i)| i);
        carry.control = info.map_or(0.0, |i| i.autopilot);
        carry.source = source::FALLBACK_AUTOPILOT;
        let flow = observer(&FrameRecord { frame_id: id, segment: carry.segment, info, outcome: Outcome::Missed { late_stage }, wheel: self.live_wheel() });
        self.segment_end(info.map_or(0, |i| i.events), carry, flow)
    }

    /// After a segment-ending event the next frame starts the next segment.
    pub(super) fn segment_end(&mut self, events: u32, carry: &mut Carry, flow: Flow) -> Flow {
        if flow == Flow::Continue && events & event::SEGMENT_END != 0 {
            let n = self.slots[Stage::Sim as usize].segments.max(1);
            return Flow::StartSegment((carry.segment + 1) % n);
        }
        flow
    }

    /// Returns true when the run must stop.
    pub(super) fn apply_flow(&mut self, flow: Flow, carry: &mut Carry) -> bool {
        match flow {
            Flow::Continue => false,
            Flow::Stop => true,
            Flow::StartSegment(s) => {
                carry.segment = s;
                carry.apply = false;
                false
            }
        }
    }
}

/// Moves lockstep's two timers on by `absent`, time nobody ran: the pending
/// frame's deadline and the hold for a re-delivered frame's control.
fn skip_absent(pending: Option<&mut Pending>, hold: &mut Option<(u64, Instant)>, absent: Duration) {
    if let Some(p) = pending {
        p.deadline += absent;
        p.deadline_ns += absent.as_nanos() as u64;
    }
    if let Some((_, until)) = hold {
        *until += absent;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_moves_the_pending_deadline_and_the_redelivery_hold_on() {
        let t = Instant::now();
        let gap = Duration::from_secs(7);
        let mut p = Pending { frame_id: 3, deadline: t, deadline_ns: 10 };
        let mut hold = Some((2, t));
        skip_absent(Some(&mut p), &mut hold, gap);
        assert_eq!((p.frame_id, p.deadline, p.deadline_ns), (3, t + gap, 10 + 7_000_000_000));
        assert_eq!(hold, Some((2, t + gap)));
        let mut none = None;
        skip_absent(None, &mut none, gap);
        assert_eq!(none, None);
    }
}
