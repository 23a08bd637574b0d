//! Running the `wingfarm` binary from integration tests (shared by `tests/cli.rs` and
//! `tests/flight_cli.rs`).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the binary in the repository root (so relative paths in messages are predictable).
pub fn wingfarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wingfarm"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("run wingfarm")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path in this test process's own temporary folder.
pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wingfarm-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
