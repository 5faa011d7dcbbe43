//! The bird's-eye view (thesis Sect. 2.2, 2.5, 3.2): per mission the GTA topography class from the sOC
//! topography amplitude sigma_Y^2 (Table 2.3) with labels beside it, per customer the mission matrix
//! (topography class x distance bin x duration bin, Table 3.1 / Fig. 3.1) and its reference missions.
//!
//! Pure: plain data in ([`crate::oc::MissionOc`]), serde structs out; no files, no MCAP, no threads.
//! The `classify` stage (`crate::classify::run`) reads and writes the files.

pub mod config;
pub mod gta;
pub mod matrix;
pub mod mission;
pub mod record;
pub mod run;
#[cfg(test)]
mod tests;

pub use config::{ClassifyConfig, VarianceBasis};
pub use gta::GtaClass;
pub use matrix::{Cell, MissionMatrix, Reference, ReferenceRole, build_matrix};
pub use mission::{MissionClass, ROAD_TYPES, TopographyLabel, WeightLabel, classify_mission};

/// Errors of the bird's-eye view.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BevError {
    /// A `[classify]` setting is out of range.
    #[error("[classify] {field}: {detail}")]
    Config {
        /// The field.
        field: &'static str,
        /// What is wrong and what is allowed.
        detail: String,
    },
}
