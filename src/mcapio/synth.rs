//! A synthetic dOC file (`opcycle synth`): exactly the mission OC contract of [`super::contract`] (so
//! `classify`, `estimate road` and the simulator read it as an ingested mission), plus
//!
//! | topic | schema | one message per |
//! |---|---|---|
//! | `/synth/grid/<name>` | `std_msgs/msg/Float64MultiArray` (one value) | grid point (heading, wind components, roughness, ground type) |
//! | `/weather/<name>`, `/traffic/<road type>/density_veh_per_km`, `/mission/pto_power_kw` | same | sample of the series |
//!
//! and the metadata record `opcycle.synth` (the sOC files, seed, dOC index, mirror flag, the absent
//! models, one per line).

use std::collections::BTreeMap;
use std::path::Path;

use super::contract::write_mission_with;
use super::{McapIoError, ros2};
use crate::oc::MissionOc;

/// Metadata record name of the provenance.
pub const SYNTH_METADATA: &str = "opcycle.synth";

/// A series over time for [`write_doc`].
pub struct Series<'a> {
    /// Topic.
    pub topic: &'a str,
    /// Times, ns.
    pub t_ns: &'a [u64],
    /// Values (as long as `t_ns`).
    pub values: &'a [f64],
}

/// Writes one synthetic dOC at `dest` (atomically).
pub fn write_doc(
    dest: &Path,
    oc: &MissionOc,
    grid_extra: &[(String, Vec<f64>)],
    series: &[Series<'_>],
    provenance: BTreeMap<String, String>,
) -> Result<(), McapIoError> {
    write_mission_with(dest, oc, |out| {
        let t = &oc.grid.t_ns;
        for (name, v) in grid_extra {
            let ch = out.ros2_channel(&format!("/synth/grid/{name}"), ros2::FLOAT64_MULTI_ARRAY)?;
            for (k, x) in v.iter().enumerate().take(t.len()) {
                out.write(ch, t[k], &ros2::encode_f64_array(&[*x]))?;
            }
        }
        for s in series {
            let ch = out.ros2_channel(s.topic, ros2::FLOAT64_MULTI_ARRAY)?;
            for (tk, x) in s.t_ns.iter().zip(s.values) {
                out.write(ch, *tk, &ros2::encode_f64_array(&[*x]))?;
            }
        }
        out.metadata(SYNTH_METADATA, provenance)
    })
}

/// The series over time a synthetic dOC carries beyond the mission OC contract: every
/// `/weather/<name>`, `/traffic/<road type>/density_veh_per_km` and `/mission/pto_power_kw` topic,
/// by topic, as (log times in ns, first value of each message), in log-time order. An ingested
/// mission has none (an empty map).
pub fn read_series(path: &Path) -> Result<crate::oc::DocSeries, McapIoError> {
    let mut out = crate::oc::DocSeries::new();
    let res = super::read::for_each(path, |item| -> Result<(), String> {
        if let super::read::Item::Message(m) = item
            && (m.topic.starts_with("/weather/") || m.topic.starts_with("/traffic/") || m.topic == "/mission/pto_power_kw")
        {
            let v = ros2::decode_f64_array(m.data).map_err(|e| format!("{}: {e}", m.topic))?;
            let e = out.entry(m.topic.to_string()).or_default();
            e.0.push(m.log_time);
            e.1.push(v.first().copied().unwrap_or(f64::NAN));
        }
        Ok(())
    });
    match res {
        Ok(_) => {}
        Err(super::read::ReadError::Mcap(e)) => return Err(e),
        Err(super::read::ReadError::Callback(d)) => {
            return Err(McapIoError::Io { path: path.to_path_buf(), source: std::io::Error::new(std::io::ErrorKind::InvalidData, d) });
        }
    }
    for (t, v) in out.values_mut() {
        let mut idx: Vec<usize> = (0..t.len()).collect();
        idx.sort_by_key(|&i| t[i]);
        *t = idx.iter().map(|&i| t[i]).collect();
        *v = idx.iter().map(|&i| v[i]).collect();
    }
    Ok(out)
}
