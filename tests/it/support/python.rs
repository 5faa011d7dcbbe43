//! The one Python runner of the tests: `$OPCYCLE_PYTHON` (default `python3`; `scripts/test.sh` sets it to a
//! venv with `tests/python/requirements.txt`) running a script of `tests/python`. A missing interpreter
//! or module fails the test, never skips it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

use serde_json::{Value, json};

/// `$OPCYCLE_PYTHON`, default `python3`.
pub fn python() -> PathBuf {
    PathBuf::from(std::env::var("OPCYCLE_PYTHON").unwrap_or_else(|_| "python3".into()))
}

/// The path of a script of `tests/python`.
pub fn script(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python")).join(name)
}

/// A command running `tests/python/<name>` (add arguments, then give it to [`output`]).
pub fn command(name: &str) -> Command {
    let mut c = Command::new(python());
    c.arg(script(name));
    c
}

/// Runs the command; panics with its stdout and stderr unless it succeeds. Returns stdout.
pub fn output(mut cmd: Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {:?} ({e}): set OPCYCLE_PYTHON (scripts/test.sh does)", cmd.get_program()));
    assert!(
        out.status.success(),
        "python {:?} failed ({}); stdout:\n{}\nstderr:\n{}\n(a missing module: run scripts/test.sh, which installs tests/python/requirements.txt)",
        cmd.get_args().collect::<Vec<_>>(),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs `tests/python/<name> args...`; returns stdout.
pub fn run(name: &str, args: &[&str]) -> String {
    let mut c = command(name);
    c.args(args);
    output(c)
}

/// Runs a reference script on named cases: writes `cases.json` into a fresh folder, runs
/// `tests/python/<name> FOLDER`, reads the `results.json` it writes.
pub fn run_cases(name: &str, cases: &Value) -> Value {
    let dir = super::tmpdir(name.trim_end_matches(".py"));
    std::fs::write(dir.join("cases.json"), serde_json::to_string(cases).unwrap()).unwrap();
    let mut c = command(name);
    c.arg(&dir);
    output(c);
    let text = std::fs::read_to_string(dir.join("results.json")).unwrap_or_else(|e| panic!("{name}: no results.json: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    serde_json::from_str(&text).unwrap()
}

/// A series as JSON, NaN as null (the reference scripts read null as NaN).
pub fn jv(x: &[f64]) -> Value {
    Value::Array(x.iter().map(|&v| if v.is_finite() { json!(v) } else { Value::Null }).collect())
}

/// A number of a reference's answer, naming it when it is missing.
pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Relative difference |a - b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
