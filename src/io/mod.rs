//! The small I/O layer every runner shares: atomic writes ([`atomic`]), input discovery
//! ([`inputs`]), the one identity-to-path rule ([`paths`]), the one per-file report type and the
//! exit-code map ([`report`]), and the location of the bundled data ([`data`]).

pub mod atomic;
pub mod data;
pub mod hash;
pub mod inputs;
pub mod paths;
pub mod report;
