//! Configuration of the ingest stage: the `[ingest]` table of a pipeline TOML.
//!
//! Every field has a default; unknown fields are rejected; [`IngestConfig::validate`] runs
//! before any file is opened.

use serde::{Deserialize, Serialize};

use crate::oc::Signal;

/// Ingest settings. See `pipelines/default.toml` for a commented example.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IngestConfig {
    /// Spacing L_s of the distance grid, m (thesis eq. 2.23: the AR(1) phi depends on it).
    pub grid_spacing_m: f64,
    /// Time step of the time series (bin width; values are bin means), s.
    pub time_step_s: f64,
    /// Speed below which the truck counts as standing still, m/s.
    pub standstill_speed_mps: f64,
    /// Shortest standstill reported as an event, s.
    pub min_standstill_s: f64,
    /// A standstill at least this long is a mission stop (loading, unloading, break); shorter
    /// ones are road stops (signs, lights, queues). An engine-off standstill is always a mission stop.
    pub mission_stop_min_s: f64,
    /// No traffic (or engine off) for at least this long is a key-off: the mission ends, s.
    pub key_off_gap_s: f64,
    /// A standstill at least this long splits the log into two missions even with the engine on, s.
    pub long_standstill_s: f64,
    /// Missions shorter than this are dropped with a warning (yard shunting), m.
    pub min_mission_m: f64,
    /// Full width of the local-linear window that turns GNSS altitude into grade, m.
    pub grade_window_m: f64,
    /// Full width of the window that smooths curvature, m.
    pub curvature_window_m: f64,
    /// Lowest speed at which curvature is taken from yaw rate / speed, m/s.
    pub curvature_min_speed_mps: f64,
    /// No valid GNSS fix for at least this long is reported as an outage, s.
    pub gnss_outage_s: f64,
    /// GNSS positions are not interpolated across outages longer than this, s.
    pub gnss_max_interp_s: f64,
    /// A fix is a jump when it is farther from the last good fix than the wheel distance driven
    /// plus this margin (plus three times both fixes' stated standard deviations), m.
    pub gnss_jump_margin_m: f64,
    /// No wheel-speed samples for at least this long (with the bus alive) is a data gap, s.
    pub data_gap_s: f64,
    /// Wheel speed is integrated across sample gaps up to this long; longer gaps use the odometer, s.
    pub max_integration_gap_s: f64,
    /// Relative disagreement between wheel, odometer and GNSS distance that raises a warning.
    pub distance_tolerance: f64,
    /// Log time may go backwards on a topic by this much without a warning (reordering jitter), s.
    pub backwards_tolerance_s: f64,
    /// Extra signals decoded by a user DBC file.
    pub dbc: Vec<DbcMapping>,
    /// Already-decoded signals on topics with numeric fields.
    pub decoded: Vec<DecodedMapping>,
    /// Topic of map attributes (JSON `speed_limit_kmh`, `road_type`).
    pub map_attributes_topic: String,
    /// Topic of map events (JSON `kind`: stop_sign, traffic_light, give_way, speed_bump).
    pub map_events_topic: String,
}

impl Default for IngestConfig {
    fn default() -> Self {
        IngestConfig {
            grid_spacing_m: 10.0,
            time_step_s: 1.0,
            standstill_speed_mps: 0.5,
            min_standstill_s: 2.0,
            mission_stop_min_s: crate::oc::DEFAULT_MISSION_STOP_MIN_S,
            key_off_gap_s: 60.0,
            long_standstill_s: 600.0,
            min_mission_m: 200.0,
            grade_window_m: 300.0,
            curvature_window_m: 40.0,
            curvature_min_speed_mps: 3.0,
            gnss_outage_s: 5.0,
            gnss_max_interp_s: 30.0,
            gnss_jump_margin_m: 25.0,
            data_gap_s: 2.0,
            max_integration_gap_s: 1.0,
            distance_tolerance: 0.03,
            backwards_tolerance_s: 0.5,
            dbc: Vec::new(),
            decoded: Vec::new(),
            map_attributes_topic: "/map/attributes".into(),
            map_events_topic: "/map/events".into(),
        }
    }
}

/// One signal taken from a user DBC file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbcMapping {
    /// Path of the DBC file (relative to the pipeline TOML).
    pub file: String,
    /// Signal name in the DBC (`SG_` name).
    pub signal: String,
    /// Canonical signal it provides (e.g. `engine_speed_rpm`); it replaces the native decoder's.
    pub canonical: String,
    /// Factor from the DBC signal's unit to the canonical unit (default 1).
    #[serde(default = "one")]
    pub scale: f64,
}

/// One already-decoded numeric field on a topic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecodedMapping {
    /// Topic name.
    pub topic: String,
    /// JSON field name (dotted path for nested objects) for `json` topics, or the element index
    /// (`"0"`, `"1"`, ...) for `std_msgs/msg/Float64MultiArray` topics.
    pub field: String,
    /// Canonical signal (e.g. `wheel_speed_mps`).
    pub signal: String,
    /// Unit of the field: converted to the canonical unit. One of `m/s`, `km/h`, `mph`, `rpm`,
    /// `%`, `L/h`, `kPa`, `hPa`, `Pa`, `C`, `K`, `F`, `deg`, `m`, `km`, `kg`, `t`, `rad/s`, `deg/s`, `1`.
    pub unit: String,
    /// Extra factor applied after the unit conversion (default 1).
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

/// A configuration value that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("ingest config: {field}: {problem}")]
pub struct ConfigError {
    /// The offending field.
    pub field: String,
    /// What is wrong and what would work.
    pub problem: String,
}

/// Converts a value in `unit` to the canonical unit of `signal`; None when the pair makes no sense.
pub fn unit_factor(unit: &str, signal: Signal) -> Option<(f64, f64)> {
    use Signal::*;
    // (factor, offset): canonical = value * factor + offset
    let r = match (signal, unit) {
        (WheelSpeedMps | SpeedLimitMps, "m/s") => (1.0, 0.0),
        (WheelSpeedMps | SpeedLimitMps, "km/h") => (1.0 / 3.6, 0.0),
        (WheelSpeedMps | SpeedLimitMps, "mph") => (0.44704, 0.0),
        (EngineSpeedRpm, "rpm") => (1.0, 0.0),
        (EngineTorquePct | DriverDemandTorquePct, "%") => (1.0, 0.0),
        (FuelRateLph, "L/h") => (1.0, 0.0),
        (BarometricPressureKpa, "kPa") => (1.0, 0.0),
        (BarometricPressureKpa, "hPa") => (0.1, 0.0),
        (BarometricPressureKpa, "Pa") => (0.001, 0.0),
        (AmbientTempC, "C") => (1.0, 0.0),
        (AmbientTempC, "K") => (1.0, -273.15),
        (AmbientTempC, "F") => (5.0 / 9.0, -32.0 * 5.0 / 9.0),
        (LatitudeDeg | LongitudeDeg, "deg") => (1.0, 0.0),
        (AltitudeM, "m") | (TotalDistanceM, "m") => (1.0, 0.0),
        (TotalDistanceM, "km") => (1000.0, 0.0),
        (CombinationWeightKg, "kg") => (1.0, 0.0),
        (CombinationWeightKg, "t") => (1000.0, 0.0),
        (YawRateRadps, "rad/s") => (1.0, 0.0),
        (YawRateRadps, "deg/s") => (std::f64::consts::PI / 180.0, 0.0),
        (CurrentGear | RoadTypeCode, "1") => (1.0, 0.0),
        _ => return None,
    };
    Some(r)
}

impl IngestConfig {
    /// Checks every value before any work starts.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError { field: field.into(), problem: format!("must be a positive number, got {v}") })
            }
        };
        pos("grid_spacing_m", self.grid_spacing_m)?;
        pos("time_step_s", self.time_step_s)?;
        pos("standstill_speed_mps", self.standstill_speed_mps)?;
        pos("min_standstill_s", self.min_standstill_s)?;
        pos("mission_stop_min_s", self.mission_stop_min_s)?;
        pos("key_off_gap_s", self.key_off_gap_s)?;
        pos("long_standstill_s", self.long_standstill_s)?;
        pos("grade_window_m", self.grade_window_m)?;
        pos("curvature_window_m", self.curvature_window_m)?;
        pos("curvature_min_speed_mps", self.curvature_min_speed_mps)?;
        pos("gnss_outage_s", self.gnss_outage_s)?;
        pos("gnss_max_interp_s", self.gnss_max_interp_s)?;
        pos("gnss_jump_margin_m", self.gnss_jump_margin_m)?;
        pos("data_gap_s", self.data_gap_s)?;
        pos("max_integration_gap_s", self.max_integration_gap_s)?;
        pos("distance_tolerance", self.distance_tolerance)?;
        if !(self.min_mission_m.is_finite() && self.min_mission_m >= 0.0) {
            return Err(ConfigError { field: "min_mission_m".into(), problem: "must be >= 0".into() });
        }
        if !(self.backwards_tolerance_s.is_finite() && self.backwards_tolerance_s >= 0.0) {
            return Err(ConfigError { field: "backwards_tolerance_s".into(), problem: "must be >= 0".into() });
        }
        if self.grid_spacing_m > 1000.0 {
            return Err(ConfigError { field: "grid_spacing_m".into(), problem: "above 1000 m the grade is meaningless; use 1-100 m".into() });
        }
        if self.time_step_s > 60.0 {
            return Err(ConfigError { field: "time_step_s".into(), problem: "above 60 s standstills vanish; use 0.1-10 s".into() });
        }
        if self.grade_window_m < 2.0 * self.grid_spacing_m {
            return Err(ConfigError {
                field: "grade_window_m".into(),
                problem: format!("must be at least twice grid_spacing_m ({})", self.grid_spacing_m),
            });
        }
        if self.mission_stop_min_s < self.min_standstill_s {
            return Err(ConfigError { field: "mission_stop_min_s".into(), problem: "must be >= min_standstill_s".into() });
        }
        for (i, d) in self.decoded.iter().enumerate() {
            let field = format!("decoded[{i}]");
            let sig = Signal::from_name(&d.signal).ok_or_else(|| ConfigError {
                field: format!("{field}.signal"),
                problem: format!("unknown signal {:?}; known: {}", d.signal, Signal::ALL.map(|s| s.name()).join(", ")),
            })?;
            if unit_factor(&d.unit, sig).is_none() {
                return Err(ConfigError { field: format!("{field}.unit"), problem: format!("unit {:?} does not fit signal {}", d.unit, d.signal) });
            }
            if d.topic.is_empty() || d.field.is_empty() {
                return Err(ConfigError { field, problem: "topic and field must be non-empty".into() });
            }
            pos(&format!("{field}.scale"), d.scale.abs())?;
        }
        for (i, d) in self.dbc.iter().enumerate() {
            if Signal::from_name(&d.canonical).is_none() {
                return Err(ConfigError { field: format!("dbc[{i}].canonical"), problem: format!("unknown signal {:?}", d.canonical) });
            }
            pos(&format!("dbc[{i}].scale"), d.scale.abs())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        IngestConfig::default().validate().unwrap();
        let c = IngestConfig { grid_spacing_m: 0.0, ..Default::default() };
        assert_eq!(c.validate().unwrap_err().field, "grid_spacing_m");
        let c = IngestConfig { grade_window_m: 5.0, ..Default::default() };
        assert_eq!(c.validate().unwrap_err().field, "grade_window_m");
        let toml_err = toml::from_str::<IngestConfig>("grid_spacing = 5").unwrap_err();
        assert!(toml_err.to_string().contains("unknown field"), "{toml_err}");
    }

    #[test]
    fn units_convert() {
        let (f, o) = unit_factor("F", Signal::AmbientTempC).unwrap();
        assert!((212.0 * f + o - 100.0).abs() < 1e-12);
        assert!(unit_factor("km/h", Signal::AmbientTempC).is_none());
    }
}
