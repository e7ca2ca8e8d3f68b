//! What the `swarm-world` tests share: running it, its JSON, and its refusals.

use std::process::{Command, Output};

use serde_json::Value;

/// `swarm-world` with `args`, run to its end.
pub fn world(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarm-world"))
        .args(args)
        .output()
        .expect("swarm-world runs")
}

/// Its JSON summary, for a run that must succeed.
pub fn json(args: &[&str]) -> Value {
    let out = world(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// Asserts a usage error: exit 2, exactly one line on stderr, mentioning every `needle`.
pub fn assert_usage_error(args: &[&str], needles: &[&str]) {
    let out = world(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} does not mention {n:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}
