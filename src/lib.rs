//! opcycle: heavy-truck logs (MCAP) become operating-cycle descriptions of road transport
//! missions (L. Romano, "Mathematical modelling of operating cycles for road vehicles",
//! Chalmers 2021), on three levels: bird's-eye view, stochastic OC (sOC), deterministic OC (dOC).
//!
//! See `ARCHITECTURE.md` for the code map, the allowed dependency arrows and the invariants.

// Shared layers, below the stages.
pub mod formats;
pub mod io;
pub mod mcapio;
pub mod models;
pub mod oc;

// Stages: each a pure core, its `config.rs` and a runner (`run.rs`).
pub mod classify;
pub mod convert;
pub mod estimate;
pub mod fleet;
pub mod import_vecto;
pub mod ingest;
pub mod sim;
pub mod synth;
pub mod view;

// Tools and glue.
pub mod cli;
pub mod pipeline;
pub mod samplegen;
