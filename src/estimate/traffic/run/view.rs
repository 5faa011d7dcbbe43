//! What `estimate traffic` says and shows: fitted / not-fitted lines, and the MCAP contents
//! (observed density, speed and flow, the fitted daily sinusoid and residual per season, the
//! Greenshields speed at the observed density, parameters, log).

use std::collections::BTreeMap;

use super::{RoadRecord, TrafficSocFile};
use crate::mcapio::ros2::LogLevel;
use crate::mcapio::soc::{LogLine, ScalarSeries, SocMcap, flatten_json};
use crate::models::fit::Fit;
use crate::models::fit::PerSeason;
use crate::models::season::Season;
use crate::models::traffic::{DensityModel, DiagramKind, TrafficSoc};

/// Topic prefix of the traffic sOC file.
pub const PREFIX: &str = "/traffic";

/// A road-type name usable in a topic: lower-case letters, digits and `_`.
pub fn topic_name(road: &str) -> String {
    let s: String = road.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
    if s.is_empty() { "road".into() } else { s }
}

/// (fitted, not fitted) lines.
pub fn summarise(soc: &TrafficSoc) -> (Vec<String>, Vec<String>) {
    let (mut ok, mut no) = (Vec::new(), Vec::new());
    for rt in &soc.road_types {
        let r = &rt.road_type;
        match &rt.fundamental {
            Fit::Fitted { params: g, n_used, .. } => ok.push(format!(
                "{r} fundamental diagram: Greenshields v_f {:.2} km/h, jam density {:.2} veh/km (rho_c of eq. 2.39), capacity {:.0} veh/h at {:.2} veh/km, from {n_used} samples",
                g.free_flow_speed_kmph, g.jam_density_veh_per_km, g.capacity_veh_per_h, g.capacity_density_veh_per_km
            )),
            Fit::NotFitted { reason } => no.push(format!("{r} fundamental diagram: {reason}")),
        }
        if let Some(c) = &rt.diagrams {
            for cand in &c.candidates {
                let mark = if c.chosen == Some(cand.kind) { " (chosen)" } else { "" };
                match &cand.fit {
                    Fit::Fitted { params: f, .. } => ok.push(format!(
                        "{r} diagram {}{mark}: {}, RSS {:.1} km2/h2, AIC {:.1}, residual sd {:.3} km/h",
                        cand.kind.name(),
                        f.diagram.describe(),
                        f.rss_kmph2,
                        f.aic,
                        f.speed_residual_sd_kmph
                    )),
                    Fit::NotFitted { reason } => no.push(format!("{r} diagram {}: {reason}", cand.kind.name())),
                }
            }
            if c.chosen.is_none() {
                no.push(format!("{r} diagram ({:?} rule): {}", c.rule, rt.diagram_absent_reason()));
            }
        }
        density_lines(r, &rt.density, &mut ok, &mut no);
        for l in &rt.per_speed_limit {
            density_lines(&format!("{r} at {} km/h", l.speed_limit_kmph), &l.density, &mut ok, &mut no);
        }
    }
    (ok, no)
}

fn density_lines(r: &str, density: &PerSeason<Fit<DensityModel>>, ok: &mut Vec<String>, no: &mut Vec<String>) {
    for s in Season::ALL {
        let sn = ["DJF", "MAM", "JJA", "SON"][s.index()];
        match density.get(s) {
            Fit::Fitted { params: d, n_used, .. } => ok.push(format!(
                "{r} density {sn}: mean {:.3} veh/km, daily amplitude {:.3} veh/km, AR(1) phi {:.4} at a {:.1} min step, sigma2_e {:.4}, from {n_used} samples (eq. 2.37-2.38)",
                d.deterministic.mean,
                d.deterministic.daily.amplitude,
                d.residual.phi,
                d.step_h * 60.0,
                d.residual.sigma2_e
            )),
            Fit::NotFitted { reason } => no.push(format!("{r} density {sn}: {reason}")),
        }
    }
}

/// The MCAP contents of a traffic sOC.
pub fn mcap_contents(recs: &[&RoadRecord], file: &TrafficSocFile) -> SocMcap {
    let mut series = Vec::new();
    for (rec, rt) in recs.iter().zip(&file.soc.road_types) {
        let t_ns: Vec<u64> = rec.t_s.iter().map(|&t| (t.max(0.0) * 1e9).round() as u64).collect();
        let base = format!("{PREFIX}/{}", topic_name(&rt.road_type));
        let mut push = |name: &str, values: Vec<f64>| {
            series.push(ScalarSeries { topic: format!("{base}/{name}"), points: t_ns.iter().copied().zip(values).collect() })
        };
        push("density/observed", rec.cols[0].clone());
        // An untimed record (a scatter) is logged at its row numbers (ns) and has no density model.
        if !rec.input.untimed {
            let det: Vec<f64> =
                rec.t_h.iter().zip(&rec.seasons).map(|(&t, &s)| rt.density.get(s).params().map_or(f64::NAN, |m| m.deterministic.eval(t))).collect();
            let resid: Vec<f64> = rec.cols[0].iter().zip(&det).map(|(x, d)| x - d).collect();
            push("density/deterministic", det);
            push("density/residual", resid);
        }
        push("speed/observed", rec.cols[1].clone());
        if let Some(g) = rt.fundamental.params() {
            push("speed/greenshields", rec.cols[0].iter().map(|&k| if k.is_finite() { g.speed_kmph(k) } else { f64::NAN }).collect());
        }
        if let Some(d) = rt.chosen_diagram().filter(|d| d.kind() != DiagramKind::Greenshields) {
            push(
                &format!("speed/{}", d.kind().name()),
                rec.cols[0].iter().map(|&k| if k.is_finite() { d.speed_kmph(k) } else { f64::NAN }).collect(),
            );
        }
        push("flow/observed", rec.cols[2].clone());
    }
    let mut params = BTreeMap::new();
    flatten_json("", &serde_json::to_value(&file.soc).unwrap_or_default(), &mut params);
    let mut source = BTreeMap::new();
    let mut head = serde_json::to_value(file).unwrap_or_default();
    if let Some(m) = head.as_object_mut() {
        m.remove("soc");
    }
    flatten_json("", &head, &mut source);
    let t0 = recs.iter().filter_map(|r| r.t_s.first()).fold(f64::INFINITY, |a, &b| a.min(b));
    let t0 = if t0.is_finite() { (t0.max(0.0) * 1e9) as u64 } else { 0 };
    let line = |level, name: &str, msg: String| LogLine { t_ns: t0, level, name: name.to_string(), text: msg };
    let model_of = |s: &str| s.split(' ').next().unwrap_or("traffic").to_string();
    let mut log = Vec::new();
    log.extend(file.fitted.iter().map(|s| line(LogLevel::Info, &model_of(s), format!("fitted: {s}"))));
    log.extend(file.not_fitted.iter().map(|s| line(LogLevel::Warn, &model_of(s), format!("not fitted: {s}"))));
    for ri in &file.road_inputs {
        log.extend(ri.warnings.iter().map(|w| line(LogLevel::Warn, &ri.road_type, w.clone())));
    }
    SocMcap {
        series,
        metadata: vec![("opcycle.soc.traffic".into(), params), ("opcycle.soc.traffic.inputs".into(), source)],
        logs: vec![(format!("{PREFIX}/log"), log)],
    }
}
