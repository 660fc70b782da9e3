//! Processes started with a run's id and root (any process of the same
//! user can copy them from a child's environment) change nothing: not the
//! saved model (byte for byte), not the counts. Only the supervisor's
//! children hold the run's key, handed down through an inherited pipe:
//! - sim-proc, vision-proc and learner-proc started by hand without it
//!   refuse to join and say why;
//! - the same binaries given a key of their own (their descriptor 3) join,
//!   but verify nothing the run sends them: a second learner-proc never
//!   answers the supervisor's SaveModel;
//! - a process that publishes frames, features, controls and "saved"
//!   statuses under its own key is refused by every receiver, and counted.
//!
//! And nothing of a run is open to other users: its shared-memory files
//! and its root are private from the first byte (the umask is 077 and the
//! root is made 0700 before the first iceoryx2 object), polled from the
//! moment the run starts. The one exception is iceoryx2's node registry,
//! which iceoryx2 0.10 always makes 0666 itself: it is 0600 before any
//! child starts (docs/runtime.md, "Trust").

use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use e2e_tests::{assert_all_accounted, bin_dir, Drive};

const FRAMES: &str = "600";

/// `bin serve ARGS` with the run's environment; `key`: a file to open as
/// descriptor 3 (named by QHEBB_KEY_FD).
fn impostor(bin: &str, args: &[&str], id: &str, root: &str, key: Option<&Path>) -> Child {
    let mut script = format!("exec \"$BIN\" {}", args.join(" "));
    if let Some(k) = key {
        script.push_str(&format!(" 3<'{}'", k.display()));
    }
    let mut c = Command::new("sh");
    c.args(["-c", &script]).env("BIN", bin_dir().join(bin)).env("QHEBB_RUN_ID", id).env("QHEBB_IOX_ROOT", root).env("NO_COLOR", "1");
    if key.is_some() {
        c.env("QHEBB_KEY_FD", "3");
    }
    c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("start an impostor")
}

fn mode(p: &Path) -> u32 {
    std::fs::symlink_metadata(p).map(|m| m.permissions().mode() & 0o777).unwrap_or(0)
}

#[test]
fn impostors_change_nothing() {
    let scratch = tempfile::tempdir().unwrap();
    let clean_model = scratch.path().join("clean.qhebb");
    let args = ["--mode", "lockstep", "--frames", FRAMES, "--strategy", "autopilot", "--save-model"];
    let clean = e2e_tests::drive(&[&args[..], &[clean_model.to_str().unwrap()]].concat());
    clean.assert_success();

    let model = scratch.path().join("with-impostors.qhebb");
    // Every file of the run, from its first: never open to group or others.
    // Polled while the run starts: its shared memory, and its root (what
    // iceoryx2 puts under a root no other user may enter is out of reach).
    let run_files = || -> Vec<std::path::PathBuf> {
        let shm = std::fs::read_dir("/dev/shm").unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with("qh")).map(|e| e.path());
        let roots =
            std::fs::read_dir(std::env::temp_dir()).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with("qhebb-iox2-")).map(|e| e.path());
        shm.chain(roots).collect()
    };
    let before: std::collections::BTreeSet<_> = run_files().into_iter().collect();
    let run = Drive::start(&[&args[..], &[model.to_str().unwrap()]].concat());
    let t0 = Instant::now();
    let (mut seen, mut open_files) = (std::collections::BTreeSet::new(), Vec::<(std::path::PathBuf, u32)>::new());
    while t0.elapsed() < Duration::from_secs(60) && !run.stderr_so_far().contains("supervisor: running pids ") {
        for p in run_files().into_iter().filter(|p| !before.contains(p)) {
            let m = mode(&p);
            let registry = p.extension().is_some_and(|e| e == "global_mgmt");
            if m & 0o077 != 0 && !registry && !open_files.iter().any(|(f, _)| *f == p) {
                open_files.push((p.clone(), m));
            }
            seen.insert(p);
        }
    }
    assert!(open_files.is_empty(), "files of a starting run open to other users: {open_files:?}");
    assert!(seen.len() > 5, "saw only {} of the run's files while it started", seen.len());
    let line = run.wait_line("supervisor: run ");
    let words: Vec<&str> = line.split_whitespace().collect();
    let (id, root) = (words[2], words[6]);
    run.pids();
    assert_eq!(mode(Path::new(root)) & 0o077, 0, "the run's root {root} is {:o}", mode(Path::new(root)));
    for f in e2e_tests::shm_files(id) {
        let m = mode(&Path::new("/dev/shm").join(&f));
        assert_eq!(m & 0o077, 0, "/dev/shm/{f} is {m:o}: open to other users");
    }

    // Without the key: refused at the door, saying why.
    for bin in ["sim-proc", "vision-proc", "learner-proc"] {
        let out = impostor(bin, &["serve"], id, root, None).wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains("not started by the run's supervisor"), "{bin} without the key: {stderr}");
    }
    // With a key of their own: joined, inert.
    let other_key = scratch.path().join("key");
    std::fs::write(&other_key, [7u8; 16]).unwrap();
    let other_model = scratch.path().join("other.qhebb");
    std::fs::copy(&clean_model, &other_model).unwrap();
    let mut inert = vec![
        impostor("sim-proc", &["serve", "--town", "town2"], id, root, Some(&other_key)),
        impostor("vision-proc", &["serve"], id, root, Some(&other_key)),
        impostor("learner-proc", &["serve", "--frozen", "--model", other_model.to_str().unwrap()], id, root, Some(&other_key)),
    ];
    // And one that publishes on every topic.
    let mut flood = Command::new(bin_dir().join("impostor"))
        .args(["--hz", "40"])
        .env("QHEBB_RUN_ID", id)
        .env("QHEBB_IOX_ROOT", root)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start the flooding impostor");

    let run = run.finish();
    let _ = flood.kill();
    let _ = flood.wait();
    for c in &mut inert {
        let _ = c.kill();
        let _ = c.wait();
    }
    run.assert_success();
    let r = run.report();
    assert_all_accounted(r, FRAMES.parse().unwrap());
    assert_eq!(r.late_controls, 0, "{r}");
    assert_eq!(r.trained_frames, clean.report().trained_frames, "the impostors changed the training");
    assert_eq!(r.segments_started, clean.report().segments_started, "the impostors changed the drive");
    assert_eq!(std::fs::read(&model).unwrap(), std::fs::read(&clean_model).unwrap(), "the saved model is not the run's own");
    let foreign = |m: &std::collections::BTreeMap<String, shm_schemas::Rejections>, k: &str| m.get(k).map_or(0, |r| r.foreign);
    assert!(foreign(&r.refused, "control") > 0 && foreign(&r.refused, "status") > 0, "the supervisor refused nothing: {:?}", r.refused);
    assert!(foreign(&r.rejected, "vision") > 0 && foreign(&r.rejected, "learner") > 0, "the stages refused nothing: {:?}", r.rejected);
    assert!(run.stdout.contains("control messages refused: not from a process this supervisor started"), "{}", run.stdout);
}
