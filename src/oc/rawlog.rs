//! The items of a raw truck log as a logger records them (CAN frames, GNSS fixes, map attributes
//! and events): what the sample generator produces and `mcapio::rawlog` writes.

use super::{CanFrame, GnssFix};

/// Kind of a map event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MapEventKind {
    /// Stop sign.
    StopSign,
    /// Traffic light.
    TrafficLight,
    /// Give-way (yield) sign.
    GiveWay,
    /// Speed bump.
    SpeedBump,
}

impl MapEventKind {
    /// Stable snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            MapEventKind::StopSign => "stop_sign",
            MapEventKind::TrafficLight => "traffic_light",
            MapEventKind::GiveWay => "give_way",
            MapEventKind::SpeedBump => "speed_bump",
        }
    }
}

/// One item of a generated log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LogItem {
    /// A J1939 CAN frame.
    Can(CanFrame),
    /// A GNSS fix.
    Gnss(GnssFix),
    /// Map attributes, sent when they change (and at every key-on).
    MapAttr {
        /// Time, ns since the Unix epoch.
        t_ns: u64,
        /// Legal speed limit, km/h.
        speed_limit_kmh: f64,
        /// "urban", "rural" or "motorway".
        road_type: &'static str,
    },
    /// A map event, sent when the truck reaches it.
    MapEvent {
        /// Time, ns since the Unix epoch.
        t_ns: u64,
        /// Kind.
        kind: MapEventKind,
        /// Latitude, deg.
        lat_deg: f64,
        /// Longitude, deg.
        lon_deg: f64,
    },
}

impl LogItem {
    /// Time of the item, ns since the Unix epoch.
    pub fn t_ns(&self) -> u64 {
        match self {
            LogItem::Can(f) => f.t_ns,
            LogItem::Gnss(g) => g.t_ns,
            LogItem::MapAttr { t_ns, .. } | LogItem::MapEvent { t_ns, .. } => *t_ns,
        }
    }
}
