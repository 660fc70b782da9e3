//! A short soak under chaos (the CI one; longer ones on demand): 40 s of
//! lockstep with seeded faults -- SIGKILL and SIGSTOP/SIGCONT of random
//! children -- at least 5 of them kills. Every fault is followed by a good
//! frame, every frame is accounted for, neither memory nor shared-memory
//! files grow, nothing of the run is left in /dev/shm, and `soak` says so
//! with exit code 0. With every fault an impostor node is started
//! (`--impostors`): those without the key refuse to join, those with a key
//! of their own are refused by the run, and neither costs a frame.

use std::process::Command;

use e2e_tests::{assert_no_shm_left, bin_dir, by_stage, soak_report, FaultKind};

#[test]
fn soak_survives_chaos() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = Command::new(bin_dir().join("supervisor"))
        .args(["soak", "--seconds", "40", "--chaos", "11", "--interval-s", "1,2", "--kill-share", "0.75", "--impostors"])
        .arg("--out")
        .arg(dir.path())
        .env("NO_COLOR", "1")
        .output()
        .expect("run supervisor soak");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}");
    assert!(out.status.success(), "soak failed ({}):\n{stdout}\n{stderr}", out.status);
    let r = soak_report(dir.path());
    let faults = &r.faults;
    let kills = faults.iter().filter(|f| f.kind == FaultKind::Kill).count();
    assert!(kills >= 5, "{kills} kills of {} faults", faults.len());
    assert!(faults.iter().all(|f| f.recovery_ms.is_some()), "a fault without recovery: {faults:?}");
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    assert!(r.growth.iter().all(|g| g.ok), "{:?}", r.growth);
    assert!(r.samples.len() >= 40, "sampled every 0.5 s");
    let run = &r.run;
    let restarts: u64 = ["sim", "vision", "learner"].iter().map(|s| by_stage(&run.restarts, s)).sum();
    assert!(restarts >= kills as u64, "every kill restarts a child: {restarts} restarts, {kills} kills");
    assert_eq!(run.frames_accounted, r.frames);
    assert!(stdout.contains("PASSED"), "{stdout}");
    assert!(dir.path().join("soak_resources.png").is_file());
    assert_no_shm_left(run);
    let (keyed, keyless): (Vec<_>, Vec<_>) = r.impostors.iter().partition(|i| i.keyed);
    assert!(keyed.len() >= 2 && !keyless.is_empty(), "impostors {:?}", r.impostors);
    assert!(keyless.iter().all(|i| i.ended.as_deref().is_some_and(|e| e != "exit code 0")), "a keyless impostor joined: {:?}", r.impostors);
    assert!(run.refused.get("status").map_or(0, |t| t.foreign) >= keyed.len() as u64, "{:?}", run.refused);
    assert!(stdout.contains("impostors: "), "{stdout}");
}
