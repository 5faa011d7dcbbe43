//! Sampling the road part of a dOC from the road sOC `R_s` (thesis Sect. 2.4-2.5, Table 2.2, Fig. 2.2):
//! the primary model first (road type over distance from its Markov chain, eq. 2.18-2.21), then the
//! secondary models of each road-type run, conditioned on it (the run's own fitted model where the sOC has
//! one per road type, else the global model): speed signs (eq. 2.18-2.20), topography (AR(1), eq. 2.22-2.24)
//! and altitude by integrating the grade, curves placed and sized by the curviness model (eq. 2.25-2.26),
//! stop signs, give way, traffic lights and speed bumps with their marks (eq. 2.15-2.17); over the whole
//! distance roughness (Laplace AR(1)) and ground type (Markov chain). Every draw goes through the models'
//! own simulators in `crate::models::road`.
//!
//! Choices (ours, the thesis leaves them open):
//! * The first road type is drawn from the share of known length per class (`RoadTypeModel::length_m`), the
//!   first speed limit of a run from the exposure of the chain's states in that class.
//! * A class whose per-road-type speed-sign chain was not fitted (one limit only in that class) holds one
//!   limit per run, drawn by exposure from the global chain's states of that class.
//! * The grade AR(1) continues across a road-type change: the first cell of a run is
//!   `c' + phi' x_prev + e` with the new run's parameters (the fit never spans a change, so this is
//!   invisible to it, and the grade has no jump of a stationary draw).
//! * Curves are cut at the end of their road-type run (as the fit cuts them).
//! * Without a road-type model but with speed signs, the global speed-sign chain runs over the whole
//!   distance; without either, there is one run and every secondary model is the global one.

use rand::RngExt;
use rand::rngs::StdRng;

use super::SynthError;
use super::rng::{Stream, stream};
use crate::models::ar1::{self, Ar1};
use crate::models::road::curviness::{Curve, Curviness, curves_to_grid, simulate_curves};
use crate::models::road::events::{PointEventModel, simulate_point_events};
use crate::models::road::markov::{StateRun, runs_to_grid, simulate_chain};
use crate::models::road::road_type::RoadTypeSource;
use crate::models::road::roughness::simulate_roughness;
use crate::models::road::topography::{Topography, phi_at_spacing};
use crate::models::road::{Fit, PointEvent, PointEventKind, RoadSoc, RoadTypeSecondary, Standstill};

/// The sampled road of one dOC, on the sOC's grid spacing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampledRoad {
    /// Grid spacing L_s, m.
    pub spacing_m: f64,
    /// Number of cells; cell k covers `[k L_s, (k+1) L_s)`.
    pub n_cells: usize,
    /// Road-type class per cell (the class index, as `road_type_code`), when the sOC has a road type.
    pub road_type: Option<Vec<f64>>,
    /// Speed limit per cell, m/s.
    pub speed_limit_mps: Option<Vec<f64>>,
    /// Grade per cell, %.
    pub grade_pct: Option<Vec<f64>>,
    /// Signed curvature per cell, 1/m (positive = left).
    pub curvature_1pm: Option<Vec<f64>>,
    /// The curves the curvature was drawn from.
    pub curves: Vec<Curve>,
    /// Roughness per cell (unit of the sOC's roughness signal).
    pub roughness: Option<Vec<f64>>,
    /// Ground type code per cell.
    pub ground_type: Option<Vec<f64>>,
    /// Map point events with their marks, in distance order.
    pub events: Vec<PointEvent>,
    /// Road stops without a map event (the sOC's unclassified stops), in distance order.
    pub road_stops: Vec<Standstill>,
    /// Models the sOC reports absent (`road.<model>: reason`), so the dOC lacks them.
    pub absent: Vec<String>,
}

/// A stretch of constant road type, in cells.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Run {
    class: Option<usize>,
    a: usize,
    b: usize,
}

fn draw_weighted(w: &[f64], rng: &mut StdRng) -> usize {
    let tot: f64 = w.iter().filter(|x| x.is_finite() && **x > 0.0).sum();
    if !(tot > 0.0) {
        return 0;
    }
    let u = rng.random::<f64>() * tot;
    let mut acc = 0.0;
    for (i, &x) in w.iter().enumerate() {
        if x.is_finite() && x > 0.0 {
            acc += x;
            if u < acc {
                return i;
            }
        }
    }
    w.iter().rposition(|x| x.is_finite() && *x > 0.0).unwrap_or(0)
}

fn cell_range(r: &StateRun<impl Copy>, ls: f64, n: usize) -> (usize, usize) {
    let a = ((r.start_m / ls).ceil().max(0.0) as usize).min(n);
    let b = ((r.end_m / ls).ceil().max(0.0) as usize).min(n);
    (a, b)
}

fn secondary(soc: &RoadSoc, class: Option<usize>) -> Option<&RoadTypeSecondary> {
    class.and_then(|c| soc.per_road_type.iter().find(|p| p.class == c))
}

/// The model of a run: the per-road-type one when fitted, else the global one.
fn pick<'a, T>(per: Option<&'a Fit<T>>, global: &'a Fit<T>) -> Option<&'a T> {
    per.and_then(Fit::params).or_else(|| global.params())
}

fn reason<T>(f: &Fit<T>) -> String {
    match f {
        Fit::NotFitted { reason } => reason.clone(),
        Fit::Fitted { .. } => String::new(),
    }
}

/// The topography model at spacing `ls`: hill length, variance and mean kept (`phi_at_spacing`).
fn topography_at(t: &Topography, ls: f64) -> Ar1 {
    let phi = if (t.spacing_m - ls).abs() <= 1e-9 * ls { t.phi } else { phi_at_spacing(t.phi, t.spacing_m, ls) };
    Ar1 { c: t.mean_pct * (1.0 - phi), phi, sigma2_e: t.variance_pct2 * (1.0 - phi * phi), n: 0 }
}

/// Sample the road of a dOC of `n_cells` cells from `soc` with the streams of (`seed`, `index`).
pub fn sample_road(soc: &RoadSoc, n_cells: usize, seed: u64, index: u64) -> Result<SampledRoad, SynthError> {
    let ls = soc.spacing_m;
    let length_m = n_cells as f64 * ls;
    let mut out = SampledRoad { spacing_m: ls, n_cells, ..Default::default() };
    let bad = |model: &str, e: String| SynthError::Model { model: model.to_string(), detail: e };

    // Primary: road type runs (and the speed limits within them).
    let mut rng_rt = stream(seed, index, Stream::RoadType);
    let mut rng_sp = stream(seed, index, Stream::SpeedSigns);
    let mut runs: Vec<Run> = Vec::new();
    let mut speed: Option<Vec<f64>> = None;
    match soc.road_type.params() {
        Some(rt) => {
            let chain = &rt.chain;
            let w: Vec<f64> = chain.states.iter().map(|&c| rt.length_m.get(c).copied().unwrap_or(0.0)).collect();
            let start = draw_weighted(&w, &mut rng_rt);
            let sim = simulate_chain(chain, length_m, start, &mut rng_rt).map_err(|e| bad("road.road_type", e.to_string()))?;
            let mut codes = vec![f64::NAN; n_cells];
            for r in &sim {
                let (a, b) = cell_range(r, ls, n_cells);
                if b > a {
                    codes[a..b].iter_mut().for_each(|c| *c = r.state as f64);
                    runs.push(Run { class: Some(r.state), a, b });
                }
            }
            out.road_type = Some(codes);
            if rt.source == RoadTypeSource::SpeedLimit {
                let Some(global) = soc.speed_signs.params() else {
                    return Err(bad("road.speed_signs", "the road type comes from speed limits but the speed-sign chain is not fitted".into()));
                };
                let mut v = vec![f64::NAN; n_cells];
                for run in &runs {
                    let class = run.class.unwrap_or(0);
                    let len = (run.b - run.a) as f64 * ls;
                    let per = secondary(soc, run.class).and_then(|p| p.speed_signs.params());
                    let sim: Vec<StateRun<f64>> = match per {
                        Some(ch) => {
                            let start = draw_weighted(&ch.exposure_m, &mut rng_sp);
                            simulate_chain(ch, len, start, &mut rng_sp).map_err(|e| bad("road.per_road_type.speed_signs", e.to_string()))?
                        }
                        None => {
                            let w: Vec<f64> = global
                                .states
                                .iter()
                                .zip(&global.exposure_m)
                                .map(|(&s, &e)| if rt.classes.classify(s) == class { e } else { 0.0 })
                                .collect();
                            if !w.iter().any(|x| *x > 0.0) {
                                return Err(bad("road.speed_signs", format!("no speed limit of road type {class} in the chain's states")));
                            }
                            let k = draw_weighted(&w, &mut rng_sp);
                            vec![StateRun { start_m: 0.0, end_m: len, state: global.states[k] }]
                        }
                    };
                    let g = runs_to_grid(&sim, ls, run.b - run.a, |s| s);
                    v[run.a..run.b].copy_from_slice(&g);
                }
                speed = Some(v);
            } else {
                out.absent.push(format!("road.speed_signs: {}", reason(&soc.speed_signs)));
            }
        }
        None => {
            out.absent.push(format!("road.road_type: {}", reason(&soc.road_type)));
            runs.push(Run { class: None, a: 0, b: n_cells });
            match soc.speed_signs.params() {
                Some(ch) => {
                    let start = draw_weighted(&ch.exposure_m, &mut rng_sp);
                    let sim = simulate_chain(ch, length_m, start, &mut rng_sp).map_err(|e| bad("road.speed_signs", e.to_string()))?;
                    speed = Some(runs_to_grid(&sim, ls, n_cells, |s| s));
                }
                None => out.absent.push(format!("road.speed_signs: {}", reason(&soc.speed_signs))),
            }
        }
    }
    out.speed_limit_mps = speed;

    // Topography: AR(1) per run, continued across runs.
    let any_topo = soc.topography.is_fitted() || soc.per_road_type.iter().any(|p| p.topography.is_fitted());
    if any_topo {
        let mut rng = stream(seed, index, Stream::Topography);
        let mut g = vec![f64::NAN; n_cells];
        let mut prev: Option<f64> = None;
        for run in &runs {
            let Some(t) = pick(secondary(soc, run.class).map(|p| &p.topography), &soc.topography) else {
                continue;
            };
            let ar = topography_at(t, ls);
            let sd = ar.sigma2_e.max(0.0).sqrt();
            let z: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            let x0 = match prev {
                Some(p) => ar.c + ar.phi * p + sd * z,
                None => ar.mean() + ar.variance().max(0.0).sqrt() * z,
            };
            let x = ar1::simulate(&ar, run.b - run.a, x0, &mut rng);
            prev = x.last().copied();
            g[run.a..run.b].copy_from_slice(&x);
        }
        out.grade_pct = Some(g);
    } else {
        out.absent.push(format!("road.topography: {}", reason(&soc.topography)));
    }

    // Curviness: curves per run, cut at the run's end.
    let any_curv = soc.curviness.is_fitted() || soc.per_road_type.iter().any(|p| p.curviness.is_fitted());
    if any_curv {
        let mut rng = stream(seed, index, Stream::Curviness);
        let mut curves = Vec::new();
        for run in &runs {
            let Some(m): Option<&Curviness> = pick(secondary(soc, run.class).map(|p| &p.curviness), &soc.curviness) else {
                continue;
            };
            let (x0, x1) = (run.a as f64 * ls, run.b as f64 * ls);
            for mut c in simulate_curves(m, x1 - x0, &mut rng).map_err(|e| bad("road.curviness", e.to_string()))? {
                c.start_m += x0;
                c.length_m = c.length_m.min(x1 - c.start_m);
                curves.push(c);
            }
        }
        out.curvature_1pm = Some(curves_to_grid(&curves, ls, n_cells));
        out.curves = curves;
    } else {
        out.absent.push(format!("road.curviness: {}", reason(&soc.curviness)));
    }

    // Roughness and ground type over the whole distance.
    match soc.roughness.params() {
        Some(r) => out.roughness = Some(simulate_roughness(r, n_cells, &mut stream(seed, index, Stream::Roughness))),
        None => out.absent.push(format!("road.roughness: {}", reason(&soc.roughness))),
    }
    match soc.ground_type.params() {
        Some(ch) => {
            let mut rng = stream(seed, index, Stream::GroundType);
            let start = draw_weighted(&ch.exposure_m, &mut rng);
            let sim = simulate_chain(ch, length_m, start, &mut rng).map_err(|e| bad("road.ground_type", e.to_string()))?;
            out.ground_type = Some(runs_to_grid(&sim, ls, n_cells, f64::from));
        }
        None => out.absent.push(format!("road.ground_type: {}", reason(&soc.ground_type))),
    }

    // Point events per run and kind.
    let mut rng = stream(seed, index, Stream::PointEvents);
    let kinds: [(PointEventKind, &Fit<PointEventModel>, &str); 4] = [
        (PointEventKind::StopSign, &soc.stop_signs, "stop_signs"),
        (PointEventKind::GiveWay, &soc.give_way, "give_way"),
        (PointEventKind::TrafficLight, &soc.traffic_lights, "traffic_lights"),
        (PointEventKind::SpeedBump, &soc.speed_bumps, "speed_bumps"),
    ];
    for (kind, global, name) in kinds {
        let per_of = |p: &'_ RoadTypeSecondary| -> bool {
            match kind {
                PointEventKind::StopSign => p.stop_signs.is_fitted(),
                PointEventKind::GiveWay => p.give_way.is_fitted(),
                PointEventKind::TrafficLight => p.traffic_lights.is_fitted(),
                PointEventKind::SpeedBump => p.speed_bumps.is_fitted(),
            }
        };
        if !global.is_fitted() && !soc.per_road_type.iter().any(per_of) {
            out.absent.push(format!("road.{name}: {}", reason(global)));
            continue;
        }
        for run in &runs {
            let per = secondary(soc, run.class).map(|p| match kind {
                PointEventKind::StopSign => &p.stop_signs,
                PointEventKind::GiveWay => &p.give_way,
                PointEventKind::TrafficLight => &p.traffic_lights,
                PointEventKind::SpeedBump => &p.speed_bumps,
            });
            let Some(m) = pick(per, global) else { continue };
            let x0 = run.a as f64 * ls;
            for mut e in simulate_point_events(m, kind, (run.b - run.a) as f64 * ls, &mut rng) {
                e.dist_m += x0;
                out.events.push(e);
            }
        }
    }
    out.events.sort_by(|a, b| a.dist_m.total_cmp(&b.dist_m));
    match soc.unclassified_stops.params() {
        Some(m) => {
            for e in simulate_point_events(m, PointEventKind::StopSign, length_m, &mut rng) {
                let Some(t) = e.standstill_s else { continue };
                out.road_stops.push(Standstill { dist_m: e.dist_m, duration_s: t, is_mission_stop: false });
            }
        }
        None => out.absent.push(format!("road.unclassified_stops: {}", reason(&soc.unclassified_stops))),
    }
    Ok(out)
}

/// The same road driven the other way (Paper 1's mirrored cycles): every cell reversed, grade and
/// curvature negated (an uphill becomes a downhill, a left curve a right one), events and stops at
/// `L - x`. The total potential energy of the pair is zero.
pub fn mirror_road(r: &SampledRoad) -> SampledRoad {
    let len = r.n_cells as f64 * r.spacing_m;
    let rev = |v: &Option<Vec<f64>>, sign: f64| v.as_ref().map(|v| v.iter().rev().map(|x| sign * x).collect::<Vec<f64>>());
    let mut events: Vec<PointEvent> = r.events.iter().map(|e| PointEvent { dist_m: (len - e.dist_m).max(0.0), ..*e }).collect();
    events.reverse();
    let mut road_stops: Vec<Standstill> = r.road_stops.iter().map(|s| Standstill { dist_m: (len - s.dist_m).max(0.0), ..*s }).collect();
    road_stops.reverse();
    let mut curves: Vec<Curve> =
        r.curves.iter().map(|c| Curve { start_m: (len - c.start_m - c.length_m).max(0.0), direction: -c.direction, ..*c }).collect();
    curves.reverse();
    SampledRoad {
        spacing_m: r.spacing_m,
        n_cells: r.n_cells,
        road_type: rev(&r.road_type, 1.0),
        speed_limit_mps: rev(&r.speed_limit_mps, 1.0),
        grade_pct: rev(&r.grade_pct, -1.0),
        curvature_1pm: rev(&r.curvature_1pm, -1.0),
        curves,
        roughness: rev(&r.roughness, 1.0),
        ground_type: rev(&r.ground_type, 1.0),
        events,
        road_stops,
        absent: r.absent.clone(),
    }
}
