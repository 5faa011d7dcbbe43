//! Runs `tests/python/check_viewer.py`: MCAP CRCs and ROS 2 decoding with the Python `mcap`
//! package, then `rerun mcap convert`, `rrd verify`, `rrd print` with expected components.
//! Needs `OPCYCLE_PYTHON` (a venv with tests/python/requirements.txt; `scripts/test.sh` sets it)
//! and `OPCYCLE_RERUN` (default: `rerun` beside that python). A missing tool fails the test.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use super::python::python;

fn rerun() -> PathBuf {
    if let Ok(r) = std::env::var("OPCYCLE_RERUN") {
        return PathBuf::from(r);
    }
    python().parent().map(|d| d.join("rerun")).unwrap_or_else(|| PathBuf::from("rerun"))
}

/// Checks `mcap` opens in Rerun with each `(topic, component)` present; panics with the reason.
pub fn check_viewer(mcap: &Path, expect: &[(&str, &str)]) -> String {
    let work = super::tmpdir("viewer");
    let mut cmd = super::python::command("check_viewer.py");
    cmd.arg(rerun()).arg(mcap).arg(&work).env("CI", "1");
    for (t, c) in expect {
        cmd.arg(format!("{t}={c}"));
    }
    super::python::output(cmd)
}
