//! The `[estimate.road]` table of a pipeline TOML (see `docs/estimate-road.md` and
//! `pipelines/default.toml`). Every field has a default, unknown fields are rejected and
//! [`EstimateRoadConfig::validate`] runs before any file is read.

use serde::{Deserialize, Serialize};

use super::RoadStageError;
use crate::models::mission::MissionRules;
use crate::models::road::RoadFitConfig;
use crate::models::road::curviness::CurveRules;
use crate::models::road::events::EventRules;
use crate::models::road::road_type::RoadTypeClasses;
use crate::models::road::topography_interval::IntervalRules;

/// Road and mission sOC settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimateRoadConfig {
    /// Road-type names `r_1..r_n`, slowest first (thesis eq. 2.21, Fig. 2.2).
    pub road_types: Vec<String>,
    /// Characteristic speeds `v_1 < .. < v_{n-1}` between the road types, km/h (eq. 2.21): a speed limit
    /// `v <= v_1` is `r_1`, `v_{i-1} < v <= v_i` is `r_i`, above the last is `r_n`.
    pub characteristic_speeds_kmh: Vec<f64>,
    /// Fewest counted state changes for a Markov chain (road type, speed signs); fewer: not fitted.
    pub min_transitions: u64,
    /// Fewest grade (or roughness) differences for an AR(1); fewer: not fitted.
    pub min_ar1_samples: usize,
    /// Least graded road of one road type for its own topography, m; below it the road type's topography is
    /// not fitted (the reason says so) and synth uses the global topography for it.
    pub min_topography_length_m: f64,
    /// Distance between the altitude points the topography's state-space fit uses, m: at least ingest's
    /// `grade_window_m` (default 300), so the smoothed altitude's noise is independent between them.
    pub altitude_obs_spacing_m: f64,
    /// Full width of the smoother that made the grid altitude, m: must equal ingest's `grade_window_m`
    /// (default 300; the mission file does not record it). 0 = the grid altitude is raw.
    pub altitude_smoothing_window_m: f64,
    /// Curve detection rule and minimum number of curves.
    pub curves: CurveConfig,
    /// Point events (stop signs, give way, traffic lights, speed bumps).
    pub events: EventConfig,
    /// Mission models (stops, cargo, PTO).
    pub mission: MissionConfig,
    /// Draws from each fitted model written to the MCAP next to the observed signal.
    pub draws: usize,
    /// Seed of those draws (combined with the mission's name, so results do not depend on file order).
    pub seed: u64,
    /// Simulated 95 % intervals of the grade topographies (phi, sigma_Y^2, L_h; `topography_interval`):
    /// `simulations` (0 = off), `seed`, `max_cell_draws`.
    pub topography_intervals: IntervalRules,
    /// Parameter uncertainty by a moving-block bootstrap (`estimate::road::bootstrap`); off by default,
    /// and then not written into the sOC's `config`.
    #[serde(skip_serializing_if = "BootstrapConfig::is_off")]
    pub bootstrap: BootstrapConfig,
}

/// `[estimate.road.bootstrap]`: the moving-block bootstrap of the whole road and mission sOC.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BootstrapConfig {
    /// Replicates (0: no bootstrap). 200 gives percentile intervals whose end points move by about
    /// 1 % of the interval between runs of different seeds.
    pub replicates: usize,
    /// Block length, m: longer than the slowest model's correlation length (hills, road-type runs).
    pub block_m: f64,
    /// Seed of the replicate streams.
    pub seed: u64,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        BootstrapConfig { replicates: 0, block_m: 5000.0, seed: 1 }
    }
}

impl BootstrapConfig {
    /// True when no bootstrap is asked for.
    pub fn is_off(&self) -> bool {
        self.replicates == 0
    }
}

impl Default for EstimateRoadConfig {
    fn default() -> Self {
        EstimateRoadConfig {
            road_types: vec!["urban".into(), "rural".into(), "motorway".into()],
            characteristic_speeds_kmh: vec![50.0, 80.0],
            min_transitions: 1,
            min_ar1_samples: 50,
            min_topography_length_m: crate::models::road::soc::DEFAULT_MIN_TOPOGRAPHY_LENGTH_M,
            altitude_obs_spacing_m: 300.0,
            altitude_smoothing_window_m: 300.0,
            curves: CurveConfig::default(),
            events: EventConfig::default(),
            mission: MissionConfig::default(),
            draws: 3,
            seed: 1,
            topography_intervals: IntervalRules::default(),
            bootstrap: BootstrapConfig::default(),
        }
    }
}

/// Curve detection (see `estimate::road::curviness`): a cell is curved when `|C| >= 1 / max_radius_m`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurveConfig {
    /// Largest radius still called a curve, m.
    pub max_radius_m: f64,
    /// Shortest curve kept, m.
    pub min_length_m: f64,
    /// Longest same-direction straight interruption merged into one curve, m.
    pub max_interruption_m: f64,
    /// Fewest curves for the curviness model.
    pub min_curves: u64,
}

impl Default for CurveConfig {
    fn default() -> Self {
        let r = CurveRules::default();
        CurveConfig { max_radius_m: r.max_radius_m, min_length_m: r.min_length_m, max_interruption_m: r.max_interruption_m, min_curves: r.min_curves }
    }
}

/// Point-event rules.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EventConfig {
    /// Fewest events of a kind for its model (intensity and marks).
    pub min_events: u64,
    /// Fewest marks (standstill times, passing speeds) for uniform bounds.
    pub min_marks: u64,
    /// A logged road stop within this distance of a map event is that event's standstill; the passing speed
    /// is the lowest grid speed within this distance, m.
    pub match_radius_m: f64,
    /// A map event with no standstill nearby whose lowest grid speed within `match_radius_m` is at least this
    /// was passed without stopping (standstill 0 s, recommended speed = that speed), m/s.
    pub min_passing_speed_mps: f64,
}

impl Default for EventConfig {
    fn default() -> Self {
        let r = EventRules::default();
        EventConfig { min_events: r.min_events, min_marks: r.min_marks, match_radius_m: r.match_radius_m, min_passing_speed_mps: 1.0 }
    }
}

/// Mission-model rules.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionConfig {
    /// Fewest mission stops for the intensity and duration models.
    pub min_stops: u64,
    /// Fewest mass samples in a leg for its mass.
    pub min_mass_samples: usize,
    /// Smallest mass difference between legs reported as a cargo change, kg.
    pub min_change_kg: f64,
    /// PTO power above this is active, kW.
    pub pto_active_kw: f64,
    /// Curb (empty) mass of the combination, kg; gives payloads. Unset: payloads are not computed.
    pub curb_mass_kg: Option<f64>,
}

impl Default for MissionConfig {
    fn default() -> Self {
        let r = MissionRules::default();
        MissionConfig {
            min_stops: r.min_stops,
            min_mass_samples: r.min_mass_samples,
            min_change_kg: r.min_change_kg,
            pto_active_kw: r.pto_active_kw,
            curb_mass_kg: None,
        }
    }
}

fn bad(field: &str, detail: String) -> RoadStageError {
    RoadStageError::Config { field: format!("estimate.road.{field}"), detail }
}

fn positive(field: &str, v: f64) -> Result<(), RoadStageError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(bad(field, format!("must be finite and > 0, got {v}"))) }
}

fn non_negative(field: &str, v: f64) -> Result<(), RoadStageError> {
    if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(bad(field, format!("must be finite and >= 0, got {v}"))) }
}

impl EstimateRoadConfig {
    /// Checks every field; run before any file is read.
    pub fn validate(&self) -> Result<(), RoadStageError> {
        let v = &self.characteristic_speeds_kmh;
        if self.road_types.len() != v.len() + 1 || self.road_types.iter().any(|n| n.trim().is_empty()) {
            return Err(bad(
                "road_types",
                format!("need n non-empty names for n-1 characteristic speeds, got {} names and {} speeds", self.road_types.len(), v.len()),
            ));
        }
        if !(v.iter().all(|x| x.is_finite() && *x > 0.0) && v.windows(2).all(|w| w[0] < w[1])) {
            return Err(bad("characteristic_speeds_kmh", format!("must be positive and strictly ascending, got {v:?}")));
        }
        if self.min_ar1_samples < 3 {
            return Err(bad("min_ar1_samples", format!("must be at least 3, got {}", self.min_ar1_samples)));
        }
        non_negative("min_topography_length_m", self.min_topography_length_m)?;
        positive("altitude_obs_spacing_m", self.altitude_obs_spacing_m)?;
        if !(self.altitude_smoothing_window_m >= 0.0 && self.altitude_smoothing_window_m <= self.altitude_obs_spacing_m) {
            return Err(bad(
                "altitude_smoothing_window_m",
                format!(
                    "must be >= 0 and at most altitude_obs_spacing_m ({}), got {}",
                    self.altitude_obs_spacing_m, self.altitude_smoothing_window_m
                ),
            ));
        }
        if self.draws > 20 {
            return Err(bad("draws", format!("at most 20 draws are written, got {}", self.draws)));
        }
        self.topography_intervals.check().map_err(|d| bad("topography_intervals", d))?;
        let b = &self.bootstrap;
        if b.replicates > 10_000 {
            return Err(bad("bootstrap.replicates", format!("at most 10000, got {}", b.replicates)));
        }
        if !(b.block_m.is_finite() && b.block_m >= 100.0) {
            return Err(bad("bootstrap.block_m", format!("must be finite and at least 100 m, got {}", b.block_m)));
        }
        let c = &self.curves;
        positive("curves.max_radius_m", c.max_radius_m)?;
        non_negative("curves.min_length_m", c.min_length_m)?;
        non_negative("curves.max_interruption_m", c.max_interruption_m)?;
        if c.min_curves < 3 {
            return Err(bad("curves.min_curves", format!("must be at least 3 (three log-normal parameters), got {}", c.min_curves)));
        }
        let e = &self.events;
        if e.min_events < 1 {
            return Err(bad("events.min_events", "must be at least 1".into()));
        }
        if e.min_marks < 2 {
            return Err(bad("events.min_marks", format!("must be at least 2 (two uniform bounds), got {}", e.min_marks)));
        }
        non_negative("events.match_radius_m", e.match_radius_m)?;
        non_negative("events.min_passing_speed_mps", e.min_passing_speed_mps)?;
        let m = &self.mission;
        if m.min_stops < 1 || m.min_mass_samples < 1 {
            return Err(bad("mission", "min_stops and min_mass_samples must be at least 1".into()));
        }
        non_negative("mission.min_change_kg", m.min_change_kg)?;
        non_negative("mission.pto_active_kw", m.pto_active_kw)?;
        if let Some(c) = m.curb_mass_kg {
            positive("mission.curb_mass_kg", c)?;
        }
        Ok(())
    }

    /// The estimator configuration of the road models.
    pub fn road_fit(&self) -> RoadFitConfig {
        RoadFitConfig {
            classes: RoadTypeClasses {
                names: self.road_types.clone(),
                characteristic_speeds_mps: self.characteristic_speeds_kmh.iter().map(|v| v / 3.6).collect(),
            },
            min_transitions: self.min_transitions,
            min_ar1_samples: self.min_ar1_samples,
            min_topography_length_m: self.min_topography_length_m,
            events: EventRules { min_events: self.events.min_events, min_marks: self.events.min_marks, match_radius_m: self.events.match_radius_m },
            curves: CurveRules {
                max_radius_m: self.curves.max_radius_m,
                min_length_m: self.curves.min_length_m,
                max_interruption_m: self.curves.max_interruption_m,
                min_curves: self.curves.min_curves,
            },
            altitude_obs_spacing_m: self.altitude_obs_spacing_m,
            altitude_smoothing_window_m: self.altitude_smoothing_window_m,
            topography_intervals: self.topography_intervals,
        }
    }

    /// The estimator rules of the mission models.
    pub fn mission_rules(&self) -> MissionRules {
        let m = &self.mission;
        MissionRules { min_stops: m.min_stops, min_mass_samples: m.min_mass_samples, min_change_kg: m.min_change_kg, pto_active_kw: m.pto_active_kw }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_defaults_unknown_fields_and_validation() {
        let c: EstimateRoadConfig = toml::from_str("").unwrap();
        assert_eq!(c, EstimateRoadConfig::default());
        c.validate().unwrap();
        let c: EstimateRoadConfig = toml::from_str("characteristic_speeds_kmh = [60.0, 90.0]\n[curves]\nmax_radius_m = 500.0\n").unwrap();
        assert_eq!(c.road_fit().curves.max_radius_m, 500.0);
        assert!((c.road_fit().classes.characteristic_speeds_mps[0] - 60.0 / 3.6).abs() < 1e-12);
        assert!(toml::from_str::<EstimateRoadConfig>("max_radius_m = 500.0").is_err());
        assert!(toml::from_str::<EstimateRoadConfig>("[curves]\nradius = 1.0").is_err());
        let bad: EstimateRoadConfig = toml::from_str("characteristic_speeds_kmh = [80.0, 50.0]").unwrap();
        assert!(matches!(bad.validate(), Err(RoadStageError::Config { field, .. }) if field.contains("characteristic")));
        let bad: EstimateRoadConfig = toml::from_str("road_types = [\"a\", \"b\"]").unwrap();
        assert!(bad.validate().is_err());
        let bad: EstimateRoadConfig = toml::from_str("[curves]\nmax_radius_m = -1.0").unwrap();
        assert!(bad.validate().is_err());
        // The smoother window may not exceed the spacing of the used altitude points (windows would overlap).
        let bad: EstimateRoadConfig = toml::from_str("altitude_smoothing_window_m = 400.0").unwrap();
        assert!(matches!(bad.validate(), Err(RoadStageError::Config { field, .. }) if field == "estimate.road.altitude_smoothing_window_m"));
        let ok: EstimateRoadConfig = toml::from_str("altitude_smoothing_window_m = 0.0").unwrap();
        assert_eq!(ok.road_fit().altitude_smoothing_window_m, 0.0);
        ok.validate().unwrap();
    }
}
