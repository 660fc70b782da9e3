//! `supervisor soak`: the pipeline in lockstep on and on (the town's
//! segments loop), optionally with chaos -- SIGKILL or SIGSTOP/SIGCONT of a
//! random child at seeded random intervals -- while a sampler records every
//! child's resident memory and the run's shared-memory files. It fails when
//! memory or files grow (see [`growth`]), a frame is unaccounted for, or a
//! fault is not followed by a good frame. docs/soak.md.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use shm_schemas::clock::monotonic_ns;
use shm_schemas::{stamp, RunIdentity, Stage};

use crate::plot::{Chart, Style};
use crate::procfs;
pub use crate::soak_report::{Fault, FaultKind, Growth, Impostor, RecoverySummary, Sample, SoakReport};
use runtime::pipeline::{Flow, FrameRecord, Outcome, PidBoard, Pipeline};
use runtime::{Mode, RunSpec, StartError, SuperviseError};

/// What to soak and how hard.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    pub duration: Duration,
    /// Seed of the fault injection; `None`: no faults.
    pub chaos: Option<u64>,
    /// Seconds between a fault's recovery and the next fault (uniform).
    pub interval_s: (f64, f64),
    /// How long a SIGSTOPped child stays stopped (uniform, seconds; below
    /// the hang timeout, or the stop turns into a hang kill).
    pub pause_s: (f64, f64),
    /// Share of the faults that are kills (the rest are stops).
    pub kill_share: f64,
    /// No new fault in this last part of the run, so that the last one can recover.
    pub quiet_tail: Duration,
    pub sample_every: Duration,
    /// The pipeline's restart policy (copied from the spec by [`soak`]).
    pub restart: runtime::RestartPolicy,
    /// Run folder: the learner's state, the JSON, the summary, the plots.
    pub out: PathBuf,
    /// Replace an earlier soak in `out` (`--force`); without it such a folder is refused.
    pub replace: bool,
    /// With faults, start an impostor node (docs/runtime.md, "Trust"):
    /// sim-proc, vision-proc or learner-proc with the run's id and root, a
    /// key of its own or none. One at a time, each given [`IMPOSTOR_LIFE`]
    /// to announce itself: it is replaced at the first fault after that.
    pub impostors: bool,
}

/// Why a soak did not run to its report.
#[derive(Debug, thiserror::Error)]
pub enum SoakError {
    /// Not transparent: the supervisor finds the runtime's cause in the
    /// chain (an interrupt is exit code 130).
    #[error("starting the pipeline")]
    Start(#[from] StartError),
    #[error("driving")]
    Drive(#[from] SuperviseError),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    #[error(transparent)]
    OutDir(#[from] crate::out_dir::OutDirError),
    #[error(transparent)]
    Town(#[from] sim::town::TownError),
}

/// SplitMix64: a few seeded draws do not need the `rand` stack in the supervisor.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[a, b)`.
    fn uniform(&mut self, (a, b): (f64, f64)) -> f64 {
        a + (b - a) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// What the observer and the chaos thread share.
#[derive(Default)]
struct Shared {
    faults: Mutex<Vec<Fault>>,
    impostors: Mutex<Vec<Impostor>>,
    stop: AtomicBool,
}

/// Growth rule: the median of the last quarter of the samples may exceed
/// the median of the first quarter by at most `rel` of it plus `abs`;
/// medians, so a transient (a restarted child, a dead node's files before
/// cleanup) does not count. Fewer than 8 samples: no verdict (ok).
pub fn growth(series: &str, values: &[f64], rel: f64, abs: f64) -> Growth {
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let q = values.len() / 4;
    let (first, last) = if q >= 2 { (median(&values[..q]), median(&values[values.len() - q..])) } else { (0.0, 0.0) };
    let limit = first * (1.0 + rel) + abs;
    Growth { series: series.into(), first_quarter_median: first, last_quarter_median: last, limit, ok: q < 2 || last <= limit }
}

/// RSS may grow 25 % + 16 MiB, shm files 2 (medians of the first and last quarters).
const RSS_GROWTH: (f64, f64) = (0.25, 16.0 * 1024.0);
const SHM_GROWTH: (f64, f64) = (0.0, 2.0);

/// Runs the soak; writes `soak.json`, `soak.txt` and `soak_resources.png` in `opts.out`.
pub fn soak(mut spec: RunSpec, opts: &SoakOptions) -> Result<SoakReport, SoakError> {
    spec.mode = Mode::Lockstep;
    let opts = &SoakOptions { restart: spec.restart, ..opts.clone() };
    // The learner's write-ahead log and checkpoints, for every incarnation.
    // An earlier soak's (finished, or cut short by a killed supervisor)
    // belongs to another run: replaced only when asked.
    // What can be refused without a pipeline is refused before the folder
    // is claimed: a refused soak leaves nothing.
    spec.town.parse::<sim::town::TownSpec>()?;
    let _lock = crate::out_dir::claim_locked(&opts.out, crate::out_dir::RunKind::Soak, opts.replace)?;
    let state = opts.out.join("learner-state");
    for f in ["soak.json", "soak.txt", "soak_resources.png"] {
        let _ = std::fs::remove_file(opts.out.join(f));
    }
    let _ = std::fs::remove_dir_all(&state);
    spec.child_args.entry(Stage::Learner).or_default().push(format!("--state-dir={}", state.display()));
    let bin_dir = spec.resolve_bin_dir()?;
    let mut pipeline = match Pipeline::start(spec) {
        Ok(p) => p,
        Err(e) => {
            // Nothing ran: the state the learner began is not a soak's.
            let _ = std::fs::remove_dir_all(&state);
            return Err(e.into());
        }
    };
    let run = pipeline.run().clone();
    tracing::info!("iox2: {}", pipeline.run().iox2_command());
    let board = pipeline.pid_board();
    let shared = Arc::new(Shared::default());
    let t0 = Instant::now();
    let samples = Arc::new(Mutex::new(Vec::new()));
    let worker = {
        let (shared, samples, opts) = (Arc::clone(&shared), Arc::clone(&samples), opts.clone());
        std::thread::spawn(move || watch(&board, &run, &bin_dir, &shared, &samples, &opts, t0))
    };
    let mut frames = 0u64;
    let mut gaps = Vec::new();
    let outcome = pipeline.drive(u64::MAX / 4, &mut |r: &FrameRecord| {
        if r.frame_id != frames {
            gaps.push(format!("frame {} reported where {} was due", r.frame_id, frames));
        }
        frames += 1;
        if let Outcome::Controlled(c) = &r.outcome {
            let (sent, got) = (c.header.stamps[stamp::STEP_SENT], c.header.stamps[stamp::CONTROL_RECEIVED]);
            if let Ok(mut faults) = shared.faults.lock() {
                for f in faults.iter_mut().filter(|f| f.recovery_ms.is_none() && sent >= f.at_ns) {
                    f.recovery_ms = Some(got.saturating_sub(f.at_ns) as f64 / 1e6);
                }
            }
        }
        if t0.elapsed() >= opts.duration {
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    shared.stop.store(true, Ordering::SeqCst);
    let _ = worker.join();
    let alive = pipeline.pids().len();
    let mut run = pipeline.finish();
    run.frames_requested = run.frames_accounted; // the soak ends on time, not on a frame count
    outcome?;
    let faults = shared.faults.lock().map(|f| f.clone()).unwrap_or_default();
    let impostors = shared.impostors.lock().map(|f| f.clone()).unwrap_or_default();
    let samples = samples.lock().map(|s| s.clone()).unwrap_or_default();
    let mut report = SoakReport {
        duration_s: t0.elapsed().as_secs_f64(),
        chaos_seed: opts.chaos,
        frames,
        recovery: recovery_summary(&faults),
        growth: growth_checks(&samples),
        faults,
        impostors,
        samples,
        failures: gaps,
        run,
    };
    judge(&mut report, alive);
    write(&report, &opts.out)?;
    Ok(report)
}

fn recovery_summary(faults: &[Fault]) -> RecoverySummary {
    let mut r: Vec<f64> = faults.iter().filter_map(|f| f.recovery_ms).collect();
    r.sort_by(f64::total_cmp);
    RecoverySummary { count: r.len(), p50_ms: r.get(r.len() / 2).copied().unwrap_or(0.0), max_ms: r.last().copied().unwrap_or(0.0) }
}

fn growth_checks(samples: &[Sample]) -> Vec<Growth> {
    let names: std::collections::BTreeSet<&String> = samples.iter().flat_map(|s| s.rss_kib.keys()).collect();
    let mut out: Vec<Growth> = names
        .into_iter()
        .map(|n| {
            let v: Vec<f64> = samples.iter().filter_map(|s| s.rss_kib.get(n)).map(|&k| k as f64).collect();
            growth(&format!("rss_kib.{n}"), &v, RSS_GROWTH.0, RSS_GROWTH.1)
        })
        .collect();
    let shm: Vec<f64> = samples.iter().map(|s| s.shm_files as f64).collect();
    out.push(growth("shm_files", &shm, SHM_GROWTH.0, SHM_GROWTH.1));
    out
}

/// Adds the failures: accounting, recovery, growth.
fn judge(r: &mut SoakReport, alive: usize) {
    let run = &r.run;
    if run.frames_accounted != r.frames {
        r.failures.push(format!("{} frames reported, {} accounted", r.frames, run.frames_accounted));
    }
    if run.controlled + run.misses != run.frames_accounted || run.outcomes.contains('?') {
        r.failures.push(format!("outcomes do not add up: {} controlled + {} missed of {}", run.controlled, run.misses, run.frames_accounted));
    }
    for f in r.faults.iter().filter(|f| f.recovery_ms.is_none()) {
        r.failures.push(format!("{} of {} at {:.1} s: no good frame after it", f.kind, f.stage, f.at_s));
    }
    if alive != Stage::ALL.len() {
        r.failures.push(format!("{alive} of {} children running at the end", Stage::ALL.len()));
    }
    for i in r.impostors.iter().filter(|i| !i.keyed && i.ended.as_deref().is_none_or(|e| e == "exit code 0")) {
        r.failures.push(format!("an impostor {} without the key at {:.1} s joined the run ({:?})", i.stage, i.at_s, i.ended));
    }
    let keyed = r.impostors.iter().filter(|i| i.keyed).count() as u64;
    let refused_status = r.run.refused.get("status").map_or(0, |t| t.foreign);
    if refused_status < keyed {
        r.failures.push(format!("{keyed} keyed impostors announced themselves, {refused_status} of their statuses refused"));
    }
    for g in r.growth.iter().filter(|g| !g.ok) {
        r.failures.push(format!(
            "{} grows: last-quarter median {:.0} > limit {:.0} (first quarter {:.0})",
            g.series, g.last_quarter_median, g.limit, g.first_quarter_median
        ));
    }
}

/// The sampler and, with a seed, the fault injector (one thread).
fn watch(board: &PidBoard, run: &RunIdentity, bin_dir: &Path, shared: &Shared, samples: &Mutex<Vec<Sample>>, opts: &SoakOptions, t0: Instant) {
    let mut impostor: Option<(std::process::Child, usize, Instant)> = None;
    let mut rng = opts.chaos.map(Rng);
    let mut next_fault = rng.as_mut().map(|r| t0 + Duration::from_secs_f64(r.uniform(opts.interval_s)));
    let mut stopped: Option<(u32, Instant)> = None;
    let mut next_sample = t0;
    let shm = Path::new("/dev/shm");
    let fault_window = opts.duration.saturating_sub(opts.quiet_tail);
    // A kill the restart budget would refuse becomes a stop: the soak tests
    // recovery, not the budget (restart.rs has its own tests).
    let mut kills: Vec<(Stage, Instant)> = Vec::new();
    let budget = opts.restart;
    while !shared.stop.load(Ordering::SeqCst) {
        let now = Instant::now();
        let pids = board.lock().map(|b| b.clone()).unwrap_or_default();
        if now >= next_sample {
            next_sample += opts.sample_every;
            let mut rss: BTreeMap<String, u64> = pids.iter().filter_map(|(s, p)| procfs::rss_kib(*p).map(|k| (s.name().to_string(), k))).collect();
            if let Some(k) = procfs::rss_kib(std::process::id()) {
                rss.insert("supervisor".into(), k);
            }
            let sample = Sample { t_s: t0.elapsed().as_secs_f64(), rss_kib: rss, shm_files: run.files_in(shm).len() };
            if let Ok(mut s) = samples.lock() {
                s.push(sample);
            }
        }
        if let Some((pid, until)) = stopped {
            if now >= until {
                // SAFETY: kill(2) on our child's pid.
                unsafe { libc::kill(pid as i32, libc::SIGCONT) };
                stopped = None;
            }
        }
        let recovered = shared.faults.lock().map(|f| f.last().is_none_or(|f| f.recovery_ms.is_some())).unwrap_or(false);
        if let (Some(rng), Some(at)) = (rng.as_mut(), next_fault) {
            if now >= at && stopped.is_none() && recovered && t0.elapsed() < fault_window && pids.len() == Stage::ALL.len() {
                let stage = Stage::ALL[(rng.next() % 3) as usize];
                let pid = pids[&stage];
                kills.retain(|(_, t)| now.duration_since(*t) < budget.window);
                let spent = kills.iter().filter(|(s, _)| *s == stage).count() + 1 >= budget.max_restarts;
                let kill = rng.uniform((0.0, 1.0)) < opts.kill_share && !spent;
                if kill {
                    kills.push((stage, now));
                }
                let pause = rng.uniform(opts.pause_s);
                let at_ns = monotonic_ns();
                // SAFETY: kill(2) on our child's pid (reaped only by the pipeline, which updates the board).
                unsafe { libc::kill(pid as i32, if kill { libc::SIGKILL } else { libc::SIGSTOP }) };
                if !kill {
                    stopped = Some((pid, now + Duration::from_secs_f64(pause)));
                }
                tracing::warn!(%stage, pid, "chaos: {}", if kill { "SIGKILL" } else { "SIGSTOP" });
                let fault = Fault {
                    at_s: t0.elapsed().as_secs_f64(),
                    stage,
                    kind: if kill { FaultKind::Kill } else { FaultKind::Stop },
                    pid,
                    paused_ms: (!kill).then_some(pause * 1e3),
                    recovery_ms: None,
                    at_ns,
                };
                if let Ok(mut f) = shared.faults.lock() {
                    f.push(fault);
                }
                // A keyed impostor needs the time to start (a sim-proc its
                // renderer) and announce itself, which a loaded machine
                // stretches past a fault interval: the one running stays
                // until it has had its time.
                let young = impostor.as_ref().is_some_and(|(_, _, born)| born.elapsed() < IMPOSTOR_LIFE);
                if opts.impostors && !young {
                    end_impostor(&mut impostor, shared);
                    let (stage, keyed) = (Stage::ALL[(rng.next() % 3) as usize], rng.next() % 3 != 0);
                    match start_impostor(bin_dir, run, stage, keyed) {
                        Ok(child) => {
                            let i = Impostor { at_s: t0.elapsed().as_secs_f64(), stage, pid: child.id(), keyed, ended: None };
                            tracing::warn!(%stage, pid = i.pid, keyed, "chaos: an impostor");
                            if let Ok(mut all) = shared.impostors.lock() {
                                all.push(i);
                                impostor = Some((child, all.len() - 1, Instant::now()));
                            }
                        }
                        Err(e) => tracing::error!("cannot start an impostor {stage}: {e}"),
                    }
                }
                next_fault = Some(now + Duration::from_secs_f64(rng.uniform(opts.interval_s)));
            } else if now >= at && !recovered {
                // The interval counts from the recovery.
                next_fault = Some(now + Duration::from_secs_f64(rng.uniform(opts.interval_s)));
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    end_impostor(&mut impostor, shared);
    if let Some((pid, _)) = stopped {
        // SAFETY: kill(2) on our child's pid.
        unsafe { libc::kill(pid as i32, libc::SIGCONT) };
    }
}

/// How long an impostor runs at least: time to start and announce itself.
const IMPOSTOR_LIFE: Duration = Duration::from_secs(4);

/// `BIN serve` of `stage` with `run`'s id and root and, when `keyed`, a
/// key of its own (not the run's) on descriptor 3.
fn start_impostor(bin_dir: &Path, run: &RunIdentity, stage: Stage, keyed: bool) -> Result<std::process::Child, Box<dyn std::error::Error>> {
    let mut cmd = std::process::Command::new(bin_dir.join(stage.binary()));
    cmd.arg("serve").stdin(std::process::Stdio::null()).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null());
    if stage == Stage::Sim {
        cmd.args(["--town", "town2"]);
    }
    // The pipe of a key of its own lives until the spawn.
    let _key = if keyed {
        Some(RunIdentity { key: Some(shm_schemas::key::RunKey::fresh()?), ..run.clone() }.hand_down(&mut cmd)?)
    } else {
        cmd.envs(run.to_env());
        None
    };
    Ok(cmd.spawn()?)
}

/// Kills the running impostor (a keyless one has exited already) and notes how it ended.
fn end_impostor(impostor: &mut Option<(std::process::Child, usize, Instant)>, shared: &Shared) {
    let Some((mut child, i, _)) = impostor.take() else { return };
    let status = match child.try_wait() {
        Ok(Some(s)) => Some(s),
        _ => {
            let _ = child.kill();
            child.wait().ok()
        }
    };
    if let (Ok(mut all), Some(s)) = (shared.impostors.lock(), status) {
        if let Some(rec) = all.get_mut(i) {
            rec.ended = Some(runtime::children::describe(&s));
        }
    }
}

fn write(r: &SoakReport, out: &Path) -> Result<(), crate::output::OutputError> {
    let json = out.join("soak.json");
    let text = crate::provenance::stamped_json(r).map_err(crate::output::json(&json))?;
    crate::output::write(&json, text)?;
    crate::output::write(&out.join("soak.txt"), r.summary())?;
    let mut chart = Chart::new("resident memory and shm files", "time (s)", "RSS (MiB) / shm files");
    let names: std::collections::BTreeSet<&String> = r.samples.iter().flat_map(|s| s.rss_kib.keys()).collect();
    for n in names {
        let pts = r.samples.iter().filter_map(|s| s.rss_kib.get(n).map(|&k| [s.t_s, k as f64 / 1024.0])).collect();
        chart = chart.with(&format!("{n} RSS"), pts, Style::Line);
    }
    chart = chart.with("shm files", r.samples.iter().map(|s| [s.t_s, s.shm_files as f64]).collect(), Style::Points);
    chart.spans = r.faults.iter().map(|f| (f.at_s, f.at_s + f.recovery_ms.unwrap_or(0.0) / 1e3)).collect();
    let png = out.join("soak_resources.png");
    Ok(chart.save(&png)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_rule_flags_a_leak_not_a_spike() {
        let flat: Vec<f64> = (0..40).map(|i| if i == 35 { 900.0 } else { 100.0 }).collect();
        assert!(growth("flat", &flat, 0.25, 10.0).ok);
        let leak: Vec<f64> = (0..40).map(|i| 100.0 + 10.0 * i as f64).collect();
        let g = growth("leak", &leak, 0.25, 10.0);
        assert!(!g.ok, "{g:?}");
        assert!(growth("short", &[1.0, 100.0, 1000.0], 0.0, 0.0).ok);
    }

    #[test]
    fn seeded_draws_repeat() {
        let (mut a, mut b) = (Rng(7), Rng(7));
        let xs: Vec<f64> = (0..5).map(|_| a.uniform((2.0, 5.0))).collect();
        assert_eq!(xs, (0..5).map(|_| b.uniform((2.0, 5.0))).collect::<Vec<_>>());
        assert!(xs.iter().all(|x| (2.0..5.0).contains(x)));
        assert_ne!(Rng(8).next(), Rng(7).next());
    }
}
