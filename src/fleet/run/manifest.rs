//! The manifest of finished work under `<out>/.opcycle/done/`: one JSON file per unit of work
//! (written last, atomically, after the unit's outputs), naming the hashes of its inputs and
//! configuration, the program that did it and the files it wrote. A unit whose record matches
//! (same inputs, configuration and program, every output present with its recorded size) is
//! skipped; anything else is redone, and a redone unit's old outputs are removed first.
//!
//! Shards running at the same time on a shared folder write different records (one file per
//! unit), so no lock is needed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::hash::file_hash;
use crate::oc::hash::fnv1a64;

/// One file a unit wrote (relative to the output folder).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutFile {
    /// Path relative to the output folder.
    pub path: String,
    /// Size, bytes.
    pub bytes: u64,
    /// Content hash (hex), the input hash of the units downstream.
    pub hash: String,
}

/// One finished unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The unit's key (`ingest:<log>`, `plan:<customer>`, `synth:<set>/<i>`, `sim:<doc>@<vehicle>`).
    pub key: String,
    /// Hash of the unit's inputs (hex).
    pub inputs: String,
    /// Hash of its configuration (hex).
    pub config: String,
    /// The program that did it (hash of the executable, hex).
    pub program: String,
    /// Files written.
    pub outputs: Vec<OutFile>,
    /// The unit's result (what the report needs), in the unit's own shape.
    pub result: serde_json::Value,
}

/// Hex of a hash.
pub fn hex(h: u64) -> String {
    format!("{h:016x}")
}

/// The manifest of one output folder (the process runs inside it: paths are relative).
#[derive(Clone, Debug)]
pub struct Manifest {
    dir: PathBuf,
    program: String,
}

impl Manifest {
    /// The manifest under `.opcycle/done/` of the current folder, for the program `program`.
    pub fn new(program: String) -> Manifest {
        Manifest { dir: PathBuf::from(".opcycle").join("done"), program }
    }

    /// The program hash.
    pub fn program(&self) -> &str {
        &self.program
    }

    fn path(&self, key: &str) -> PathBuf {
        let kind = key.split(':').next().unwrap_or("unit");
        self.dir.join(crate::io::paths::component(kind)).join(format!("{}.json", hex(fnv1a64(key.as_bytes()))))
    }

    /// The record of `key`, whatever it says (None when absent or unreadable).
    pub fn get(&self, key: &str) -> Option<Entry> {
        let text = std::fs::read_to_string(self.path(key)).ok()?;
        let e: Entry = serde_json::from_str(&text).ok()?;
        (e.key == key).then_some(e)
    }

    /// The record of `key` when it still holds: same inputs, configuration and program, and every
    /// output present with its recorded size.
    pub fn done(&self, key: &str, inputs: u64, config: u64) -> Option<Entry> {
        let e = self.get(key)?;
        let ok = e.inputs == hex(inputs)
            && e.config == hex(config)
            && e.program == self.program
            && e.outputs.iter().all(|o| std::fs::metadata(&o.path).is_ok_and(|m| m.is_file() && m.len() == o.bytes));
        ok.then_some(e)
    }

    /// Removes the outputs a previous record of `key` names (before the unit is redone), so a
    /// redone unit that writes fewer files leaves none of the old ones behind. Only paths inside
    /// the output folder are touched.
    pub fn clear(&self, key: &str) {
        if let Some(e) = self.get(key) {
            for o in &e.outputs {
                let p = Path::new(&o.path);
                if p.is_relative() && !p.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
                    let _ = std::fs::remove_file(p);
                }
            }
            let _ = std::fs::remove_file(self.path(key));
        }
    }

    /// Records a finished unit (after its outputs are complete), hashing each output.
    pub fn record(&self, key: &str, inputs: u64, config: u64, outputs: &[PathBuf], result: serde_json::Value) -> std::io::Result<Entry> {
        let mut outs = Vec::with_capacity(outputs.len());
        for p in outputs {
            let bytes = std::fs::metadata(p)?.len();
            outs.push(OutFile { path: p.display().to_string(), bytes, hash: hex(file_hash(p)?) });
        }
        let e = Entry { key: key.to_string(), inputs: hex(inputs), config: hex(config), program: self.program.clone(), outputs: outs, result };
        crate::io::atomic::write_json(&self.path(key), &e)?;
        Ok(e)
    }
}

/// Removes temporary files (`.<name>.tmp-<pid>-<n>`, see `io::atomic`) that a killed run left
/// under `dir`. Only for a run that owns the folder alone (not while shards write into it).
pub fn sweep_temporaries(dir: &Path) -> usize {
    let mut removed = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for entry in rd.flatten() {
            let p = entry.path();
            let Ok(ft) = entry.file_type() else { continue };
            if ft.is_dir() {
                stack.push(p);
            } else if ft.is_file() && is_temporary(&entry.file_name().to_string_lossy()) && std::fs::remove_file(&p).is_ok() {
                removed += 1;
            }
        }
    }
    removed
}

fn is_temporary(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else { return false };
    let Some((_, tail)) = rest.rsplit_once(".tmp-") else { return false };
    let mut parts = tail.split('-');
    let digits = |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
    digits(parts.next()) && digits(parts.next()) && parts.next().is_none()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporaries_are_recognised_by_the_atomic_writer_pattern_only() {
        assert!(is_temporary(".a.oc.mcap.tmp-123-4"));
        assert!(!is_temporary("a.oc.mcap.tmp-123-4"));
        assert!(!is_temporary(".a.oc.mcap"));
        assert!(!is_temporary(".a.tmp-12x-4"));
        assert!(!is_temporary(".a.tmp-12-4-5"));
        let t = crate::io::atomic::temp_path(Path::new("x/report.json"));
        crate::io::atomic::release_temp(&t);
        assert!(is_temporary(&t.file_name().unwrap().to_string_lossy()), "{t:?}");
    }
}
