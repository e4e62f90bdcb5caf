//! Running the `railrig` binary from the CLI tests: a scratch folder per test, the command's status and output,
//! and its `--json` result.
#![allow(dead_code)]
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// A scratch folder `railrig_<suite>_<name>_<pid>` under the system temp directory.
pub fn dir(suite: &str, name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("railrig_{suite}_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `railrig args`: (success, stdout, stderr).
pub fn railrig(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_railrig")).args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Runs `railrig args` (which must succeed) and parses its stdout as JSON.
pub fn json(args: &[&str]) -> Value {
    let (ok, out, err) = railrig(args);
    assert!(ok, "railrig {args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}
