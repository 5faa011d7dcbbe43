//! Runs `tests/python/check_viewer.py`: MCAP CRCs and ROS 2 decoding with the Python `mcap`
//! package, then `rerun mcap convert`, `rrd verify`, `rrd print` with expected components.
//! Needs `OPCYCLE_PYTHON` (a venv with tests/python/requirements.txt; `scripts/test.sh` sets it)
//! and `OPCYCLE_RERUN` (default: `rerun` beside that python). A missing tool fails the test.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn python() -> PathBuf {
    PathBuf::from(std::env::var("OPCYCLE_PYTHON").unwrap_or_else(|_| "python3".into()))
}

fn rerun() -> PathBuf {
    if let Ok(r) = std::env::var("OPCYCLE_RERUN") {
        return PathBuf::from(r);
    }
    python().parent().map(|d| d.join("rerun")).unwrap_or_else(|| PathBuf::from("rerun"))
}

/// Checks `mcap` opens in Rerun with each `(topic, component)` present; panics with the reason.
pub fn check_viewer(mcap: &Path, expect: &[(&str, &str)]) -> String {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/check_viewer.py");
    let work = super::tmpdir("viewer");
    let mut cmd = Command::new(python());
    cmd.arg(script).arg(rerun()).arg(mcap).arg(&work).env("CI", "1");
    for (t, c) in expect {
        cmd.arg(format!("{t}={c}"));
    }
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {} ({e}): run the tests through scripts/test.sh, which sets OPCYCLE_PYTHON", python().display()));
    assert!(
        out.status.success(),
        "viewer check failed for {}:\n{}\n{}\n(if a module is missing, run scripts/test.sh, which installs tests/python/requirements.txt)",
        mcap.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}
