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
//! ([`TRAFFIC_METADATA`]), format 2 ([`TRAFFIC_METADATA_FORMAT`]): the fundamental diagram of each
//! traffic road type (and posted speed limit), and the road-type codes of the grid its density series
//! applies on:
//!
//! | key | value |
//! |---|---|
//! | `format` | `opcycle.traffic/2` |
//! | `classes` | the road sOC's road-type class names in code order, comma-separated (`urban,rural,motorway`) |
//! | `road_types` | the density series' names, comma-separated (the `<name>` of `/traffic/<name>/density_veh_per_km`) |
//! | `<name>.road_type` | the traffic sOC's road type it comes from |
//! | `<name>.diagram` | `greenshields`, `greenberg`, `underwood` or `triangular` |
//! | `<name>.<parameter>` | each parameter of the diagram, named with its unit (`free_flow_speed_kmph`, `jam_density_veh_per_km`, `capacity_speed_kmph`, `max_speed_kmph`, `critical_density_veh_per_km`, `wave_speed_kmph`) |
//! | `<name>.speed_limit_kmph` | the posted speed limit the density model belongs to (absent: the road type's model, any limit) |
//! | `<name>.road_type_codes` | the `road_type_code` values (class indices) it applies on, comma-separated |
//!
//! Format 1 (no `format` key, written before the diagram choice) is read too: one `diagram` key
//! (`greenshields`) and per road type `free_flow_speed_kmph` and `jam_density_veh_per_km`.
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

/// The `format` value of the `opcycle.traffic` record written.
pub const TRAFFIC_METADATA_FORMAT: &str = "opcycle.traffic/2";

/// Keys of a road type that are not diagram parameters.
const NOT_PARAMS: [&str; 4] = ["road_type", "diagram", "speed_limit_kmph", "road_type_codes"];

/// The `opcycle.traffic` record of `t`.
pub fn traffic_metadata(t: &DocTraffic) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("format".to_string(), TRAFFIC_METADATA_FORMAT.to_string());
    m.insert("classes".to_string(), t.classes.join(","));
    m.insert("road_types".to_string(), t.road_types.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(","));
    for r in &t.road_types {
        m.insert(format!("{}.road_type", r.name), r.road_type.clone());
        m.insert(format!("{}.diagram", r.name), r.diagram.clone());
        for (k, v) in &r.params {
            m.insert(format!("{}.{k}", r.name), v.to_string());
        }
        if let Some(l) = r.speed_limit_kmph {
            m.insert(format!("{}.speed_limit_kmph", r.name), l.to_string());
        }
        m.insert(format!("{}.road_type_codes", r.name), r.road_type_codes.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(","));
    }
    m
}

/// Parses an `opcycle.traffic` record (format 2, or format 1 without a `format` key); the error names
/// the key. Parameter names are not checked here (the simulator knows the diagrams).
pub fn parse_traffic_metadata(m: &BTreeMap<String, String>) -> Result<DocTraffic, String> {
    let get = |k: &str| m.get(k).ok_or_else(|| format!("{TRAFFIC_METADATA}: key {k} missing"));
    let list = |v: &str| -> Vec<String> { v.split(',').map(str::trim).filter(|x| !x.is_empty()).map(String::from).collect() };
    let num = |k: &str| -> Result<f64, String> {
        let v = get(k)?;
        v.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{TRAFFIC_METADATA}: {k} = {v:?} is not a finite number"))
    };
    let v1 = match m.get("format").map(|s| s.as_str()) {
        None => true,
        Some(TRAFFIC_METADATA_FORMAT) => false,
        Some(f) => {
            return Err(format!(
                "{TRAFFIC_METADATA}: format {f:?} is not read by this opcycle ({TRAFFIC_METADATA_FORMAT}, or format 1 without the key)"
            ));
        }
    };
    let mut road_types = Vec::new();
    for name in list(get("road_types")?.as_str()) {
        let codes_key = format!("{name}.road_type_codes");
        let mut codes = Vec::new();
        for c in list(get(&codes_key)?.as_str()) {
            codes.push(c.parse::<u32>().map_err(|_| format!("{TRAFFIC_METADATA}: {codes_key}: {c:?} is not a road-type code"))?);
        }
        let r = if v1 {
            DocTrafficRoadType {
                road_type: name.clone(),
                diagram: get("diagram")?.clone(),
                params: vec![
                    ("free_flow_speed_kmph".into(), num(&format!("{name}.free_flow_speed_kmph"))?),
                    ("jam_density_veh_per_km".into(), num(&format!("{name}.jam_density_veh_per_km"))?),
                ],
                speed_limit_kmph: None,
                road_type_codes: codes,
                name,
            }
        } else {
            let prefix = format!("{name}.");
            let mut params = Vec::new();
            for k in m.keys() {
                if let Some(p) = k.strip_prefix(&prefix)
                    && !NOT_PARAMS.contains(&p)
                {
                    params.push((p.to_string(), num(k)?));
                }
            }
            let lim_key = format!("{name}.speed_limit_kmph");
            DocTrafficRoadType {
                road_type: get(&format!("{name}.road_type"))?.clone(),
                diagram: get(&format!("{name}.diagram"))?.clone(),
                params,
                speed_limit_kmph: if m.contains_key(&lim_key) { Some(num(&lim_key)?) } else { None },
                road_type_codes: codes,
                name,
            }
        };
        road_types.push(r);
    }
    Ok(DocTraffic { classes: list(m.get("classes").map_or("", |s| s.as_str())), road_types })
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
            classes: vec!["urban".into(), "rural".into(), "motorway".into()],
            road_types: vec![
                DocTrafficRoadType {
                    name: "arterial".into(),
                    road_type: "arterial".into(),
                    diagram: "greenshields".into(),
                    params: vec![("free_flow_speed_kmph".into(), 60.0), ("jam_density_veh_per_km".into(), 110.0)],
                    speed_limit_kmph: None,
                    road_type_codes: vec![0, 1],
                },
                DocTrafficRoadType {
                    name: "mainline".into(),
                    road_type: "mainline".into(),
                    // Parameters in key order (the record is a sorted map).
                    diagram: "underwood".into(),
                    params: vec![("critical_density_veh_per_km".into(), 0.1 + 0.2), ("free_flow_speed_kmph".into(), 101.23456789012345)],
                    speed_limit_kmph: None,
                    road_type_codes: vec![2],
                },
                DocTrafficRoadType {
                    name: "mainline_at_90kmph".into(),
                    road_type: "mainline".into(),
                    diagram: "underwood".into(),
                    params: vec![("critical_density_veh_per_km".into(), 0.1 + 0.2), ("free_flow_speed_kmph".into(), 101.23456789012345)],
                    speed_limit_kmph: Some(90.0),
                    road_type_codes: vec![2],
                },
            ],
        };
        let m = traffic_metadata(&t);
        assert_eq!(m["format"], "opcycle.traffic/2");
        assert_eq!(m["mainline.road_type_codes"], "2");
        assert_eq!(m["arterial.road_type_codes"], "0,1");
        assert_eq!(m["mainline_at_90kmph.speed_limit_kmph"], "90");
        assert_eq!(parse_traffic_metadata(&m).unwrap(), t);
        let mut bad = m.clone();
        bad.insert("mainline.critical_density_veh_per_km".into(), "NaN".into());
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("mainline.critical_density_veh_per_km"));
        let mut bad = m.clone();
        bad.remove("mainline.diagram");
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("mainline.diagram missing"));
        let mut bad = m.clone();
        bad.insert("mainline.road_type_codes".into(), "2,x".into());
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("mainline.road_type_codes"));
        let mut bad = m;
        bad.insert("format".into(), "opcycle.traffic/9".into());
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("opcycle.traffic/9"));
        // Format 1 (dOCs written before the diagram choice): one Greenshields diagram for all.
        let v1: BTreeMap<String, String> = [
            ("diagram", "greenshields"),
            ("classes", "urban,rural,motorway"),
            ("road_types", "mainline"),
            ("mainline.free_flow_speed_kmph", "128.5"),
            ("mainline.jam_density_veh_per_km", "57.5"),
            ("mainline.road_type_codes", "1,2"),
        ]
        .into_iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
        let r = &parse_traffic_metadata(&v1).unwrap().road_types[0];
        assert_eq!(
            (r.diagram.as_str(), r.param("free_flow_speed_kmph"), r.param("jam_density_veh_per_km")),
            ("greenshields", Some(128.5), Some(57.5))
        );
        let mut bad = v1;
        bad.remove("mainline.jam_density_veh_per_km");
        assert!(parse_traffic_metadata(&bad).unwrap_err().contains("mainline.jam_density_veh_per_km missing"));
    }
}
