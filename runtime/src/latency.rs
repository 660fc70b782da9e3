//! Latency per stage and end to end, from the timestamps the messages carry.

use std::collections::BTreeMap;

use hdrhistogram::Histogram;
use serde::Serialize;
use shm_schemas::{stamp, Header};

/// The spans measured for every frame whose control arrived: (name, from, to).
/// The first eight are whole stages, hops and end to end; the rest split
/// the stages (schema version 2 stamps; docs/profile.md).
pub const SPANS: [(&str, usize, usize); 17] = [
    ("sim", stamp::STEP_SENT, stamp::FRAME_PUBLISHED),
    ("hop_frame", stamp::FRAME_PUBLISHED, stamp::VISION_RECEIVED),
    ("vision", stamp::VISION_RECEIVED, stamp::FEATURES_PUBLISHED),
    ("hop_features", stamp::FEATURES_PUBLISHED, stamp::LEARNER_RECEIVED),
    ("learner", stamp::LEARNER_RECEIVED, stamp::CONTROL_PUBLISHED),
    ("hop_control", stamp::CONTROL_PUBLISHED, stamp::CONTROL_RECEIVED),
    ("frame_to_control", stamp::FRAME_PUBLISHED, stamp::CONTROL_RECEIVED),
    ("cycle", stamp::STEP_SENT, stamp::CONTROL_RECEIVED),
    ("hop_step", stamp::STEP_SENT, stamp::SIM_RECEIVED),
    ("physics", stamp::SIM_RECEIVED, stamp::PHYSICS_DONE),
    ("autopilot", stamp::PHYSICS_DONE, stamp::AUTOPILOT_DONE),
    ("render", stamp::AUTOPILOT_DONE, stamp::FRAME_PUBLISHED),
    ("gist", stamp::VISION_RECEIVED, stamp::GIST_DONE),
    ("publish_features", stamp::GIST_DONE, stamp::FEATURES_PUBLISHED),
    ("predict", stamp::LEARNER_RECEIVED, stamp::PREDICT_DONE),
    ("train", stamp::PREDICT_DONE, stamp::TRAIN_DONE),
    // The write-ahead log's append (when the learner has one) and the publication.
    ("log_publish", stamp::TRAIN_DONE, stamp::CONTROL_PUBLISHED),
];

/// Percentiles of one span, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SpanSummary {
    pub count: u64,
    pub mean_us: f64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p95_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    /// Jitter: the standard deviation.
    pub stdev_us: f64,
}

/// One histogram (ns, 3 significant digits) per span.
pub struct LatencyBook {
    hists: Vec<Histogram<u64>>,
}

impl Default for LatencyBook {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyBook {
    pub fn new() -> Self {
        Self { hists: SPANS.iter().map(|_| histogram()).collect() }
    }

    /// Records every span of `header` whose two stamps are set.
    pub fn record(&mut self, header: &Header) {
        for (i, _, ns) in set_spans_ns(header) {
            let _ = self.hists[i].record(ns.max(1));
        }
    }

    pub fn summary(&self) -> BTreeMap<String, SpanSummary> {
        SPANS.iter().zip(&self.hists).map(|((name, _, _), h)| (name.to_string(), summarise(h))).collect()
    }
}

/// The spans of `header` whose two stamps are set: (index in [`SPANS`], name, ns).
pub fn set_spans_ns(header: &Header) -> impl Iterator<Item = (usize, &'static str, u64)> + '_ {
    SPANS.iter().enumerate().filter_map(|(i, &(name, from, to))| Some((i, name, header.span_ns(from, to)?)))
}

/// Every span of `header` whose two stamps are set, in microseconds.
pub fn spans_us(header: &Header) -> BTreeMap<String, f64> {
    set_spans_ns(header).map(|(_, name, ns)| (name.to_string(), ns as f64 / 1e3)).collect()
}

/// A new histogram of nanoseconds: 1 ns .. 1 h, 3 significant digits, auto-resizing beyond.
pub fn histogram() -> Histogram<u64> {
    let mut h = Histogram::new_with_bounds(1, 3_600_000_000_000, 3).expect("static bounds are valid");
    h.auto(true);
    h
}

/// Percentiles of a histogram of nanoseconds, in microseconds.
pub fn summarise(h: &Histogram<u64>) -> SpanSummary {
    let us = |v: u64| v as f64 / 1000.0;
    SpanSummary {
        count: h.len(),
        mean_us: h.mean() / 1000.0,
        p50_us: us(h.value_at_quantile(0.5)),
        p90_us: us(h.value_at_quantile(0.9)),
        p95_us: us(h.value_at_quantile(0.95)),
        p99_us: us(h.value_at_quantile(0.99)),
        p999_us: us(h.value_at_quantile(0.999)),
        max_us: us(h.max()),
        stdev_us: if h.len() > 1 { h.stdev() / 1000.0 } else { 0.0 },
    }
}

impl LatencyBook {
    /// The histogram of span `name` (one of [`SPANS`]).
    pub fn histogram(&self, name: &str) -> Option<&Histogram<u64>> {
        SPANS.iter().position(|(n, _, _)| *n == name).map(|i| &self.hists[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_schemas::MessageKind;

    #[test]
    fn spans_come_from_the_stamps() {
        let mut book = LatencyBook::new();
        let mut h = Header::new(1, MessageKind::Control, 1, 0);
        for (i, s) in h.stamps.iter_mut().enumerate() {
            *s = 1_000_000 + i as u64 * 1000; // 1 us per stage
        }
        book.record(&h);
        let s = book.summary();
        assert_eq!(s["sim"].count, 1);
        assert!((s["sim"].p50_us - 2.0).abs() < 0.01);
        assert!((s["cycle"].max_us - 7.0).abs() < 0.01);
        // A frame without the control stamp records no end-to-end span.
        h.stamps[stamp::CONTROL_RECEIVED] = 0;
        book.record(&h);
        assert_eq!(book.summary()["cycle"].count, 1);
        assert_eq!(book.summary()["vision"].count, 2);
    }
}
