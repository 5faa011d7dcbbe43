//! The view of a mission OC file (ingest, import-vecto) or a synthetic dOC (synth): the road
//! signals over distance (speed with the speed limit, altitude, grade, curvature), the route on the
//! map with the events as labelled points, the events as a log and the summary.
//!
//! Every grid signal is logged on both timelines (distance of the grid point, and its passing
//! time); time-based signals get the distance driven at their time, so the whole file reads on
//! the distance axis.

use std::collections::BTreeSet;

use super::input::FileData;
use super::names::{distance_at, metres, nanos, readable};
use super::scene::{Axis, Content, Entity, Layout, Level, Part, ViewKind, colour, span};
use crate::oc::EventKind;

/// Grid signals drawn in the profile plots (not repeated under `signals/`).
const PROFILE: [&str; 5] = ["speed_mps", "speed_limit_mps", "altitude_m", "grade_pct", "curvature_1pm"];
/// Grid signals not plotted (the route is on the map).
const ON_MAP: [&str; 2] = ["latitude_deg", "longitude_deg"];

fn series(path: String, name: String, c: [u8; 4], width: f32, points: Vec<(Option<i64>, Option<i64>, f64)>) -> Entity {
    Entity { path, content: Content::Series { name, colour: c, width, points } }
}

/// Event kinds and their colours on the map.
fn event_colour(k: EventKind) -> [u8; 4] {
    match k {
        EventKind::RoadStop => [255, 127, 14, 255],
        EventKind::MissionStop => [214, 39, 40, 255],
        EventKind::GnssOutage | EventKind::GnssJump | EventKind::DataGap => [127, 127, 127, 255],
        EventKind::StopSign => [148, 103, 189, 255],
        EventKind::TrafficLight => [44, 160, 44, 255],
        EventKind::GiveWay => [140, 86, 75, 255],
        EventKind::SpeedBump => [227, 119, 194, 255],
    }
}

/// Builds the part of one mission file under entity path `root`.
pub fn build(d: &FileData, root: &str) -> Part {
    let mut ents = Vec::new();
    // The grid: `/grid/distance_m` gives each grid point's distance at its passing time.
    let knots: Vec<(u64, f64)> = d.first_values("/grid/distance_m");
    let on_grid = |topic: &str, scale: f64| -> Vec<(Option<i64>, Option<i64>, f64)> {
        let v = d.first_values(topic);
        if v.len() == knots.len() {
            v.iter().zip(&knots).map(|((t, x), (_, dist))| (metres(*dist), nanos(*t), x * scale)).collect()
        } else {
            v.iter().map(|(t, x)| (distance_at(&knots, *t).and_then(metres), nanos(*t), x * scale)).collect()
        }
    };
    let kmh = 3.6;
    ents.push(series(format!("{root}/speed/speed"), "speed (km/h)".into(), colour::OBSERVED, 1.5, on_grid("/grid/speed_mps", kmh)));
    if d.series.contains_key("/grid/speed_limit_mps") {
        ents.push(series(
            format!("{root}/speed/speed_limit"),
            "speed limit (km/h)".into(),
            colour::LIMIT,
            1.5,
            on_grid("/grid/speed_limit_mps", kmh),
        ));
    }
    ents.push(series(format!("{root}/altitude/altitude"), "altitude (m)".into(), colour::NEUTRAL, 1.5, on_grid("/grid/altitude_m", 1.0)));
    ents.push(series(format!("{root}/grade/grade"), "grade (%)".into(), colour::OBSERVED, 1.0, on_grid("/grid/grade_pct", 1.0)));
    ents.push(series(format!("{root}/curvature/curvature"), "curvature (1/m)".into(), colour::OBSERVED, 1.0, on_grid("/grid/curvature_1pm", 1.0)));

    // Every other numeric topic: grid signals, time signals, synth extras (weather, traffic, PTO).
    let mut others: Vec<(String, String)> = Vec::new();
    for topic in d.series.keys() {
        let Some(rest) = topic.strip_prefix('/') else { continue };
        if topic == "/grid/distance_m" || topic == "/time/distance_m" {
            continue;
        }
        if let Some(name) = rest.strip_prefix("grid/")
            && (PROFILE.contains(&name) || ON_MAP.contains(&name))
        {
            continue;
        }
        others.push((topic.clone(), rest.replace('/', "_")));
    }
    let time_knots: Vec<(u64, f64)> = d.first_values("/time/distance_m");
    let mut other_paths = Vec::new();
    for (topic, flat) in &others {
        let pts: Vec<(Option<i64>, Option<i64>, f64)> = if topic.starts_with("/grid/") || topic.starts_with("/synth/grid/") {
            on_grid(topic, 1.0)
        } else {
            // Time-based: the distance at that time, from the time series' own distance when it has
            // one sample there, else interpolated over the grid's passing times.
            let exact: std::collections::HashMap<u64, f64> =
                if topic.starts_with("/time/") { time_knots.iter().copied().collect() } else { Default::default() };
            d.first_values(topic)
                .iter()
                .map(|(t, x)| (exact.get(t).copied().or_else(|| distance_at(&knots, *t)).and_then(metres), nanos(*t), *x))
                .collect()
        };
        let last = topic.rsplit('/').next().unwrap_or(topic);
        let path = format!("{root}/signals/{flat}");
        other_paths.push(path.clone());
        let name = format!("{} [{}]", readable(last), topic);
        ents.push(series(path, name, colour::NEUTRAL, 1.0, pts));
    }

    // The route: the cleaned GNSS track, else the grid's latitude/longitude.
    let mut route: Vec<[f64; 2]> = d
        .fixes
        .get("/gnss/track")
        .map(|v| v.iter().filter(|f| f.valid && f.lat_deg.is_finite() && f.lon_deg.is_finite()).map(|f| [f.lat_deg, f.lon_deg]).collect())
        .unwrap_or_default();
    if route.is_empty() {
        let (la, lo) = (d.first_values("/grid/latitude_deg"), d.first_values("/grid/longitude_deg"));
        if la.len() == lo.len() {
            route = la.iter().zip(&lo).filter(|(a, b)| a.1.is_finite() && b.1.is_finite()).map(|(a, b)| [a.1, b.1]).collect();
        }
    }
    if !route.is_empty() {
        // The route's start and end as points too: the map view frames its points.
        let ends = vec![route[0], route[route.len() - 1]];
        ents.push(Entity { path: format!("{root}/map/route"), content: Content::GeoLine { lat_lon: route, colour: colour::OBSERVED, width: 3.0 } });
        ents.push(Entity {
            path: format!("{root}/map/start_end"),
            content: Content::GeoPoints { lat_lon: ends, label: "start, end".into(), colour: colour::OBSERVED, radius: 5.0 },
        });
    }
    let kinds: BTreeSet<&'static str> = d.events.iter().map(|e| e.kind.name()).collect();
    for k in kinds {
        let Some(kind) = EventKind::from_name(k) else { continue };
        // A GNSS jump's position is the rejected fix, off the route by definition: it stays in the
        // events log, not on the map (where it would also pull the framing away from the route).
        if kind == EventKind::GnssJump {
            continue;
        }
        let pts: Vec<[f64; 2]> =
            d.events.iter().filter(|e| e.kind == kind && e.lat_deg.is_finite() && e.lon_deg.is_finite()).map(|e| [e.lat_deg, e.lon_deg]).collect();
        if !pts.is_empty() {
            let label = format!("{} ({})", k.replace('_', " "), pts.len());
            ents.push(Entity {
                path: format!("{root}/map/events/{k}"),
                content: Content::GeoPoints { lat_lon: pts, label, colour: event_colour(kind), radius: 6.0 },
            });
        }
    }
    // Events (and ingest warnings) as a log on both timelines.
    let mut lines: Vec<(Option<i64>, Option<i64>, Level, String)> = d
        .events
        .iter()
        .map(|e| {
            let warn = matches!(e.kind, EventKind::GnssOutage | EventKind::GnssJump | EventKind::DataGap);
            (
                metres(e.dist_m),
                nanos(e.start_ns),
                if warn { Level::Warn } else { Level::Info },
                format!("{} at {:.3} km for {:.0} s", e.kind.name().replace('_', " "), e.dist_m / 1000.0, e.duration_s),
            )
        })
        .collect();
    for l in d.logs.get("/ingest/log").into_iter().flatten() {
        lines.push((distance_at(&knots, l.t_ns).and_then(metres), nanos(l.t_ns), Level::from_ros(l.level), l.text.clone()));
    }
    ents.push(Entity { path: format!("{root}/events"), content: Content::Log(lines) });
    ents.push(Entity { path: format!("{root}/summary"), content: Content::Markdown(summary(d)) });

    let p = |s: &str| format!("{root}/{s}");
    let profile = Layout::Vertical(
        "profile over distance".into(),
        vec![
            Layout::view(ViewKind::TimeSeries, "speed and speed limit (km/h)", &[&p("speed")]),
            Layout::view(ViewKind::TimeSeries, "altitude (m)", &[&p("altitude")]),
            Layout::view(ViewKind::TimeSeries, "grade (%)", &[&p("grade")]),
            Layout::view(ViewKind::TimeSeries, "curvature (1/m)", &[&p("curvature")]),
        ],
        vec![],
    );
    let mut more = vec![Layout::view(ViewKind::Document, "summary", &[&p("summary")])];
    for path in &other_paths {
        let title = path.rsplit('/').next().unwrap_or(path).to_string();
        more.push(Layout::view(ViewKind::TimeSeries, readable(&title), &[path]));
    }
    let context = Layout::Vertical(
        "route and events".into(),
        vec![
            Layout::view(ViewKind::Map, "route and events", &[&p("map")]),
            Layout::view(ViewKind::TextLog, "events", &[&p("events")]),
            Layout::Tabs("more".into(), more),
        ],
        vec![2.0, 1.0, 1.2],
    );
    let title = if d.metadata.contains_key("opcycle.synth") { "dOC" } else { "mission" };
    let layout = Layout::Horizontal(format!("{title} {root}"), vec![profile, context], vec![3.0, 2.0]);
    Part { kind: title_kind(d), entities: ents, layout, axis: Axis::Distance, range: span(knots.iter().filter_map(|k| metres(k.1))) }
}

fn title_kind(d: &FileData) -> &'static str {
    if d.metadata.contains_key("opcycle.synth") { "synthetic dOC" } else { "mission OC" }
}

fn summary(d: &FileData) -> String {
    let m = |k: &str| d.meta("opcycle.mission", k).unwrap_or("?").to_string();
    let num = |k: &str, scale: f64, dec: usize| d.meta_f64("opcycle.mission", k).map_or("?".into(), |v| format!("{:.*}", dec, v * scale));
    let mut s = format!(
        "## {}/{}/{} mission {}\n\n| | |\n|---|---|\n| distance | {} km ({}) |\n| duration | {} h, moving {} h |\n| stops | {} road, {} mission |\n| grade noise variance | {} %^2 |\n| end | {} |\n",
        m("customer"),
        m("vehicle"),
        m("log"),
        m("mission_index"),
        num("distance_m", 1e-3, 2),
        m("distance_source"),
        num("duration_s", 1.0 / 3600.0, 2),
        num("moving_s", 1.0 / 3600.0, 2),
        m("road_stops"),
        m("mission_stops"),
        num("grade_noise_var_pct2", 1.0, 3),
        m("end_reason"),
    );
    let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
    for e in &d.events {
        *counts.entry(e.kind.name()).or_default() += 1;
    }
    if !counts.is_empty() {
        s.push_str("\n**events**: ");
        s.push_str(&counts.iter().map(|(k, n)| format!("{} {n}", k.replace('_', " "))).collect::<Vec<_>>().join(", "));
        s.push('\n');
    }
    if let Some(w) = d.meta("opcycle.mission", "warnings").filter(|w| !w.is_empty()) {
        s.push_str("\n**warnings**\n\n");
        for l in w.lines() {
            s.push_str(&format!("- {l}\n"));
        }
    }
    if let Some(p) = d.metadata.get("opcycle.synth") {
        s.push_str("\n**synthetic dOC** (`opcycle.synth`)\n\n| key | value |\n|---|---|\n");
        for (k, v) in p {
            s.push_str(&format!("| {k} | {} |\n", v.replace('\n', "; ").replace('|', "/")));
        }
    }
    s
}
