//! Where a result came from: the build (commit, compiler), the machine
//! (CPU, cores, kernel) and when. Every report the project writes carries
//! this one type, since figures and even learning results depend on it (the
//! render adapter, which sim-proc reports, is recorded beside it).

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

/// The commit and compiler of the binary, set once by its `main` (its build
/// script knows them; a library that embedded them would be rebuilt, with
/// everything above it, on every commit).
static BUILD: OnceLock<(&'static str, &'static str)> = OnceLock::new();

/// Records the binary's commit and `rustc --version` for [`Provenance::current`].
pub fn set_build(commit: &'static str, rustc: &'static str) {
    let _ = BUILD.set((commit, rustc));
}

/// The build and the machine of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// Commit of the source tree the binary was built from (`-dirty`: it
    /// had uncommitted changes).
    pub commit: String,
    /// `rustc --version` of the build.
    pub rustc: String,
    /// CPU model (`/proc/cpuinfo`).
    pub cpu: String,
    /// Cores this process may use.
    pub cores: usize,
    /// Kernel release (`/proc/sys/kernel/osrelease`).
    pub kernel: String,
    /// When the result was made (UTC, `YYYY-MM-DD HH:MM UTC`); empty in
    /// reports written before it was stored.
    #[serde(default)]
    pub date: String,
}

impl Provenance {
    /// This build on this machine, now.
    pub fn current() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| t.lines().find_map(|l| l.strip_prefix("model name")?.split_once(':').map(|(_, v)| v.trim().to_string())))
            .unwrap_or_else(|| "unknown".into());
        let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease").map_or_else(|_| "unknown".into(), |s| s.trim().to_string());
        let (commit, rustc) = BUILD.get().copied().unwrap_or(("unknown", "unknown"));
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        Self {
            commit: commit.to_string(),
            rustc: rustc.to_string(),
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            kernel,
            date: utc(now),
        }
    }

    /// The machine in a few words: CPU and cores.
    pub fn machine(&self) -> String {
        format!("{}, {} cores", self.cpu, self.cores)
    }
}

impl std::fmt::Display for Provenance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "commit {}, {}, {} ({} cores), Linux {}", self.commit, self.rustc, self.cpu, self.cores, self.kernel)?;
        if !self.date.is_empty() {
            write!(f, ", {}", self.date)?;
        }
        Ok(())
    }
}

/// `secs` since the Unix epoch as `YYYY-MM-DD HH:MM UTC` (the proleptic
/// Gregorian calendar, Howard Hinnant's days-to-civil).
fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let (h, m) = (secs % 86_400 / 3600, secs % 3600 / 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {h:02}:{m:02} UTC")
}

/// `report` as pretty JSON text with the current provenance beside its own
/// fields: the runtime's reports know nothing of builds and machines.
pub fn stamped_json(report: &impl Serialize) -> Result<String, serde_json::Error> {
    let mut v = serde_json::to_value(report)?;
    if let Some(map) = v.as_object_mut() {
        map.insert("provenance".into(), serde_json::to_value(Provenance::current())?);
    }
    serde_json::to_string_pretty(&v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_utc_calendar_dates() {
        assert_eq!(utc(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc(951_782_400), "2000-02-29 00:00 UTC");
        assert_eq!(utc(1_798_075_500), "2026-12-24 01:25 UTC");
    }

    #[test]
    fn reports_without_a_date_still_read() {
        let old = r#"{"commit":"c","rustc":"r","cpu":"x","cores":2,"kernel":"k"}"#;
        let p: Provenance = serde_json::from_str(old).unwrap();
        assert_eq!(p.date, "");
    }
}
