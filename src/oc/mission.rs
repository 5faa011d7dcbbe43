//! Mission identity and summary.

use serde::{Deserialize, Serialize};

/// Who and what a mission belongs to: customer, vehicle, source log and the mission's index in it.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct MissionId {
    /// Customer (fleet owner) identifier.
    pub customer: String,
    /// Vehicle identifier (e.g. a fleet number or VIN).
    pub vehicle: String,
    /// Source log identifier (the log file stem unless the log says otherwise).
    pub log: String,
    /// Zero-based index of the mission within the log.
    pub index: usize,
}

/// A standstill at least this long (s), or one with the engine off, is a mission stop (loading,
/// unloading) rather than a road stop: the default of ingest's `mission_stop_min_s`, also used for
/// imported cycles.
pub const DEFAULT_MISSION_STOP_MIN_S: f64 = 120.0;

impl MissionId {
    /// A stable file-name stem: `<log>.m<index>`.
    pub fn stem(&self) -> String {
        format!("{}.m{}", self.log, self.index)
    }
}

/// Bird's-eye facts about one mission, written as MCAP metadata by the adapters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionSummary {
    /// Identity of the mission.
    pub id: MissionId,
    /// Start time, nanoseconds since the Unix epoch.
    pub start_ns: u64,
    /// End time, nanoseconds since the Unix epoch.
    pub end_ns: u64,
    /// Distance driven according to the distance source used for the grid, m.
    pub distance_m: f64,
    /// Distance from integrated wheel-based speed (CCVS1), m; NaN when absent.
    pub distance_wheel_m: f64,
    /// Distance from the high-resolution odometer (VDHR), m; NaN when absent.
    pub distance_odometer_m: f64,
    /// Distance along the cleaned GNSS track, m; NaN when absent.
    pub distance_gnss_m: f64,
    /// Which source the distance grid is built on: `wheel`, `odometer` or `gnss`.
    pub distance_source: String,
    /// Time spent moving (speed above the standstill threshold), s.
    pub moving_s: f64,
    /// Number of road stops and mission stops.
    pub road_stops: usize,
    /// Number of mission stops (loading, unloading, breaks).
    pub mission_stops: usize,
    /// Estimated variance that GNSS altitude noise adds to the grade, %^2 (see `ingest::road`).
    pub grade_noise_var_pct2: f64,
    /// Why the mission ended: `end_of_log`, `key_off` or `long_standstill`.
    pub end_reason: String,
    /// Warnings raised while extracting this mission (recoveries that the user should know of).
    pub warnings: Vec<String>,
    /// The vehicle identification number the truck sent on its bus (J1939 PGN 65260), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vin: Option<String>,
}

impl MissionSummary {
    /// Duration from start to end, s.
    pub fn duration_s(&self) -> f64 {
        self.end_ns.saturating_sub(self.start_ns) as f64 * 1e-9
    }
}
