//! One logging set-up for every binary of the stack: `tracing` to stderr,
//! filtered by `RUST_LOG` (default per binary), with colour only when stderr
//! is a terminal, so a log written to a file holds no escape sequences.

use std::io::IsTerminal;

/// Installs the subscriber; `default` is the filter when `RUST_LOG` is
/// unset or unparsable (e.g. "info", "warn").
pub fn init(default: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| default.into());
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
}
