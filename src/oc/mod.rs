//! Operating-cycle (OC) data model: the plain types every stage exchanges.
//!
//! This module knows nothing of MCAP, files, customers' folders or threads. It holds the
//! deterministic-operating-cycle (dOC) view of one mission (thesis section 2.4, Table 2.2):
//! road signals over a regular distance grid, the same signals over time, isolated events,
//! and the mission's identity and summary.

mod events;
pub mod hash;
mod mission;
pub mod rawlog;
mod series;
mod signal;
pub mod time;

pub use events::{Event, EventKind};
pub use mission::{DEFAULT_MISSION_STOP_MIN_S, MissionId, MissionSummary};
pub use series::{DistanceGrid, DocSeries, DocTraffic, DocTrafficRoadType, GridSignal, TimeSeries};
pub use signal::{CanFrame, GnssFix, Signal};

/// Everything ingest extracts for one mission: the dOC of a real mission.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionOc {
    /// Identity and summary.
    pub summary: MissionSummary,
    /// Road signals over distance.
    pub grid: DistanceGrid,
    /// Signals over time.
    pub time: TimeSeries,
    /// Events in time order.
    pub events: Vec<Event>,
    /// The cleaned GNSS track (rejected jumps removed).
    pub track: Vec<GnssFix>,
}
