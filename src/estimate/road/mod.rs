//! `opcycle estimate road`: mission OC files become road and mission sOCs (thesis Sect. 2.3.1-2.3.2,
//! Table 2.1). Core: [`inputs`] (a mission OC as the estimators' plain views) and [`doc`] (the fitted
//! document); [`config`] is the `[estimate.road]` table; [`run`] reads and writes the files.

pub mod bootstrap;
pub mod config;
pub mod doc;
pub mod inputs;
pub mod run;

pub use config::EstimateRoadConfig;
pub use doc::{RoadSocDocument, fit_document};
pub use inputs::RoadInputs;
pub use run::*;
