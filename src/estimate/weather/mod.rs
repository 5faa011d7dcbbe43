//! The weather part of the sOC from station records: [`config`] is the `[estimate.weather]` table,
//! [`doc`] the sOC file's shape, [`bootstrap`] the block bootstrap of the whole sOC (core), [`run`] reads, fits (through `models::weather`) and writes.

pub mod bootstrap;
pub mod config;
pub mod doc;
pub mod run;
