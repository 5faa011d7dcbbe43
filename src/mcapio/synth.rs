//! A synthetic dOC file (`opcycle synth`): exactly the mission OC contract of [`super::contract`] (so
//! `classify`, `estimate road` and the simulator read it as an ingested mission), plus
//!
//! | topic | schema | one message per |
//! |---|---|---|
//! | `/synth/grid/<name>` | `std_msgs/msg/Float64MultiArray` (one value) | grid point (heading, wind components, roughness, ground type) |
//! | `/weather/<name>`, `/traffic/<road type>/density_veh_per_km`, `/mission/pto_power_kw` | same | sample of the series |
//!
//! the metadata record `opcycle.synth` (the sOC files, seed, dOC index, mirror flag, the absent
//! models, one per line) and, when the dOC carries traffic, the metadata record `opcycle.traffic`
//! ([`TRAFFIC_METADATA`]): the fundamental diagram of each traffic road type and the road-type codes
//! of the grid its density series applies on:
//!
//! | key | value |
//! |---|---|
//! | `diagram` | `greenshields` (v = v_f (1 - rho / rho_jam), thesis eq. 2.39) |
//! | `classes` | the road sOC's road-type class names in code order, comma-separated (`urban,rural,motorway`) |
//! | `road_types` | the traffic road types, comma-separated (the `<road type>` of the density topics) |
//! | `<road type>.free_flow_speed_kmph` | v_f, km/h |
//! | `<road type>.jam_density_veh_per_km` | rho_jam (the thesis' rho_c), veh/km/lane |
//! | `<road type>.road_type_codes` | the `road_type_code` values (class indices) it applies on, comma-separated |
//!
//! Numbers are written in Rust's shortest round-trip form, so they read back exactly.

use std::collections::BTreeMap;
use std::path::Path;

use super::contract::write_mission_with;
use super::{McapIoError, ros2};
use crate::oc::{DocSeries, DocTraffic, DocTrafficRoadType, MissionOc};

/// Metadata record name of the provenance.
pub const SYNTH_METADATA: &str = "opcycle.synth";

/// Metadata record name of the traffic model (see the module doc).
pub const TRAFFIC_METADATA: &str = "opcycle.traffic";

/// The `opcycle.traffic` record of `t`.
pub fn traffic_metadata(t: &DocTraffic) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("diagram".to_string(), t.diagram.clone());
    m.insert("classes".to_string(), t.classes.join(","));
    m.insert("road_types".to_string(), t.road_types.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(","));
    for r in &t.road_types {
        m.insert(format!("{}.free_flow_speed_kmph", r.name), r.free_flow_speed_kmph.to_string());
        m.insert(format!("{}.jam_density_veh_per_km", r.name), r.jam_density_veh_per_km.to_string());
        m.insert(format!("{}.road_type_codes", r.name), r.road_type_codes.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(","));
    }
    m
}

/// Parses an `opcycle.traffic` record; the error names the key.
pub fn parse_traffic_metadata(m: &BTreeMap<String, String>) -> Result<DocTraffic, String> {
    let get = |k: &str| m.get(k).ok_or_else(|| format!("{TRAFFIC_METADATA}: key {k} missing"));
    let list = |v: &str| -> Vec<String> { v.split(',').map(str::trim).filter(|x| !x.is_empty()).map(String::from).collect() };
    let num = |k: &str| -> Result<f64, String> {
        let v = get(k)?;
        v.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{TRAFFIC_METADATA}: {k} = {v:?} is not a finite number"))
    };
    let diagram = get("diagram")?.clone();
    let mut road_types = Vec::new();
    for name in list(get("road_types")?.as_str()) {
        let codes_key = format!("{name}.road_type_codes");
        let mut codes = Vec::new();
        for c in list(get(&codes_key)?.as_str()) {
            codes.push(c.parse::<u32>().map_err(|_| format!("{TRAFFIC_METADATA}: {codes_key}: {c:?} is not a road-type code"))?);
        }
        road_types.push(DocTrafficRoadType {
            free_flow_speed_kmph: num(&format!("{name}.free_flow_speed_kmph"))?,
            jam_density_veh_per_km: num(&format!("{name}.jam_density_veh_per_km"))?,
            road_type_codes: codes,
            name,
        });
    }
    Ok(DocTraffic { diagram, classes: list(m.get("classes").map_or("", |s| s.as_str())), road_types })
}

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
    traffic: Option<&DocTraffic>,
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
        if let Some(t) = traffic {
            out.metadata(TRAFFIC_METADATA, traffic_metadata(t))?;
        }
        out.metadata(SYNTH_METADATA, provenance)
    })
}

/// What a synthetic dOC carries beyond the mission OC contract: every `/weather/<name>`,
/// `/traffic/<road type>/density_veh_per_km` and `/mission/pto_power_kw` topic, by topic, as (log
/// times in ns, first value of each message), in log-time order; and the traffic model of the
/// `opcycle.traffic` record (None without one). An ingested mission has neither.
pub fn read_series(path: &Path) -> Result<DocSeries, McapIoError> {
    let mut out = DocSeries::default();
    let res = super::read::for_each(path, |item| -> Result<(), String> {
        match item {
            super::read::Item::Message(m)
                if m.topic.starts_with("/weather/") || m.topic.starts_with("/traffic/") || m.topic == "/mission/pto_power_kw" =>
            {
                let v = ros2::decode_f64_array(m.data).map_err(|e| format!("{}: {e}", m.topic))?;
                let e = out.topics.entry(m.topic.to_string()).or_default();
                e.0.push(m.log_time);
                e.1.push(v.first().copied().unwrap_or(f64::NAN));
            }
            super::read::Item::Metadata { name, map } if name == TRAFFIC_METADATA => {
                out.traffic = Some(parse_traffic_metadata(map)?);
            }
            _ => {}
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
    for (t, v) in out.topics.values_mut() {
        let mut idx: Vec<usize> = (0..t.len()).collect();
        idx.sort_by_key(|&i| t[i]);
        *t = idx.iter().map(|&i| t[i]).collect();
        *v = idx.iter().map(|&i| v[i]).collect();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traffic_metadata_round_trip_and_errors_name_the_key() {
        let t = DocTraffic {
            diagram: "greenshields".into(),
            classes: vec!["urban".into(), "rural".into(), "motorway".into()],
            road_types: vec![
                DocTrafficRoadType {
                    name: "mainline".into(),
                    free_flow_speed_kmph: 101.23456789012345,
                    jam_density_veh_per_km: 0.1 + 0.2,
                    road_type_codes: vec![2],
                },
                DocTrafficRoadType {
                    name: "arterial".into(),
                    free_flow_speed_kmph: 60.0,
                    jam_density_veh_per_km: 110.0,
                    road_type_codes: vec![0, 1],
                },
            ],
        };
        let m = traffic_metadata(&t);
        assert_eq!(m["mainline.road_type_codes"], "2");
        assert_eq!(m["arterial.road_type_codes"], "0,1");
        assert_eq!(parse_traffic_metadata(&m).unwrap(), t);
        let mut bad = m.clone();
        bad.insert("arterial.jam_density_veh_per_km".into(), "NaN".into());
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("arterial.jam_density_veh_per_km"));
        let mut bad = m.clone();
        bad.remove("mainline.free_flow_speed_kmph");
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("mainline.free_flow_speed_kmph missing"));
        let mut bad = m;
        bad.insert("mainline.road_type_codes".into(), "2,x".into());
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("mainline.road_type_codes"));
    }
}
