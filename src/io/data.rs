//! Where the bundled public data lives (`data/` in the repository: VECTO cycles and trucks,
//! FASTSim trucks, weather, traffic and real J1939 traffic, with their licences in
//! `data/SOURCES.md`). One lookup for the whole crate, its tests and its examples.

use std::path::PathBuf;

/// The data folder: `$OPCYCLE_DATA` when set, else the `data/` folder of this source tree (the
/// folder the binary was built from), so a fresh clone needs nothing beside it.
pub fn data_dir() -> PathBuf {
    match std::env::var_os("OPCYCLE_DATA") {
        Some(d) if !d.is_empty() => PathBuf::from(d),
        _ => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/data")),
    }
}

/// `--data DIR` when given, else [`data_dir`].
pub fn data_dir_or(arg: Option<PathBuf>) -> PathBuf {
    arg.unwrap_or_else(data_dir)
}
