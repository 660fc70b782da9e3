//! The real `iox2` tools (iceoryx2-cli, `cargo install iceoryx2-cli`, as
//! `.ci/setup` does, into cargo's bin folder, which is searched even when it
//! is not on PATH) see a running pipeline through the configuration the
//! supervisor writes into the run's root, with the one command it prints.

use std::process::Command;

use e2e_tests::{signal, Drive};

#[test]
fn iox2_lists_a_running_pipeline() {
    let drive = Drive::start(&["--mode", "realtime", "--frames", "100000"]);
    let line = drive.wait_line("supervisor: iox2: ");
    let command = line.trim_start_matches("supervisor: iox2: ").to_string();
    drive.wait_containing("running pids");
    let (dir, tool) = command.split_once(" && ").expect("cd ROOT && iox2 ...");
    let dir = dir.strip_prefix("cd ").expect("cd ROOT");
    assert_eq!(tool, "iox2 service list");
    // `iox2` runs its subcommands (`iox2-service`, ...) from PATH as well.
    let cargo_bin = std::env::var_os("CARGO_HOME")
        .map_or_else(|| std::path::PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".cargo"), Into::into)
        .join("bin");
    let path = std::env::join_paths(std::iter::once(cargo_bin).chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()))).expect("PATH");
    let run = |args: &[&str]| {
        let out = Command::new("iox2")
            .args(args)
            .current_dir(dir)
            .env("PATH", &path)
            .output()
            .expect("iox2 in cargo's bin folder or on PATH (bash .ci/setup installs it)");
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "iox2 {args:?} failed: {text}");
        text
    };
    let services = run(&["service", "list"]);
    for service in ["qhebb/sim/frame", "qhebb/vision/features", "qhebb/learner/control", "qhebb/supervisor/command", "qhebb/status"] {
        assert!(services.contains(service), "iox2 service list misses {service}:\n{services}");
    }
    let nodes = run(&["node", "list"]);
    let pids = drive.pids();
    for (stage, pid) in &pids {
        assert!(nodes.contains(&pid.to_string()), "iox2 node list misses {stage} (pid {pid}):\n{nodes}");
    }
    // Another run's tools see nothing of this one: the global config lists none of its services.
    let global = Command::new("iox2").args(["service", "list"]).current_dir(std::env::temp_dir()).output().expect("iox2");
    assert!(!String::from_utf8_lossy(&global.stdout).contains("qhebb/sim/frame"));
    signal(drive.pid(), libc::SIGINT);
    let done = drive.finish();
    assert_eq!(done.status.code(), Some(130), "{}", done.stderr);
}
