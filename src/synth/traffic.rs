//! Traffic road types placed on the road model's road-type classes (thesis Sect. 2.3.4 with eq. 2.21).
//!
//! A traffic sOC has one density model and one fundamental diagram per *traffic road type*, a label
//! given to the detector records (`opcycle estimate traffic mainline=detector.csv`). The road sOC has
//! its own road-type classes (eq. 2.21: `urban`, `rural`, `motorway` by default), and a dOC's
//! `road_type_code` grid signal is the class index. The mapping `[synth] traffic_road_types` ties the
//! two: detector road type -> the class names it stands for, e.g.
//!
//! ```toml
//! [synth.traffic_road_types]
//! mainline = ["motorway"]
//! arterial = ["urban", "rural"]
//! ```
//!
//! Without the table a traffic road type applies to the class of the same name (`motorway=...` records
//! apply on motorway cells). It is checked once, before any dOC is drawn ([`resolve_traffic_map`]):
//! a detector road type the traffic sOC does not have, a class the road sOC does not have, or a class
//! named twice is refused with the list of what exists. On a grid cell of a class no traffic road type
//! stands for, the truck meets no traffic (free flow), and the dOC's absent list says so.

use std::collections::BTreeMap;

use super::SynthError;
use super::weather::SampledTraffic;
use crate::models::fit::Fit;
use crate::models::road::RoadSoc;
use crate::models::traffic::TrafficSoc;
use crate::oc::{DocTraffic, DocTrafficRoadType};

/// `[synth] traffic_road_types`: detector road type -> road-model class names.
pub type TrafficRoadTypes = BTreeMap<String, Vec<String>>;

/// The mapping resolved against one road sOC and one traffic sOC.
#[derive(Clone, Debug, PartialEq)]
pub struct TrafficMap {
    /// The road sOC's class names, in code order (empty when it has no road-type model).
    pub classes: Vec<String>,
    /// Per class code: the index of the traffic sOC road type that applies there.
    pub per_class: Vec<Option<usize>>,
}

/// The topic segment of a traffic road type (`/traffic/<segment>/density_veh_per_km`): ASCII letters,
/// digits and `_`, anything else replaced by `_`.
pub fn topic_name(road_type: &str) -> String {
    road_type.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect()
}

/// The density series' name of a traffic road type's pooled model (`mainline`), or of its model at a
/// posted speed limit (`mainline_at_90kmph`, `mainline_at_112p7kmph`: the limit to 0.1 km/h, `p` for
/// the decimal point, so the name stays a topic segment and a metadata key without dots).
pub fn series_name(road_type: &str, speed_limit_kmph: Option<f64>) -> String {
    let base = topic_name(road_type);
    match speed_limit_kmph {
        None => base,
        Some(l) => {
            let t = (l * 10.0).round() as i64;
            if t % 10 == 0 { format!("{base}_at_{}kmph", t / 10) } else { format!("{base}_at_{}p{}kmph", t / 10, t % 10) }
        }
    }
}

fn err(detail: String) -> SynthError {
    SynthError::Invalid { field: "[synth] traffic_road_types".into(), detail }
}

/// Resolves `mapping` (empty: each traffic road type on the class of the same name) against the road
/// sOC's classes and the traffic sOC's road types; errors name the unknown entry and list the known ones.
pub fn resolve_traffic_map(road: &RoadSoc, traffic: &TrafficSoc, mapping: &TrafficRoadTypes) -> Result<TrafficMap, SynthError> {
    let classes: Vec<String> = road.road_type.params().map(|r| r.classes.names.clone()).unwrap_or_default();
    let mut per_class: Vec<Option<usize>> = vec![None; classes.len()];
    let known_rt = || traffic.road_types.iter().map(|r| r.road_type.as_str()).collect::<Vec<_>>().join(", ");
    if mapping.is_empty() {
        for (i, rt) in traffic.road_types.iter().enumerate() {
            if let Some(c) = classes.iter().position(|c| *c == rt.road_type)
                && per_class[c].is_none()
            {
                per_class[c] = Some(i);
            }
        }
        return Ok(TrafficMap { classes, per_class });
    }
    for (detector, names) in mapping {
        let Some(i) = traffic.road_types.iter().position(|r| r.road_type == *detector) else {
            return Err(err(format!("detector road type {detector:?} is not in the traffic sOC (its road types: {})", known_rt())));
        };
        if names.is_empty() {
            return Err(err(format!("{detector}: names no road-type class")));
        }
        if classes.is_empty() {
            return Err(err(format!(
                "{detector} -> {names:?}: the road sOC has no road-type model (road.road_type: {}), so no grid cell has a class",
                match &road.road_type {
                    Fit::NotFitted { reason } => reason.as_str(),
                    Fit::Fitted { .. } => "",
                }
            )));
        }
        for name in names {
            let Some(c) = classes.iter().position(|c| c == name) else {
                return Err(err(format!("{detector} -> {name:?}: not a road-type class of the road sOC (its classes: {})", classes.join(", "))));
            };
            if let Some(j) = per_class[c] {
                return Err(err(format!(
                    "class {name} is named by both {:?} and {detector:?}: one density series per class",
                    traffic.road_types[j].road_type
                )));
            }
            per_class[c] = Some(i);
        }
    }
    Ok(TrafficMap { classes, per_class })
}

/// The traffic model a dOC carries: per traffic road type that stands for some class and was sampled
/// (`sampled`: its pooled density and any per-speed-limit ones), its chosen fundamental diagram
/// (`diagrams.chosen`; Greenshields for a format-2 sOC) and its class codes. Adds to `absent` a road
/// type whose diagram is not fitted, and each class of the grid (`codes`, the dOC's `road_type_code`)
/// without traffic. None when no road type applies anywhere.
pub fn doc_traffic(
    traffic: &TrafficSoc,
    map: &TrafficMap,
    sampled: &[SampledTraffic],
    codes: Option<&[f64]>,
    absent: &mut Vec<String>,
) -> Option<DocTraffic> {
    let mut road_types: Vec<DocTrafficRoadType> = Vec::new();
    for (i, rt) in traffic.road_types.iter().enumerate() {
        let mine: Vec<u32> = map.per_class.iter().enumerate().filter(|(_, x)| **x == Some(i)).map(|(c, _)| c as u32).collect();
        let series: Vec<&SampledTraffic> = sampled.iter().filter(|s| s.road_type == rt.road_type).collect();
        if mine.is_empty() || series.is_empty() {
            continue;
        }
        match rt.chosen_diagram() {
            Some(d) => {
                for s in series {
                    road_types.push(DocTrafficRoadType {
                        name: series_name(&rt.road_type, s.speed_limit_kmph),
                        road_type: rt.road_type.clone(),
                        diagram: d.kind().name().to_string(),
                        params: d.named_params().into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
                        speed_limit_kmph: s.speed_limit_kmph,
                        road_type_codes: mine.clone(),
                    });
                }
            }
            None => absent.push(format!("traffic.{}.fundamental: {}", rt.road_type, rt.diagram_absent_reason())),
        }
    }
    if let Some(codes) = codes {
        let mut seen = vec![false; map.classes.len()];
        for c in codes.iter().filter(|c| c.is_finite() && **c >= 0.0) {
            if let Some(s) = seen.get_mut(*c as usize) {
                *s = true;
            }
        }
        let free: Vec<&str> = (0..map.classes.len())
            .filter(|&c| seen[c] && !road_types.iter().any(|r| r.road_type_codes.contains(&(c as u32))))
            .map(|c| map.classes[c].as_str())
            .collect();
        if !free.is_empty() {
            absent.push(format!("traffic on road-type class(es) {}: no traffic road type with a density and diagram applies (free flow there; see [synth] traffic_road_types)", free.join(", ")));
        }
    } else {
        absent.push("traffic: the dOC has no road type, so no density series applies (free flow)".into());
    }
    if road_types.is_empty() {
        return None;
    }
    Some(DocTraffic { classes: map.classes.clone(), road_types })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fit::{PerSeason, UsedUnit};
    use crate::models::traffic::{DensityModel, Greenshields, RoadTypeTraffic};

    fn soc(names: &[&str]) -> TrafficSoc {
        let g = Greenshields {
            free_flow_speed_kmph: 100.0,
            jam_density_veh_per_km: 100.0,
            capacity_density_veh_per_km: 50.0,
            capacity_veh_per_h: 2500.0,
            speed_residual_sd_kmph: 1.0,
            n: 10,
        };
        TrafficSoc {
            road_types: names
                .iter()
                .map(|n| RoadTypeTraffic {
                    road_type: n.to_string(),
                    fundamental: Fit::Fitted { params: g, n_used: 10, unit: UsedUnit::Samples },
                    diagrams: None,
                    density: PerSeason::from_fn(|_| Fit::<DensityModel>::not_fitted("test")),
                    speed_limits_kmph: Vec::new(),
                    per_speed_limit: Vec::new(),
                })
                .collect(),
        }
    }

    fn map(pairs: &[(&str, &[&str])]) -> TrafficRoadTypes {
        pairs.iter().map(|(k, v)| (k.to_string(), v.iter().map(|x| x.to_string()).collect())).collect()
    }

    #[test]
    fn mapping_ties_detector_road_types_to_the_road_models_classes() {
        let (road, _) = crate::synth::truth::truth();
        // The truth sOC's classes: urban, rural, motorway (codes 0, 1, 2).
        let t = soc(&["mainline", "arterial", "motorway"]);
        // Default: same names only.
        let m = resolve_traffic_map(&road, &t, &TrafficRoadTypes::new()).unwrap();
        assert_eq!(m.classes, ["urban", "rural", "motorway"]);
        assert_eq!(m.per_class, [None, None, Some(2)]);
        // Explicit: each class to the detector road type naming it.
        let m = resolve_traffic_map(&road, &t, &map(&[("mainline", &["motorway"]), ("arterial", &["urban", "rural"])])).unwrap();
        assert_eq!(m.per_class, [Some(1), Some(1), Some(0)]);
        // Unknown detector road type, unknown class, a class twice: refused, naming it and the known ones.
        let e = resolve_traffic_map(&road, &t, &map(&[("ramp", &["motorway"])])).unwrap_err().to_string();
        assert!(e.contains("[synth] traffic_road_types") && e.contains("\"ramp\"") && e.contains("mainline, arterial, motorway"), "{e}");
        let e = resolve_traffic_map(&road, &t, &map(&[("mainline", &["freeway"])])).unwrap_err().to_string();
        assert!(e.contains("\"freeway\"") && e.contains("urban, rural, motorway"), "{e}");
        let e = resolve_traffic_map(&road, &t, &map(&[("mainline", &["motorway"]), ("motorway", &["motorway"])])).unwrap_err().to_string();
        assert!(e.contains("class motorway is named by both"), "{e}");
        // A road sOC without a road-type model: a mapping cannot be placed.
        let mut flat = road.clone();
        flat.road_type = Fit::not_fitted("no speed-limit or road-type signal");
        let e = resolve_traffic_map(&flat, &t, &map(&[("mainline", &["motorway"])])).unwrap_err().to_string();
        assert!(e.contains("no road-type model") && e.contains("no speed-limit or road-type signal"), "{e}");
        assert_eq!(resolve_traffic_map(&flat, &t, &TrafficRoadTypes::new()).unwrap().per_class, Vec::<Option<usize>>::new());
    }

    #[test]
    fn doc_traffic_carries_the_diagrams_of_the_mapped_road_types() {
        let (road, _) = crate::synth::truth::truth();
        let mut t = soc(&["mainline", "arterial"]);
        t.road_types[1].fundamental = Fit::not_fitted("speed does not fall with density");
        let m = resolve_traffic_map(&road, &t, &map(&[("mainline", &["motorway", "rural"]), ("arterial", &["urban"])])).unwrap();
        let sampled: Vec<SampledTraffic> = ["mainline", "arterial"]
            .iter()
            .map(|n| SampledTraffic { road_type: n.to_string(), speed_limit_kmph: None, t_s: vec![0.0], density_veh_per_km: vec![1.0] })
            .collect();
        let mut absent = Vec::new();
        let d = doc_traffic(&t, &m, &sampled, Some(&[0.0, 1.0, 2.0, 2.0]), &mut absent).unwrap();
        assert_eq!(d.road_types.len(), 1);
        assert_eq!((d.road_types[0].name.as_str(), d.road_types[0].road_type_codes.as_slice()), ("mainline", &[1u32, 2][..]));
        // A format-2 sOC (no diagram choice): Greenshields.
        assert_eq!(d.road_types[0].diagram, "greenshields");
        assert_eq!(d.road_types[0].param("jam_density_veh_per_km"), Some(100.0));
        assert_eq!(series_name("main line", Some(112.65)), "main_line_at_112p7kmph");
        assert_eq!(series_name("mainline", Some(90.0)), "mainline_at_90kmph");
        assert!(absent.iter().any(|a| a.starts_with("traffic.arterial.fundamental: speed does not fall")), "{absent:?}");
        assert!(absent.iter().any(|a| a.contains("class(es) urban:")), "{absent:?}");
        // Nothing sampled: no model in the dOC.
        assert!(doc_traffic(&t, &m, &[], Some(&[2.0]), &mut Vec::new()).is_none());
    }
}
