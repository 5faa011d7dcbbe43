//! Everything an opcycle MCAP file holds, in one validating pass (for `opcycle view`, which reads
//! every kind of output): metadata records, `Float64MultiArray` topics, text logs, GNSS fixes and the
//! mission events. Other schemas are counted, not decoded.

use std::collections::BTreeMap;
use std::path::Path;

use super::McapIoError;
use super::contract::{EVENTS_TOPIC, parse_event};
use super::read::{self, Item, ReadError};
use super::ros2;
use crate::oc::{Event, GnssFix};

/// One text-log line.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpLog {
    /// Log time, ns.
    pub t_ns: u64,
    /// Level byte (10 debug, 20 info, 30 warn, 40 error).
    pub level: u8,
    /// Logger name.
    pub name: String,
    /// Text.
    pub text: String,
}

/// The contents of one file.
#[derive(Clone, Debug, Default)]
pub struct Dump {
    /// Metadata records by name (the last record of a name wins).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// `std_msgs/msg/Float64MultiArray` topics: `(log time ns, values)` in file order.
    pub series: BTreeMap<String, Vec<(u64, Vec<f64>)>>,
    /// `rcl_interfaces/msg/Log` topics.
    pub logs: BTreeMap<String, Vec<DumpLog>>,
    /// `sensor_msgs/msg/NavSatFix` topics (time = log time).
    pub fixes: BTreeMap<String, Vec<GnssFix>>,
    /// The mission events of [`EVENTS_TOPIC`], parsed (lines that do not parse stay in `logs` only).
    pub events: Vec<Event>,
    /// Messages of other schemas, not decoded.
    pub other_messages: u64,
    /// Set when the file ended early.
    pub truncated: Option<String>,
}

/// Reads every message and metadata record of `path`.
pub fn read_all(path: &Path) -> Result<Dump, McapIoError> {
    let mut d = Dump::default();
    let res = read::for_each(path, |item| -> Result<(), String> {
        match item {
            Item::Metadata { name, map } => {
                d.metadata.insert(name.to_string(), map.clone());
            }
            Item::Message(m) => {
                let at = |e: String| format!("{} at log time {} ns: {e}", m.topic, m.log_time);
                if m.encoding != "cdr" {
                    d.other_messages += 1;
                    return Ok(());
                }
                match m.schema {
                    ros2::FLOAT64_MULTI_ARRAY => {
                        let v = ros2::decode_f64_array(m.data).map_err(|e| at(e.to_string()))?;
                        d.series.entry(m.topic.to_string()).or_default().push((m.log_time, v));
                    }
                    ros2::LOG => {
                        let l = ros2::decode_log(m.data).map_err(|e| at(e.to_string()))?;
                        if m.topic == EVENTS_TOPIC
                            && let Some(e) = parse_event(&l.msg)
                        {
                            d.events.push(e);
                        }
                        d.logs.entry(m.topic.to_string()).or_default().push(DumpLog { t_ns: m.log_time, level: l.level, name: l.name, text: l.msg });
                    }
                    ros2::NAV_SAT_FIX => {
                        let mut f = ros2::decode_nav_sat_fix(m.data).map_err(|e| at(e.to_string()))?;
                        f.t_ns = m.log_time;
                        d.fixes.entry(m.topic.to_string()).or_default().push(f);
                    }
                    _ => d.other_messages += 1,
                }
            }
        }
        Ok(())
    });
    match res {
        Ok(stats) => {
            d.truncated = stats.truncated;
            Ok(d)
        }
        Err(ReadError::Mcap(e)) => Err(e),
        Err(ReadError::Callback(detail)) => Err(McapIoError::Corrupt { path: path.to_path_buf(), offset: 0, last_time_ns: None, detail }),
    }
}
