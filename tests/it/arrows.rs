//! The allowed dependency arrows of `ARCHITECTURE.md` ("Allowed arrows" table), checked on every
//! `crate::...` path in `src/` so the layering cannot erode silently. The table in the document is
//! the source of truth: this test parses it.
//!
//! A file belongs to a *component*: its top folder under `src/` (`oc`, `models`, `ingest`, ...), or
//! `<stage>/run` when it is a stage's runner (`run.rs` or anything under a `run/` folder, and the
//! `estimate` group's own `mod.rs`, `error.rs` and `records/`). Every `crate::a::b` path in it names
//! the component `a` (or `a/run` when `b` is `run`); that arrow must be in the table, or be the
//! component itself, or a stage runner reaching into its own stage.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const STAGES: [&str; 9] = ["ingest", "classify", "estimate", "synth", "sim", "convert", "import_vecto", "fleet", "view"];

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The component of a source file, from its path relative to `src/`.
fn component_of(rel: &Path) -> String {
    let parts: Vec<String> = rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    let top = parts[0].trim_end_matches(".rs").to_string();
    if !STAGES.contains(&top.as_str()) {
        return top;
    }
    let inner = &parts[1..];
    // The estimate group's own mod.rs and error.rs, and records/series.rs (it reads the files), are its
    // runner; the rest of records/ (CSV text, units, the mapping, the read record's plain types, the
    // hourly grid) is core, so the weather and traffic config.rs and doc.rs can use it.
    let is_run = inner.iter().any(|p| p == "run" || p == "run.rs")
        || (top == "estimate"
            && (inner.len() == 1 && (inner[0] == "mod.rs" || inner[0] == "error.rs")
                || inner.len() == 2 && inner[0] == "records" && inner[1] == "series.rs"));
    if is_run { format!("{top}/run") } else { top }
}

/// The component a `crate::a::b` path names.
fn target_of(a: &str, b: Option<&str>, rest: &str) -> String {
    // `rest`: the path and what follows it in the statement (`records::{csv::x, series::y}`).
    let estimate_run = a == "estimate" && (matches!(b, Some("error" | "StageError")) || b == Some("records") && rest.contains("series"));
    if STAGES.contains(&a) && b == Some("run") || estimate_run { format!("{a}/run") } else { a.to_string() }
}

/// Removes `//` comments (doc comments included) so prose naming a module is not an import.
fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every component named by a `crate::` path in `text`, with the line it is on.
fn arrows_in(text: &str) -> Vec<(String, usize)> {
    let text = strip_comments(text);
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + 7..];
            if let Some(group) = after.strip_prefix('{') {
                // `use crate::{a::b, c};` (one line): each top-level name.
                let body = group.split('}').next().unwrap_or("");
                for item in body.split(',') {
                    let segs: Vec<&str> = item.trim().split("::").collect();
                    if !segs[0].is_empty() {
                        out.push((
                            target_of(segs[0], segs.get(1).map(|s| s.trim_matches(|c: char| !c.is_alphanumeric() && c != '_')), item.trim()),
                            ln + 1,
                        ));
                    }
                }
            } else {
                let segs: Vec<&str> =
                    after.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).next().unwrap_or("").split("::").collect();
                if !segs[0].is_empty() {
                    // The rest of the statement: a group after `records::` may name `series`.
                    let rest = &after[..after.find(';').unwrap_or(after.len())];
                    out.push((target_of(segs[0], segs.get(1).copied(), rest), ln + 1));
                }
            }
            rest = &rest[i + 7..];
        }
    }
    out
}

/// The "Allowed arrows" table of ARCHITECTURE.md: component -> components it may use.
fn allowed_table() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(manifest().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let start = text.find("## Allowed arrows").expect("ARCHITECTURE.md has an `## Allowed arrows` section");
    let mut table = BTreeMap::new();
    for line in text[start..].lines().skip(1) {
        if line.starts_with("## ") {
            break;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 || cells[1].starts_with("from") || cells[1].starts_with("---") {
            continue;
        }
        let ticks = |s: &str| -> Vec<String> { s.split('`').skip(1).step_by(2).map(str::to_string).collect() };
        let uses: BTreeSet<String> = ticks(cells[2]).into_iter().collect();
        for from in ticks(cells[1]) {
            table.insert(from, uses.clone());
        }
    }
    assert!(table.len() >= 10, "the Allowed arrows table has only {} rows", table.len());
    table
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_crate_path_follows_an_allowed_arrow() {
    let table = allowed_table();
    let src = manifest().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    assert!(files.len() > 50, "only {} source files found", files.len());
    let mut bad = Vec::new();
    let mut checked = 0;
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let name = rel.file_name().unwrap().to_string_lossy();
        if name == "tests.rs" || name.ends_with("_tests.rs") {
            continue; // test modules may join stages (documented in ARCHITECTURE.md)
        }
        let from = component_of(rel);
        let allowed = table.get(&from).unwrap_or_else(|| panic!("{}: component `{from}` is not in the Allowed arrows table", rel.display()));
        for (to, line) in arrows_in(&std::fs::read_to_string(f).unwrap()) {
            checked += 1;
            let own_stage = from.strip_suffix("/run").is_some_and(|s| s == to);
            if to == from || own_stage || allowed.contains(&to) {
                continue;
            }
            bad.push(format!("{}:{line}: `{from}` -> `{to}`", rel.display()));
        }
    }
    assert!(checked > 200, "only {checked} crate paths found: is the parser broken?");
    assert!(bad.is_empty(), "arrows not in ARCHITECTURE.md's table:\n{}", bad.join("\n"));
}

#[test]
fn nothing_imports_the_cli_and_only_mcapio_names_the_mcap_crate() {
    let src = manifest().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut bad = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let text = strip_comments(&std::fs::read_to_string(f).unwrap());
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
        if top != "cli.rs" && top != "main.rs" && (text.contains("crate::cli") || text.contains("opcycle::cli")) {
            bad.push(format!("{}: imports cli", rel.display()));
        }
        let names_mcap = text.lines().any(|l| {
            let l = l.trim_start();
            l.starts_with("use mcap") || l.contains(" mcap::") || l.contains("(mcap::") || l.contains("<mcap::") || l.contains("&mcap::")
        });
        if top != "mcapio" && names_mcap {
            bad.push(format!("{}: uses the mcap crate outside mcapio", rel.display()));
        }
        if rel != Path::new(RERUN_ADAPTER) && names_rerun(&text) {
            bad.push(format!("{}: names the rerun crate outside {RERUN_ADAPTER}", rel.display()));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The one file that may name the `rerun` crate (ARCHITECTURE.md, Invariants).
const RERUN_ADAPTER: &str = "view/run/rrd.rs";

/// Whether code (comments stripped) names the `rerun` crate: `use rerun`, `rerun::` as a path
/// start, or `extern crate rerun`.
fn names_rerun(text: &str) -> bool {
    text.lines().any(|l| {
        let l = l.trim_start();
        l.starts_with("use rerun") || l.starts_with("extern crate rerun") || {
            let b = l.as_bytes();
            l.match_indices("rerun::").any(|(i, _)| i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b':'))
        }
    })
}

#[test]
fn only_the_adapter_names_rerun() {
    assert!(names_rerun("use rerun::TimeColumn;\n"));
    assert!(names_rerun("let x = rerun::Scalars::new([1.0]);"));
    assert!(names_rerun("f(&rerun::TextLog::new(\"a\"))"));
    assert!(!names_rerun("let rerun_path = opcycle_rerun::x;"));
    assert!(!names_rerun("my_rerun::x()"));
    let adapter = std::fs::read_to_string(manifest().join("src").join(RERUN_ADAPTER)).expect("the adapter exists");
    assert!(names_rerun(&strip_comments(&adapter)), "{RERUN_ADAPTER} should be the file that uses the rerun crate");
}

#[test]
fn the_parser_sees_grouped_and_inline_paths() {
    let text = "use crate::{oc::MissionOc, models::ar1};\nlet x = crate::classify::run::go(); // crate::sim\n";
    let got: Vec<String> = arrows_in(text).into_iter().map(|(c, _)| c).collect();
    assert_eq!(got, ["oc", "models", "classify/run"]);
    assert_eq!(component_of(Path::new("classify/run/view.rs")), "classify/run");
    assert_eq!(component_of(Path::new("classify/gta.rs")), "classify");
    assert_eq!(component_of(Path::new("estimate/records/csv.rs")), "estimate");
    assert_eq!(component_of(Path::new("estimate/records/series.rs")), "estimate/run");
    assert_eq!(component_of(Path::new("estimate/weather/config.rs")), "estimate");
    assert_eq!(arrows_in("use crate::estimate::records::series::read_csv;")[0].0, "estimate/run");
    assert_eq!(arrows_in("use crate::estimate::records::{csv::iso_utc, series::read_csv};")[0].0, "estimate/run");
    assert_eq!(arrows_in("use crate::estimate::records::mapping::ConfigError;")[0].0, "estimate");
    assert_eq!(arrows_in("use crate::estimate::StageError;")[0].0, "estimate/run");
    assert_eq!(component_of(Path::new("estimate/road/doc.rs")), "estimate");
    assert_eq!(component_of(Path::new("models/ar1.rs")), "models");
}

#[test]
fn cores_models_oc_and_formats_touch_no_files_threads_or_clock() {
    // ARCHITECTURE.md, Invariants: the pure layers name none of these. Runners (`run.rs`, `run/`,
    // the estimate group's files) and in-crate test modules may.
    let forbidden = ["std::fs", "File::", "rayon", "SystemTime", "Instant::now", "thread::spawn", "std::env::var"];
    let src = manifest().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut bad = Vec::new();
    let mut checked = 0;
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let name = rel.file_name().unwrap().to_string_lossy();
        if name == "tests.rs" || name.ends_with("_tests.rs") {
            continue;
        }
        let comp = component_of(rel);
        let pure = ["oc", "models", "formats"].contains(&comp.as_str()) || STAGES.contains(&comp.as_str());
        if !pure {
            continue;
        }
        checked += 1;
        let text = strip_comments(&std::fs::read_to_string(f).unwrap());
        // `#[cfg(test)] mod tests { .. }` at the end of a file may make temporary folders.
        let body = text.split("#[cfg(test)]").next().unwrap_or("");
        for word in forbidden {
            if body.contains(word) {
                bad.push(format!("{}: `{word}` in `{comp}`", rel.display()));
            }
        }
    }
    assert!(checked > 60, "only {checked} pure files checked");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
