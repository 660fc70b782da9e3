//! Fault injection for the end-to-end durability test (`learner-proc
//! serve --die-at`, hidden): a test hook of this binary, not of the
//! learner library.

use std::fs::File;
use std::path::Path;

/// Where in a frame's handling a test makes the learner die.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Point {
    /// Features received, nothing logged.
    Received,
    /// Logged, control not published.
    Logged,
    /// Control published.
    Published,
}

/// Fault injection for the end-to-end test (`learner-proc serve --die-at`,
/// hidden): abort at given frames and points, once each (a marker file in
/// the state directory keeps a restarted learner from dying again there).
#[derive(Debug, Clone, Default)]
pub struct DieAt(Vec<(u64, Point)>);

impl std::str::FromStr for DieAt {
    type Err = String;
    /// `FRAME@POINT,...` with POINT one of received, logged, published.
    fn from_str(s: &str) -> Result<Self, String> {
        let one = |t: &str| {
            let (f, p) = t.split_once('@').ok_or(format!("{t:?}: expected FRAME@POINT"))?;
            let f = f.parse().map_err(|e| format!("{f:?}: {e}"))?;
            let p = match p {
                "received" => Point::Received,
                "logged" => Point::Logged,
                "published" => Point::Published,
                _ => return Err(format!("{p:?}: expected received, logged or published")),
            };
            Ok((f, p))
        };
        s.split(',').filter(|t| !t.is_empty()).map(one).collect::<Result<_, _>>().map(DieAt)
    }
}

impl DieAt {
    /// Aborts the process when `(frame, point)` is due and has not fired yet.
    pub fn check(&self, dir: &Path, frame: u64, point: Point) {
        if !self.0.contains(&(frame, point)) {
            return;
        }
        let marker = dir.join(format!("died-at-{frame}-{point:?}"));
        if marker.exists() || File::create(&marker).is_err() {
            return;
        }
        tracing::warn!(frame, ?point, "fault injection: dying");
        std::process::abort();
    }
}
