//! `supervisor profile`: a real-time run measured from the stamps every
//! message carries (docs/profile.md): per stage, sub-stage and IPC hop and
//! end to end, the percentiles and jitter; the cycle's tick jitter; deadline
//! misses; CPU time per process (/proc). Writes `profile.json`, PNG plots
//! (histograms, latency over time) and `trace.json` (Chrome trace event
//! format: opens in Perfetto or chrome://tracing).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use serde::Serialize;
use serde_json::json;
use shm_schemas::{stamp, Header, Stage};

use crate::output;
use crate::plot::{Chart, Style};
use crate::procfs;
use runtime::latency::{self, LatencyBook, SpanSummary, SPANS};
use runtime::pipeline::{Flow, Outcome, Pipeline};
use runtime::report::RunReport;
use runtime::{Mode, RunSpec, StartError, SuperviseError};

/// Why a profile did not complete.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    #[error("starting the pipeline: {0}")]
    Start(#[from] StartError),
    #[error("driving: {0}")]
    Drive(#[from] SuperviseError),
    #[error(transparent)]
    Output(#[from] output::OutputError),
}

/// CPU use of one stage's process over the profile.
#[derive(Debug, Clone, Serialize)]
pub struct CpuUse {
    pub pid: u32,
    pub cpu_s: f64,
    /// `cpu_s` over the wall time (1.0 = one core busy).
    pub cores: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ProfileReport {
    pub seconds: f64,
    pub period_ms: f64,
    pub frames: u64,
    pub controlled: u64,
    pub misses: u64,
    pub misses_by_stage: BTreeMap<String, u64>,
    /// Per span ([`latency::SPANS`]): p50 .. p99.9, max, jitter (stdev).
    pub spans_us: BTreeMap<String, SpanSummary>,
    /// |interval between consecutive steps - period|.
    pub tick_jitter_us: SpanSummary,
    /// By process: the three stages (the process alive at the end; a
    /// restarted stage counts from its restart) and `supervisor`.
    pub cpu: BTreeMap<String, CpuUse>,
    pub run: RunReport,
}

/// Runs the pipeline in real time for `seconds` and writes the profile to `out`.
pub fn profile(mut spec: RunSpec, seconds: f64, out: &Path) -> Result<ProfileReport, ProfileError> {
    spec.mode = Mode::Realtime;
    output::create_dir(out)?;
    let period = spec.period;
    let frames = (seconds / period.as_secs_f64()).ceil().max(1.0) as u64;
    let mut pipeline = Pipeline::start(spec)?;
    tracing::info!("iox2: {}", pipeline.run().iox2_command());
    let mut pids: BTreeMap<String, u32> = pipeline.pids().into_iter().map(|(s, p)| (s.name().to_string(), p)).collect();
    pids.insert("supervisor".into(), std::process::id());
    let cpu0: BTreeMap<u32, Duration> = pids.values().filter_map(|&p| procfs::cpu_time(p).map(|c| (p, c))).collect();
    let t0 = Instant::now();
    // The headers of the controls that came in time.
    let mut stamped: Vec<Header> = Vec::with_capacity(frames as usize);
    let mut missed: Vec<(u64, Stage)> = Vec::new();
    let outcome = pipeline.drive(frames, &mut |r| {
        match &r.outcome {
            Outcome::Controlled(c) => stamped.push(c.header),
            Outcome::Missed { late_stage } => missed.push((r.frame_id, *late_stage)),
        }
        Flow::Continue
    });
    let wall = t0.elapsed().as_secs_f64();
    let mut cpu = BTreeMap::new();
    let mut now_pids: BTreeMap<String, u32> = pipeline.pids().into_iter().map(|(s, p)| (s.name().to_string(), p)).collect();
    now_pids.insert("supervisor".into(), std::process::id());
    for (name, pid) in now_pids {
        if let Some(c) = procfs::cpu_time(pid) {
            let cpu_s = c.saturating_sub(cpu0.get(&pid).copied().unwrap_or_default()).as_secs_f64();
            cpu.insert(name, CpuUse { pid, cpu_s, cores: cpu_s / wall.max(1e-9) });
        }
    }
    let run = pipeline.finish();
    outcome?;
    let late: Vec<Header> = run.miss_events.iter().filter_map(|e| e.late_control).collect();
    let mut tick = latency::histogram();
    let period_ns = period.as_nanos() as i64;
    for w in stamped.windows(2).filter(|w| w[1].frame_id == w[0].frame_id + 1) {
        let dt = w[1].stamps[stamp::STEP_SENT] as i64 - w[0].stamps[stamp::STEP_SENT] as i64;
        let _ = tick.record((dt - period_ns).unsigned_abs().max(1));
    }
    let mut book = LatencyBook::new();
    for h in &stamped {
        book.record(h);
    }
    let report = ProfileReport {
        seconds: wall,
        period_ms: period.as_secs_f64() * 1e3,
        frames: run.frames_accounted,
        controlled: run.controlled,
        misses: run.misses,
        misses_by_stage: run.misses_by_stage.clone(),
        spans_us: book.summary(),
        tick_jitter_us: latency::summarise(&tick),
        cpu,
        run,
    };
    let json_path = out.join("profile.json");
    let text = crate::provenance::stamped_json(&report).map_err(output::json(&json_path))?;
    output::write(&json_path, text)?;
    plots(&book, &stamped, out)?;
    let trace_path = out.join("trace.json");
    let trace = trace(&stamped, &missed, &late, &pids);
    output::write(&trace_path, serde_json::to_string(&trace).map_err(output::json(&trace_path))?)?;
    Ok(report)
}

/// Histograms of the sub-stages, hops and end to end (one figure of small
/// multiples, in the order of [`SPANS`]), and latency over time.
fn plots(book: &LatencyBook, stamped: &[Header], out: &Path) -> Result<(), output::OutputError> {
    let mut histograms = Vec::new();
    for (name, _, _) in SPANS {
        let Some(h) = book.histogram(name).filter(|h| !h.is_empty()) else { continue };
        // 40 bins up to the p99.9 (beyond: the last bin).
        let top = h.value_at_quantile(0.999).max(h.min() + 40) as f64;
        let width = top / 40.0;
        let mut bins = [0u64; 40];
        for v in h.iter_recorded() {
            let b = ((v.value_iterated_to() as f64 / width) as usize).min(39);
            bins[b] += v.count_at_value();
        }
        // Milliseconds, the unit of the printed table.
        let pts = bins.iter().enumerate().map(|(i, &n)| [(i as f64 + 0.5) * width / 1e6, n as f64]).collect();
        let mut chart = Chart::new(name, "latency (ms)", "frames").with(name, pts, Style::Bars);
        chart.log_y = true;
        chart.legend = false;
        (chart.width, chart.height) = (560, 300);
        histograms.push(chart);
    }
    if !histograms.is_empty() {
        let path = out.join("histograms.png");
        crate::plot::save_grid(&histograms, 3, &path)?;
    }
    let t0 = stamped.first().map_or(0, |h| h.stamps[stamp::STEP_SENT]);
    let series = |from: usize, to: usize| -> Vec<[f64; 2]> {
        stamped
            .iter()
            .filter_map(|h| {
                let ns = h.span_ns(from, to)?;
                Some([(h.stamps[stamp::STEP_SENT] - t0) as f64 / 1e9, ns as f64 / 1e6])
            })
            .collect()
    };
    let mut chart = Chart::new("latency over time", "time (s)", "latency (ms)");
    for (name, from, to) in SPANS.iter().filter(|(n, _, _)| ["cycle", "sim", "vision", "learner"].contains(n)) {
        chart = chart.with(name, series(*from, *to), Style::Line);
    }
    let path = out.join("latency_over_time.png");
    Ok(chart.save(&path)?)
}

/// The trace (Chrome trace event format): one process per stage, one
/// complete event ("X") per span and frame, hops on a thread of the
/// receiving process, an instant event ("i") per missed frame, and the
/// spans of a missed frame's control that came in late, named
/// "SPAN (late)" on a thread of their own ("late"), so the trace shows where
/// that frame's time went without overlapping the frames after it.
///
/// Times are whole microseconds, each stamp rounded down on its own: a span
/// and the spans inside it come from the same stamps, and rounding is
/// monotonic, so every slice stays nested in its parent exactly (a float
/// start plus a float duration can end a nanosecond past its parent).
pub fn trace(stamped: &[Header], missed: &[(u64, Stage)], late: &[Header], pids: &BTreeMap<String, u32>) -> serde_json::Value {
    let t0 = stamped.first().map_or(0, |h| h.stamps[stamp::STEP_SENT]);
    let us = |ns: u64| ns.saturating_sub(t0) / 1000;
    // Stages without a pid (never started) get their own made-up one, so
    // that no two stages share a track.
    let pid = |name: &str| {
        pids.get(name).copied().unwrap_or(match name {
            "supervisor" => 1,
            "sim" => 2,
            "vision" => 3,
            _ => 4,
        })
    };
    // Where each span is drawn: (process, thread).
    let place = |span: &str| -> (&'static str, u32) {
        match span {
            "cycle" | "frame_to_control" | "hop_control" => ("supervisor", 1),
            "sim" | "physics" | "autopilot" | "render" => ("sim", 1),
            "hop_step" => ("sim", 2),
            "vision" | "gist" | "publish_features" => ("vision", 1),
            "hop_frame" => ("vision", 2),
            "learner" | "predict" | "train" | "log_publish" => ("learner", 1),
            _ => ("learner", 2), // hop_features
        }
    };
    const LATE_TID: u32 = 3;
    let mut events = Vec::new();
    for name in ["supervisor", "sim", "vision", "learner"] {
        events.push(json!({"name": "process_name", "ph": "M", "pid": pid(name), "args": {"name": name}}));
        events.push(json!({"name": "thread_name", "ph": "M", "pid": pid(name), "tid": 2, "args": {"name": "ipc"}}));
        events.push(json!({"name": "thread_name", "ph": "M", "pid": pid(name), "tid": LATE_TID, "args": {"name": "late"}}));
    }
    let frames = stamped.iter().map(|f| (f, false)).chain(late.iter().map(|f| (f, true)));
    for (h, is_late) in frames {
        for (i, name, _) in latency::set_spans_ns(h) {
            let (proc_name, tid) = place(name);
            let (start, end) = (us(h.stamps[SPANS[i].1]), us(h.stamps[SPANS[i].2]));
            events.push(json!({
                "name": if is_late { format!("{name} (late)") } else { name.to_string() },
                "ph": "X", "ts": start, "dur": end - start,
                "pid": pid(proc_name), "tid": if is_late { LATE_TID } else { tid }, "args": {"frame": h.frame_id}
            }));
        }
    }
    // A miss has no stamps: placed one period after the previous frame's step.
    let by_id: BTreeMap<u64, u64> = stamped.iter().map(|h| (h.frame_id, h.stamps[stamp::STEP_SENT])).collect();
    for (id, stage) in missed {
        let ts = by_id.range(..*id).next_back().map_or(0, |(_, &t)| us(t));
        events.push(json!({"name": format!("miss ({stage})"), "ph": "i", "s": "g", "ts": ts, "pid": pid("supervisor"), "tid": 1, "args": {"frame": id}}));
    }
    json!({"traceEvents": events, "displayTimeUnit": "ms"})
}

impl ProfileReport {
    /// The table printed at the end: one line per span.
    pub fn table(&self) -> String {
        let mut s = format!(
            "profile {:.1} s at {:.0} ms: {} frames, {} controlled, {} missed {:?}\n",
            self.seconds, self.period_ms, self.frames, self.controlled, self.misses, self.misses_by_stage
        );
        s += "| span | p50 (ms) | p95 | p99 | p99.9 | max | jitter (stdev) |\n|---|---|---|---|---|---|---|\n";
        let ms = |v: f64| v / 1e3;
        let mut row = |name: &str, x: &SpanSummary| {
            s += &format!(
                "| {name} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
                ms(x.p50_us),
                ms(x.p95_us),
                ms(x.p99_us),
                ms(x.p999_us),
                ms(x.max_us),
                ms(x.stdev_us)
            );
        };
        for (name, _, _) in SPANS {
            if let Some(x) = self.spans_us.get(name).filter(|x| x.count > 0) {
                row(name, x);
            }
        }
        row("tick jitter", &self.tick_jitter_us);
        for (name, c) in &self.cpu {
            s += &format!("cpu {name} (pid {}): {:.2} s, {:.2} cores\n", c.pid, c.cpu_s, c.cores);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A control of frame `id` with stamps `start + k * step` ns for stamp index `k`.
    fn control(id: u64, start: u64, step: u64) -> Header {
        let mut h = Header::new(1, shm_schemas::MessageKind::Control, 1, id);
        h.stamps = std::array::from_fn(|k| start + k as u64 * step);
        h
    }

    fn events<'a>(trace: &'a serde_json::Value, name: &str) -> Vec<&'a serde_json::Value> {
        trace["traceEvents"].as_array().expect("events").iter().filter(|e| e["name"] == name).collect()
    }

    #[test]
    fn a_late_control_is_drawn_beside_its_miss() {
        let on_time = control(1, 1_000_000, 100_000);
        let mut late = control(2, 51_000_000, 100_000);
        // The late frame's GIST took 60 ms.
        late.stamps[stamp::GIST_DONE] = late.stamps[stamp::VISION_RECEIVED] + 60_000_000;
        let pids = BTreeMap::from([("vision".to_string(), 7), ("supervisor".to_string(), 1)]);
        let trace = trace(&[on_time], &[(2, Stage::Vision)], &[late], &pids);

        let gist = events(&trace, "gist");
        assert_eq!(gist.len(), 1, "only the frame in time has plain spans");
        assert_eq!(gist[0]["args"]["frame"], 1);
        let late_gist = events(&trace, "gist (late)");
        assert_eq!(late_gist.len(), 1);
        assert_eq!(late_gist[0]["args"]["frame"], 2);
        assert_eq!(late_gist[0]["pid"], 7);
        assert_eq!(late_gist[0]["tid"], 3, "late spans on their own track");
        assert_eq!(late_gist[0]["dur"].as_u64(), Some(60_000), "microseconds");
        let miss = events(&trace, "miss (vision)");
        assert_eq!(miss.len(), 1);
        assert_eq!(miss[0]["args"]["frame"], 2);
    }
}
