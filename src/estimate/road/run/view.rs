//! The MCAP view of a fitted sOC (layout in `mcapio::road_soc`): observed signals against the fitted
//! models' one-step predictions and draws, the detected curves, the fitted/not-fitted log and the
//! parameters as metadata.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand::rngs::StdRng;
use serde_json::Value;

use crate::estimate::road::doc::{FORMAT, RoadSocDocument};
use crate::estimate::road::inputs::RoadInputs;
use crate::mcapio::road_soc::{self as layout, LogLine, ScalarSeries, SocMcap};
use crate::mcapio::ros2::LogLevel;
use crate::mcapio::soc::{flatten_json, scalar_text};
use crate::models::road::curviness::{Curve, curves_to_grid, simulate_curves};
use crate::models::road::markov::{quantise_speed_limit_mps, runs_to_grid, simulate_chain};
use crate::models::road::topography::simulate_topography;

/// Seed of the draws: FNV-1a of the name, mixed with the configured seed.
pub fn draw_seed(seed: u64, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    h ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

fn series(topic: impl Into<String>, t: &[u64], v: &[f64]) -> ScalarSeries {
    ScalarSeries { topic: topic.into(), points: t.iter().copied().zip(v.iter().copied()).filter(|p| p.1.is_finite()).collect() }
}

fn push(out: &mut Vec<ScalarSeries>, s: ScalarSeries) {
    if !s.points.is_empty() {
        out.push(s);
    }
}

fn metadata(doc: &RoadSocDocument) -> Vec<(String, BTreeMap<String, String>)> {
    let mut head = BTreeMap::new();
    head.insert("format".to_string(), FORMAT.to_string());
    head.insert("name".to_string(), doc.name.clone());
    head.insert("pooled".to_string(), doc.pooled.to_string());
    head.insert("spacing_m".to_string(), doc.grid.spacing_m.to_string());
    head.insert("n_cells".to_string(), doc.grid.n_cells.to_string());
    head.insert("length_m".to_string(), doc.grid.length_m.to_string());
    head.insert("sources".to_string(), doc.sources.iter().map(|s| s.path.as_str()).collect::<Vec<_>>().join("\n"));
    head.insert("fitted".to_string(), doc.models.iter().filter(|m| m.fitted).count().to_string());
    head.insert("not_fitted".to_string(), doc.models.iter().filter(|m| !m.fitted).count().to_string());
    head.insert("notes".to_string(), doc.notes.join("\n"));
    let mut out = vec![(layout::SOC_METADATA.to_string(), head)];
    for (root, v) in [("road", serde_json::to_value(&doc.road)), ("mission", serde_json::to_value(&doc.mission))] {
        let Ok(Value::Object(m)) = v else { continue };
        for (k, x) in &m {
            if k == "per_road_type" {
                for rt in x.as_array().into_iter().flatten() {
                    let name = rt.get("name").and_then(Value::as_str).unwrap_or("?");
                    let mut rows = BTreeMap::new();
                    flatten_json("", rt, &mut rows);
                    out.push((format!("{}.{root}.per_road_type.{name}", layout::SOC_METADATA), rows));
                }
            } else if x.is_object() {
                let mut rows = BTreeMap::new();
                flatten_json("", x, &mut rows);
                out.push((format!("{}.{root}.{k}", layout::SOC_METADATA), rows));
            }
        }
    }
    out
}

fn status_log(doc: &RoadSocDocument, t0: u64) -> Vec<LogLine> {
    let mut lines: Vec<LogLine> = doc
        .models
        .iter()
        .map(|m| LogLine {
            t_ns: t0,
            level: if m.fitted { LogLevel::Info } else { LogLevel::Warn },
            name: m.model.clone(),
            text: match (&m.reason, m.n_used, m.unit) {
                (Some(r), _, _) => format!("{}: not fitted: {r}", m.model),
                (None, Some(n), Some(u)) => {
                    format!("{}: fitted from {n} {}", m.model, serde_json::to_value(u).map(|v| scalar_text(&v)).unwrap_or_default())
                }
                _ => format!("{}: fitted", m.model),
            },
        })
        .collect();
    if let Some(t) = doc.road.topography.params() {
        lines.push(LogLine {
            t_ns: t0,
            level: LogLevel::Info,
            name: "road.topography".into(),
            text: format!(
                "topography: phi {:.5} at L_s {} m, L_h {:.0} m, sigma_e^2 {:.4} %^2, sigma_Y^2 {:.4} %^2 (sample variance {:.4} %^2)",
                t.phi, t.spacing_m, t.hill_length_m, t.sigma2_e_pct2, t.variance_pct2, t.sample_variance_pct2
            ),
        });
    }
    for n in &doc.notes {
        lines.push(LogLine { t_ns: t0, level: LogLevel::Warn, name: "input".into(), text: n.clone() });
    }
    lines
}

/// Builds the MCAP content for a fitted document, its inputs and the curves the fit detected.
pub fn build(doc: &RoadSocDocument, inp: &RoadInputs, curves: &[Curve], draws: usize, seed: u64) -> SocMcap {
    let t = &inp.t_ns;
    let n = t.len();
    let ls = inp.spacing_m;
    let t0 = t.first().copied().unwrap_or(0);
    let mut rng = StdRng::seed_from_u64(draw_seed(seed, &inp.name));
    let mut s = Vec::new();
    let dist: Vec<f64> = (0..n).map(|k| k as f64 * ls).collect();
    push(&mut s, series(layout::DISTANCE_TOPIC, t, &dist));
    if let Some(g) = &inp.grade_pct {
        push(&mut s, series(layout::GRADE_OBSERVED_TOPIC, t, g));
        if let Some(m) = doc.road.topography.params() {
            let pred: Vec<f64> = (0..n).map(|k| if k > 0 { m.c_pct + m.phi * g[k - 1] } else { f64::NAN }).collect();
            push(&mut s, series(layout::GRADE_ONE_STEP_TOPIC, t, &pred));
            for i in 0..draws {
                push(&mut s, series(layout::grade_draw_topic(i), t, &simulate_topography(m, n, &mut rng)));
            }
        }
    }
    if let Some(v) = &inp.speed_limit_mps {
        let kmh: Vec<f64> = v.iter().map(|x| x * 3.6).collect();
        push(&mut s, series(layout::SPEED_LIMIT_OBSERVED_TOPIC, t, &kmh));
        if let Some(chain) = doc.road.speed_signs.params() {
            let first = v.iter().find(|x| x.is_finite()).map(|x| quantise_speed_limit_mps(*x));
            let start = first.and_then(|f| chain.index_of(f)).unwrap_or(0);
            for i in 0..draws {
                if let Ok(runs) = simulate_chain(chain, n as f64 * ls, start, &mut rng) {
                    push(&mut s, series(layout::speed_limit_draw_topic(i), t, &runs_to_grid(&runs, ls, n, |x| x * 3.6)));
                }
            }
        }
    }
    let mut curve_lines = Vec::new();
    if let Some(c) = &inp.curvature_1pm {
        push(&mut s, series(layout::CURVATURE_OBSERVED_TOPIC, t, c));
        push(&mut s, series(layout::CURVES_DETECTED_TOPIC, t, &curves_to_grid(curves, ls, n)));
        for (j, cv) in curves.iter().enumerate() {
            let k = ((cv.start_m / ls) as usize).min(n.saturating_sub(1));
            curve_lines.push(LogLine {
                t_ns: t.get(k).copied().unwrap_or(t0),
                level: LogLevel::Info,
                name: "curve".into(),
                text: format!(
                    "curve {j}: {} at {:.3} km, radius {:.0} m, length {:.0} m",
                    if cv.direction > 0 { "left" } else { "right" },
                    cv.start_m / 1000.0,
                    cv.radius_m,
                    cv.length_m
                ),
            });
        }
        if let Some(m) = doc.road.curviness.params() {
            for i in 0..draws {
                if let Ok(curves) = simulate_curves(m, n as f64 * ls, &mut rng) {
                    push(&mut s, series(layout::curvature_draw_topic(i), t, &curves_to_grid(&curves, ls, n)));
                }
            }
        }
    }
    if let Some(m) = &inp.mass_kg {
        push(&mut s, series(layout::MASS_OBSERVED_TOPIC, t, m));
        if let Some(profile) = doc.mission.cargo.params() {
            let mut legs = vec![f64::NAN; n];
            for src in &doc.sources {
                for k in 0..src.n_cells {
                    if let Some(cell) = legs.get_mut(src.first_cell + k) {
                        *cell = profile.mass_at(src.mission_offset_m + k as f64 * ls).unwrap_or(f64::NAN);
                    }
                }
            }
            push(&mut s, series(layout::MASS_LEGS_TOPIC, t, &legs));
        }
    }
    let mut logs = vec![(layout::SOC_LOG_TOPIC.to_string(), status_log(doc, t0))];
    if !curve_lines.is_empty() {
        logs.push((layout::CURVES_LOG_TOPIC.to_string(), curve_lines));
    }
    SocMcap { metadata: metadata(doc), series: s, logs }
}
