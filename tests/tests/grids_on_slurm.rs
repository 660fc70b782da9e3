//! The grids on a real Slurm (docs/cluster.md). The test starts `munged`,
//! `slurmctld` and `slurmd` on this machine with a generated one-node
//! `slurm.conf` (2 CPUs) in a temporary folder, and then:
//! - submits a small suite (2 methods x town1, first segment of every town)
//!   with `suite --slurm`, cancels one array task while its pipeline runs,
//!   checks that the collect job (afterany) lists it as failed and counts
//!   the other as done, resubmits (only the cancelled task goes), and checks
//!   that the collected tables equal, line for line, the same suite run
//!   here without Slurm (the provenance line aside);
//! - tunes the small grid on a short recording with `tune --slurm
//!   --shards 3` and checks the collected report against a local `tune`.
//!
//! Every daemon it started is stopped and its folder removed. Without
//! Slurm installed (Debian: slurm-wlm, munge), or not as root, it says so
//! and passes; CI installs both and runs as root.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use e2e_tests::bin_dir;

const METHODS: &str = "autopilot tau 0.1,noisy U(-0.1,0.1)";

struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a free port")
}

fn found(program: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {program}")]).stdout(Stdio::null()).status().is_ok_and(|s| s.success())
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

impl Cluster {
    /// A one-node cluster, or `None` (with the reason on stderr) where Slurm cannot run.
    fn start() -> Option<Self> {
        let missing: Vec<&str> =
            ["munged", "mungekey", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "sinfo"].into_iter().filter(|p| !found(p)).collect();
        if !missing.is_empty() {
            eprintln!("SKIPPED grids_on_slurm: {missing:?} not installed (Debian: apt-get install slurm-wlm munge)");
            return None;
        }
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("SKIPPED grids_on_slurm: slurmd must run as root");
            return None;
        }
        let dir = tempfile::Builder::new().prefix("qhebb-slurm-").tempdir().expect("tempdir");
        let d = dir.path();
        // munged wants its socket's folder searchable by all.
        std::fs::set_permissions(d, std::os::unix::fs::PermissionsExt::from_mode(0o755)).expect("chmod");
        for sub in ["state", "spool"] {
            std::fs::create_dir_all(d.join(sub)).expect("mkdir");
        }
        let key = d.join("munge.key");
        let ok = Command::new("mungekey").args(["-c", "-k"]).arg(&key).status().expect("mungekey");
        assert!(ok.success(), "mungekey failed");
        let host = String::from_utf8(Command::new("hostname").arg("-s").output().expect("hostname").stdout).unwrap().trim().to_string();
        let conf = d.join("slurm.conf");
        let p = |f: &str| d.join(f).display().to_string();
        let text = format!(
            "ClusterName=qhebbtest\nSlurmctldHost={host}(127.0.0.1)\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={sock}\n\
             StateSaveLocation={state}\nSlurmdSpoolDir={spool}\n\
             SlurmctldPidFile={cpid}\nSlurmdPidFile={dpid}\nSlurmctldPort={cport}\nSlurmdPort={dport}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/backfill\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nReturnToService=2\nMpiDefault=none\n\
             SwitchType=switch/none\nJobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\n\
             JobAcctGatherType=jobacct_gather/none\nSlurmctldLogFile={clog}\nSlurmdLogFile={dlog}\nKillWait=5\n\
             SchedulerParameters=sched_interval=2\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=2000 State=UNKNOWN\n\
             PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            sock = p("munge.sock"),
            state = p("state"),
            spool = p("spool"),
            cpid = p("slurmctld.pid"),
            dpid = p("slurmd.pid"),
            cport = free_port(),
            dport = free_port(),
            clog = p("slurmctld.log"),
            dlog = p("slurmd.log"),
        );
        std::fs::write(&conf, text).expect("slurm.conf");
        let mut cluster = Cluster { conf, daemons: Vec::new(), dir };
        let d = cluster.dir.path().to_path_buf();
        let spawn = |name: &'static str, cmd: &mut Command| (name, cmd.stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect(name));
        cluster.daemons.push(spawn(
            "munged",
            Command::new("munged")
                .args(["-F", "-f"])
                .arg(format!("--socket={}", d.join("munge.sock").display()))
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--pid-file={}", d.join("munged.pid").display()))
                .arg(format!("--log-file={}", d.join("munged.log").display()))
                .arg(format!("--seed-file={}", d.join("munged.seed").display())),
        ));
        let start = Duration::from_secs(60);
        cluster.wait_within("munge socket", start, || d.join("munge.sock").exists());
        cluster.daemons.push(spawn("slurmctld", Command::new("slurmctld").args(["-D", "-c", "-f"]).arg(&cluster.conf)));
        cluster.daemons.push(spawn("slurmd", Command::new("slurmd").args(["-D", "-f"]).arg(&cluster.conf)));
        cluster.wait_within("the node to be idle", start, || {
            cluster.cmd("sinfo").args(["-h", "-o", "%t"]).output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        });
        Some(cluster)
    }

    /// A Slurm client (or our supervisor) pointed at this cluster.
    fn cmd(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf).env("NO_COLOR", "1");
        c
    }

    fn wait_for(&self, what: &str, done: impl FnMut() -> bool) {
        self.wait_within(what, Duration::from_secs(600), done);
    }

    fn wait_within(&self, what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
        let deadline = Instant::now() + limit;
        while !done() {
            assert!(
                Instant::now() < deadline,
                "gave up waiting for {what}; slurmctld.log:\n{}\nslurmd.log:\n{}",
                self.log("slurmctld.log"),
                self.log("slurmd.log")
            );
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.path().join(name)).unwrap_or_default()
    }

    /// Waits until no job is queued or running.
    fn wait_idle(&self) {
        self.wait_for("the queue to empty", || self.cmd("squeue").args(["-h", "-o", "%i"]).output().is_ok_and(|o| o.status.success() && o.stdout.is_empty()));
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for (_, d) in self.daemons.iter_mut().rev() {
            // SAFETY: kill only sends a signal to our own child.
            unsafe { libc::kill(d.id() as i32, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(10);
            while matches!(d.try_wait(), Ok(None)) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

/// `supervisor ARGS` on this machine (or submitting to `cluster`).
fn supervisor(cluster: &Cluster, args: &[&str]) -> Output {
    let out = cluster.cmd(bin_dir().join("supervisor")).args(args).output().expect("run supervisor");
    eprintln!("+ supervisor {}\n{}", args.join(" "), text(&out));
    out
}

fn suite_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["suite", "--methods", METHODS, "--sets", "town1", "--segments", "1", "--out", out];
    a.extend_from_slice(extra);
    a
}

/// A table file without its provenance lines (commit, date, machine; wall time, threads).
fn tables(path: &Path) -> Vec<String> {
    let md = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    md.lines().filter(|l| !l.starts_with("Commit `") && !l.contains("wall") && !l.contains("threads")).map(String::from).collect()
}

/// Seconds since midnight UTC of a log line's leading `2026-12-18T03:17:08.364292Z` (for the figures only).
fn utc_seconds_of_day(line: &str) -> Option<f64> {
    let t = line.get(11..26)?;
    let (h, m, s) = (t.get(0..2)?.parse::<f64>().ok()?, t.get(3..5)?.parse::<f64>().ok()?, t.get(6..)?.parse::<f64>().ok()?);
    (line.as_bytes().get(10) == Some(&b'T')).then_some(h * 3600.0 + m * 60.0 + s)
}

fn utc_seconds_of_day_now(at: std::time::SystemTime) -> f64 {
    at.duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64() % 86_400.0)
}

/// The array's job id, from `slurm: submitted job array ID (...)`.
fn array_job(out: &Output) -> String {
    let s = String::from_utf8_lossy(&out.stdout);
    let line = s.lines().find(|l| l.starts_with("slurm: submitted job array ")).unwrap_or_else(|| panic!("no submission: {}", text(out)));
    line["slurm: submitted job array ".len()..].split_whitespace().next().unwrap().to_string()
}

#[test]
fn grids_on_slurm() {
    let Some(cluster) = Cluster::start() else { return };
    let work = tempfile::tempdir().expect("tempdir");
    let dir = |name: &str| work.path().join(name).display().to_string();
    let (local, remote) = (dir("local"), dir("slurm"));

    // The suite here, then on the cluster.
    let t = Instant::now();
    assert!(supervisor(&cluster, &suite_args(&local, &[])).status.success());
    eprintln!("the suite here (2 experiments one after the other): {:.1} s", t.elapsed().as_secs_f64());
    let submitted_at = std::time::SystemTime::now();
    let submitted = supervisor(&cluster, &suite_args(&remote, &["--slurm", "--cpus-per-task", "1"]));
    let t = Instant::now();
    assert!(submitted.status.success());
    let job = array_job(&submitted);
    let log0 = Path::new(&remote).join("slurm/logs/task-0.out");
    cluster.wait_for("task 0 to start its pipeline", || std::fs::read_to_string(&log0).is_ok_and(|l| l.contains("all stages ready")));
    let started = std::fs::read_to_string(&log0).unwrap().lines().find_map(utc_seconds_of_day).expect("a timestamped log line");
    eprintln!("submission to task 0's first log line: {:.1} s", started - utc_seconds_of_day_now(submitted_at));
    // Cancel task 1 once its pipeline is training; task 0 goes on.
    let log1 = Path::new(&remote).join("slurm/logs/task-1.out");
    cluster.wait_for("task 1 to train", || std::fs::read_to_string(&log1).is_ok_and(|l| l.contains("training on")));
    let cancelled = cluster.cmd("scancel").arg(format!("{job}_1")).output().expect("scancel");
    assert!(cancelled.status.success(), "{}", text(&cancelled));
    cluster.wait_idle();
    eprintln!("array with one task cancelled, and its collect job: {:.1} s", t.elapsed().as_secs_f64());
    let collect = std::fs::read_to_string(Path::new(&remote).join("slurm/logs/collect.out")).expect("the collect job's log");
    assert!(collect.contains("1 done, 0 running, 1 failed, 0 not started, of 2"), "collect log:\n{collect}");
    let md = std::fs::read_to_string(Path::new(&remote).join("suite.md")).unwrap();
    assert!(md.contains("| noisy U(-0.1,0.1) | failed |"), "{md}");
    // A resubmission runs only the cancelled task.
    let t = Instant::now();
    let again = supervisor(&cluster, &suite_args(&remote, &["--slurm", "--cpus-per-task", "1"]));
    assert!(String::from_utf8_lossy(&again.stdout).contains("(1 tasks)"), "{}", text(&again));
    cluster.wait_idle();
    eprintln!("resubmitted task and collect job: {:.1} s", t.elapsed().as_secs_f64());
    assert_eq!(tables(&Path::new(&local).join("suite.md")), tables(&Path::new(&remote).join("suite.md")));
    let t = Instant::now();
    let status = supervisor(&cluster, &suite_args(&remote, &["--status"]));
    eprintln!("the collect step's work (suite --status) here: {:.1} s", t.elapsed().as_secs_f64());
    assert!(String::from_utf8_lossy(&status.stdout).contains("2 done, 0 running, 0 failed, 0 not started, of 2"));

    // The small tuning grid in 3 shards against the same grid here.
    // A record folder: tune finds its recording.mcap.
    let rec = dir("drive");
    let recorded = supervisor(
        &cluster,
        &["record", "--town", "town1", "--weather", "clear,wet", "--segments", "0", "--max-frames-per-segment", "120", "--out", &rec, "--quiet"],
    );
    assert!(recorded.status.success());
    let tune = |out: &str, extra: &[&str]| {
        let mut a: Vec<String> =
            ["tune", "--data", &rec, "--grid", "small", "--no-write-range", "--quiet", "--threads", "1", "--out", out].map(String::from).to_vec();
        a.extend(extra.iter().map(|s| s.to_string()));
        supervisor(&cluster, &a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let (tune_local, tune_remote) = (dir("tune-local"), dir("tune-slurm"));
    assert!(tune(&tune_local, &[]).status.success());
    let t = Instant::now();
    assert!(tune(&tune_remote, &["--slurm", "--shards", "3", "--cpus-per-task", "1"]).status.success());
    cluster.wait_idle();
    eprintln!("tuning array of 3 shards and its collect job: {:.1} s", t.elapsed().as_secs_f64());
    let collect = std::fs::read_to_string(Path::new(&tune_remote).join("slurm/logs/collect.out")).unwrap_or_default();
    assert!(Path::new(&tune_remote).join("tune.md").is_file(), "no report collected:\n{collect}");
    assert_eq!(tables(&Path::new(&tune_local).join("tune.md")), tables(&Path::new(&tune_remote).join("tune.md")));
}
