//! Writes generated raw truck logs (`oc::rawlog::LogItem`, made by the sample generator) as MCAP in the form ingest accepts:
//! CAN on `/can0/frames` (`can_msgs/msg/Frame`), GNSS on `/gnss/fix` (`sensor_msgs/msg/NavSatFix`)
//! or `/gnss/location` (protobuf `foxglove.LocationFix`), map attributes on `/map/attributes` and
//! map events on `/map/events` (JSON), the identity as `opcycle.identity` metadata.

use std::collections::BTreeMap;
use std::path::Path;

use super::write::{OutMcap, OutOptions};
use super::{IDENTITY_METADATA, McapIoError, protobuf, ros2};
use crate::oc::rawlog::LogItem;

/// How the logger encodes GNSS.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GnssEncoding {
    /// ROS 2 `sensor_msgs/msg/NavSatFix`.
    NavSatFix,
    /// Protobuf `foxglove.LocationFix`.
    LocationFix,
}

const MAP_ATTR_SCHEMA: &str = r#"{"type":"object","properties":{"speed_limit_kmh":{"type":"number"},"road_type":{"type":"string"}}}"#;
const MAP_EVENT_SCHEMA: &str = r#"{"type":"object","properties":{"kind":{"type":"string"},"lat_deg":{"type":"number"},"lon_deg":{"type":"number"}}}"#;

/// A raw log being written.
pub struct RawLogWriter {
    out: OutMcap,
    can: u16,
    gnss: u16,
    gnss_enc: GnssEncoding,
    attrs: u16,
    events: u16,
}

impl RawLogWriter {
    /// Starts a raw log at `dest` with its identity.
    pub fn create(dest: &Path, customer: &str, vehicle: &str, log_id: &str, gnss_enc: GnssEncoding) -> Result<Self, McapIoError> {
        // Raw logs are large and read linearly: no message indexes (16 bytes a message).
        let mut out = OutMcap::create(dest, OutOptions { zstd: true, message_indexes: false, zstd_level: 19 })?;
        let mut m = BTreeMap::new();
        m.insert("customer".to_string(), customer.to_string());
        m.insert("vehicle".to_string(), vehicle.to_string());
        m.insert("log_id".to_string(), log_id.to_string());
        out.metadata(IDENTITY_METADATA, m)?;
        let can = out.ros2_channel("/can0/frames", ros2::CAN_FRAME)?;
        let gnss = match gnss_enc {
            GnssEncoding::NavSatFix => out.ros2_channel("/gnss/fix", ros2::NAV_SAT_FIX)?,
            GnssEncoding::LocationFix => out.location_fix_channel("/gnss/location")?,
        };
        let attrs = out.json_channel("/map/attributes", "opcycle.MapAttributes", MAP_ATTR_SCHEMA)?;
        let events = out.json_channel("/map/events", "opcycle.MapEvent", MAP_EVENT_SCHEMA)?;
        Ok(RawLogWriter { out, can, gnss, gnss_enc, attrs, events })
    }

    /// Writes one item.
    pub fn item(&mut self, item: &LogItem) -> Result<(), McapIoError> {
        match item {
            LogItem::Can(f) => self.out.write(self.can, f.t_ns, &ros2::encode_can_frame(f)),
            LogItem::Gnss(g) => {
                let data = match self.gnss_enc {
                    GnssEncoding::NavSatFix => ros2::encode_nav_sat_fix(g, "gnss"),
                    GnssEncoding::LocationFix => protobuf::encode_location_fix(g, "gnss"),
                };
                self.out.write(self.gnss, g.t_ns, &data)
            }
            LogItem::MapAttr { t_ns, speed_limit_kmh, road_type } => {
                let v = serde_json::json!({ "speed_limit_kmh": speed_limit_kmh, "road_type": road_type });
                self.out.write(self.attrs, *t_ns, v.to_string().as_bytes())
            }
            LogItem::MapEvent { t_ns, kind, lat_deg, lon_deg } => {
                let v = serde_json::json!({ "kind": kind.name(), "lat_deg": lat_deg, "lon_deg": lon_deg });
                self.out.write(self.events, *t_ns, v.to_string().as_bytes())
            }
        }
    }

    /// Finishes the file.
    pub fn finish(self) -> Result<(), McapIoError> {
        self.out.finish().map(|_| ())
    }
}
