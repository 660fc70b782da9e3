//! A folder that is not a run's own is refused before anything is written,
//! `--force` or not, and what was in it is left as it was (docs/outputs.md):
//! the home folder; a person's files named like a run's (report.md,
//! summary.json, model.qhebb) without the run's marker; a folder whose
//! entries are symbolic links (a run would write through them); another
//! command's run (replay into an experiment's folder). A refused soak leaves
//! nothing, so the same command refused twice says the same thing; an empty
//! town list is a usage error.

use std::path::Path;
use std::process::{Command, Output};

use e2e_tests::bin_dir;

fn supervisor(cwd: &Path, home: &Path, args: &[&str]) -> Output {
    let out = Command::new(bin_dir().join("supervisor")).current_dir(cwd).env("HOME", home).args(args).env("NO_COLOR", "1").output().unwrap();
    eprintln!("+ supervisor {}\n{}{}", args.join(" "), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    out
}

fn refused(out: &Output, says: &str) {
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(says), "expected {says:?} in:\n{stderr}");
}

fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap_or_default()))
        .collect();
    v.sort();
    v
}

#[test]
fn refused_folders_are_left_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let (cwd, home) = (tmp.path().join("work"), tmp.path().join("home"));
    std::fs::create_dir_all(&cwd).unwrap();
    std::fs::create_dir_all(&home).unwrap();
    std::fs::write(home.join(".profile"), "# mine").unwrap();
    let train = |out: &Path| supervisor(&cwd, &home, &["--quiet", "train", "--train-set", "town1@0", "--force", "--out", out.to_str().unwrap()]);

    // The home folder.
    refused(&train(&home), "is the home folder, no run folder");
    assert_eq!(listing(&home), vec![(".profile".to_string(), b"# mine".to_vec())]);

    // A person's own files, named like a run's.
    let mine = tmp.path().join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    for f in ["report.md", "summary.json", "model.qhebb"] {
        std::fs::write(mine.join(f), format!("my {f}")).unwrap();
    }
    let before = listing(&mine);
    refused(&train(&mine), "holds files this project did not write");
    assert_eq!(listing(&mine), before, "nothing written, removed or replaced");

    // Symbolic links inside the folder: nothing is written through them.
    let linked = tmp.path().join("linked");
    std::fs::create_dir_all(&linked).unwrap();
    std::os::unix::fs::symlink("../v1", linked.join("learner.toml")).unwrap();
    std::os::unix::fs::symlink("../v2", linked.join(".lock")).unwrap();
    refused(&train(&linked), "is a symbolic link");
    assert!(!tmp.path().join("v1").exists() && !tmp.path().join("v2").exists());

    // Replay into a finished experiment's folder.
    let record = ["--quiet", "record", "--town", "town1", "--segments", "0", "--max-frames-per-segment", "20", "--out", "rec"];
    assert!(supervisor(&cwd, &home, &record).status.success());
    let experiment = cwd.join("exp");
    std::fs::create_dir_all(&experiment).unwrap();
    std::fs::write(experiment.join("run.toml"), "name = \"x\"\n").unwrap();
    std::fs::write(experiment.join("learner.toml"), "# the experiment's\n").unwrap();
    let before = listing(&experiment);
    refused(
        &supervisor(&cwd, &home, &["--quiet", "replay", "rec", "--force", "--out", "exp"]),
        "holds an earlier experiment (its run.toml), not this command's",
    );
    assert_eq!(listing(&experiment), before);

    // A refused soak leaves nothing: refused the same way twice.
    for _ in 0..2 {
        refused(&supervisor(&cwd, &home, &["--quiet", "soak", "--seconds", "5", "--town", "town9", "--out", "soak"]), "unknown town spec");
        assert!(!cwd.join("soak").exists(), "a refused soak left its folder");
    }

    // No town is no test.
    let empty = supervisor(&cwd, &home, &["--quiet", "test", "--model", "m.qhebb", "--test-towns", ""]);
    assert_eq!(empty.status.code(), Some(2), "{}", String::from_utf8_lossy(&empty.stderr));
    assert!(String::from_utf8_lossy(&empty.stderr).contains("an empty town name"));
}
