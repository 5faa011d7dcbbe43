//! The MCAP layout of a road/mission sOC file (`opcycle estimate road`), made for Rerun:
//!
//! | topic | schema | content | Rerun shows |
//! |---|---|---|---|
//! | `/road/distance_m` | `std_msgs/msg/Float64MultiArray` | distance of each grid cell | Scalars |
//! | `/road/grade/observed_pct` | Float64MultiArray | observed grade (missing cells skipped) | Scalars |
//! | `/road/grade/ar1_one_step_pct` | Float64MultiArray | AR(1) one-step prediction `c + phi y_{k-1}` | Scalars |
//! | `/road/grade/draw_<i>_pct` | Float64MultiArray | draw `i` from the fitted topography model | Scalars |
//! | `/road/speed_limit/observed_kmh`, `/road/speed_limit/draw_<i>_kmh` | Float64MultiArray | speed-limit runs, observed and simulated from the chain | Scalars |
//! | `/road/curvature/observed_1pm`, `/road/curvature/detected_curves_1pm`, `/road/curvature/draw_<i>_1pm` | Float64MultiArray | curvature, the detected curves as constant-radius arcs, simulated curves | Scalars |
//! | `/mission/mass/observed_kg`, `/mission/mass/cargo_legs_kg` | Float64MultiArray | mass samples and the fitted cargo legs | Scalars |
//! | `/soc/log` | `rcl_interfaces/msg/Log` | one line per sub-model: fitted from how much data, or not fitted and why | TextLog |
//! | `/road/curves` | `rcl_interfaces/msg/Log` | one line per detected curve | TextLog |
//!
//! Log time of every message is the passing time of its grid cell (the same time base as the mission OC
//! file, so both can be opened together). Metadata records: `opcycle.soc` (name, format, sources, L_s) and
//! one `opcycle.soc.<model>` record per sub-model with its parameters flattened to `key = value` rows.

pub use super::soc::{LogLine, ScalarSeries, SocMcap, write_soc};

/// Topic of the grid distance.
pub const DISTANCE_TOPIC: &str = "/road/distance_m";
/// Topic of the observed grade.
pub const GRADE_OBSERVED_TOPIC: &str = "/road/grade/observed_pct";
/// Topic of the AR(1) one-step prediction of the grade.
pub const GRADE_ONE_STEP_TOPIC: &str = "/road/grade/ar1_one_step_pct";
/// Topic of the observed speed limit.
pub const SPEED_LIMIT_OBSERVED_TOPIC: &str = "/road/speed_limit/observed_kmh";
/// Topic of the observed curvature.
pub const CURVATURE_OBSERVED_TOPIC: &str = "/road/curvature/observed_1pm";
/// Topic of the detected curves (constant-radius arcs, signed 1/R; 0 on straights).
pub const CURVES_DETECTED_TOPIC: &str = "/road/curvature/detected_curves_1pm";
/// Topic of the observed mass.
pub const MASS_OBSERVED_TOPIC: &str = "/mission/mass/observed_kg";
/// Topic of the fitted cargo legs.
pub const MASS_LEGS_TOPIC: &str = "/mission/mass/cargo_legs_kg";
/// Text log of fitted / not fitted.
pub const SOC_LOG_TOPIC: &str = "/soc/log";
/// Text log of the detected curves.
pub const CURVES_LOG_TOPIC: &str = "/road/curves";
/// Metadata record of the document head.
pub const SOC_METADATA: &str = "opcycle.soc";

/// Topic of draw `i` of the grade.
pub fn grade_draw_topic(i: usize) -> String {
    format!("/road/grade/draw_{i}_pct")
}

/// Topic of draw `i` of the speed limit.
pub fn speed_limit_draw_topic(i: usize) -> String {
    format!("/road/speed_limit/draw_{i}_kmh")
}

/// Topic of draw `i` of the curvature.
pub fn curvature_draw_topic(i: usize) -> String {
    format!("/road/curvature/draw_{i}_1pm")
}
