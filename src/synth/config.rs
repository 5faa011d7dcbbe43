//! The `[synth]` table of a pipeline TOML: every setting of `opcycle synth` (command-line options
//! override it). `validate()` checks ranges without I/O and names the key.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::core::SynthSettings;
use super::route::RouteOrigin;
use super::traffic::TrafficRoadTypes;
use super::weather::WeatherSettings;

/// `[synth]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SynthConfig {
    /// Number of dOCs.
    pub n: usize,
    /// Run seed: dOC i draws from streams seeded by (seed, i) only.
    pub seed: u64,
    /// Mission distance, km (default: the reference mission's, else the road sOC's length).
    pub distance_km: Option<f64>,
    /// Weather and traffic duration, days (default: the mission's duration).
    pub days: Option<f64>,
    /// Also write each dOC driven in reverse.
    pub mirror: bool,
    /// Also write each dOC as a VECTO distance-based cycle (`.vdri`).
    pub vdri: bool,
    /// Base start time, Unix s (default 2024-01-01T08:00:00Z); a reference mission's start replaces it.
    pub start_unix_s: i64,
    /// Route origin latitude, deg (default Gothenburg, 57.7089).
    pub origin_lat_deg: f64,
    /// Route origin longitude, deg (default 11.9746).
    pub origin_lon_deg: f64,
    /// Initial heading, deg clockwise from north.
    pub origin_heading_deg: f64,
    /// Altitude at the start, m (a reference mission's first altitude replaces it).
    pub start_altitude_m: f64,
    /// Target speed where the sOC has no speed limit, km/h.
    pub default_speed_kmh: f64,
    /// Level the d = 1 pressure ARIMA is integrated from, hPa (ISA sea level).
    pub pressure_start_hpa: f64,
    /// Height the 10 m wind is reduced to, m.
    pub vehicle_height_m: f64,
    /// Roughness length z0 of the logarithmic wind profile, m (0.03: open flat land).
    pub roughness_length_m: f64,
    /// One GNSS track point per this many grid points (the map view).
    pub track_every: usize,
    /// Detector road type of the traffic sOC -> the road sOC's road-type class names it applies on
    /// (`[synth.traffic_road_types]`, e.g. `mainline = ["motorway"]`; `synth::traffic`). Empty: each
    /// traffic road type applies on the class of the same name.
    pub traffic_road_types: TrafficRoadTypes,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            n: 10,
            seed: 0,
            distance_km: None,
            days: None,
            mirror: false,
            vdri: false,
            start_unix_s: 1_704_096_000,
            origin_lat_deg: 57.7089,
            origin_lon_deg: 11.9746,
            origin_heading_deg: 0.0,
            start_altitude_m: 0.0,
            default_speed_kmh: 80.0,
            pressure_start_hpa: 1013.25,
            vehicle_height_m: 2.0,
            roughness_length_m: 0.03,
            track_every: 10,
            traffic_road_types: TrafficRoadTypes::new(),
        }
    }
}

/// A `[synth]` key out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("[synth] {field}: {detail}")]
pub struct SynthConfigError {
    /// The key.
    pub field: &'static str,
    /// What is wrong and what is allowed.
    pub detail: String,
}

impl SynthConfig {
    /// Checks every key's range.
    pub fn validate(&self) -> Result<(), SynthConfigError> {
        let e = |field: &'static str, detail: String| Err(SynthConfigError { field, detail });
        if self.n == 0 || self.n > 1_000_000 {
            return e("n", format!("{} must be in 1..=1000000", self.n));
        }
        if let Some(d) = self.distance_km
            && !(d.is_finite() && d > 0.0 && d <= 100_000.0)
        {
            return e("distance_km", format!("{d} must be > 0 and at most 100000"));
        }
        if let Some(d) = self.days
            && !(d.is_finite() && d > 0.0 && d <= 3660.0)
        {
            return e("days", format!("{d} must be > 0 and at most 3660"));
        }
        if !(self.origin_lat_deg.is_finite() && self.origin_lat_deg.abs() <= 85.0) {
            return e("origin_lat_deg", format!("{} must be within +-85 deg", self.origin_lat_deg));
        }
        if !(self.origin_lon_deg.is_finite() && self.origin_lon_deg.abs() <= 180.0) {
            return e("origin_lon_deg", format!("{} must be within +-180 deg", self.origin_lon_deg));
        }
        if !self.origin_heading_deg.is_finite() {
            return e("origin_heading_deg", "must be finite".into());
        }
        if !self.start_altitude_m.is_finite() {
            return e("start_altitude_m", "must be finite".into());
        }
        if !(self.default_speed_kmh.is_finite() && self.default_speed_kmh > 0.0 && self.default_speed_kmh <= 200.0) {
            return e("default_speed_kmh", format!("{} must be in (0, 200]", self.default_speed_kmh));
        }
        if !(self.pressure_start_hpa.is_finite() && (500.0..=1100.0).contains(&self.pressure_start_hpa)) {
            return e("pressure_start_hpa", format!("{} must be in [500, 1100]", self.pressure_start_hpa));
        }
        if !(self.roughness_length_m.is_finite() && self.roughness_length_m > 0.0 && self.roughness_length_m < 2.0) {
            return e("roughness_length_m", format!("{} must be in (0, 2) m", self.roughness_length_m));
        }
        if !(self.vehicle_height_m.is_finite() && self.vehicle_height_m > self.roughness_length_m && self.vehicle_height_m <= 10.0) {
            return e("vehicle_height_m", format!("{} must be above roughness_length_m and at most 10 m", self.vehicle_height_m));
        }
        if self.track_every == 0 {
            return e("track_every", "must be at least 1".into());
        }
        // Classes against the sOCs: `synth::traffic::resolve_traffic_map`, once the sOCs are read.
        let mut named: BTreeMap<&str, &str> = BTreeMap::new();
        for (detector, classes) in &self.traffic_road_types {
            if detector.trim().is_empty() || classes.is_empty() || classes.iter().any(|c| c.trim().is_empty()) {
                return e("traffic_road_types", format!("{detector:?} = {classes:?}: need a detector road type and at least one class name"));
            }
            for c in classes {
                if let Some(other) = named.insert(c, detector) {
                    return e("traffic_road_types", format!("class {c:?} is named by both {other:?} and {detector:?}: one density series per class"));
                }
            }
        }
        Ok(())
    }

    /// The core's settings (identity filled in by the runner).
    pub fn settings(&self, customer: &str, vehicle: &str, log: &str) -> SynthSettings {
        SynthSettings {
            seed: self.seed,
            distance_m: self.distance_km.map(|d| d * 1000.0),
            days: self.days,
            start_s: self.start_unix_s,
            origin: RouteOrigin { lat_deg: self.origin_lat_deg, lon_deg: self.origin_lon_deg, heading_deg: self.origin_heading_deg },
            start_altitude_m: self.start_altitude_m,
            default_speed_kmh: self.default_speed_kmh,
            weather: WeatherSettings {
                pressure_start_hpa: self.pressure_start_hpa,
                vehicle_height_m: self.vehicle_height_m,
                roughness_length_m: self.roughness_length_m,
            },
            track_every: self.track_every,
            traffic_road_types: self.traffic_road_types.clone(),
            customer: customer.to_string(),
            vehicle: vehicle.to_string(),
            log: log.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_valid_and_bad_keys_named() {
        assert!(SynthConfig::default().validate().is_ok());
        let c: SynthConfig = toml::from_str("n = 3\nseed = 7\nmirror = true\n").unwrap();
        assert_eq!((c.n, c.seed, c.mirror), (3, 7, true));
        assert!(toml::from_str::<SynthConfig>("count = 3\n").unwrap_err().to_string().contains("count"));
        let bad = SynthConfig { vehicle_height_m: 0.01, ..Default::default() };
        assert_eq!(bad.validate().unwrap_err().field, "vehicle_height_m");
        let bad = SynthConfig { distance_km: Some(f64::NAN), ..Default::default() };
        assert_eq!(bad.validate().unwrap_err().field, "distance_km");
        let c: SynthConfig = toml::from_str("[traffic_road_types]\nmainline = [\"motorway\"]\narterial = [\"urban\", \"rural\"]\n").unwrap();
        assert!(c.validate().is_ok());
        assert_eq!(c.traffic_road_types["arterial"], ["urban", "rural"]);
        let c: SynthConfig = toml::from_str("[traffic_road_types]\nmainline = [\"motorway\"]\nramp = [\"motorway\"]\n").unwrap();
        let err = c.validate().unwrap_err();
        assert!(err.field == "traffic_road_types" && err.detail.contains("motorway"), "{err}");
        let c: SynthConfig = toml::from_str("[traffic_road_types]\nmainline = []\n").unwrap();
        assert_eq!(c.validate().unwrap_err().field, "traffic_road_types");
    }
}
