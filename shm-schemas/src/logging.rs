//! One logging set-up for every binary of the stack: `tracing` to stderr,
//! filtered by `RUST_LOG` (default per binary), with colour only when stderr
//! is a terminal, so a log written to a file holds no escape sequences.

use std::io::IsTerminal;

/// Installs the subscriber; `default` is the filter when `RUST_LOG` is
/// unset or unparsable (e.g. "info", "warn").
pub fn init(default: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| default.into());
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(std::io::stderr().is_terminal()).init();
}

/// An error and its causes on one line, `outer: cause: cause`, each said
/// once: a cause whose text is already part of the line is left out (an
/// error that prints its source and also returns it from `source()`).
pub fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = e.to_string();
    let mut next = e.source();
    while let Some(c) = next {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        next = c.source();
    }
    line
}

/// How every binary ends on an error: `BIN: error: CHAIN` on stderr and
/// exit code 1, never a backtrace (whatever `RUST_BACKTRACE` says: an
/// ordinary error is not a crash).
pub fn exit_on_error<E: AsRef<dyn std::error::Error + Send + Sync + 'static>>(bin: &str, result: Result<(), E>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{bin}: error: {}", chain(e.as_ref()));
            std::process::ExitCode::from(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("reading {path}: {source}")]
    struct Outer {
        path: String,
        source: std::io::Error,
    }

    #[test]
    fn a_cause_is_said_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory (os error 2)");
        let e = Outer { path: "/x".into(), source: io };
        assert_eq!(chain(&e), "reading /x: No such file or directory (os error 2)");
        let wrapped = anyhow::Error::new(e).context("inspecting /x");
        assert_eq!(chain(wrapped.as_ref()), "inspecting /x: reading /x: No such file or directory (os error 2)");
    }
}
