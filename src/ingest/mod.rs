//! Ingest stage: truck logs (MCAP) become mission operating cycles (road signals over distance
//! and time, events, summary).
//!
//! Core: one streaming pass per file (the runner's `run::decode`, the only part that knows the MCAP
//! message codecs, feeds [`accumulate`]), then the dense [`timeline`],
//! the split into missions and their [`mission`] OCs with the [`road`] grid; [`gnss`] cleans the
//! track. [`config`] is the `[ingest]` table; [`run`] reads and writes the files.

pub mod accumulate;
pub mod config;
pub mod gnss;
pub mod mission;
pub mod road;
pub mod run;
pub mod timeline;

pub use config::IngestConfig;
pub use run::{FileReport, FleetReport, IngestError, MissionReport, discover, ingest_all, ingest_file, load_dbc};
