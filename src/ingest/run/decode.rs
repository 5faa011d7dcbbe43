//! Turns each MCAP message into canonical samples, choosing a decoder per channel once.
//!
//! Accepted inputs (documented in `docs/ingest.md`):
//! - raw CAN as `can_msgs/msg/Frame` (CDR): J1939 decoded natively (`j1939`), plus user DBC signals;
//! - GNSS as `sensor_msgs/msg/NavSatFix` (CDR) or `foxglove.LocationFix` (protobuf);
//! - decoded numeric fields on mapped topics (`json`, or `std_msgs/msg/Float64MultiArray`);
//! - map attributes and map events (JSON) on the configured topics.
//!
//! Topics with other schemas are ignored and listed in the report.

use std::collections::HashMap;

use crate::formats::can::dbc::DbcSignal;
use crate::formats::can::j1939::{self, SpnValue};
use crate::ingest::accumulate::{Collected, MapAttr, plausible, road_type_code};
use crate::ingest::config::{IngestConfig, unit_factor};
use crate::mcapio::read::Msg;
use crate::mcapio::{protobuf, ros2};
use crate::oc::{EventKind, GnssFix, Signal};

/// A DBC signal mapped to a canonical signal.
#[derive(Clone, Debug)]
pub struct DbcExtra {
    /// The DBC message's CAN id (29 bits; priority and source address are ignored).
    pub message_id: u32,
    /// The DBC signal definition.
    pub signal: DbcSignal,
    /// Canonical signal it provides.
    pub canonical: Signal,
    /// Factor to the canonical unit.
    pub scale: f64,
}

/// How one channel is decoded.
#[derive(Clone, Debug)]
enum Handler {
    Can,
    NavSatFix,
    LocationFix,
    JsonFields(Vec<(String, Signal, f64, f64)>),
    ArrayFields(Vec<(usize, Signal, f64, f64)>),
    MapAttributes,
    MapEvents,
    Ignore,
}

/// A channel that cannot be decoded as configured: a hard error for the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelError {
    /// Topic.
    pub topic: String,
    /// What is wrong.
    pub detail: String,
}

/// Per-file decoding state.
pub struct Decoder<'c> {
    cfg: &'c IngestConfig,
    /// Extra DBC signals by PGN.
    dbc: HashMap<u32, Vec<DbcExtra>>,
    /// Canonical signals that a DBC mapping replaces (the native decoder's are dropped).
    replaced: Vec<Signal>,
    handlers: HashMap<u16, Handler>,
    scratch: Vec<(Signal, SpnValue)>,
    step_ns: u64,
    back_bins: i64,
    max_gap_ns: u64,
    /// The accumulated result.
    pub out: Collected,
}

impl<'c> Decoder<'c> {
    /// A decoder for one file.
    pub fn new(cfg: &'c IngestConfig, dbc: &[DbcExtra]) -> Self {
        let step_ns = (cfg.time_step_s * 1e9).round().max(1.0) as u64;
        let mut by_pgn: HashMap<u32, Vec<DbcExtra>> = HashMap::new();
        let mut replaced = Vec::new();
        for d in dbc {
            // J1939 DBC ids carry priority and source address: key by PGN.
            let pgn = j1939::J1939Id::from_raw(d.message_id).pgn;
            by_pgn.entry(pgn).or_default().push(d.clone());
            replaced.push(d.canonical);
        }
        Decoder {
            cfg,
            dbc: by_pgn,
            replaced,
            handlers: HashMap::new(),
            scratch: Vec::with_capacity(8),
            step_ns,
            back_bins: ((cfg.backwards_tolerance_s * 1e9) as u64 / step_ns) as i64 + 1,
            max_gap_ns: (cfg.max_integration_gap_s * 1e9) as u64,
            out: Collected { step_ns, ..Default::default() },
        }
    }

    fn handler_for(&self, m: &Msg<'_>) -> Result<Handler, ChannelError> {
        let err = |detail: String| ChannelError { topic: m.topic.to_string(), detail };
        let json_fields: Vec<_> = self.cfg.decoded.iter().filter(|d| d.topic == m.topic).collect();
        if !json_fields.is_empty() {
            let conv = |d: &crate::ingest::config::DecodedMapping| {
                let sig = Signal::from_name(&d.signal).ok_or_else(|| err(format!("unknown signal {}", d.signal)))?;
                let (f, o) = unit_factor(&d.unit, sig).ok_or_else(|| err(format!("unit {} does not fit {}", d.unit, d.signal)))?;
                Ok::<_, ChannelError>((sig, f * d.scale, o * d.scale))
            };
            return if m.encoding == "json" {
                let mut v = Vec::new();
                for d in json_fields {
                    let (s, f, o) = conv(d)?;
                    v.push((d.field.clone(), s, f, o));
                }
                Ok(Handler::JsonFields(v))
            } else if m.encoding == "cdr" && m.schema == ros2::FLOAT64_MULTI_ARRAY {
                let mut v = Vec::new();
                for d in json_fields {
                    let (s, f, o) = conv(d)?;
                    let idx = d
                        .field
                        .parse::<usize>()
                        .map_err(|_| err(format!("field {:?} must be an element index for {}", d.field, ros2::FLOAT64_MULTI_ARRAY)))?;
                    v.push((idx, s, f, o));
                }
                Ok(Handler::ArrayFields(v))
            } else {
                Err(err(format!(
                    "the pipeline maps this topic, but its encoding {:?} / schema {:?} is not readable: use JSON or {}",
                    m.encoding,
                    m.schema,
                    ros2::FLOAT64_MULTI_ARRAY
                )))
            };
        }
        if m.topic == self.cfg.map_attributes_topic {
            return if m.encoding == "json" { Ok(Handler::MapAttributes) } else { Err(err("map attributes must be JSON".into())) };
        }
        if m.topic == self.cfg.map_events_topic {
            return if m.encoding == "json" { Ok(Handler::MapEvents) } else { Err(err("map events must be JSON".into())) };
        }
        Ok(match (m.encoding, m.schema) {
            ("cdr", ros2::CAN_FRAME) => Handler::Can,
            ("cdr", ros2::NAV_SAT_FIX) => Handler::NavSatFix,
            ("protobuf", protobuf::LOCATION_FIX) => Handler::LocationFix,
            _ => Handler::Ignore,
        })
    }

    /// Records the identity metadata record.
    pub fn metadata(&mut self, name: &str, map: &std::collections::BTreeMap<String, String>) {
        if name == crate::mcapio::IDENTITY_METADATA {
            self.out.identity = Some((map.get("customer").cloned(), map.get("vehicle").cloned(), map.get("log_id").cloned()));
        }
    }

    /// Decodes one message into the accumulators.
    pub fn message(&mut self, m: &Msg<'_>) -> Result<(), ChannelError> {
        let handler = match self.handlers.get(&m.channel_id) {
            Some(h) => h.clone(),
            None => {
                let h = self.handler_for(m)?;
                let st = self.out.topics.entry(m.topic.to_string()).or_default();
                st.schema = m.schema.to_string();
                st.ignored = matches!(h, Handler::Ignore);
                self.handlers.insert(m.channel_id, h.clone());
                h
            }
        };
        let t = m.log_time;
        let bin = (t / self.step_ns) as i64;
        // Counting per topic costs a map lookup; only on the slow paths and for the report.
        match handler {
            Handler::Can => {
                let frame = match ros2::decode_can_frame(m.data) {
                    Ok(f) if !f.is_rtr && !f.is_error => f.frame,
                    Ok(_) => return Ok(()),
                    Err(_) => {
                        self.bad(m.topic, t, |s| s.undecodable += 1);
                        return Ok(());
                    }
                };
                self.out.activity.push(bin, t, 1.0, i64::MAX);
                if !frame.extended {
                    return Ok(());
                }
                self.out.vehicle_id.push(&frame);
                let id = j1939::J1939Id::from_raw(frame.id);
                let data = &frame.data[..usize::from(frame.len.min(8))];
                self.scratch.clear();
                let mut scratch = std::mem::take(&mut self.scratch);
                j1939::decode_standard(id.pgn, data, &mut scratch);
                // Native values first; DBC values after them replace the native ones they map to.
                let native_len = scratch.len();
                if let Some(extras) = self.dbc.get(&id.pgn) {
                    for e in extras {
                        if let Some(v) = e.signal.decode(data) {
                            scratch.push((e.canonical, SpnValue::Value(v * e.scale)));
                        }
                    }
                }
                for (k, &(sig, val)) in scratch.iter().enumerate() {
                    if k < native_len && self.replaced.contains(&sig) {
                        continue;
                    }
                    match val {
                        SpnValue::Value(v) => self.sample(m.topic, sig, t, bin, v),
                        SpnValue::NotAvailable | SpnValue::Error => self.bad(m.topic, t, |s| s.not_available += 1),
                    }
                }
                self.scratch = scratch;
            }
            Handler::NavSatFix | Handler::LocationFix => {
                let fix = if matches!(handler, Handler::NavSatFix) {
                    ros2::decode_nav_sat_fix(m.data).map_err(|e| e.to_string())
                } else {
                    protobuf::decode_location_fix(m.data).map_err(|e| e.to_string())
                };
                match fix {
                    Ok(mut f) => {
                        f.t_ns = t;
                        self.fix(m.topic, f);
                    }
                    Err(_) => self.bad(m.topic, t, |s| s.undecodable += 1),
                }
            }
            Handler::JsonFields(fields) => {
                let Ok(v) = serde_json::from_slice::<serde_json::Value>(m.data) else {
                    self.bad(m.topic, t, |s| s.undecodable += 1);
                    return Ok(());
                };
                self.out.activity.push(bin, t, 1.0, i64::MAX);
                for (path, sig, f, o) in fields {
                    match json_path(&v, &path).and_then(|x| x.as_f64()) {
                        Some(x) => self.sample(m.topic, sig, t, bin, x * f + o),
                        None => self.bad(m.topic, t, |s| s.not_available += 1),
                    }
                }
            }
            Handler::ArrayFields(fields) => {
                let Ok(v) = ros2::decode_f64_array(m.data) else {
                    self.bad(m.topic, t, |s| s.undecodable += 1);
                    return Ok(());
                };
                self.out.activity.push(bin, t, 1.0, i64::MAX);
                for (idx, sig, f, o) in fields {
                    match v.get(idx) {
                        Some(&x) => self.sample(m.topic, sig, t, bin, x * f + o),
                        None => self.bad(m.topic, t, |s| s.not_available += 1),
                    }
                }
            }
            Handler::MapAttributes => {
                let Ok(v) = serde_json::from_slice::<serde_json::Value>(m.data) else {
                    self.bad(m.topic, t, |s| s.undecodable += 1);
                    return Ok(());
                };
                let limit = v.get("speed_limit_kmh").and_then(|x| x.as_f64()).map(|x| x / 3.6).unwrap_or(f64::NAN);
                let road = v.get("road_type").and_then(|x| x.as_str()).and_then(road_type_code).unwrap_or(f64::NAN);
                if limit.is_nan() && road.is_nan() {
                    self.bad(m.topic, t, |s| s.undecodable += 1);
                    return Ok(());
                }
                if limit.is_finite() && !plausible(Signal::SpeedLimitMps, limit) {
                    self.bad(m.topic, t, |s| s.out_of_range += 1);
                    return Ok(());
                }
                self.out.map_attrs.push(MapAttr { t_ns: t, speed_limit_mps: limit, road_type: road });
            }
            Handler::MapEvents => {
                let v = serde_json::from_slice::<serde_json::Value>(m.data).ok();
                let kind = v.as_ref().and_then(|v| v.get("kind")).and_then(|k| k.as_str()).and_then(|k| match k {
                    "stop_sign" => Some(EventKind::StopSign),
                    "traffic_light" => Some(EventKind::TrafficLight),
                    "give_way" => Some(EventKind::GiveWay),
                    "speed_bump" => Some(EventKind::SpeedBump),
                    _ => None,
                });
                match kind {
                    Some(k) => {
                        let num = |key: &str| v.as_ref().and_then(|v| v.get(key)).and_then(|x| x.as_f64()).unwrap_or(f64::NAN);
                        self.out.map_events.push((t, k, num("lat_deg"), num("lon_deg")));
                    }
                    None => self.bad(m.topic, t, |s| s.undecodable += 1),
                }
            }
            Handler::Ignore => {}
        }
        Ok(())
    }

    fn bad(&mut self, topic: &str, t: u64, f: impl FnOnce(&mut crate::ingest::accumulate::TopicStats)) {
        if let Some(s) = self.out.topics.get_mut(topic) {
            f(s);
            s.problem(t);
        }
    }

    fn sample(&mut self, topic: &str, sig: Signal, t: u64, bin: i64, v: f64) {
        if !plausible(sig, v) {
            self.bad(topic, t, |s| s.out_of_range += 1);
            return;
        }
        let acc = self.out.signals.entry(sig).or_default();
        if !acc.push(bin, t, v, self.back_bins) {
            self.bad(topic, t, |s| s.backwards += 1);
            return;
        }
        if sig == Signal::WheelSpeedMps {
            self.out.wheel.push(t, bin, v, self.max_gap_ns);
        }
    }

    fn fix(&mut self, topic: &str, f: GnssFix) {
        if let Some(last) = self.out.fixes.last() {
            let tol = (self.cfg.backwards_tolerance_s * 1e9) as u64;
            if f.t_ns + tol < last.t_ns {
                self.bad(topic, f.t_ns, |s| s.backwards += 1);
                return;
            }
        }
        let valid_pos = f.lat_deg.is_finite() && f.lon_deg.is_finite() && f.lat_deg.abs() <= 90.0 && f.lon_deg.abs() <= 180.0;
        if f.valid && !valid_pos {
            self.bad(topic, f.t_ns, |s| s.out_of_range += 1);
            return;
        }
        let mut f = f;
        if f.alt_m.is_finite() && !plausible(Signal::AltitudeM, f.alt_m) {
            self.bad(topic, f.t_ns, |s| s.out_of_range += 1);
            f.alt_m = f64::NAN;
        }
        // Keep fixes sorted (small reorderings within the tolerance).
        let pos = self.out.fixes.partition_point(|g| g.t_ns <= f.t_ns);
        self.out.fixes.insert(pos, f);
    }
}

fn json_path<'v>(v: &'v serde_json::Value, path: &str) -> Option<&'v serde_json::Value> {
    path.split('.').try_fold(v, |acc, key| acc.get(key))
}
