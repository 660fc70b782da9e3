//! SIGSTOP of vision-proc in real-time mode: the missed deadlines are detected
//! at the first frame the stopped stage cannot deliver, blamed on vision, the
//! fallback applied; after SIGCONT the run recovers (controlled frames again)
//! and completes; a control that comes in after its deadline leaves its
//! spans in that frame's miss event. With a hang timeout longer than the
//! stop the stage is left alone; with a shorter one it is killed as hung and
//! restarted.
//!
//! The period is 300 ms, not the 20 Hz default: the dev build on the shared
//! 2-core machine needs ~110 ms a cycle, so at 50 ms every frame would miss
//! and a stop could not be told apart from the background.

use std::time::Duration;

use e2e_tests::{assert_all_accounted, assert_no_shm_left, by_stage, monotonic_ns, signal, Drive, Finished};

const FRAMES: u64 = 20;
const PERIOD_MS: u64 = 300;
const STOP: Duration = Duration::from_millis(1500);
/// Time from a deadline to its detection, allowing for a loaded machine.
const DETECTION_SLACK_NS: u64 = 30_000_000;

/// Stops vision for [`STOP`] about four frames into the run; returns the run
/// and the monotonic times of the stop and of the continue.
fn stop_vision(hang_ms: u64) -> (Finished, u64, u64) {
    let args = ["--mode", "realtime", "--period-ms", &PERIOD_MS.to_string(), "--hang-ms", &hang_ms.to_string()];
    let drive = Drive::start(&[&args[..], &["--frames", &FRAMES.to_string()]].concat());
    let pid = drive.stage_pid("vision");
    std::thread::sleep(Duration::from_millis(4 * PERIOD_MS));
    let stop_ns = monotonic_ns();
    signal(pid, libc::SIGSTOP);
    std::thread::sleep(STOP);
    // SAFETY: plain kill(2); the process may be gone (killed as hung).
    unsafe { libc::kill(pid, libc::SIGCONT) };
    let cont_ns = monotonic_ns();
    (drive.finish(), stop_ns, cont_ns)
}

/// Checks of both variants: detection within the frame the stop hit, blame,
/// recovery, accounting, cleanup.
fn assert_detected_and_recovered(run: &Finished, stop_ns: u64) {
    run.assert_success();
    let r = run.report();
    assert_all_accounted(r, FRAMES);
    let o = r.outcomes.as_str();
    let period_ns = PERIOD_MS * 1_000_000;
    let events = &r.miss_events;
    let first = events.iter().find(|e| e.detected_ns >= stop_ns).unwrap_or_else(|| panic!("no miss detected after the stop: {o}"));
    // The frame vision held at the stop is due within one period of it (at
    // most one more if vision had just finished its frame); the miss is seen
    // at its deadline.
    let (deadline, detected) = (first.deadline_ns, first.detected_ns);
    assert!(deadline <= stop_ns + 2 * period_ns, "first miss due {} ms after the stop", (deadline - stop_ns) / 1_000_000);
    assert!(detected - deadline <= DETECTION_SLACK_NS, "miss detected {} ms after its deadline", (detected - deadline) / 1_000_000);
    assert_eq!(first.stage, "vision", "{first:?}");
    eprintln!(
        "first miss: frame {} due {} ms after the stop, detected {:.2} ms after its deadline",
        first.frame_id,
        (deadline - stop_ns) / 1_000_000,
        (detected - deadline) as f64 / 1e6
    );
    // Recovery: controls again after the stop's misses, through to the end.
    let last_miss = o.rfind('m').expect("a miss");
    assert!(o[last_miss..].contains('c'), "no control after the stop: {o}");
    assert!(o.ends_with('c'), "the run did not recover: {o}: {}", run.stderr);
    assert_no_shm_left(r);
}

#[test]
fn stopped_stage_misses_then_recovers() {
    let (run, stop_ns, cont_ns) = stop_vision(5_000);
    assert_detected_and_recovered(&run, stop_ns);
    let r = run.report();
    let (o, period_ns) = (r.outcomes.as_str(), PERIOD_MS * 1_000_000);
    let events = &r.miss_events;
    // Every frame due while vision was stopped missed, blamed on vision.
    let during: Vec<_> = events.iter().filter(|e| e.deadline_ns > stop_ns + period_ns && e.deadline_ns < cont_ns).collect();
    let due_while_stopped = (cont_ns - stop_ns) / period_ns - 1;
    assert!(during.len() as u64 >= due_while_stopped, "{} misses while stopped, {due_while_stopped} frames due: {o}", during.len());
    assert!(during.iter().all(|e| e.stage == "vision"), "{during:?}");
    // After SIGCONT vision finishes a frame whose deadline has passed: its
    // control comes in late, and that frame's miss event keeps its spans. A
    // control is late when it arrives after the tick that follows its step,
    // so its cycle (step sent to control received) is longer than a period.
    let late: Vec<f64> = events.iter().filter_map(|e| e.late_spans_us.as_ref()?.get("cycle").copied()).collect();
    assert!(!late.is_empty(), "no miss event has a late control's spans: {events:?}");
    assert!(late.iter().all(|&us| us > (PERIOD_MS * 1000) as f64), "a late cycle shorter than the period: {late:?}");
    for stage in ["sim", "vision", "learner"] {
        assert_eq!(by_stage(&r.hang_kills, stage), 0, "{stage} killed although the stop was shorter than --hang-ms");
        assert_eq!(by_stage(&r.restarts, stage), 0, "{stage} restarted: {}", run.stderr);
    }
}

#[test]
fn stopped_stage_past_hang_timeout_is_restarted() {
    let (run, stop_ns, _) = stop_vision(600);
    assert_detected_and_recovered(&run, stop_ns);
    let r = run.report();
    assert_eq!(by_stage(&r.hang_kills, "vision"), 1, "{:?}", r.hang_kills);
    assert_eq!(by_stage(&r.restarts, "vision"), 1, "{:?}", r.restarts);
}
