//! The weather sOC file written by `opcycle estimate weather` and read by `synth` and the fleet run:
//! the one place of its JSON shape.

use serde::{Deserialize, Serialize};

use crate::estimate::records::var::VarReport;
use crate::models::uncertainty::StandardError;
use crate::models::weather::WeatherSoc;

/// The weather sOC file: what was read, what was (not) fitted and why, and the parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeatherSocFile {
    /// Format tag, `opcycle.soc.weather/4` (3: the pressure d from the ADF test in `unit_root`, the
    /// amount Gamma's truncation point `lower`, wind `Components` by default; 4: the amount Gamma's
    /// recording step `resolution` (interval-censored fit) and standard errors `se_shape`, `se_rate`,
    /// and `config.precip_resolution_mm`).
    pub format: String,
    /// Input file name.
    pub input: String,
    /// First hour of the grid, ISO 8601 UTC.
    pub first_hour_utc: String,
    /// Hours on the grid (first to last, gaps included).
    pub hours: usize,
    /// Local standard time used for hour of day and season, h from UTC.
    pub local_utc_offset_h: f64,
    /// What was read per variable, with its gaps on the hourly grid.
    pub inputs: Vec<VarReport>,
    /// One line per fitted model: how much data it used.
    pub fitted: Vec<String>,
    /// One line per model not fitted: why.
    pub not_fitted: Vec<String>,
    /// Data warnings (dropped values, gaps of a day or more, truncated files).
    pub warnings: Vec<String>,
    /// The parameters (thesis Table 2.1, weather).
    pub soc: WeatherSoc,
    /// Asymptotic standard errors of the parameters that have one, by their path in this file
    /// ([`crate::models::uncertainty`]; the block bootstrap, `--bootstrap`, covers the rest).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub standard_errors: Vec<StandardError>,
}

/// Format tag of [`WeatherSocFile`].
pub const WEATHER_FORMAT: &str = "opcycle.soc.weather/4";
