//! The one outcome type of a command and the one place it becomes an exit code
//! (0 success, 1 some inputs failed, 2 usage or configuration error).

use std::path::Path;

use anyhow::{Context, Result};

/// Outcome of a command, mapped to the exit code in one place.
pub enum Outcome {
    /// Everything succeeded.
    Success,
    /// Some inputs failed; the others were processed.
    Partial,
}

impl Outcome {
    /// `Success` when every input succeeded, else `Partial`.
    pub fn from_all_ok(all_ok: bool) -> Outcome {
        if all_ok { Outcome::Success } else { Outcome::Partial }
    }
}

impl Outcome {
    /// The process exit code of this outcome (an `Err` of a command is 2, see [`ERROR_EXIT`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            Outcome::Success => 0,
            Outcome::Partial => 1,
        }
    }
}

/// The one failure line of a per-file report: `FAIL <input>: <why>` on stderr. Every stage reports
/// a bad input this way and carries on with the others.
pub fn fail_line(input: impl std::fmt::Display, why: impl std::fmt::Display) {
    eprintln!("FAIL {input}: {why}");
}

/// The one success line of a per-file report: `ok   <what>` on stdout.
pub fn ok_line(what: impl std::fmt::Display) {
    println!("ok   {what}");
}

/// Exit code of a usage or configuration error.
pub const ERROR_EXIT: u8 = 2;

/// Writes JSON to `path` through a temporary file and a rename (see [`crate::io::atomic`]).
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::io::atomic::write_json(path, value).with_context(|| format!("{}: cannot write", path.display()))
}
