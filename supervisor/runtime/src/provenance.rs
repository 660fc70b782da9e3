//! Where a result came from: the build (commit, compiler) and the machine
//! (CPU, cores, kernel). Reports carry it, since figures and even learning
//! results depend on it (the render adapter, which sim-proc reports, is
//! recorded beside it).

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
    /// Commit of the source tree (`-dirty`: it had uncommitted changes).
    pub commit: String,
    /// `rustc --version` of the build.
    pub rustc: String,
    /// CPU model (`/proc/cpuinfo`).
    pub cpu: String,
    /// Cores this process may use.
    pub cores: usize,
    /// Kernel release (`/proc/sys/kernel/osrelease`).
    pub kernel: String,
}

impl Provenance {
    /// This build on this machine.
    pub fn current() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| t.lines().find_map(|l| l.strip_prefix("model name")?.split_once(':').map(|(_, v)| v.trim().to_string())))
            .unwrap_or_else(|| "unknown".into());
        let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease").map_or_else(|_| "unknown".into(), |s| s.trim().to_string());
        let (commit, rustc) = BUILD.get().copied().unwrap_or(("unknown", "unknown"));
        Self { commit: commit.to_string(), rustc: rustc.to_string(), cpu, cores: std::thread::available_parallelism().map_or(1, |n| n.get()), kernel }
    }
}

impl std::fmt::Display for Provenance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "commit {}, {}, {} ({} cores), Linux {}", self.commit, self.rustc, self.cpu, self.cores, self.kernel)
    }
}
