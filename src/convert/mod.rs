//! `opcycle convert`: CAN text exports (candump, CSS CSV) become MCAP that ingest accepts. The
//! parsing is the pure [`crate::formats::can::cantext`]; [`run`] reads the text and writes the file.

pub mod run;

pub use run::*;
