//! A VECTO distance-based cycle as a mission OC (the dOC of Table 2.2 that `classify` and the estimators
//! read), for `opcycle import-vecto`. Pure: parsed rows in, a [`MissionOc`] out.
//!
//! Rules (docs/classify.md):
//! - grid: cell k covers `[s_0 + k L, s_0 + (k+1) L)`; its grade is the overlap-weighted mean of the rows'
//!   grades (`estimate::road::grid::resample_piecewise_constant`), stored at grid point k;
//! - altitude by integration: `h_0` given, `h_{k+1} = h_k + grade_k / 100 * L`;
//! - speed limit: the target speed `v` of the row holding at the grid point (a stop row's 0 is replaced by
//!   the next non-zero target speed), snapped to the region's posted limits ([`SpeedLimitRule::Posted`],
//!   the default: 30/50/60/70/80/90/100/110 km/h): the smallest posted limit at or above `v - tolerance`
//!   (5 km/h: a driver's target sits at or a little above the sign, e.g. VECTO's 51-53 km/h in 50 zones and
//!   83-85 km/h on 80 km/h truck roads), the largest limit above them all. A VECTO cycle's targets are
//!   driving speeds, not signs: taken as limits (`SpeedLimitRule::Target`, the first version's rule) they
//!   made the speed-sign chain of UrbanDelivery dozens of states (2.8, 3.1, 3.3, 4.2 ... m/s) where Table
//!   2.1 means the few posted limits. The targets still set the nominal time base;
//! - time: nominal, driving each row at its target speed (no acceleration) and standing for its stop time;
//!   a stop is a road stop, or a mission stop when it lasts at least `mission_stop_min_s`;
//! - summary: distance of the cycle, grade noise 0 (the profile is exact), `distance_source = "vecto"`.

pub mod run;

use crate::formats::vecto::VectoPoint;
use crate::models::road::RoadEstimateError;
use crate::models::road::grid::resample_piecewise_constant;
use crate::oc::{DistanceGrid, Event, EventKind, GridSignal, MissionId, MissionOc, MissionSummary, TimeSeries};

/// Why a cycle cannot become a mission.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VectoMissionError {
    /// The cycle is shorter than two grid cells.
    #[error("VECTO cycle covers {length_m} m, less than two grid cells of {spacing_m} m; use a smaller --spacing-m")]
    TooShort {
        /// Cycle length, m.
        length_m: f64,
        /// Grid spacing, m.
        spacing_m: f64,
    },
    /// The grid would have more than [`MAX_GRID_CELLS`] cells (a hostile or corrupt distance column).
    #[error("VECTO cycle covers {length_m} m: more than {max} grid cells of {spacing_m} m; check the <s> column or use a larger --spacing-m")]
    TooLong {
        /// Cycle length, m.
        length_m: f64,
        /// Grid spacing, m.
        spacing_m: f64,
        /// The limit, cells.
        max: usize,
    },
    /// The nominal driving time does not fit the time base (stop times or distances far beyond any cycle).
    #[error("VECTO cycle lasts {duration_s} s at its target speeds: beyond {MAX_DURATION_S} s; check the <stop> and <s> columns")]
    TooLongInTime {
        /// Nominal duration, s.
        duration_s: f64,
    },
    /// The cycle never moves (every target speed is 0).
    #[error("VECTO cycle has no row with a target speed above 0")]
    NoSpeed,
    /// The speed-limit rule is invalid.
    #[error("{0}")]
    SpeedLimits(String),
    /// Resampling failed.
    #[error(transparent)]
    Grid(#[from] RoadEstimateError),
}

/// The most grid cells a cycle may have: 100,000 km at the default 10 m (the longest VECTO cycle is about
/// 100 km); a few hundred MB of series at most.
pub const MAX_GRID_CELLS: usize = 10_000_000;

/// The longest nominal duration, s (10 years: far beyond any cycle, and far below the u64 ns time base).
pub const MAX_DURATION_S: f64 = 3.2e8;

/// The posted limits of the default [`SpeedLimitRule`], km/h.
pub const DEFAULT_POSTED_LIMITS_KMH: [f64; 8] = [30.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0];

/// How far a target may exceed a posted limit and still be read as that limit, km/h (default).
pub const DEFAULT_LIMIT_TOLERANCE_KMH: f64 = 5.0;

/// How a cycle's target speed becomes the speed-limit signal (module doc).
#[derive(Clone, Debug, PartialEq)]
pub enum SpeedLimitRule {
    /// The target speed itself (VECTO's driving speed; the simulator then drives the cycle's own speeds).
    Target,
    /// Snapped to posted limits: the smallest `limits_kmh` at or above `target - tolerance_kmh`, the largest
    /// when the target is above them all.
    Posted {
        /// The region's posted limits, km/h (positive, any order).
        limits_kmh: Vec<f64>,
        /// Tolerance above a limit, km/h (>= 0).
        tolerance_kmh: f64,
    },
}

impl Default for SpeedLimitRule {
    fn default() -> Self {
        SpeedLimitRule::Posted { limits_kmh: DEFAULT_POSTED_LIMITS_KMH.to_vec(), tolerance_kmh: DEFAULT_LIMIT_TOLERANCE_KMH }
    }
}

impl SpeedLimitRule {
    /// Checks the limits (finite, positive, at least one) and the tolerance (finite, >= 0).
    pub fn validate(&self) -> Result<(), String> {
        if let SpeedLimitRule::Posted { limits_kmh, tolerance_kmh } = self {
            if limits_kmh.is_empty() {
                return Err("posted limits: need at least one".into());
            }
            if let Some(v) = limits_kmh.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(format!("posted limits: {v} km/h is not a speed limit (finite, > 0)"));
            }
            if !(tolerance_kmh.is_finite() && *tolerance_kmh >= 0.0) {
                return Err(format!("limit tolerance: {tolerance_kmh} km/h must be finite and >= 0"));
            }
        }
        Ok(())
    }

    /// The speed limit for a target speed, km/h.
    pub fn limit_kmh(&self, target_kmh: f64) -> f64 {
        match self {
            SpeedLimitRule::Target => target_kmh,
            SpeedLimitRule::Posted { limits_kmh, tolerance_kmh } => {
                let floor = target_kmh - tolerance_kmh;
                let above = limits_kmh.iter().copied().filter(|l| *l >= floor).fold(f64::INFINITY, f64::min);
                if above.is_finite() { above } else { limits_kmh.iter().copied().fold(f64::NEG_INFINITY, f64::max) }
            }
        }
    }
}

/// Settings of the conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct VectoImport {
    /// Identity written into the summary.
    pub id: MissionId,
    /// Start time, ns since the Unix epoch.
    pub start_ns: u64,
    /// Grid spacing L, m.
    pub spacing_m: f64,
    /// Altitude at the start, m.
    pub start_alt_m: f64,
    /// A stop at least this long is a mission stop, s (ingest's default: 180).
    pub mission_stop_min_s: f64,
    /// How the target speed becomes the speed limit.
    pub speed_limits: SpeedLimitRule,
}

/// Converts parsed VECTO rows into a mission OC (rules in the module doc).
pub fn vecto_mission(points: &[VectoPoint], imp: &VectoImport) -> Result<MissionOc, VectoMissionError> {
    let l = imp.spacing_m;
    let (s0, s_last) = (points.first().map_or(0.0, |p| p.s_m), points.last().map_or(0.0, |p| p.s_m));
    if l.is_nan() || l <= 0.0 || s_last - s0 < 2.0 * l {
        return Err(VectoMissionError::TooShort { length_m: s_last - s0, spacing_m: l });
    }
    if (s_last - s0) / l > MAX_GRID_CELLS as f64 {
        return Err(VectoMissionError::TooLong { length_m: s_last - s0, spacing_m: l, max: MAX_GRID_CELLS });
    }
    let s: Vec<f64> = points.iter().map(|p| p.s_m).collect();
    let g: Vec<f64> = points.iter().map(|p| p.grade_pct).collect();
    let grade = resample_piecewise_constant(&s, &g, l)?;
    let n = grade.len();
    // Effective driving speed per row: its target, or the next non-zero one after a stop row.
    let mut v_eff = vec![0.0; points.len()];
    let mut next = f64::NAN;
    for i in (0..points.len()).rev() {
        if points[i].v_kmh > 0.0 {
            next = points[i].v_kmh;
        }
        v_eff[i] = next;
    }
    if v_eff.iter().all(|v| v.is_nan()) {
        return Err(VectoMissionError::NoSpeed);
    }
    imp.speed_limits.validate().map_err(VectoMissionError::SpeedLimits)?;
    let last_v = points.iter().rev().find(|p| p.v_kmh > 0.0).map_or(f64::NAN, |p| p.v_kmh);
    let v_eff: Vec<f64> = v_eff.into_iter().map(|v| if v.is_nan() { last_v } else { v }).collect();
    // Arrival time (s from start) at each row, and the time it leaves the row (after its stop).
    let mut arrive = vec![0.0; points.len()];
    let mut leave = vec![0.0; points.len()];
    let mut moving_s = 0.0;
    for i in 0..points.len() {
        if i > 0 {
            let dt = (s[i] - s[i - 1]) / (v_eff[i - 1] / 3.6);
            moving_s += dt;
            arrive[i] = leave[i - 1] + dt;
        }
        leave[i] = arrive[i] + points[i].stop_s;
    }
    let duration_s = leave.last().copied().unwrap_or(0.0);
    // Also bounds every time below, so `start_ns + t * 1e9` cannot overflow.
    if !duration_s.is_finite() || duration_s > MAX_DURATION_S || imp.start_ns > u64::MAX / 2 {
        return Err(VectoMissionError::TooLongInTime { duration_s });
    }
    let mut t_ns = Vec::with_capacity(n);
    let mut limit = Vec::with_capacity(n);
    let mut alt = Vec::with_capacity(n);
    let mut h = imp.start_alt_m;
    let mut j = 0usize;
    for (k, gk) in grade.iter().enumerate() {
        let x = s0 + k as f64 * l;
        while j + 1 < points.len() && s[j + 1] <= x {
            j += 1;
        }
        let t = leave[j] + (x - s[j]) / (v_eff[j] / 3.6);
        t_ns.push(imp.start_ns + (t * 1e9).round() as u64);
        limit.push(imp.speed_limits.limit_kmh(v_eff[j]) / 3.6);
        alt.push(h);
        h += gk / 100.0 * l;
    }
    let mut events = Vec::new();
    let (mut road_stops, mut mission_stops) = (0, 0);
    for (i, p) in points.iter().enumerate().filter(|(_, p)| p.stop_s > 0.0) {
        let kind = if p.stop_s >= imp.mission_stop_min_s { EventKind::MissionStop } else { EventKind::RoadStop };
        match kind {
            EventKind::MissionStop => mission_stops += 1,
            _ => road_stops += 1,
        }
        events.push(Event {
            kind,
            start_ns: imp.start_ns + (arrive[i] * 1e9).round() as u64,
            duration_s: p.stop_s,
            dist_m: p.s_m - s0,
            lat_deg: f64::NAN,
            lon_deg: f64::NAN,
        });
    }
    let end_s = leave[points.len() - 1];
    let summary = MissionSummary {
        id: imp.id.clone(),
        start_ns: imp.start_ns,
        end_ns: imp.start_ns + (end_s * 1e9).round() as u64,
        distance_m: s_last - s0,
        distance_wheel_m: f64::NAN,
        distance_odometer_m: f64::NAN,
        distance_gnss_m: f64::NAN,
        distance_source: "vecto".into(),
        moving_s,
        road_stops,
        mission_stops,
        grade_noise_var_pct2: 0.0,
        end_reason: "end_of_log".into(),
        warnings: vec!["imported from a VECTO cycle: times are nominal (target speed, no acceleration); no speed, GNSS or CAN signals".into()],
        vin: None,
    };
    let grid = DistanceGrid {
        spacing_m: l,
        t_ns,
        signals: vec![(GridSignal::AltitudeM, alt), (GridSignal::GradePct, grade), (GridSignal::SpeedLimitMps, limit)],
    };
    Ok(MissionOc { summary, grid, time: TimeSeries { step_s: 1.0, ..Default::default() }, events, track: Vec::new() })
}

#[cfg(test)]
mod tests;
