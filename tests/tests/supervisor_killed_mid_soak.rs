//! The supervisor itself among the processes killed. A harness (this test)
//! runs a chaos soak, kills its supervisor with SIGKILL at seeded times and
//! starts it again, as a watchdog would. Every kill takes the children with
//! it within a second; the killed soak leaves no result, so nothing looks
//! finished; a restart over its folder is refused without `--force` and
//! leaves the folder as it was; with `--force` it starts at once, sweeps
//! what the killed run left in /dev/shm and soaks on, every fault of its
//! own chaos recovered. The last incarnation runs to its end and passes.
//!
//! `QHEBB_CHAOS_S` sets the whole length in seconds (default 60) and
//! `QHEBB_SUPERVISOR_KILLS` the number of supervisor kills (default 2);
//! one line per incarnation goes to stderr (docs/soak.md, "The supervisor
//! killed").

use std::path::Path;
use std::time::{Duration, Instant};

use e2e_tests::{alive, assert_no_shm_left, assert_run_swept, children_of, run_of, signal, soak_report, wait_gone, Drive};

const SEED: u64 = 23;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// SplitMix64: the harness's kill times, from [`SEED`].
fn draw(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) as f64 / u64::MAX as f64
}

fn soak_args(out: &Path, seconds: f64, chaos: u64, force: bool) -> Vec<String> {
    let mut a: Vec<String> = ["soak", "--seconds", &format!("{seconds:.1}"), "--chaos", &chaos.to_string()]
        .into_iter()
        .chain(["--interval-s", "1,3", "--kill-share", "0.6", "--out"])
        .map(String::from)
        .collect();
    a.push(out.display().to_string());
    if force {
        a.push("--force".into());
    }
    a
}

fn start(args: &[String]) -> Drive {
    Drive::spawn(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

#[test]
fn supervisor_killed_mid_soak() {
    let total: f64 = env_or("QHEBB_CHAOS_S", 60.0);
    let kills: usize = env_or("QHEBB_SUPERVISOR_KILLS", 2);
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("soak");
    let mut rng = SEED;
    let mut left = total;
    let mut previous: Option<String> = None;
    for i in 0..=kills {
        let last = i == kills;
        if i > 0 {
            // A watchdog's plain restart: refused, the folder untouched.
            let t = Instant::now();
            let refused = start(&soak_args(&out, left, SEED + i as u64, false)).finish();
            assert_eq!(refused.status.code(), Some(1), "a restart without --force: {}", refused.stderr);
            assert!(refused.stderr.contains("holds an earlier soak"), "{}", refused.stderr);
            assert!(out.join("learner-state").is_dir() && !out.join("soak.json").exists());
            eprintln!("harness: restart without --force refused in {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
        }
        // Each killed incarnation runs 0.5 to 1.5 times its share; the last gets what is left.
        let up = if last { left } else { (total / (kills + 1) as f64 * (0.5 + draw(&mut rng))).min(left - 20.0) };
        assert!(up >= 10.0, "{total} s is too short for {kills} kills");
        let t = Instant::now();
        let soak = start(&soak_args(&out, left, SEED + i as u64, i > 0));
        soak.wait_containing("all stages ready");
        let ready_ms = t.elapsed().as_secs_f64() * 1e3;
        let id = run_of(soak.pid()).expect("the soak's run root names its supervisor");
        if let Some(old) = previous.take() {
            assert_run_swept(&old);
        }
        if last {
            let done = soak.finish_within(Duration::from_secs_f64(left + 120.0));
            assert!(done.status.success(), "the last soak failed ({}):\n{}\n{}", done.status, done.stdout, done.stderr);
            let r = soak_report(&out);
            assert!(r.faults.iter().all(|f| f.recovery_ms.is_some()), "a fault without recovery: {:?}", r.faults);
            assert!(r.failures.is_empty(), "{:?}", r.failures);
            assert_no_shm_left(&r.run);
            eprintln!(
                "harness: incarnation {i} (run {id}): ready in {ready_ms:.0} ms, ran {:.0} s to its end: {}",
                t.elapsed().as_secs_f64(),
                done.stdout.lines().find(|l| l.starts_with("soak ")).unwrap_or("")
            );
            break;
        }
        while t.elapsed().as_secs_f64() < up {
            assert!(alive(soak.pid()), "the soak ended before its kill: {}", soak.finish().stderr);
            std::thread::sleep(Duration::from_millis(100));
        }
        let children = children_of(soak.pid());
        assert_eq!(children.len(), 3, "sim, vision and learner run under the supervisor");
        signal(soak.pid(), libc::SIGKILL);
        let gone = wait_gone(&children, Duration::from_secs(2));
        let gone_ms = gone.unwrap_or_else(|| panic!("children {children:?} outlived their supervisor")).as_secs_f64() * 1e3;
        let status = soak.finish().status;
        assert_eq!(status.code(), None, "killed by a signal: {status}");
        assert!(!out.join("soak.json").exists(), "a killed soak looks finished");
        eprintln!(
            "harness: incarnation {i} (run {id}): ready in {ready_ms:.0} ms, killed after {:.0} s, children gone {gone_ms:.0} ms later",
            t.elapsed().as_secs_f64() - gone_ms / 1e3
        );
        left -= t.elapsed().as_secs_f64();
        previous = Some(id);
    }
}
