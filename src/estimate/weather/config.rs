//! The `[estimate.weather]` table of a pipeline TOML: the station record's mapping (CSV columns or MCAP
//! topic fields) and the estimator options; `deny_unknown_fields`, checked by `validate` without I/O,
//! once, when the pipeline is loaded.

use serde::{Deserialize, Serialize};

use super::bootstrap::WeatherBootstrapConfig;
use crate::estimate::records::mapping::{ConfigError, CsvColumn, CsvSource, Mapping, TopicField, validate_csv, validate_mapping};
use crate::estimate::records::units::{COMPASS, Quantity};
use crate::estimate::records::var::VarSpec;
use crate::models::weather::WeatherConfig;

/// The weather variables and where each comes from (`C`: a CSV column or an MCAP topic field).
/// An unmapped variable is reported as absent and its models are not fitted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeatherColumns<C> {
    /// Air temperature (units `degC`, `degF`, `K`).
    pub temperature: Option<C>,
    /// Relative humidity (`%`, `fraction`).
    pub humidity: Option<C>,
    /// Sea-level pressure (`hPa`, `mbar`, `kPa`, `Pa`, `inHg`).
    pub pressure: Option<C>,
    /// Precipitation amount per sample interval (`mm`, `cm`, `in`).
    pub precipitation: Option<C>,
    /// Wind speed (`m/s`, `km/h`, `mph`, `kn`).
    pub wind_speed: Option<C>,
    /// Wind direction, the direction the wind blows from (`deg`, or `compass` for CSV text `N`,
    /// `NNE`, .., `NNW`, with `VRB` and calm read as missing).
    pub wind_direction: Option<C>,
    /// Dew point (`degC`, `degF`, `K`), for records without relative humidity (NOAA ISD and many
    /// others): with `temperature` also mapped and `humidity` not, the humidity is derived per hour
    /// by the Magnus formula ([`magnus_rh_pct`]) and its input report says so.
    pub dew_point: Option<C>,
}

impl<C> WeatherColumns<C> {
    pub(crate) fn specs(&self) -> Vec<VarSpec<'_, C>> {
        let all = [
            ("temperature", Quantity::Temperature, &self.temperature),
            ("humidity", Quantity::RelativeHumidity, &self.humidity),
            ("pressure", Quantity::Pressure, &self.pressure),
            ("precipitation", Quantity::Precipitation, &self.precipitation),
            ("wind_speed", Quantity::WindSpeed, &self.wind_speed),
            ("wind_direction", Quantity::Direction, &self.wind_direction),
            ("dew_point", Quantity::Temperature, &self.dew_point),
        ];
        all.into_iter().filter_map(|(name, quantity, m)| m.as_ref().map(|map| VarSpec { name, quantity, map })).collect()
    }
}

/// The `[estimate.weather]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeatherStageConfig {
    /// Local standard time of the station, h from UTC: the hour of day (eq. 2.28a) and the
    /// season (months) are local. Default 0.
    #[serde(default)]
    pub local_utc_offset_h: f64,
    /// Estimator options (`[estimate.weather.model]`): wet threshold, ARIMA and VAR orders.
    #[serde(default)]
    pub model: WeatherConfig,
    /// Mapping for `.csv` (and any non-`.mcap`) inputs.
    pub csv: Option<CsvSource<WeatherColumns<CsvColumn>>>,
    /// Mapping for `.mcap` inputs: topic fields.
    pub mcap: Option<WeatherColumns<TopicField>>,
    /// Parameter uncertainty by a block bootstrap (`[estimate.weather.bootstrap]`,
    /// [`crate::estimate::weather::bootstrap`]); off by default, and then not written.
    #[serde(default, skip_serializing_if = "WeatherBootstrapConfig::is_off")]
    pub bootstrap: WeatherBootstrapConfig,
}

impl WeatherStageConfig {
    /// Checks everything before any file is read.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let cfg = |field: &str, problem: String| ConfigError { table: "estimate.weather".into(), field: field.into(), problem };
        if !(self.local_utc_offset_h.abs() <= 14.0) {
            return Err(cfg("local_utc_offset_h", format!("{} h is not a UTC offset (-14..14)", self.local_utc_offset_h)));
        }
        let m = &self.model;
        if !(m.wet_threshold_mm.is_finite() && m.wet_threshold_mm > 0.0) {
            return Err(cfg("model.wet_threshold_mm", format!("{} must be > 0 mm", m.wet_threshold_mm)));
        }
        if let Some(r) = m.precip_resolution_mm
            && !(r.is_finite() && r >= 0.0)
        {
            return Err(cfg("model.precip_resolution_mm", format!("{r} must be >= 0 mm (0: exact amounts; leave it out to detect it)")));
        }
        if m.arima_max_p > 3 || m.arima_max_q > 3 {
            return Err(cfg("model.arima_max_p", "the ARIMA grid supports p, q <= 3".into()));
        }
        if !(1..=48).contains(&m.var_maxlags) {
            return Err(cfg("model.var_maxlags", format!("{} must be in 1..=48 h", m.var_maxlags)));
        }
        if m.min_run_len < 2 {
            return Err(cfg("model.min_run_len", "must be at least 2 samples".into()));
        }
        if let Some((field, problem)) = self.bootstrap.problem() {
            return Err(cfg(field, problem));
        }
        if self.csv.is_none() && self.mcap.is_none() {
            return Err(cfg("csv", "give a [estimate.weather.csv] or [estimate.weather.mcap] mapping".into()));
        }
        if let Some(c) = &self.csv {
            validate_csv(c, "estimate.weather.csv")?;
            check_columns(&c.columns, "estimate.weather.csv.columns")?;
        }
        if let Some(c) = &self.mcap {
            check_columns(c, "estimate.weather.mcap")?;
            if c.wind_direction.as_ref().is_some_and(|m| m.unit == COMPASS) {
                return Err(cfg(
                    "mcap.wind_direction",
                    "unit `compass` (text) is read from CSV columns only; MCAP fields are numbers (`deg`)".into(),
                ));
            }
        }
        Ok(())
    }
}

fn check_columns<C: Mapping>(c: &WeatherColumns<C>, table: &str) -> Result<(), ConfigError> {
    let specs = c.specs();
    if specs.is_empty() {
        return Err(ConfigError { table: table.into(), field: "temperature".into(), problem: "map at least one variable".into() });
    }
    for s in &specs {
        validate_mapping(s.map, s.quantity, table, s.name)?;
    }
    let problem = |problem: &str| Err(ConfigError { table: table.into(), field: "dew_point".into(), problem: problem.into() });
    if c.dew_point.is_some() && c.humidity.is_some() {
        return problem("map humidity or dew_point, not both (the humidity is derived from the dew point only when it is not recorded)");
    }
    if c.dew_point.is_some() && c.temperature.is_none() {
        return problem("deriving the humidity from the dew point needs the temperature mapped too");
    }
    Ok(())
}
