//! A run folder belongs to one run at a time and never says more than is
//! true (docs/experiments.md, "One experiment"):
//! - a training set of 4294967295 x town1 is refused at once, naming the
//!   limit, under a 4 GiB address-space limit, and creates nothing;
//! - a second `run` into the folder of a live run is refused, naming the
//!   live run's pid; the first finishes and its report is its own;
//! - a run killed with SIGKILL at each step of writing its folder (its
//!   configuration written, its model saved, its first figure written)
//!   never leaves the folder looking finished, and a rerun over it without
//!   `--force` is refused, and so is `--out` naming the folder of these
//!   runs (it is the run's own folder, not their parent);
//! - SIGINT stops a run with exit code 130 and no `summary.json`.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use e2e_tests::{bin_dir, signal, Drive, SHORT_EXPERIMENT};

struct Runs {
    dir: tempfile::TempDir,
}

impl Runs {
    fn new() -> Self {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::write(dir.path().join("short.toml"), SHORT_EXPERIMENT).expect("config");
        Self { dir }
    }

    fn args(&self, name: &str, extra: &[&str]) -> Vec<String> {
        let d = self.dir.path();
        let mut a: Vec<String> = ["run", "--config", &d.join("short.toml").display().to_string(), "--out", &d.join(name).display().to_string(), "--name", name]
            .map(String::from)
            .to_vec();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    }

    fn start(&self, name: &str, extra: &[&str]) -> Drive {
        Drive::spawn(&self.args(name, extra).iter().map(String::as_str).collect::<Vec<_>>())
    }

    fn folder(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

fn wait_for(what: &str, done: impl Fn() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(180);
    while !done() {
        assert!(Instant::now() < deadline, "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A killed run is not finished: no `summary.json`, the marker a finished
/// run writes last (and that `suite` and `report` go by).
fn assert_not_finished(dir: &Path, when: &str) {
    assert!(dir.join("run.toml").exists(), "the folder of the run killed {when} has its configuration");
    assert!(!dir.join("summary.json").exists(), "killed {when}, the folder has a summary.json");
}

#[test]
fn a_huge_repeat_count_is_refused_within_bounded_memory() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut cmd = Command::new(bin_dir().join("supervisor"));
    cmd.args(["train", "--train-set", "4294967295xtown1", "--name", "huge", "--out"]).arg(dir.path().join("huge"));
    // SAFETY: setrlimit is async-signal-safe and touches only the child.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit { rlim_cur: 4 << 30, rlim_max: 4 << 30 };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let out = cmd.output().expect("run supervisor");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("at most 100"), "the error names the limit: {stderr}");
    assert!(!dir.path().join("huge").exists(), "a refused run creates no folder");
}

#[test]
fn a_second_run_into_a_live_runs_folder_is_refused() {
    let runs = Runs::new();
    let first = runs.start("shared", &[]);
    let dir = runs.folder("shared");
    wait_for("the first run's configuration", || dir.join("run.toml").exists());
    let second = runs.start("shared", &["--force"]).finish();
    assert_eq!(second.status.code(), Some(1), "{}", second.stderr);
    assert!(second.stderr.contains(&format!("in use by another run (pid {})", first.pid())), "{}", second.stderr);
    let first = first.finish();
    assert!(first.status.success(), "{}", first.stderr);
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["name"], "shared");
    assert!(first.stdout.contains(&dir.join("report.md").display().to_string()), "{}", first.stdout);
}

#[test]
fn a_killed_run_never_looks_finished() {
    let runs = Runs::new();
    type Reached = fn(&Path) -> bool;
    let steps: [(&str, Reached); 3] = [
        ("once its configuration is written", |d| d.join("run.toml").exists()),
        ("once its model is saved", |d| d.join("model.qhebb").exists()),
        ("once its first figure is written", |d| {
            std::fs::read_dir(d).into_iter().flatten().flatten().any(|e| e.path().extension().is_some_and(|x| x == "png" || x == "gif"))
        }),
    ];
    for (i, (when, reached)) in steps.iter().enumerate() {
        let name = format!("killed-{i}");
        let run = runs.start(&name, &[]);
        let dir = runs.folder(&name);
        wait_for(when, || reached(&dir));
        signal(run.pid(), libc::SIGKILL);
        let gone = run.finish();
        assert_eq!(gone.status.code(), None, "killed by a signal");
        assert_not_finished(&dir, when);
        let again = Command::new(bin_dir().join("supervisor")).args(runs.args(&name, &[])).output().expect("rerun");
        assert_eq!(again.status.code(), Some(1), "a rerun over the killed run's folder without --force");
        assert!(String::from_utf8_lossy(&again.stderr).contains("pass --force"), "{}", String::from_utf8_lossy(&again.stderr));
    }
    // `--out` is the run's own folder: the folder holding these runs is
    // refused, even with --force, and gets no run of its own.
    let parent = Command::new(bin_dir().join("supervisor"))
        .args(["run", "--config", &runs.dir.path().join("short.toml").display().to_string(), "--force", "--out"])
        .arg(runs.dir.path())
        .output()
        .expect("run into the parent");
    let stderr = String::from_utf8_lossy(&parent.stderr);
    assert_eq!(parent.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("not their parent"), "{stderr}");
    assert!(!runs.dir.path().join("run.toml").exists(), "the parent got a run");
}

#[test]
fn sigint_stops_a_run_with_130() {
    let runs = Runs::new();
    let run = runs.start("interrupted", &[]);
    let dir = runs.folder("interrupted");
    wait_for("the run to train", || dir.join("run.toml").exists());
    std::thread::sleep(Duration::from_secs(2));
    signal(run.pid(), libc::SIGINT);
    let done = run.finish();
    assert_eq!(done.status.code(), Some(130), "{}", done.stderr);
    assert!(!dir.join("summary.json").exists());
}
