//! MCAP of the estimate stages: reading numeric fields of topics (station or detector series, or a
//! truck log's ambient signals), and the one sOC writer ([`write_soc`], every part: road, mission,
//! weather, traffic) with the one flattener of parameters into metadata rows ([`flatten_json`]).
//!
//! Output layout (see `docs/estimate-weather-traffic.md`):
//!
//! | topic | schema | Rerun shows |
//! |---|---|---|
//! | `/<part>/<variable>/observed` | `std_msgs/msg/Float64MultiArray` (one value) | Scalars |
//! | `/<part>/<variable>/deterministic` | same: the fitted sinusoids (eq. 2.27, 2.37) | Scalars |
//! | `/<part>/<variable>/residual` | same: observed - deterministic, or ARIMA innovations | Scalars |
//! | `/<part>/log` | `rcl_interfaces/msg/Log`: what was (not) fitted, warnings | TextLog |
//!
//! Metadata: `opcycle.soc.<part>` (every parameter, flattened `a.b.c = value`), `opcycle.soc.source`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::McapIoError;
use super::read::{self, Item, ReadError};
use super::ros2::{self, LogLevel};
use super::write::{OutMcap, OutOptions};

/// Why topic fields could not be read.
#[derive(Debug, thiserror::Error)]
pub enum FieldReadError {
    /// The MCAP file itself.
    #[error(transparent)]
    Mcap(#[from] McapIoError),
    /// A message could not be decoded.
    #[error("{path}: topic {topic} at log time {t_ns} ns: {detail}")]
    Decode {
        /// File.
        path: PathBuf,
        /// Topic.
        topic: String,
        /// Log time.
        t_ns: u64,
        /// What failed.
        detail: String,
    },
}

/// Field values read from a file.
pub struct FieldValues {
    /// Per requested (topic, field): (log time ns, value) in file order; NaN where the message
    /// lacks the field or holds null; infinity where it holds a non-number.
    pub values: Vec<Vec<(u64, f64)>>,
    /// Set when the file ended early (read up to its last complete chunk).
    pub truncated: Option<String>,
}

fn json_field(v: &serde_json::Value, path: &str) -> f64 {
    let mut cur = v;
    for key in path.split('.') {
        match cur.get(key) {
            Some(c) => cur = c,
            None => return f64::NAN,
        }
    }
    match cur {
        serde_json::Value::Null => f64::NAN,
        serde_json::Value::Number(n) => n.as_f64().unwrap_or(f64::INFINITY),
        _ => f64::INFINITY,
    }
}

/// Reads `(topic, field)` pairs: `field` is an element index for `std_msgs/msg/Float64MultiArray`
/// (CDR) topics, a dotted JSON path for `json` topics. Other encodings are a decode error.
pub fn read_fields(path: &Path, fields: &[(&str, &str)]) -> Result<FieldValues, FieldReadError> {
    let mut values: Vec<Vec<(u64, f64)>> = vec![Vec::new(); fields.len()];
    let res = read::for_each(path, |item| -> Result<(), FieldReadError> {
        let Item::Message(m) = item else { return Ok(()) };
        let wanted: Vec<usize> = (0..fields.len()).filter(|&k| fields[k].0 == m.topic).collect();
        if wanted.is_empty() {
            return Ok(());
        }
        let bad = |detail: String| FieldReadError::Decode { path: path.to_path_buf(), topic: m.topic.to_string(), t_ns: m.log_time, detail };
        if m.encoding == "json" {
            let v: serde_json::Value = serde_json::from_slice(m.data).map_err(|e| bad(format!("invalid JSON: {e}")))?;
            for k in wanted {
                values[k].push((m.log_time, json_field(&v, fields[k].1)));
            }
        } else if m.encoding == "cdr" && m.schema == ros2::FLOAT64_MULTI_ARRAY {
            let d = ros2::decode_f64_array(m.data).map_err(|e| bad(e.to_string()))?;
            for k in wanted {
                let i: usize = fields[k]
                    .1
                    .parse()
                    .map_err(|_| bad(format!("field `{}` must be an element index for {}", fields[k].1, ros2::FLOAT64_MULTI_ARRAY)))?;
                values[k].push((m.log_time, d.get(i).copied().unwrap_or(f64::NAN)));
            }
        } else {
            return Err(bad(format!(
                "schema `{}` with encoding `{}`: only {} (cdr) and json topics can be read",
                m.schema,
                m.encoding,
                ros2::FLOAT64_MULTI_ARRAY
            )));
        }
        Ok(())
    });
    match res {
        Ok(stats) => Ok(FieldValues { values, truncated: stats.truncated.map(|t| format!("{}: {t}", path.display())) }),
        Err(ReadError::Mcap(e)) => Err(e.into()),
        Err(ReadError::Callback(e)) => Err(e),
    }
}

/// One plotted series: `(log time ns, value)` points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScalarSeries {
    /// Topic.
    pub topic: String,
    /// Points (non-finite values are not written).
    pub points: Vec<(u64, f64)>,
}

/// One text-log line.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    /// Log time, ns.
    pub t_ns: u64,
    /// Level.
    pub level: LogLevel,
    /// Logger name (e.g. the model path).
    pub name: String,
    /// Text.
    pub text: String,
}

/// Everything an sOC MCAP file holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SocMcap {
    /// Metadata records `(name, key/value rows)`.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Plotted series.
    pub series: Vec<ScalarSeries>,
    /// Text logs `(topic, lines)`.
    pub logs: Vec<(String, Vec<LogLine>)>,
}

/// Writes `content` to `dest` atomically; messages of all topics are merged in log-time order.
pub fn write_soc(dest: &Path, content: &SocMcap) -> Result<PathBuf, McapIoError> {
    let mut out = OutMcap::create(dest, OutOptions::default())?;
    for (name, map) in &content.metadata {
        out.metadata(name, map.clone())?;
    }
    // (time, kind 0 = scalar / 1 = log, channel index, item index)
    let mut rows: Vec<(u64, u8, usize, usize)> = Vec::new();
    let mut scalar_ch = Vec::new();
    for (c, s) in content.series.iter().enumerate() {
        scalar_ch.push(out.ros2_channel(&s.topic, ros2::FLOAT64_MULTI_ARRAY)?);
        rows.extend(s.points.iter().enumerate().filter(|(_, p)| p.1.is_finite()).map(|(i, p)| (p.0, 0, c, i)));
    }
    let mut log_ch = Vec::new();
    for (c, (topic, lines)) in content.logs.iter().enumerate() {
        log_ch.push(out.ros2_channel(topic, ros2::LOG)?);
        rows.extend(lines.iter().enumerate().map(|(i, l)| (l.t_ns, 1, c, i)));
    }
    rows.sort_unstable();
    for (t, kind, c, i) in rows {
        if kind == 0 {
            out.write(scalar_ch[c], t, &ros2::encode_f64_array(&[content.series[c].points[i].1]))?;
        } else {
            let l = &content.logs[c].1[i];
            out.write(log_ch[c], t, &ros2::encode_log(t, l.level, &l.name, &l.text))?;
        }
    }
    out.finish()
}

/// A JSON scalar as a metadata value (strings unquoted, null as `none`).
pub fn scalar_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => "none".into(),
        other => other.to_string(),
    }
}

/// Flattens `v` into `prefix.key = value` rows; arrays of scalars (or of arrays of scalars) become one
/// compact JSON value, arrays of objects are indexed.
pub fn flatten_json(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    let key = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                flatten_json(&key(k), x, out);
            }
        }
        serde_json::Value::Array(a) if a.iter().any(serde_json::Value::is_object) => {
            for (i, x) in a.iter().enumerate() {
                flatten_json(&key(&i.to_string()), x, out);
            }
        }
        serde_json::Value::Array(_) => {
            out.insert(prefix.to_string(), v.to_string());
        }
        _ => {
            out.insert(prefix.to_string(), scalar_text(v));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flatten() {
        let v = serde_json::json!({"a": {"b": [1.5, {"c": "x"}], "s": [1, 2]}, "d": null, "e": true});
        let mut m = BTreeMap::new();
        flatten_json("", &v, &mut m);
        assert_eq!(m["a.b.0"], "1.5");
        assert_eq!(m["a.b.1.c"], "x");
        assert_eq!(m["a.s"], "[1,2]");
        assert_eq!(m["d"], "none");
        assert_eq!(m["e"], "true");
        assert_eq!(m.len(), 5);
        assert_eq!(json_field(&serde_json::json!({"w": {"t": 3}}), "w.t"), 3.0);
        assert!(json_field(&serde_json::json!({"w": null}), "w").is_nan());
        assert!(json_field(&serde_json::json!({"w": "x"}), "w").is_infinite());
    }
}
