//! Fixtures shared by the test modules, each defined once: scripted truck logs ([`logs`]), the road
//! simulators and the Python runner ([`road`]), the weather and traffic loaders ([`weather`]) and
//! the Rerun viewer check ([`viewer`]).
#![allow(dead_code)]

pub mod logs;
pub mod road;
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
