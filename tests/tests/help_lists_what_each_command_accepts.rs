//! Every command's `--help` lists only the flags the command accepts (suite
//! once listed --strategy and --tau, which it refused; train listed
//! --test-towns, test --train-set), and the strategies a help lists are the
//! ones the parser names in its error (run's help once left out
//! siphon-corrections).

use std::process::Command;

use e2e_tests::bin_dir;

fn supervisor(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(bin_dir().join("supervisor")).args(args).env("NO_COLOR", "1").output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The `--long` flags a help text lists.
fn flags(help: &str) -> Vec<String> {
    help.lines().filter_map(|l| l.split_whitespace().find(|w| w.starts_with("--"))).map(|w| w.trim_end_matches(',').to_string()).collect()
}

#[test]
fn help_lists_what_each_command_accepts() {
    let refused = [
        ("suite", &["--strategy", "--tau", "--test-towns", "--train-set", "--name"][..]),
        ("train", &["--test-towns", "--test-weather"][..]),
        ("test", &["--train-set", "--strategy", "--tau", "--steer-range", "--train-weather"][..]),
    ];
    for (cmd, absent) in refused {
        let (code, help, _) = supervisor(&[cmd, "--help"]);
        assert_eq!(code, Some(0));
        let listed = flags(&help);
        for f in absent {
            assert!(!listed.iter().any(|l| l == f), "`supervisor {cmd} --help` lists {f}, which {cmd} does not take:\n{help}");
        }
        // A flag it does not list is a usage error (exit 2), not a run.
        let (code, _, stderr) = supervisor(&[cmd, absent[0], "x"]);
        assert_eq!(code, Some(2), "{cmd} {}: {stderr}", absent[0]);
    }
    let (_, run_help, _) = supervisor(&["run", "--help"]);
    for f in ["--train-set", "--strategy", "--tau", "--test-towns", "--test-weather", "--steer-range", "--name", "--out"] {
        assert!(flags(&run_help).iter().any(|l| l == f), "run --help leaves out {f}:\n{run_help}");
    }
    // One list of strategies: the parser's error and every help show it.
    let (code, _, stderr) = supervisor(&["--quiet", "run", "--strategy", "no-such-strategy"]);
    assert_eq!(code, Some(1), "{stderr}");
    let forms = stderr.split("valid forms: ").nth(1).expect("the error lists the valid forms").trim();
    assert!(forms.contains("siphon-corrections:T_LOW,T_HIGH"), "{forms}");
    for cmd in ["run", "train", "drive", "soak", "replay"] {
        let (_, help, _) = supervisor(&[cmd, "--help"]);
        assert!(help.contains(forms), "`supervisor {cmd} --help` does not list the strategies the parser takes ({forms}):\n{help}");
    }
}
