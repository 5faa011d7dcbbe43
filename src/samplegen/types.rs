//! Plain-data types of the sample generator: specification in, items and truth out.

use super::library::TruckChoice;
use crate::formats::vecto::VectoError;
use crate::sim::SimError;

pub use super::can_schedule::CanProfile;
pub use super::route::CurvatureSegment;

/// What happens after a mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AfterMission {
    /// The engine idles for `idle_s`, then the log ends.
    End {
        /// Idle time before the log ends, s.
        idle_s: f64,
    },
    /// The engine idles for `idle_s`, then the key is off for `off_s` (CAN and GNSS silent).
    KeyOff {
        /// Idle time before key-off, s.
        idle_s: f64,
        /// Key-off time, s.
        off_s: f64,
    },
    /// A long standstill with the engine idling for `idle_s`; the next mission follows.
    Idle {
        /// Idle time, s.
        idle_s: f64,
    },
}

/// A loading or unloading stop of a mission (thesis Table 2.2: mission stops, cargo weight).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionStop {
    /// Position, m from the mission start.
    pub at_m: f64,
    /// Standstill time, s.
    pub duration_s: f64,
    /// Payload change, kg (loading > 0, unloading < 0).
    pub payload_change_kg: f64,
}

/// One mission: a segment of a VECTO cycle driven from rest to rest.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionSpec {
    /// Name of the VECTO cycle in the [`super::CycleLibrary`] (e.g. "LongHaul").
    pub cycle: String,
    /// Segment start, m along the cycle.
    pub from_m: f64,
    /// Segment end, m along the cycle.
    pub to_m: f64,
    /// Payload at the start, kg.
    pub payload_kg: f64,
    /// Loading/unloading stops.
    pub stops: Vec<MissionStop>,
    /// Engine idling before driving off, s.
    pub warmup_idle_s: f64,
    /// What follows.
    pub after: AfterMission,
}

/// GNSS receiver model options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssOptions {
    /// Fix rate, Hz.
    pub rate_hz: f64,
    /// Horizontal error, RMS radial, m (half white, half an AR(1) with 20 s time constant).
    pub horiz_noise_m: f64,
    /// Vertical white noise, standard deviation, m.
    pub vert_noise_m: f64,
    /// Vertical slowly varying bias, standard deviation, m (AR(1), time constant `vert_bias_tau_s`).
    pub vert_bias_m: f64,
    /// Time constant of the vertical bias, s.
    pub vert_bias_tau_s: f64,
    /// Outages per hour of engine-on time (at least `min_dropouts` per log).
    pub dropouts_per_hour: f64,
    /// Minimum number of outages per log.
    pub min_dropouts: usize,
    /// Outage duration range, s (uniform).
    pub dropout_s: (f64, f64),
    /// Number of multipath position jumps per log (range, uniform).
    pub jumps: (usize, usize),
    /// Jump size range, m (uniform).
    pub jump_m: (f64, f64),
    /// No altitude at all (the receiver gives NaN).
    pub altitude_missing: bool,
}

impl Default for GnssOptions {
    fn default() -> Self {
        GnssOptions {
            rate_hz: 1.0,
            horiz_noise_m: 2.0,
            vert_noise_m: 1.5,
            vert_bias_m: 4.0,
            vert_bias_tau_s: 600.0,
            dropouts_per_hour: 1.5,
            min_dropouts: 1,
            dropout_s: (40.0, 120.0),
            jumps: (1, 2),
            jump_m: (50.0, 300.0),
            altitude_missing: false,
        }
    }
}

/// Everything that defines one log.
#[derive(Clone, Debug, PartialEq)]
pub struct LogSpec {
    /// Customer id, e.g. "nordic-gravel".
    pub customer: String,
    /// Vehicle id.
    pub vehicle: String,
    /// Log id (unique).
    pub log_id: String,
    /// Log start, ns since the Unix epoch.
    pub start_unix_ns: u64,
    /// Which truck model.
    pub truck: TruckChoice,
    /// Random seed (route geometry, GNSS errors, frame timing, CVW estimation error).
    pub seed: u64,
    /// Missions in order.
    pub missions: Vec<MissionSpec>,
    /// GNSS model.
    pub gnss: GnssOptions,
    /// Which CAN messages to send.
    pub can_profile: CanProfile,
    /// Start latitude, deg WGS84.
    pub start_lat_deg: f64,
    /// Start longitude, deg WGS84.
    pub start_lon_deg: f64,
    /// Start altitude, m.
    pub start_alt_m: f64,
    /// Odometer at the log start, m (VDHR SPN 917).
    pub odometer_start_m: f64,
    /// Ambient temperature at the start altitude, C.
    pub ambient_temp_c: f64,
    /// Sea-level pressure, kPa.
    pub sea_level_pressure_kpa: f64,
}

pub use crate::oc::rawlog::{LogItem, MapEventKind};

/// Why a stop happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopCause {
    /// A stop of the VECTO cycle, mapped to a map event kind.
    Cycle(MapEventKind),
    /// A mission stop: loading (payload change > 0) or unloading.
    Mission {
        /// Payload change, kg.
        payload_change_kg: f64,
    },
}

/// A stop as it happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopTruth {
    /// Cause.
    pub cause: StopCause,
    /// Position, m from the mission start.
    pub s_m: f64,
    /// Position, m from the log start (route distance).
    pub log_dist_m: f64,
    /// Arrival, ns since the Unix epoch.
    pub arrive_ns: u64,
    /// Departure, ns.
    pub depart_ns: u64,
    /// Latitude, deg.
    pub lat_deg: f64,
    /// Longitude, deg.
    pub lon_deg: f64,
}

/// Truth of one mission.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionTruth {
    /// Cycle name.
    pub cycle: String,
    /// Segment of the cycle, m.
    pub from_m: f64,
    /// Segment end, m.
    pub to_m: f64,
    /// Mission start (warm-up idle starts), ns.
    pub start_ns: u64,
    /// Driving starts, ns.
    pub drive_start_ns: u64,
    /// Arrival at the segment end, ns.
    pub drive_end_ns: u64,
    /// Mission end (after the idle that follows), ns.
    pub end_ns: u64,
    /// Distance driven, m.
    pub distance_m: f64,
    /// Driving time (drive start to arrival, stops included), s.
    pub duration_s: f64,
    /// Route distance at the mission start, m from the log start.
    pub log_dist_start_m: f64,
    /// Payload at the start, kg.
    pub payload_start_kg: f64,
    /// True gross combination mass at the start, kg.
    pub gross_mass_start_kg: f64,
    /// Relative error of the CVW (SPN 1760) estimate the EBS reports for this mission.
    pub cvw_error_rel: f64,
    /// Fuel used while driving, L.
    pub fuel_l: f64,
    /// True grade profile: (m from the mission start, %), each holding to the next point.
    pub grade_profile: Vec<(f64, f64)>,
    /// Stops in order (cycle and mission stops).
    pub stops: Vec<StopTruth>,
}

/// A GNSS outage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssOutage {
    /// Start, ns.
    pub start_ns: u64,
    /// End, ns.
    pub end_ns: u64,
    /// True: the receiver sends nothing; false: it sends fixes with `valid = false` and NaN positions.
    pub silent: bool,
}

/// A multipath position jump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssJump {
    /// First affected fix, ns.
    pub start_ns: u64,
    /// Number of affected fixes.
    pub n_fixes: u32,
    /// Offset east, m.
    pub east_m: f64,
    /// Offset north, m.
    pub north_m: f64,
}

/// Truth of a generated log.
#[derive(Clone, Debug, PartialEq)]
pub struct LogTruth {
    /// Log id.
    pub log_id: String,
    /// Missions.
    pub missions: Vec<MissionTruth>,
    /// Route curvature (piecewise constant over route distance).
    pub curvature: Vec<CurvatureSegment>,
    /// Engine-on (key-on) intervals, ns.
    pub engine_on: Vec<(u64, u64)>,
    /// GNSS outages.
    pub gnss_outages: Vec<GnssOutage>,
    /// GNSS jumps.
    pub gnss_jumps: Vec<GnssJump>,
    /// Number of CAN frames emitted.
    pub can_frames: u64,
    /// Number of GNSS fixes emitted.
    pub gnss_fixes: u64,
    /// Number of map items emitted.
    pub map_items: u64,
    /// Route distance at the end, m.
    pub total_distance_m: f64,
}

/// Errors of the generator.
#[derive(Debug, thiserror::Error)]
pub enum GenError {
    /// The spec names a cycle the library does not hold.
    #[error("log {log_id}, mission {mission}: unknown cycle `{cycle}`; load it into the CycleLibrary")]
    UnknownCycle {
        /// Log id.
        log_id: String,
        /// Mission index.
        mission: usize,
        /// Cycle name.
        cycle: String,
    },
    /// The spec names a truck the library does not hold.
    #[error("log {log_id}: truck {truck:?} is not in the CycleLibrary")]
    UnknownTruck {
        /// Log id.
        log_id: String,
        /// Truck.
        truck: TruckChoice,
    },
    /// A spec value is out of range.
    #[error("log {log_id}: {msg}")]
    BadSpec {
        /// Log id.
        log_id: String,
        /// What is wrong.
        msg: String,
    },
    /// The simulation failed.
    #[error("log {log_id}, mission {mission}: {source}")]
    Sim {
        /// Log id.
        log_id: String,
        /// Mission index.
        mission: usize,
        /// Cause.
        source: SimError,
    },
    /// A library input could not be parsed.
    #[error("{file}: {source}")]
    Cycle {
        /// File.
        file: String,
        /// Cause.
        source: VectoError,
    },
    /// A truck input could not be parsed.
    #[error("{file}: {source}")]
    Truck {
        /// File.
        file: String,
        /// Cause.
        source: SimError,
    },
    /// A library file could not be read by the caller's reader.
    #[error("cannot read {file}: {msg}")]
    Read {
        /// File.
        file: String,
        /// Reader's message.
        msg: String,
    },
}
