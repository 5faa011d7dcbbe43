//! The traffic part of the sOC from detector records: [`config`] is the `[estimate.traffic]` table,
//! [`doc`] the sOC file's shape, [`run`] reads, fits (through `models::traffic`) and writes.

pub mod config;
pub mod doc;
pub mod run;
