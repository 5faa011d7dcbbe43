//! The stage contract: how one mission's operating cycle is laid out in MCAP.
//!
//! Written by `ingest`, read back by every later stage; documented in `docs/oc-mcap.md`.
//!
//! | topic | schema | one message per | Rerun shows |
//! |---|---|---|---|
//! | `/grid/<signal>` | `std_msgs/msg/Float64MultiArray` (one value) | grid point, log time = passing time | Scalars |
//! | `/time/<signal>` | `std_msgs/msg/Float64MultiArray` (one value) | time bin with data | Scalars |
//! | `/gnss/track` | `sensor_msgs/msg/NavSatFix` | cleaned fix | GeoPoints (map) |
//! | `/events` | `rcl_interfaces/msg/Log` | event (name = kind) | TextLog |
//! | `/ingest/log` | `rcl_interfaces/msg/Log` | warning | TextLog |
//!
//! Metadata records: `opcycle.mission` (summary), `opcycle.grid` (spacing, length, signals),
//! `opcycle.time` (step, start, length, signals), `opcycle.identity`.

use std::collections::BTreeMap;
use std::path::Path;

use super::read::{self, Item, ReadError};
use super::ros2::{self, LogLevel};
use super::write::{OutMcap, OutOptions};
use super::{IDENTITY_METADATA, McapIoError};
use crate::oc::{DistanceGrid, Event, EventKind, GridSignal, MissionId, MissionOc, MissionSummary, Signal, TimeSeries};

/// Metadata record name of the mission summary.
pub const MISSION_METADATA: &str = "opcycle.mission";
/// Metadata record name of the grid description.
pub const GRID_METADATA: &str = "opcycle.grid";
/// Metadata record name of the time-series description.
pub const TIME_METADATA: &str = "opcycle.time";
/// Topic of the events.
pub const EVENTS_TOPIC: &str = "/events";
/// Topic of the ingest warnings.
pub const LOG_TOPIC: &str = "/ingest/log";
/// Topic of the cleaned GNSS track.
pub const TRACK_TOPIC: &str = "/gnss/track";

fn f(v: f64) -> String {
    format!("{v}")
}

/// The human-and-machine-readable text of an event (`key=value` pairs after a sentence).
pub fn event_text(e: &Event) -> String {
    format!(
        "{} at {:.3} km, {:.0} s ({:.5}, {:.5}) | kind={} start_ns={} duration_s={} dist_m={} lat_deg={} lon_deg={}",
        e.kind.name().replace('_', " "),
        e.dist_m / 1000.0,
        e.duration_s,
        e.lat_deg,
        e.lon_deg,
        e.kind.name(),
        e.start_ns,
        f(e.duration_s),
        f(e.dist_m),
        f(e.lat_deg),
        f(e.lon_deg)
    )
}

/// Inverse of [`event_text`]: `None` when the text is not an opcycle event line.
pub fn parse_event(text: &str) -> Option<Event> {
    let (_, kv) = text.split_once(" | ")?;
    let mut m = BTreeMap::new();
    for pair in kv.split_whitespace() {
        let (k, v) = pair.split_once('=')?;
        m.insert(k, v);
    }
    Some(Event {
        kind: EventKind::from_name(m.get("kind")?)?,
        start_ns: m.get("start_ns")?.parse().ok()?,
        duration_s: m.get("duration_s")?.parse().ok()?,
        dist_m: m.get("dist_m")?.parse().ok()?,
        lat_deg: m.get("lat_deg")?.parse().ok()?,
        lon_deg: m.get("lon_deg")?.parse().ok()?,
    })
}

fn summary_map(s: &MissionSummary) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("customer".into(), s.id.customer.clone());
    m.insert("vehicle".into(), s.id.vehicle.clone());
    m.insert("log".into(), s.id.log.clone());
    m.insert("mission_index".into(), s.id.index.to_string());
    m.insert("start_ns".into(), s.start_ns.to_string());
    m.insert("end_ns".into(), s.end_ns.to_string());
    m.insert("duration_s".into(), f(s.duration_s()));
    m.insert("distance_m".into(), f(s.distance_m));
    m.insert("distance_wheel_m".into(), f(s.distance_wheel_m));
    m.insert("distance_odometer_m".into(), f(s.distance_odometer_m));
    m.insert("distance_gnss_m".into(), f(s.distance_gnss_m));
    m.insert("distance_source".into(), s.distance_source.clone());
    m.insert("moving_s".into(), f(s.moving_s));
    m.insert("road_stops".into(), s.road_stops.to_string());
    m.insert("mission_stops".into(), s.mission_stops.to_string());
    m.insert("grade_noise_var_pct2".into(), f(s.grade_noise_var_pct2));
    m.insert("end_reason".into(), s.end_reason.clone());
    m.insert("warnings".into(), s.warnings.join("\n"));
    // Only when present, so the outputs of logs without a VIN stay as they were.
    if let Some(v) = &s.vin {
        m.insert("vin".into(), v.clone());
    }
    m
}

/// The summary of a mission OC file (identity, distance, times) from its metadata alone, without
/// reading the messages (the summary section's metadata index where the file has one).
pub fn read_summary(path: &Path) -> Result<MissionSummary, ContractError> {
    let bad = |detail: String| ContractError::Contract { path: path.to_path_buf(), detail };
    let m = read::metadata_named(path, MISSION_METADATA)?.ok_or_else(|| bad(format!("no {MISSION_METADATA} metadata")))?;
    parse_summary(&m).ok_or_else(|| bad(format!("incomplete {MISSION_METADATA} metadata")))
}

fn parse_summary(m: &BTreeMap<String, String>) -> Option<MissionSummary> {
    let g = |k: &str| m.get(k).cloned();
    let n = |k: &str| m.get(k).and_then(|v| v.parse::<f64>().ok());
    Some(MissionSummary {
        id: MissionId { customer: g("customer")?, vehicle: g("vehicle")?, log: g("log")?, index: g("mission_index")?.parse().ok()? },
        start_ns: g("start_ns")?.parse().ok()?,
        end_ns: g("end_ns")?.parse().ok()?,
        distance_m: n("distance_m")?,
        distance_wheel_m: n("distance_wheel_m")?,
        distance_odometer_m: n("distance_odometer_m")?,
        distance_gnss_m: n("distance_gnss_m")?,
        distance_source: g("distance_source")?,
        moving_s: n("moving_s")?,
        road_stops: g("road_stops")?.parse().ok()?,
        mission_stops: g("mission_stops")?.parse().ok()?,
        grade_noise_var_pct2: n("grade_noise_var_pct2")?,
        end_reason: g("end_reason")?,
        warnings: g("warnings").map(|w| w.lines().map(str::to_string).collect()).unwrap_or_default(),
        vin: g("vin"),
    })
}

/// Writes one mission's OC as MCAP at `dest` (atomically).
pub fn write_mission(dest: &Path, oc: &MissionOc) -> Result<(), McapIoError> {
    write_mission_with(dest, oc, |_| Ok(()))
}

/// [`write_mission`], then `extra` adds further channels, messages or metadata before the file is finished
/// (used by `synth` for its weather, traffic and provenance records).
pub fn write_mission_with(dest: &Path, oc: &MissionOc, extra: impl FnOnce(&mut OutMcap) -> Result<(), McapIoError>) -> Result<(), McapIoError> {
    let mut out = OutMcap::create(dest, OutOptions::default())?;
    let s = &oc.summary;
    let mut ident = BTreeMap::new();
    ident.insert("customer".to_string(), s.id.customer.clone());
    ident.insert("vehicle".to_string(), s.id.vehicle.clone());
    ident.insert("log_id".to_string(), s.id.log.clone());
    out.metadata(IDENTITY_METADATA, ident)?;
    out.metadata(MISSION_METADATA, summary_map(s))?;
    let mut gm = BTreeMap::new();
    gm.insert("spacing_m".to_string(), f(oc.grid.spacing_m));
    gm.insert("len".to_string(), oc.grid.len().to_string());
    gm.insert("signals".to_string(), oc.grid.signals.iter().map(|(g, _)| g.name()).collect::<Vec<_>>().join(","));
    out.metadata(GRID_METADATA, gm)?;
    let mut tm = BTreeMap::new();
    tm.insert("step_s".to_string(), f(oc.time.step_s));
    tm.insert("len".to_string(), oc.time.t_ns.len().to_string());
    tm.insert("start_ns".to_string(), oc.time.t_ns.first().copied().unwrap_or(0).to_string());
    tm.insert("signals".to_string(), oc.time.signals.iter().map(|(g, _)| g.name()).collect::<Vec<_>>().join(","));
    out.metadata(TIME_METADATA, tm)?;

    // Grid signals: one channel each, one message per grid point.
    let mut grid_ch = Vec::new();
    for (g, _) in &oc.grid.signals {
        grid_ch.push(out.ros2_channel(&format!("/grid/{}", g.name()), ros2::FLOAT64_MULTI_ARRAY)?);
    }
    let dist_ch = out.ros2_channel("/grid/distance_m", ros2::FLOAT64_MULTI_ARRAY)?;
    let mut time_ch = Vec::new();
    for (sig, _) in &oc.time.signals {
        time_ch.push(out.ros2_channel(&format!("/time/{}", sig.name()), ros2::FLOAT64_MULTI_ARRAY)?);
    }
    let tdist_ch = out.ros2_channel("/time/distance_m", ros2::FLOAT64_MULTI_ARRAY)?;
    let track_ch = out.ros2_channel(TRACK_TOPIC, ros2::NAV_SAT_FIX)?;
    let ev_ch = out.ros2_channel(EVENTS_TOPIC, ros2::LOG)?;
    let log_ch = out.ros2_channel(LOG_TOPIC, ros2::LOG)?;

    // Merge everything in log-time order so the file reads well linearly.
    let mut rows: Vec<(u64, u8, usize)> = Vec::new();
    for i in 0..oc.grid.len() {
        rows.push((oc.grid.t_ns[i], 0, i));
    }
    for i in 0..oc.time.t_ns.len() {
        rows.push((oc.time.t_ns[i], 1, i));
    }
    for (i, fix) in oc.track.iter().enumerate() {
        rows.push((fix.t_ns, 2, i));
    }
    for (i, e) in oc.events.iter().enumerate() {
        rows.push((e.start_ns, 3, i));
    }
    rows.sort_by_key(|r| (r.0, r.1, r.2));
    for (t, kind, i) in rows {
        match kind {
            0 => {
                for (k, (_, v)) in oc.grid.signals.iter().enumerate() {
                    out.write(grid_ch[k], t, &ros2::encode_f64_array(&[v[i]]))?;
                }
                out.write(dist_ch, t, &ros2::encode_f64_array(&[oc.grid.dist_m(i)]))?;
            }
            1 => {
                for (k, (_, v)) in oc.time.signals.iter().enumerate() {
                    if v[i].is_finite() {
                        out.write(time_ch[k], t, &ros2::encode_f64_array(&[v[i]]))?;
                    }
                }
                out.write(tdist_ch, t, &ros2::encode_f64_array(&[oc.time.dist_m[i]]))?;
            }
            2 => out.write(track_ch, t, &ros2::encode_nav_sat_fix(&oc.track[i], "gnss"))?,
            _ => {
                let e = &oc.events[i];
                let level = match e.kind {
                    EventKind::GnssOutage | EventKind::GnssJump | EventKind::DataGap => LogLevel::Warn,
                    _ => LogLevel::Info,
                };
                out.write(ev_ch, t, &ros2::encode_log(t, level, e.kind.name(), &event_text(e)))?;
            }
        }
    }
    let t_end = s.end_ns;
    for w in &s.warnings {
        out.write(log_ch, t_end, &ros2::encode_log(t_end, LogLevel::Warn, "ingest", w))?;
    }
    extra(&mut out)?;
    out.finish()?;
    Ok(())
}

/// Why a mission file could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum ContractError {
    /// The MCAP itself is unreadable.
    #[error(transparent)]
    Mcap(#[from] McapIoError),
    /// The MCAP is fine but is not an opcycle mission file.
    #[error("{path}: not an opcycle mission file: {detail} (write it with `opcycle ingest`)")]
    Contract {
        /// The file.
        path: std::path::PathBuf,
        /// What is missing or inconsistent.
        detail: String,
    },
}

/// Reads a mission OC file written by [`write_mission`].
pub fn read_mission(path: &Path) -> Result<MissionOc, ContractError> {
    let bad = |detail: String| ContractError::Contract { path: path.to_path_buf(), detail };
    let mut summary = None;
    let mut grid_meta = None;
    let mut time_meta = None;
    let mut grid_vals: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut grid_t = Vec::new();
    let mut time_vals: BTreeMap<String, Vec<(u64, f64)>> = BTreeMap::new();
    let mut time_dist: Vec<(u64, f64)> = Vec::new();
    let mut events = Vec::new();
    let mut track = Vec::new();
    let res = read::for_each(path, |item| -> Result<(), String> {
        match item {
            Item::Metadata { name, map } => match name {
                MISSION_METADATA => summary = Some(map.clone()),
                GRID_METADATA => grid_meta = Some(map.clone()),
                TIME_METADATA => time_meta = Some(map.clone()),
                _ => {}
            },
            Item::Message(m) => {
                if let Some(name) = m.topic.strip_prefix("/grid/") {
                    let v = ros2::decode_f64_array(m.data).map_err(|e| format!("{}: {e}", m.topic))?;
                    let x = v.first().copied().unwrap_or(f64::NAN);
                    if name == "distance_m" {
                        grid_t.push(m.log_time);
                    } else {
                        grid_vals.entry(name.to_string()).or_default().push(x);
                    }
                } else if let Some(name) = m.topic.strip_prefix("/time/") {
                    let v = ros2::decode_f64_array(m.data).map_err(|e| format!("{}: {e}", m.topic))?;
                    let x = v.first().copied().unwrap_or(f64::NAN);
                    if name == "distance_m" {
                        time_dist.push((m.log_time, x));
                    } else {
                        time_vals.entry(name.to_string()).or_default().push((m.log_time, x));
                    }
                } else if m.topic == TRACK_TOPIC {
                    let mut fix = ros2::decode_nav_sat_fix(m.data).map_err(|e| format!("{}: {e}", m.topic))?;
                    fix.t_ns = m.log_time;
                    track.push(fix);
                } else if m.topic == EVENTS_TOPIC {
                    let l = ros2::decode_log(m.data).map_err(|e| format!("{}: {e}", m.topic))?;
                    events.push(parse_event(&l.msg).ok_or_else(|| format!("{}: unparseable event {:?}", m.topic, l.msg))?);
                }
            }
        }
        Ok(())
    });
    match res {
        Ok(stats) => {
            if let Some(t) = stats.truncated {
                return Err(bad(t));
            }
        }
        Err(ReadError::Mcap(e)) => return Err(e.into()),
        Err(ReadError::Callback(d)) => return Err(bad(d)),
    }
    let summary = parse_summary(&summary.ok_or_else(|| bad(format!("no {MISSION_METADATA} metadata")))?)
        .ok_or_else(|| bad(format!("incomplete {MISSION_METADATA} metadata")))?;
    let gm = grid_meta.ok_or_else(|| bad(format!("no {GRID_METADATA} metadata")))?;
    let spacing_m: f64 = gm.get("spacing_m").and_then(|v| v.parse().ok()).ok_or_else(|| bad("grid spacing missing".into()))?;
    let len: usize = gm.get("len").and_then(|v| v.parse().ok()).ok_or_else(|| bad("grid len missing".into()))?;
    if grid_t.len() != len {
        return Err(bad(format!("grid has {} points, metadata says {len}", grid_t.len())));
    }
    let mut grid = DistanceGrid { spacing_m, t_ns: grid_t, signals: Vec::new() };
    for name in gm.get("signals").map(|s| s.as_str()).unwrap_or("").split(',').filter(|s| !s.is_empty()) {
        let g = GridSignal::from_name(name).ok_or_else(|| bad(format!("unknown grid signal {name}")))?;
        let v = grid_vals.remove(name).unwrap_or_default();
        if v.len() != len {
            return Err(bad(format!("grid signal {name} has {} points, expected {len}", v.len())));
        }
        grid.signals.push((g, v));
    }
    let tm = time_meta.ok_or_else(|| bad(format!("no {TIME_METADATA} metadata")))?;
    let step_s: f64 = tm.get("step_s").and_then(|v| v.parse().ok()).ok_or_else(|| bad("time step missing".into()))?;
    let tlen = time_dist.len();
    let mut time =
        TimeSeries { step_s, t_ns: time_dist.iter().map(|x| x.0).collect(), dist_m: time_dist.iter().map(|x| x.1).collect(), signals: Vec::new() };
    let index: BTreeMap<u64, usize> = time.t_ns.iter().enumerate().map(|(i, &t)| (t, i)).collect();
    for name in tm.get("signals").map(|s| s.as_str()).unwrap_or("").split(',').filter(|s| !s.is_empty()) {
        let sig = Signal::from_name(name).ok_or_else(|| bad(format!("unknown time signal {name}")))?;
        let mut v = vec![f64::NAN; tlen];
        for (t, x) in time_vals.remove(name).unwrap_or_default() {
            let i = *index.get(&t).ok_or_else(|| bad(format!("/time/{name} sample at {t} ns is off the time base")))?;
            v[i] = x;
        }
        time.signals.push((sig, v));
    }
    Ok(MissionOc { summary, grid, time, events, track })
}
