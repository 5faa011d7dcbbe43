//! Fixtures shared by the test modules, each defined once: scripted truck logs ([`logs`]), the road
//! simulators ([`road`]), the Python runner ([`python`]), the JSON comparison ([`json`]), the VECTO
//! cycles and their grade variance ([`vecto`]), the weather and traffic loaders ([`weather`]), the
//! Rerun viewer check ([`viewer`]); here the data folder and temporary folders.
#![allow(dead_code)]

pub mod json;
pub mod logs;
pub mod python;
pub mod road;
pub mod vecto;
pub mod viewer;
pub mod weather;

/// The data folder (`data/` of the repository, or `$OPCYCLE_DATA`): the one lookup of the tests.
pub fn data() -> std::path::PathBuf {
    opcycle::io::data::data_dir()
}

/// Reads a file of the data folder (`rel` relative to it), naming it on failure.
pub fn data_file(rel: &str) -> std::path::PathBuf {
    let p = data().join(rel);
    assert!(p.exists(), "{}: missing from the data folder (set OPCYCLE_DATA?)", p.display());
    p
}

/// The text of a file of the data folder, decoded lossily (VECTO's Truck.vacc has a Latin-1 byte).
pub fn data_text(rel: &str) -> String {
    let p = data().join(rel);
    let b = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e} (set OPCYCLE_DATA?)", p.display()));
    String::from_utf8_lossy(&b).into_owned()
}

/// A fresh, empty temporary folder, unique per call in this process (the tests of all modules run
/// in one binary, in parallel, under one process id): the one way the tests make folders.
pub fn tmpdir(name: &str) -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("opcycle-test-{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}
