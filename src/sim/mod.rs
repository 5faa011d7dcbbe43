//! Deterministic longitudinal truck simulation (FASTSim-style, backward-facing with a traction limit).
//!
//! Road loads follow thesis eq. 2.11-2.13 (Romano 2021, Sec. 2.1); the driver follows a VECTO
//! distance-based cycle with VECTO's acceleration limits. This module draws no random numbers and
//! knows nothing of files: every input is plain data or `&str` text.

pub mod config;
pub mod docsim;
pub mod driver;
pub mod fuelgrid;
pub mod maps;
pub mod route;
pub mod run;
pub mod vecto_files;
pub mod vehbuild;
pub mod vehicle;
pub mod vehspec;

pub use driver::{CycleStop, DriveSummary, DrivingCycle, SimSample, StopRecord, simulate_cycle};
pub use maps::{AccelLimits, FuelMap, FullLoadCurve};
pub use vecto_files::{VectoTruckTexts, parse_truck};
pub use vehicle::{RoadLoad, StepInput, StepOutput, TruckParams, TruckState, step};

/// Errors of the simulation layer.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// A CSV input (map, curve, limits) could not be read.
    #[error("{what}, line {line}: {msg}")]
    Csv {
        /// Which input.
        what: &'static str,
        /// 1-based line number (0: whole file).
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// A JSON input (.vveh, .vgbx, .veng) could not be read.
    #[error("{what}: {msg}")]
    Json {
        /// Which input.
        what: &'static str,
        /// What is wrong.
        msg: String,
    },
    /// A parameter is missing or out of range.
    #[error("{what}: {msg}")]
    BadParam {
        /// Which parameter or input.
        what: &'static str,
        /// What is wrong and what is expected.
        msg: String,
    },
    /// The cycle segment is unusable.
    #[error("driving cycle: {msg}")]
    BadCycle {
        /// What is wrong.
        msg: String,
    },
    /// The vehicle did not finish the cycle in the allowed time (stalled on a grade?).
    #[error(
        "simulation did not finish: at {dist_m:.1} m of {length_m:.1} m after {t_s:.0} s (limit {limit_s:.0} s); is the truck able to climb this grade?"
    )]
    NotFinished {
        /// Distance reached, m.
        dist_m: f64,
        /// Cycle length, m.
        length_m: f64,
        /// Simulated time, s.
        t_s: f64,
        /// Time limit, s.
        limit_s: f64,
    },
}
