//! The traffic sOC file written by `opcycle estimate traffic` and read by `synth` and the fleet run:
//! the one place of its JSON shape.

use serde::{Deserialize, Serialize};

use crate::estimate::records::var::VarReport;
use crate::models::traffic::TrafficSoc;
use crate::models::uncertainty::StandardError;

/// What was read for one road type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadInput {
    /// Road type.
    pub road_type: String,
    /// Input file name.
    pub input: String,
    /// Samples (time steps).
    pub samples: usize,
    /// Modal sampling step, s (the AR(1) phi belongs to it).
    pub step_s: f64,
    /// First sample, ISO 8601 UTC.
    pub first_utc: String,
    /// Last sample.
    pub last_utc: String,
    /// Time jumps longer than the step (e.g. nights of a 06:00-21:00 record): AR(1) segment breaks.
    pub time_jumps: usize,
    /// Longest time jump, h.
    pub longest_jump_h: f64,
    /// Which variable was derived from the other two, if any.
    pub derived: Option<String>,
    /// What was read per variable.
    pub inputs: Vec<VarReport>,
    /// Data warnings.
    pub warnings: Vec<String>,
    /// The record has no timestamps (a speed-density scatter): `step_s` is 0, `first_utc` and
    /// `last_utc` empty, and only the fundamental diagram is fitted. Written only when true.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub untimed: bool,
    /// Where the posted speed limit came from (a column, or the pipeline's table), if known (format 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_limit: Option<String>,
}

/// The traffic sOC file.
///
/// Format 3 (`opcycle.soc.traffic/3`) adds, per road type, `diagrams` (every fundamental diagram
/// fitted on the same samples, each with its parameters, RSS and AIC, the rule and the chosen one),
/// `speed_limits_kmph` and `per_speed_limit` (density per posted limit and season), and per input
/// `speed_limit` (its source). A format-2 file reads as before: no `diagrams`, so Greenshields
/// (`fundamental`) is the diagram, and no speed limits. Any other format is refused ([`check_format`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrafficSocFile {
    /// Format tag, `opcycle.soc.traffic/3` (`/2` read too).
    pub format: String,
    /// Local standard time used, h from UTC.
    pub local_utc_offset_h: f64,
    /// Per road type, what was read.
    pub road_inputs: Vec<RoadInput>,
    /// One line per fitted model.
    pub fitted: Vec<String>,
    /// One line per model not fitted: why.
    pub not_fitted: Vec<String>,
    /// The parameters (thesis Table 2.1, traffic).
    pub soc: TrafficSoc,
    /// Asymptotic standard errors of the parameters that have one, by their path in this file
    /// ([`crate::models::uncertainty`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub standard_errors: Vec<StandardError>,
}

/// Format tag of [`TrafficSocFile`] written.
pub const TRAFFIC_FORMAT: &str = "opcycle.soc.traffic/3";

/// Format tags read: the current one and format 2 (no diagram choice, no speed limits).
pub const TRAFFIC_FORMATS_READ: [&str; 2] = [TRAFFIC_FORMAT, "opcycle.soc.traffic/2"];

/// Refuses a traffic sOC of a format this build does not read, naming the formats it does.
pub fn check_format(format: &str) -> Result<(), String> {
    if TRAFFIC_FORMATS_READ.contains(&format) {
        Ok(())
    } else {
        Err(format!(
            "format {format:?} is not a traffic sOC this opcycle reads ({}); re-run `opcycle estimate traffic`",
            TRAFFIC_FORMATS_READ.join(", ")
        ))
    }
}
