//! MCAP layout of the bird's-eye view (written by `opcycle classify`; see docs/classify.md).
//!
//! Per mission, `<log>.m<k>.bev.mcap` beside the mission's `.oc.mcap`:
//!
//! | topic | schema | messages | Rerun shows |
//! |---|---|---|---|
//! | `/bev/log` | `rcl_interfaces/msg/Log` | one line: class, metrics, bins | TextLog |
//! | `/bev/<metric>` | `std_msgs/msg/Float64MultiArray` (one value) | one, at the mission start | Scalars |
//!
//! Metadata: `opcycle.identity`, `opcycle.bev` (the mission record, the same columns as `missions.csv`).
//!
//! Per customer, `mission-matrix.mcap`, every message at one real time, the matrix's "as of" time
//! (the end of the customer's last mission; no cell index or parameter is ever encoded as a time):
//! `/matrix/count/<class>` (one message holding every cell of the class, distance-major:
//! `distance_bin * n_duration + duration_bin`), `/matrix/total/<class>` (one message), `/matrix/log`
//! (TextLog: one line per cell with its labels and counts, the mode cells, the reference missions);
//! metadata `opcycle.identity`, `opcycle.matrix` (labels, `cell_order`, `as_of_ns`, and the mode cells
//! and references as `CLASS<TAB>distance_bin<TAB>duration_bin<TAB>text` rows: `mode_cells`,
//! `overall_mode`, `references`). `opcycle view` draws it as bar charts.

use std::collections::BTreeMap;
use std::path::Path;

use crate::classify::record::Record;
use crate::classify::{GtaClass, MissionMatrix};
use crate::mcapio::read::{self, Item, ReadError};
use crate::mcapio::ros2::{self, LogLevel};
use crate::mcapio::write::{OutMcap, OutOptions};
use crate::mcapio::{IDENTITY_METADATA, McapIoError};
use crate::oc::MissionId;

/// Metadata record name of a mission's bird's-eye view.
pub const BEV_METADATA: &str = "opcycle.bev";
/// Metadata record name of a customer's matrix.
pub const MATRIX_METADATA: &str = "opcycle.matrix";
/// Text-log topic of a mission's bird's-eye view.
pub const BEV_LOG_TOPIC: &str = "/bev/log";
/// Text-log topic of a customer's matrix.
pub const MATRIX_LOG_TOPIC: &str = "/matrix/log";
/// Record columns written as `/bev/<column>` Scalars (when finite).
pub const BEV_SCALARS: [&str; 10] = [
    "topography_variance_pct2",
    "topography_variance_raw_pct2",
    "grade_noise_var_pct2",
    "hill_length_m",
    "distance_km",
    "duration_h",
    "stops_per_km",
    "moving_speed_kmh",
    "gcw_p95_kg",
    "class_index",
];

/// Topic-safe class name: `flat`, `p_flat`, `hilly`, `v_hilly`.
pub fn class_slug(c: GtaClass) -> String {
    c.name().to_ascii_lowercase().replace('-', "_")
}

fn options() -> OutOptions {
    OutOptions { zstd: true, message_indexes: true, zstd_level: 3 }
}

/// Writes one mission's bird's-eye view. `record` is the mission row; `class_index` (0 FLAT .. 3 V-HILLY)
/// is added as a Scalar when the mission has a class; `line` is the TextLog line.
pub fn write_mission_bev(
    dest: &Path,
    id: &MissionId,
    start_ns: u64,
    record: &Record,
    class: Option<GtaClass>,
    line: &str,
) -> Result<(), McapIoError> {
    let mut out = OutMcap::create(dest, options())?;
    let mut ident = BTreeMap::new();
    ident.insert("customer".to_string(), id.customer.clone());
    ident.insert("vehicle".to_string(), id.vehicle.clone());
    ident.insert("log_id".to_string(), id.log.clone());
    out.metadata(IDENTITY_METADATA, ident)?;
    out.metadata(BEV_METADATA, record.iter().map(|(k, v)| (k.clone(), v.to_string())).collect())?;
    let log = out.ros2_channel(BEV_LOG_TOPIC, ros2::LOG)?;
    let level = if class.is_some() { LogLevel::Info } else { LogLevel::Warn };
    out.write(log, start_ns, &ros2::encode_log(start_ns, level, "classify", line))?;
    for name in BEV_SCALARS {
        let v = if name == "class_index" {
            class.map_or(f64::NAN, |c| c.index() as f64)
        } else {
            record
                .iter()
                .find(|(k, _)| k == name)
                .and_then(|(_, v)| match v {
                    crate::classify::record::Value::Num(x) => Some(*x),
                    crate::classify::record::Value::Int(i) => Some(*i as f64),
                    crate::classify::record::Value::Text(_) => None,
                })
                .unwrap_or(f64::NAN)
        };
        if v.is_finite() {
            let ch = out.ros2_channel(&format!("/bev/{name}"), ros2::FLOAT64_MULTI_ARRAY)?;
            out.write(ch, start_ns, &ros2::encode_f64_array(&[v]))?;
        }
    }
    out.finish()?;
    Ok(())
}

/// Writes a customer's matrix at log time `as_of_ns`; `lines` go to the text log after the cells
/// (mode cells, references).
pub fn write_matrix(dest: &Path, m: &MissionMatrix, meta: BTreeMap<String, String>, lines: &[String], as_of_ns: u64) -> Result<(), McapIoError> {
    let mut out = OutMcap::create(dest, options())?;
    let mut ident = BTreeMap::new();
    ident.insert("customer".to_string(), m.customer.clone());
    out.metadata(IDENTITY_METADATA, ident)?;
    out.metadata(MATRIX_METADATA, meta)?;
    let nt = m.duration_labels.len();
    let t = as_of_ns;
    let log = out.ros2_channel(MATRIX_LOG_TOPIC, ros2::LOG)?;
    for (d, dl) in m.distance_labels.iter().enumerate() {
        for (k, tl) in m.duration_labels.iter().enumerate() {
            let counts: Vec<String> = GtaClass::ALL.iter().map(|c| format!("{} {}", c.name(), m.count(*c, d, k))).collect();
            let text = format!("cell {}: {dl}, {tl}: {}", d * nt + k, counts.join(", "));
            out.write(log, t, &ros2::encode_log(t, LogLevel::Info, "matrix", &text))?;
        }
    }
    for l in lines {
        out.write(log, t, &ros2::encode_log(t, LogLevel::Info, "matrix", l))?;
    }
    for c in GtaClass::ALL {
        let ch = out.ros2_channel(&format!("/matrix/count/{}", class_slug(c)), ros2::FLOAT64_MULTI_ARRAY)?;
        let mut cells = Vec::with_capacity(m.distance_labels.len() * nt);
        for d in 0..m.distance_labels.len() {
            for k in 0..nt {
                cells.push(m.count(c, d, k) as f64);
            }
        }
        let total: f64 = cells.iter().sum();
        out.write(ch, t, &ros2::encode_f64_array(&cells))?;
        let ch = out.ros2_channel(&format!("/matrix/total/{}", class_slug(c)), ros2::FLOAT64_MULTI_ARRAY)?;
        out.write(ch, t, &ros2::encode_f64_array(&[total]))?;
    }
    out.finish()?;
    Ok(())
}

/// Metadata records by name.
pub type MetadataRecords = BTreeMap<String, BTreeMap<String, String>>;

/// Reads the metadata records and text-log lines of a bird's-eye-view or matrix file (for checks).
pub fn read_summary(path: &Path) -> Result<(MetadataRecords, Vec<String>), McapIoError> {
    let mut meta = BTreeMap::new();
    let mut lines = Vec::new();
    let res = read::for_each(path, |item| -> Result<(), String> {
        match item {
            Item::Metadata { name, map } => {
                meta.insert(name.to_string(), map.clone());
            }
            Item::Message(m) if m.topic == BEV_LOG_TOPIC || m.topic == MATRIX_LOG_TOPIC => {
                lines.push(ros2::decode_log(m.data).map_err(|e| e.to_string())?.msg);
            }
            Item::Message(_) => {}
        }
        Ok(())
    });
    match res {
        Ok(_) => Ok((meta, lines)),
        Err(ReadError::Mcap(e)) => Err(e),
        Err(ReadError::Callback(d)) => Err(McapIoError::Corrupt { path: path.to_path_buf(), offset: 0, last_time_ns: None, detail: d }),
    }
}
