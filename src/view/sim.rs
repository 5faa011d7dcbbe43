//! The view of `sim`'s outputs: one run (speed against desired speed, grade, gear, engine, power,
//! fuel over distance and time, the route), the runs of the same dOC by different vehicles overlaid
//! (speed and cumulative fuel), and the fuel distributions of the vehicles as the dual histogram of
//! thesis Fig. 3.4 on the shared bins.

use std::collections::BTreeMap;

use super::input::FileData;
use super::names::{metres, nanos, readable};
use super::scene::{Axis, Content, Entity, Layout, Part, ViewKind, colour, part, span};

/// The value names of a `/sim/<group>` topic (metadata `topic./sim/<group>`).
fn fields(d: &FileData, topic: &str) -> Vec<String> {
    d.meta("opcycle.sim", &format!("topic.{topic}")).map(|v| v.split(',').map(str::to_string).collect()).unwrap_or_default()
}

/// `(distance m, time ns)` of every trace row: the distance from `/sim/route` (`distance_km`).
fn coords(d: &FileData) -> Vec<(Option<i64>, Option<i64>)> {
    let f = fields(d, "/sim/route");
    let k = f.iter().position(|n| n == "distance_km");
    d.series
        .get("/sim/route")
        .map(|v| v.iter().map(|(t, x)| (k.and_then(|k| x.get(k)).and_then(|km| metres(km * 1000.0)), nanos(*t))).collect())
        .unwrap_or_default()
}

/// One value of a group as points, scaled; empty when the group or value is missing.
fn values(d: &FileData, topic: &str, field: &str, scale: f64, xy: &[(Option<i64>, Option<i64>)]) -> Vec<(Option<i64>, Option<i64>, f64)> {
    let Some(k) = fields(d, topic).iter().position(|n| n == field) else { return Vec::new() };
    let Some(msgs) = d.series.get(topic) else { return Vec::new() };
    if msgs.len() != xy.len() {
        // Groups are written together, row by row; a file where they differ is shown on time only.
        return msgs.iter().map(|(t, x)| (None, nanos(*t), x.get(k).copied().unwrap_or(f64::NAN) * scale)).collect();
    }
    msgs.iter().zip(xy).map(|((_, x), (dm, tn))| (*dm, *tn, x.get(k).copied().unwrap_or(f64::NAN) * scale)).collect()
}

/// Builds the part of one sim run file under `root`.
pub fn run(d: &FileData, root: &str) -> Part {
    let xy = coords(d);
    let mut ents = Vec::new();
    let mut plots = Vec::new();
    let mut add = |group: &str, title: &str, series: &[(&str, &str, f64, &str, [u8; 4])]| {
        let gpath = format!("{root}/{group}");
        let mut any = false;
        for (topic, field, scale, name, c) in series {
            let pts = values(d, topic, field, *scale, &xy);
            if pts.is_empty() {
                continue;
            }
            any = true;
            ents.push(Entity {
                path: format!("{gpath}/{}", part(field)),
                content: Content::Series { name: name.to_string(), colour: *c, width: 1.5, points: pts },
            });
        }
        if any {
            plots.push(Layout::view(ViewKind::TimeSeries, title, &[&gpath]));
        }
    };
    let kmh = 3.6;
    add(
        "speed",
        "speed vs desired speed (km/h)",
        &[
            ("/sim/speed_mps", "speed_mps", kmh, "speed (km/h)", colour::OBSERVED),
            ("/sim/speed_mps", "desired_speed_mps", kmh, "desired speed (km/h)", colour::LIMIT),
        ],
    );
    add("grade", "grade (%)", &[("/sim/route", "grade_pct", 1.0, "grade (%)", colour::NEUTRAL)]);
    add("gear", "gear", &[("/sim/gear", "gear", 1.0, "gear", colour::NEUTRAL)]);
    add(
        "engine",
        "engine speed (rpm) and torque (N m)",
        &[
            ("/sim/engine_speed_rpm", "engine_speed_rpm", 1.0, "engine speed (rpm)", colour::OBSERVED),
            ("/sim/engine_torque_nm", "engine_torque_nm", 1.0, "engine torque (N m)", colour::FITTED),
        ],
    );
    let kw = 1e-3;
    add(
        "power",
        "road loads (kW)",
        &[
            ("/sim/power_w", "grade_w", kw, "grade (kW)", colour::PALETTE[0]),
            ("/sim/power_w", "roll_w", kw, "rolling (kW)", colour::PALETTE[1]),
            ("/sim/power_w", "air_w", kw, "air (kW)", colour::PALETTE[2]),
            ("/sim/power_w", "inertia_w", kw, "inertia (kW)", colour::PALETTE[3]),
            ("/sim/power_w", "brake_w", kw, "brake (kW)", colour::PALETTE[4]),
        ],
    );
    add("fuel_rate", "fuel rate (l/h)", &[("/sim/fuel_l", "fuel_rate_lph", 1.0, "fuel rate (l/h)", colour::FITTED)]);
    add("fuel", "cumulative fuel (l)", &[("/sim/fuel_l", "fuel_cumulative_l", 1.0, "fuel (l)", colour::FITTED)]);
    add("payload", "payload (t)", &[("/sim/route", "payload_t", 1.0, "payload (t)", colour::NEUTRAL)]);
    let route: Vec<[f64; 2]> = d
        .fixes
        .get("/sim/position")
        .map(|v| v.iter().filter(|f| f.lat_deg.is_finite() && f.lon_deg.is_finite()).map(|f| [f.lat_deg, f.lon_deg]).collect())
        .unwrap_or_default();
    let mut side = Vec::new();
    if !route.is_empty() {
        ents.push(Entity { path: format!("{root}/map/route"), content: Content::GeoLine { lat_lon: route, colour: colour::OBSERVED, width: 3.0 } });
        side.push(Layout::view(ViewKind::Map, "route", &[&format!("{root}/map")]));
    }
    let mut s = String::from("## sim run\n\n");
    for l in d.logs.get("/sim/log").into_iter().flatten() {
        s.push_str(&format!("{}\n\n", l.text));
    }
    s.push_str("| key | value |\n|---|---|\n");
    for (k, v) in d.metadata.get("opcycle.sim").into_iter().flatten() {
        if !k.starts_with("topic.") {
            s.push_str(&format!("| {} | {} |\n", readable(k), v.replace('\n', "; ").replace('|', "/")));
        }
    }
    ents.push(Entity { path: format!("{root}/summary"), content: Content::Markdown(s) });
    side.push(Layout::view(ViewKind::Document, "summary", &[&format!("{root}/summary")]));
    let vehicle = d.meta("opcycle.sim", "vehicle").unwrap_or("?");
    Part {
        kind: "sim run",
        entities: ents,
        layout: Layout::Horizontal(
            format!("sim {vehicle} {root}"),
            vec![Layout::Vertical("trace".into(), plots, vec![]), Layout::Vertical("route".into(), side, vec![])],
            vec![3.0, 1.0],
        ),
        axis: Axis::Distance,
        range: span(xy.iter().filter_map(|p| p.0)),
    }
}

/// The runs of the same dOC by several vehicles, overlaid: speed and cumulative fuel over distance.
/// `runs` are `(file, its root)`; groups with one run only are skipped.
pub fn compare(runs: &[(&FileData, String)], root: &str) -> Vec<Part> {
    let mut by_doc: BTreeMap<&str, Vec<&(&FileData, String)>> = BTreeMap::new();
    for r in runs {
        if let Some(doc) = r.0.meta("opcycle.sim", "doc") {
            by_doc.entry(doc).or_default().push(r);
        }
    }
    let mut parts = Vec::new();
    for (k, (doc, rs)) in by_doc.iter().filter(|(_, rs)| rs.len() > 1).enumerate() {
        let base = format!("{root}/compare_{k}");
        let mut ents = Vec::new();
        let mut xs = Vec::new();
        for (i, (d, _)) in rs.iter().enumerate() {
            let xy = coords(d);
            xs.extend(xy.iter().filter_map(|p| p.0));
            let v = part(d.meta("opcycle.sim", "vehicle").unwrap_or("vehicle"));
            let c = colour::PALETTE[i % colour::PALETTE.len()];
            let vname = d.meta("opcycle.sim", "vehicle").unwrap_or("vehicle");
            let speed = values(d, "/sim/speed_mps", "speed_mps", 3.6, &xy);
            let fuel = values(d, "/sim/fuel_l", "fuel_cumulative_l", 1.0, &xy);
            ents.push(Entity {
                path: format!("{base}/speed/{v}"),
                content: Content::Series { name: format!("{vname}: speed (km/h)"), colour: c, width: 1.5, points: speed },
            });
            ents.push(Entity {
                path: format!("{base}/fuel/{v}"),
                content: Content::Series { name: format!("{vname}: fuel (l)"), colour: c, width: 2.0, points: fuel },
            });
        }
        let name = doc.rsplit('/').next().unwrap_or(doc);
        parts.push(Part {
            kind: "sim comparison",
            entities: ents,
            layout: Layout::Vertical(
                format!("vehicles on {name}"),
                vec![
                    Layout::view(ViewKind::TimeSeries, format!("speed of {} vehicles on {name} (km/h)", rs.len()), &[&format!("{base}/speed")]),
                    Layout::view(ViewKind::TimeSeries, format!("cumulative fuel of {} vehicles on {name} (l)", rs.len()), &[&format!("{base}/fuel")]),
                ],
                vec![],
            ),
            axis: Axis::Distance,
            range: span(xs),
        });
    }
    parts
}

/// One vehicle's distribution from its metadata record.
struct Dist {
    vehicle: String,
    edges: Vec<f64>,
    counts: Vec<f64>,
    stats: BTreeMap<String, String>,
}

/// Builds the part of a `fuel-distribution.mcap` under `root`: the dual histogram (Fig. 3.4).
pub fn distribution(d: &FileData, root: &str) -> Part {
    let prefix = "opcycle.sim.distribution.";
    let nums = |v: Option<&String>| -> Vec<f64> { v.map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect()).unwrap_or_default() };
    let dists: Vec<Dist> = d
        .metadata
        .iter()
        .filter_map(|(name, m)| {
            Some(Dist {
                vehicle: name.strip_prefix(prefix)?.to_string(),
                edges: nums(m.get("histogram_edges_l_per_100km")),
                counts: nums(m.get("histogram_counts")),
                stats: m.clone(),
            })
        })
        .collect();
    let nv = dists.len().max(1) as f64;
    let mut ents = Vec::new();
    let mut doc = String::from(
        "## fuel distributions (thesis Fig. 3.4)\n\nBars: runs per bin of l/100 km, the vehicles side by side on the same bins.\n\n| vehicle | colour | n | mean (l/100 km) | sd | quantiles |\n|---|---|---|---|---|---|\n",
    );
    let names = ["blue", "orange", "green", "red", "purple", "brown", "pink", "grey"];
    for (i, v) in dists.iter().enumerate() {
        if v.edges.len() != v.counts.len() + 1 {
            doc.push_str(&format!("| {} | - | histogram malformed: {} edges for {} counts | | | |\n", v.vehicle, v.edges.len(), v.counts.len()));
            continue;
        }
        let bw: Vec<f64> = v.edges.windows(2).map(|e| e[1] - e[0]).collect();
        // Bars are drawn from their abscissa to abscissa + width: the vehicles side by side over the
        // middle 0.8 of each bin.
        let abscissa: Vec<f64> = v.edges.windows(2).zip(&bw).map(|(e, w)| e[0] + 0.1 * w + i as f64 * w * 0.8 / nv).collect();
        ents.push(Entity {
            path: format!("{root}/histogram/{}", part(&v.vehicle)),
            content: Content::Bars {
                values: v.counts.clone(),
                abscissa,
                widths: bw.iter().map(|w| (w * 0.8 / nv) as f32).collect(),
                colour: colour::PALETTE[i % colour::PALETTE.len()],
            },
        });
        let q: Vec<String> = v
            .stats
            .iter()
            .filter(|(k, _)| k.starts_with('q'))
            .map(|(k, x)| format!("{}: {}", k.trim_end_matches("_l_per_100km"), short(x)))
            .collect();
        doc.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            v.vehicle,
            names[i % names.len()],
            v.stats.get("n").map_or("?", |s| s.as_str()),
            v.stats.get("mean_l_per_100km").map_or("?".into(), |s| short(s)),
            v.stats.get("sd_l_per_100km").map_or("?".into(), |s| short(s)),
            q.join(", ")
        ));
    }
    // The runs themselves (one message per run) as points over the runs' start times.
    for (i, (topic, msgs)) in d.series.iter().filter(|(t, _)| t.starts_with("/sim/fuel_l_per_100km/")).enumerate() {
        let v = topic.rsplit('/').next().unwrap_or(topic);
        ents.push(Entity {
            path: format!("{root}/runs/{}", part(v)),
            content: Content::Series {
                name: format!("{v} (l/100 km)"),
                colour: colour::PALETTE[i % colour::PALETTE.len()],
                width: 1.0,
                points: msgs.iter().map(|(t, x)| (None, nanos(*t), x.first().copied().unwrap_or(f64::NAN))).collect(),
            },
        });
    }
    ents.push(Entity { path: format!("{root}/statistics"), content: Content::Markdown(doc) });
    Part {
        kind: "fuel distribution",
        entities: ents,
        layout: Layout::Horizontal(
            "fuel distributions".into(),
            vec![
                Layout::view(ViewKind::BarChart, "fuel per run: runs per l/100 km bin, per vehicle", &[&format!("{root}/histogram")]),
                Layout::view(ViewKind::Document, "statistics", &[&format!("{root}/statistics")]),
            ],
            vec![3.0, 2.0],
        ),
        axis: Axis::Time,
        range: None,
    }
}

fn short(s: &str) -> String {
    s.parse::<f64>().map_or(s.to_string(), |v| format!("{v:.2}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_histogram_on_shared_bins() {
        let mut d = FileData::default();
        for (v, counts) in [("big", "1,3,0"), ("small", "0,2,2")] {
            let mut m = BTreeMap::new();
            m.insert("histogram_edges_l_per_100km".to_string(), "30,32,34,36".to_string());
            m.insert("histogram_counts".to_string(), counts.to_string());
            m.insert("n".to_string(), "4".to_string());
            d.metadata.insert(format!("opcycle.sim.distribution.{v}"), m);
        }
        let p = distribution(&d, "f");
        let bars: Vec<(Vec<f64>, Vec<f64>, Vec<f32>)> = p
            .entities
            .iter()
            .filter_map(|e| match &e.content {
                Content::Bars { values, abscissa, widths, .. } => Some((values.clone(), abscissa.clone(), widths.clone())),
                _ => None,
            })
            .collect();
        assert_eq!(bars.len(), 2);
        // Bins 30-32, 32-34, 34-36 (2 wide); two vehicles each 0.8 wide from lo + 0.2 and lo + 1.0.
        let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert_eq!((&bars[0].0, &bars[1].0), (&vec![1.0, 3.0, 0.0], &vec![0.0, 2.0, 2.0]));
        assert!(close(&bars[0].1, &[30.2, 32.2, 34.2]), "{:?}", bars[0].1);
        assert!(close(&bars[1].1, &[31.0, 33.0, 35.0]), "{:?}", bars[1].1);
        assert_eq!((bars[0].2.clone(), bars[1].2.clone()), (vec![0.8f32; 3], vec![0.8f32; 3]));
    }
}
