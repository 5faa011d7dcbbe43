//! Plain input views for the road estimators: the distance grid and event lists.

use serde::{Deserialize, Serialize};

use super::RoadEstimateError;

/// Road signals on a regular distance grid (the dOC road part, thesis Table 2.2).
///
/// Cell `k` starts at `k * spacing_m` from the mission start and covers `[k L_s, (k+1) L_s)`; its value is the
/// signal there (piecewise-constant signals are right-continuous). NaN marks a missing cell (e.g. inside a GNSS
/// outage); infinities are input errors. Every present signal must have `n_cells` values. Codes (road type,
/// ground type) are non-negative integers stored as `f64` (as in the main crate's `DistanceGrid`), NaN = missing.
#[derive(Clone, Copy, Debug, Default)]
pub struct RoadGrid<'a> {
    /// Grid spacing L_s, m (> 0). The AR(1) coefficient of the topography depends on it (notes sect. 6).
    pub spacing_m: f64,
    /// Number of cells; the covered distance is `n_cells * spacing_m`.
    pub n_cells: usize,
    /// Legal speed limit, m/s (piecewise constant).
    pub speed_limit_mps: Option<&'a [f64]>,
    /// Road grade, % (rise over run x 100).
    pub grade_pct: Option<&'a [f64]>,
    /// Measured (noisy, e.g. GNSS) altitude at the cell starts, m. When present the topography is fitted from
    /// it by the state-space model (`topography_kalman`); leave it `None` for a noise-free grade (VECTO).
    pub altitude_m: Option<&'a [f64]>,
    /// Signed curvature, 1/m (positive = left turn).
    pub curvature_1pm: Option<&'a [f64]>,
    /// Road type code from map attributes (index into the road-type classes, see `road_type`).
    pub road_type_code: Option<&'a [f64]>,
    /// Ground (surface) type code from map attributes.
    pub ground_type_code: Option<&'a [f64]>,
    /// Road roughness measure (e.g. IRI, mm/m); any unit, reported as given.
    pub roughness: Option<&'a [f64]>,
}

impl<'a> RoadGrid<'a> {
    /// Distance covered by the grid, m.
    pub fn length_m(&self) -> f64 {
        self.n_cells as f64 * self.spacing_m
    }

    /// Start distance of cell `k`, m.
    pub fn dist_m(&self, k: usize) -> f64 {
        k as f64 * self.spacing_m
    }

    /// Index of the cell containing `dist_m`, if on the grid.
    pub fn cell_of(&self, dist_m: f64) -> Option<usize> {
        if dist_m.is_nan() || dist_m < 0.0 || self.spacing_m <= 0.0 {
            return None;
        }
        let k = (dist_m / self.spacing_m).floor();
        if k < self.n_cells as f64 { Some(k as usize) } else { None }
    }

    /// Check spacing, lengths and values (NaN allowed, infinities not; codes non-negative integers).
    pub fn validate(&self) -> Result<(), RoadEstimateError> {
        if !(self.spacing_m > 0.0 && self.spacing_m.is_finite()) {
            return Err(RoadEstimateError::InvalidArgument {
                model: "road_grid",
                what: "spacing_m",
                detail: format!("must be finite and > 0, got {}", self.spacing_m),
            });
        }
        let sigs: [(&'static str, Option<&[f64]>, bool); 7] = [
            ("speed_limit_mps", self.speed_limit_mps, false),
            ("grade_pct", self.grade_pct, false),
            ("altitude_m", self.altitude_m, false),
            ("curvature_1pm", self.curvature_1pm, false),
            ("road_type_code", self.road_type_code, true),
            ("ground_type_code", self.ground_type_code, true),
            ("roughness", self.roughness, false),
        ];
        for (name, sig, is_code) in sigs {
            let Some(v) = sig else { continue };
            if v.len() != self.n_cells {
                return Err(RoadEstimateError::LengthMismatch { model: "road_grid", signal: name, expected: self.n_cells, got: v.len() });
            }
            for (i, &x) in v.iter().enumerate() {
                let bad = x.is_infinite() || (is_code && !x.is_nan() && (x < 0.0 || x.fract() != 0.0));
                let bad = bad || (name == "speed_limit_mps" && x <= 0.0);
                if bad {
                    return Err(RoadEstimateError::InvalidValue { model: "road_grid", signal: name, index: i, dist_m: self.dist_m(i), value: x });
                }
            }
        }
        Ok(())
    }
}

/// Kind of a point event from map attributes (thesis Sect. 2.3.2, eq. 2.15-2.17).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointEventKind {
    /// Stop sign (model: intensity, standstill-time bounds).
    StopSign,
    /// Give way sign (model: intensity, standstill-time and recommended-speed bounds).
    GiveWay,
    /// Traffic light (model: intensity, standstill-time and recommended-speed bounds).
    TrafficLight,
    /// Speed bump (model: intensity, recommended-speed bounds).
    SpeedBump,
}

impl PointEventKind {
    /// All kinds, in report order.
    pub const ALL: [PointEventKind; 4] = [PointEventKind::StopSign, PointEventKind::GiveWay, PointEventKind::TrafficLight, PointEventKind::SpeedBump];

    /// Kinds at which a vehicle may come to a standstill (used to attach logged standstills to map events).
    pub fn can_stop(self) -> bool {
        !matches!(self, PointEventKind::SpeedBump)
    }

    /// Kinds that are passed without stopping as often as not (give way, traffic light): their standstill
    /// mark is zero-inflated (`events::PassProbability`); a stop sign always stops, a speed bump never.
    pub fn can_pass(self) -> bool {
        matches!(self, PointEventKind::GiveWay | PointEventKind::TrafficLight)
    }
}

/// One point event on the road, e.g. a stop sign from map attributes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointEvent {
    /// Distance from the mission start, m.
    pub dist_m: f64,
    /// What it is.
    pub kind: PointEventKind,
    /// Standstill time observed there, s (mark T_k, eq. 2.16), if known.
    pub standstill_s: Option<f64>,
    /// Recommended (sign-posted or observed passing) speed, m/s (mark V_k, eq. 2.17), if known.
    pub recommended_speed_mps: Option<f64>,
}

/// One logged standstill of the vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Standstill {
    /// Distance from the mission start, m.
    pub dist_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// True for a mission stop (loading, unloading, break), false for a road/traffic stop.
    pub is_mission_stop: bool,
}

/// Check that a list of distances/values is finite and non-negative.
pub(crate) fn check_nonneg(model: &'static str, signal: &'static str, items: impl Iterator<Item = (f64, f64)>) -> Result<(), RoadEstimateError> {
    for (index, (dist_m, value)) in items.enumerate() {
        for v in [dist_m, value] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RoadEstimateError::InvalidValue { model, signal, index, dist_m, value: v });
            }
        }
    }
    Ok(())
}
