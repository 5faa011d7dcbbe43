//! The view of an sOC file (road and mission, weather, traffic): every fitted quantity in ONE plot
//! with what it was fitted to (observed, fitted / one-step prediction / deterministic part, draws),
//! residuals in their own plot, the fitted/not-fitted log and the parameters as a document.
//!
//! A road sOC is distance based (`/road/distance_m` gives each cell's distance at its passing time);
//! weather and traffic sOCs are time based.

use std::collections::{BTreeMap, HashMap};

use super::input::{FileData, Kind};
use super::names::{distance_at, metres, nanos, split_unit, with_unit};
use super::scene::{Axis, Content, Entity, Layout, Level, Part, ViewKind, colour, span};

/// The unit of a weather or traffic variable (their topics carry no unit suffix).
fn unit_of(group: &str) -> &'static str {
    let last = group.rsplit('/').next().unwrap_or(group);
    match last {
        "temperature" => "degC",
        "humidity" => "%",
        "pressure" => "hPa",
        "precipitation" => "mm/h",
        "wind_speed" => "m/s",
        "wind_direction" => "deg",
        "density" => "veh/km",
        "speed" => "km/h",
        "flow" => "veh/h",
        "season" => "0 DJF .. 3 SON",
        _ => "",
    }
}

/// The role of a series from its last topic part: (sort key, colour, line width).
fn style(name: &str) -> (u8, [u8; 4], f32) {
    if name.starts_with("observed") {
        (0, colour::OBSERVED, 1.5)
    } else if let Some(i) = name.strip_prefix("draw_").and_then(|r| r.split('_').next()).and_then(|i| i.parse::<usize>().ok()) {
        (2, colour::DRAWS[i % colour::DRAWS.len()], 1.0)
    } else if name.starts_with("residual") {
        (3, colour::NEUTRAL, 1.0)
    } else {
        (1, colour::FITTED, 2.0)
    }
}

/// Builds the part of one sOC file of `kind` under entity path `root`.
pub fn build(d: &FileData, root: &str, kind: Kind) -> Part {
    let road = kind == Kind::RoadSoc;
    let knots: Vec<(u64, f64)> = if road { d.first_values("/road/distance_m") } else { Vec::new() };
    let exact: HashMap<u64, f64> = knots.iter().copied().collect();
    // Group topics by their parent (`/road/grade/observed_pct` -> `/road/grade`); residuals get a
    // group of their own so their scale does not flatten the fit.
    let mut groups: BTreeMap<String, Vec<&String>> = BTreeMap::new();
    for topic in d.series.keys() {
        if topic == "/road/distance_m" {
            continue;
        }
        let (parent, last) = topic.rsplit_once('/').unwrap_or(("", topic));
        // A topic directly under its part (`/weather/season`) is a group of its own.
        let parent = if parent.matches('/').count() < 2 { topic.as_str() } else { parent };
        let key = if last.starts_with("residual") { format!("{parent}/residual") } else { parent.to_string() };
        groups.entry(key).or_default().push(topic);
    }
    let mut ents = Vec::new();
    let mut plots = Vec::new();
    let mut xs = Vec::new();
    // The fits the sOC is about first (grade, speed limit, curvature; the weather's temperature),
    // then the rest by name.
    const FIRST: [&str; 6] = ["/road/grade", "/road/speed_limit", "/road/curvature", "/mission/mass", "/weather/temperature", "/weather/humidity"];
    let mut ordered: Vec<(&String, &Vec<&String>)> = groups.iter().collect();
    ordered
        .sort_by_key(|(g, _)| (FIRST.iter().position(|f| g.as_str() == *f || g.starts_with(&format!("{f}/"))).unwrap_or(FIRST.len()), g.to_string()));
    for (group, topics) in ordered {
        let mut topics = topics.clone();
        topics.sort_by_key(|t| (style(t.rsplit('/').next().unwrap_or(t)).0, t.to_string()));
        let gpath = format!("{root}/{}", group.trim_start_matches('/').replace('/', "_"));
        let mut unit = "";
        for topic in topics {
            let last = topic.rsplit('/').next().unwrap_or(topic);
            let (sort, c, w) = style(last);
            let (words, u) = split_unit(last);
            let u = if u.is_empty() { unit_of(group.trim_end_matches("/residual")) } else { u };
            if sort != 2 || unit.is_empty() {
                unit = u;
            }
            let pts: Vec<(Option<i64>, Option<i64>, f64)> = d
                .first_values(topic)
                .iter()
                .map(|(t, x)| {
                    let dist = if road { exact.get(t).copied().or_else(|| distance_at(&knots, *t)).and_then(metres) } else { None };
                    (dist, nanos(*t), *x)
                })
                .collect();
            if road {
                xs.extend(pts.iter().filter_map(|p| p.0));
            } else {
                xs.extend(pts.iter().filter_map(|p| p.1));
            }
            ents.push(Entity {
                path: format!("{gpath}/{}", super::scene::part(last)),
                content: Content::Series { name: with_unit(&words, u), colour: c, width: w, points: pts },
            });
        }
        let title = group.trim_start_matches('/').replace(['/', '_'], " ");
        plots.push(Layout::view(ViewKind::TimeSeries, with_unit(&title, unit), &[&gpath]));
    }
    // Text logs (fitted / not fitted, detected curves) on the file's axis.
    for (topic, lines) in &d.logs {
        let path = format!("{root}/log/{}", topic.trim_start_matches('/').replace('/', "_"));
        let l = lines
            .iter()
            .map(|l| {
                let dist = if road { exact.get(&l.t_ns).copied().or_else(|| distance_at(&knots, l.t_ns)).and_then(metres) } else { None };
                (dist, nanos(l.t_ns), Level::from_ros(l.level), format!("{}: {}", l.name, l.text))
            })
            .collect();
        ents.push(Entity { path, content: Content::Log(l) });
    }
    ents.push(Entity { path: format!("{root}/parameters"), content: Content::Markdown(parameters(d)) });
    let n = plots.len().max(1);
    let plots_col = if n <= 5 { Layout::Vertical("fits".into(), plots, vec![]) } else { grid_of(plots) };
    let side = Layout::Vertical(
        "log and parameters".into(),
        vec![
            Layout::view(ViewKind::TextLog, "fitted / not fitted", &[&format!("{root}/log")]),
            Layout::view(ViewKind::Document, "parameters", &[&format!("{root}/parameters")]),
        ],
        vec![],
    );
    let name = match kind {
        Kind::RoadSoc => "road sOC",
        Kind::WeatherSoc => "weather sOC",
        _ => "traffic sOC",
    };
    Part {
        kind: name,
        entities: ents,
        layout: Layout::Horizontal(format!("{name} {root}"), vec![plots_col, side], vec![3.0, 1.0]),
        axis: if road { Axis::Distance } else { Axis::Time },
        range: span(xs),
    }
}

/// Many plots as two columns.
fn grid_of(plots: Vec<Layout>) -> Layout {
    let half = plots.len().div_ceil(2);
    let mut a = plots;
    let b = a.split_off(half);
    Layout::Horizontal("fits".into(), vec![Layout::Vertical("fits 1".into(), a, vec![]), Layout::Vertical("fits 2".into(), b, vec![])], vec![])
}

/// The parameters (every `opcycle.soc*` metadata record) as Markdown tables.
fn parameters(d: &FileData) -> String {
    let mut s = String::from("## parameters\n");
    for (name, rows) in &d.metadata {
        if !name.starts_with("opcycle.soc") {
            continue;
        }
        s.push_str(&format!("\n### {name}\n\n| key | value |\n|---|---|\n"));
        for (k, v) in rows {
            let v = v.replace('\n', "; ").replace('|', "/");
            let v = if v.len() > 200 { format!("{}...", &v[..v.char_indices().nth(200).map_or(v.len(), |c| c.0)]) } else { v };
            s.push_str(&format!("| {} | {v} |\n", k.replace('|', "/")));
        }
    }
    s
}
