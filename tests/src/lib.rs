//! Helpers shared by the end-to-end tests: locate the workspace's built
//! binaries (build them first: `cargo build --workspace --bins`), run the
//! supervisor in the background, signal its children, read its JSON report
//! (as the runtime's own report type: a renamed or missing field fails)
//! and check what a run must leave behind (nothing).

pub mod xvfb;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

pub use lab::soak_report::{FaultKind, SoakReport};
pub use runtime::RunReport;

/// An experiment configuration for `supervisor run --config`: one training
/// segment of town1, one test segment of town2.
pub const SHORT_EXPERIMENT: &str = r#"
[train]
set = "town1@0"

[test]
towns = ["town2"]
segments = 1
"#;

/// How long any run of a test may take before the test gives up (and kills it).
pub const RUN_TIMEOUT: Duration = Duration::from_secs(120);

/// Directory of the built binaries: `$CARGO_TARGET_DIR/debug` or the one
/// holding this test executable's parent.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let mut dir = exe.parent().expect("deps dir").to_path_buf();
    if dir.ends_with("deps") {
        dir.pop();
    }
    for b in ["supervisor", "sim-proc", "vision-proc", "learner-proc"] {
        assert!(dir.join(b).is_file(), "{} missing: run `cargo build --workspace --bins` first", dir.join(b).display());
    }
    dir
}

/// Lines read so far from one of the supervisor's pipes, with a wake-up for waiters.
#[derive(Default)]
struct Lines {
    text: Mutex<(Vec<String>, bool)>,
    grown: Condvar,
}

/// Reads `pipe` to its end on a thread. The pipes must be drained for the
/// whole run: a supervisor whose stderr is closed fails on its next log line.
fn drain(pipe: impl Read + Send + 'static) -> (Arc<Lines>, JoinHandle<()>) {
    let lines = Arc::new(Lines::default());
    let l = Arc::clone(&lines);
    let handle = std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines() {
            let Ok(line) = line else { break };
            l.text.lock().expect("lines lock").0.push(line);
            l.grown.notify_all();
        }
        l.text.lock().expect("lines lock").1 = true;
        l.grown.notify_all();
    });
    (lines, handle)
}

/// A `supervisor drive` running in the background. Dropping it kills the
/// supervisor (its children follow through their parent-death signal).
pub struct Drive {
    child: Child,
    stderr: Arc<Lines>,
    readers: Vec<JoinHandle<()>>,
    stdout: Arc<Lines>,
    json: Option<PathBuf>,
    _dir: ScratchDir,
}

/// A fresh directory under the system temp dir, removed on drop. Not
/// `tempfile`: as a normal dependency of this crate it would turn on
/// features (bitflags' `std`) that the supervisor's own dependency graph
/// lacks, and `cargo run -p supervisor` after a workspace build would then
/// rebuild wgpu and the rest with other features.
struct ScratchDir(PathBuf);

impl ScratchDir {
    fn new() -> Self {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("qhebb-e2e-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        Self(dir)
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// A finished drive.
pub struct Finished {
    pub status: ExitStatus,
    pub stderr: String,
    pub stdout: String,
    /// The JSON report, if the supervisor wrote one.
    pub report: Option<RunReport>,
}

impl Finished {
    /// The report, or a panic that shows the supervisor's log.
    pub fn report(&self) -> &RunReport {
        self.report.as_ref().unwrap_or_else(|| panic!("no report written ({}): {}", self.status, self.stderr))
    }

    /// Asserts exit code 0.
    pub fn assert_success(&self) {
        assert!(self.status.success(), "supervisor failed ({}): {}", self.status, self.stderr);
    }
}

impl Drive {
    /// `supervisor drive <args> --json <tmp>`.
    pub fn start(args: &[&str]) -> Self {
        let dir = ScratchDir::new();
        let json = dir.0.join("report.json");
        let mut all = vec!["drive".to_string()];
        all.extend(args.iter().map(|a| a.to_string()));
        all.extend(["--json".to_string(), json.display().to_string()]);
        Self::spawn_in(&all, Some(json), dir)
    }

    /// Any `supervisor <args>` in the background (no JSON report of its own).
    pub fn spawn(args: &[&str]) -> Self {
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        Self::spawn_in(&args, None, ScratchDir::new())
    }

    fn spawn_in(args: &[String], json: Option<PathBuf>, dir: ScratchDir) -> Self {
        let mut child = Command::new(bin_dir().join("supervisor"))
            .args(args)
            .env("NO_COLOR", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start supervisor");
        let (stderr, e) = drain(child.stderr.take().expect("stderr piped"));
        let (stdout, o) = drain(child.stdout.take().expect("stdout piped"));
        Self { child, stderr, readers: vec![e, o], stdout, json, _dir: dir }
    }

    /// The supervisor's pid.
    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Stderr so far, without waiting.
    pub fn stderr_so_far(&self) -> String {
        self.stderr.text.lock().expect("lines lock").0.join("\n")
    }

    /// The first stderr line starting with `prefix` (waits up to [`RUN_TIMEOUT`]).
    pub fn wait_line(&self, prefix: &str) -> String {
        self.wait_for(prefix, |l| l.starts_with(prefix))
    }

    /// The first stderr line containing `text` (a log line's message; waits up to [`RUN_TIMEOUT`]).
    pub fn wait_containing(&self, text: &str) -> String {
        self.wait_for(text, |l| l.contains(text))
    }

    fn wait_for(&self, what: &str, found: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + RUN_TIMEOUT;
        let mut g = self.stderr.text.lock().expect("lines lock");
        loop {
            if let Some(l) = g.0.iter().find(|l| found(l)) {
                return l.clone();
            }
            let now = Instant::now();
            assert!(!g.1 && now < deadline, "no stderr line {what:?}; stderr so far:\n{}", g.0.join("\n"));
            g = self.stderr.grown.wait_timeout(g, deadline - now).expect("lines lock").0;
        }
    }

    /// The run id (hex), from `supervisor: run <id> prefix ..`.
    pub fn run_id(&self) -> String {
        let line = self.wait_line("supervisor: run ");
        line["supervisor: run ".len()..].split_whitespace().next().expect("run id").to_string()
    }

    /// Pids of the children by stage, from `supervisor: running pids sim=.. vision=.. learner=..`
    /// (printed once every stage is ready and the run begins).
    pub fn pids(&self) -> BTreeMap<String, i32> {
        let line = self.wait_line("supervisor: running pids ");
        line["supervisor: running pids ".len()..]
            .split_whitespace()
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, v)| (k.to_string(), v.parse().expect("pid")))
            .collect()
    }

    /// The pid of one stage's (first) process.
    pub fn stage_pid(&self, stage: &str) -> i32 {
        *self.pids().get(stage).unwrap_or_else(|| panic!("no pid for {stage}"))
    }

    /// Waits for the end of the run (killing it after [`RUN_TIMEOUT`]).
    pub fn finish(self) -> Finished {
        self.finish_within(RUN_TIMEOUT)
    }

    /// Waits for the end of the run (killing it after `timeout`).
    pub fn finish_within(mut self, timeout: Duration) -> Finished {
        let deadline = Instant::now() + timeout;
        let status = loop {
            if let Some(s) = self.child.try_wait().expect("waitpid") {
                break s;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("supervisor still running after {timeout:?}: {}", join(&self.stderr));
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        for r in self.readers.drain(..) {
            let _ = r.join();
        }
        let report = self
            .json
            .as_ref()
            .and_then(|j| std::fs::read_to_string(j).ok())
            .map(|t| serde_json::from_str(&t).unwrap_or_else(|e| panic!("the report is not a RunReport ({e}): {t}")));
        Finished { status, stderr: join(&self.stderr), stdout: join(&self.stdout), report }
    }
}

impl Drop for Drive {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn join(lines: &Lines) -> String {
    lines.text.lock().expect("lines lock").0.join("\n")
}

/// Runs a drive to its end.
pub fn drive(args: &[&str]) -> Finished {
    Drive::start(args).finish()
}

/// kill(2); panics when the process is gone (the test would prove nothing).
pub fn signal(pid: i32, sig: i32) {
    // SAFETY: plain kill(2).
    let r = unsafe { libc::kill(pid, sig) };
    assert_eq!(r, 0, "kill({pid}, {sig}): {}", std::io::Error::last_os_error());
}

/// CLOCK_MONOTONIC in ns: the clock of the report's timestamps (the bus's own).
pub use shm_schemas::clock::monotonic_ns;

/// Whether process `pid` runs (a zombie waiting for its reaper does not).
pub fn alive(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the parenthesised command name.
        Ok(stat) => stat.rsplit_once(") ").is_some_and(|(_, rest)| !rest.starts_with('Z') && !rest.starts_with('X')),
        Err(_) => false,
    }
}

/// The running children of process `pid` (from /proc/*/stat).
pub fn children_of(pid: i32) -> Vec<i32> {
    let parent = |stat: &str| stat.rsplit_once(") ").and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<i32>().ok());
    std::fs::read_dir("/proc")
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<i32>().ok())
        .filter(|&p| std::fs::read_to_string(format!("/proc/{p}/stat")).ok().and_then(|s| parent(&s)) == Some(pid))
        .filter(|&p| alive(p))
        .collect()
}

/// The id (hex) of the run that supervisor `pid` owns: the root under the
/// temp dir whose `supervisor.pid` names it.
pub fn run_of(pid: i32) -> Option<String> {
    std::fs::read_dir(std::env::temp_dir()).ok()?.flatten().find_map(|e| {
        let name = e.file_name().to_string_lossy().into_owned();
        let id = name.strip_prefix("qhebb-iox2-")?;
        let owner = std::fs::read_to_string(e.path().join("supervisor.pid")).ok()?;
        (owner.trim() == pid.to_string()).then(|| id.to_string())
    })
}

/// Files of a run's prefix in /dev/shm.
pub fn shm_files(run_id: &str) -> Vec<String> {
    let prefix = format!("qh{run_id}_");
    std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

/// Nothing of the run is left: no file of its prefix in /dev/shm, root removed.
pub fn assert_no_shm_left(report: &RunReport) {
    assert_eq!(report.cleanup.shm_files_left, 0);
    assert!(report.cleanup.root_removed);
    assert_run_swept(&report.run_id);
}

/// Nothing of run `run_id` is left: no file of its prefix in /dev/shm, no root.
pub fn assert_run_swept(run_id: &str) {
    let left = shm_files(run_id);
    assert!(left.is_empty(), "files of run {run_id} left in /dev/shm: {left:?}");
    let root = std::env::temp_dir().join(format!("qhebb-iox2-{run_id}"));
    assert!(!root.exists(), "{} is still there", root.display());
}

/// Waits until none of `pids` runs; how long that took, or `None` past `limit`.
pub fn wait_gone(pids: &[i32], limit: Duration) -> Option<Duration> {
    let t0 = Instant::now();
    while pids.iter().any(|&p| alive(p)) {
        if t0.elapsed() > limit {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Some(t0.elapsed())
}

/// Every one of the `frames` frames has an outcome (control or miss), none twice.
pub fn assert_all_accounted(report: &RunReport, frames: u64) {
    assert_eq!(report.frames_accounted, frames, "frames accounted");
    let outcomes = &report.outcomes;
    assert_eq!(outcomes.len() as u64, frames, "{outcomes}");
    assert!(outcomes.chars().all(|c| c == 'c' || c == 'm'), "{outcomes}");
    assert_eq!(report.controlled + report.misses, frames);
    assert_eq!(outcomes.matches('m').count() as u64, report.misses);
}

/// A per-stage count (`restarts`, `hang_kills`, `misses_by_stage`): a stage
/// that never restarted is absent from its map.
pub fn by_stage<V: Copy + TryInto<u64>>(counts: &BTreeMap<String, V>, stage: &str) -> u64 {
    counts.get(stage).map_or(0, |&v| v.try_into().unwrap_or(u64::MAX))
}

/// The soak report a soak wrote into its folder.
pub fn soak_report(dir: &std::path::Path) -> SoakReport {
    let text = std::fs::read_to_string(dir.join("soak.json")).expect("soak.json");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("soak.json is not a SoakReport ({e}): {text}"))
}

/// A complete event on its track: start, end (µs), name, frame.
type Slice = (u64, u64, String, u64);

/// `(name, frame)` of the complete events of a Chrome trace that stick out
/// of the slice they overlap on their track (process and thread): empty for
/// a trace Perfetto imports without a misnesting warning. Times must be
/// whole microseconds and every event must name its frame.
pub fn misnested(trace: &serde_json::Value) -> Vec<(String, u64)> {
    let mut tracks: BTreeMap<(u64, u64), Vec<Slice>> = BTreeMap::new();
    for e in trace["traceEvents"].as_array().expect("traceEvents").iter().filter(|e| e["ph"] == "X") {
        let ts = e["ts"].as_u64().unwrap_or_else(|| panic!("ts not whole microseconds: {e}"));
        let dur = e["dur"].as_u64().unwrap_or_else(|| panic!("dur not whole microseconds: {e}"));
        let key = (e["pid"].as_u64().expect("pid"), e["tid"].as_u64().expect("tid"));
        tracks.entry(key).or_default().push((ts, ts + dur, e["name"].as_str().expect("name").into(), e["args"]["frame"].as_u64().expect("frame")));
    }
    let mut bad = Vec::new();
    for slices in tracks.values_mut() {
        slices.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));
        let mut open: Vec<u64> = Vec::new();
        for (start, end, name, frame) in slices.iter() {
            while open.last().is_some_and(|&e| e <= *start) {
                open.pop();
            }
            if open.last().is_some_and(|&e| *end > e) {
                bad.push((name.clone(), *frame));
            } else {
                open.push(*end);
            }
        }
    }
    bad
}
