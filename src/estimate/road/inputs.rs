//! From a mission OC (as ingest wrote it) to the estimator inputs: the distance grid, map point events,
//! standstills and mass samples; and the pooling of several missions into one input.
//!
//! Rules (documented in `docs/estimate-road.md`):
//! * Grid cells that are infinite, a speed limit <= 0, or a road-type code that is not a class index become
//!   NaN (missing) with a note; NaN cells are counted per signal.
//! * `road_stop` / `mission_stop` events are standstills (distance, duration); events with a non-finite or
//!   negative distance or duration are skipped with a note.
//! * Map events (`stop_sign`, `give_way`, `traffic_light`, `speed_bump`) are point events. A map event with
//!   no logged standstill within `match_radius_m` whose lowest grid speed within `match_radius_m` is at
//!   least `min_passing_speed_mps` was *passed without stopping*: give way and traffic light get standstill
//!   time 0 and that lowest speed as the recommended (passing) speed (eq. 2.16-2.17), a speed bump gets the
//!   passing speed; a stop sign gets no mark (a stop shorter than ingest's `min_standstill_s` is not logged).
//!   Events with a logged standstill nearby get its duration inside the road fit (`attach_standstills`).
//! * Pooling lays the missions end to end with one NaN cell between them, so no AR(1) difference, Markov
//!   transition or curve spans two missions; events and standstills are offset accordingly.

use serde::{Deserialize, Serialize};

use super::config::EstimateRoadConfig;
use crate::models::mission::MassSample;
use crate::models::road::{PointEvent, PointEventKind, RoadGrid, Standstill};
use crate::oc::{EventKind, GridSignal, MissionOc};

/// Where one pooled (or the single) mission came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceMission {
    /// Mission OC file.
    pub path: String,
    /// Customer.
    pub customer: String,
    /// Vehicle.
    pub vehicle: String,
    /// Source log.
    pub log: String,
    /// Mission index in the log.
    pub mission_index: usize,
    /// Mission start, ns since the Unix epoch.
    pub start_ns: u64,
    /// Grid cells of this mission.
    pub n_cells: usize,
    /// First cell of this mission in the (pooled) grid.
    pub first_cell: usize,
    /// Start of this mission in the mission models' distance (missions end to end, no separator), m.
    pub mission_offset_m: f64,
    /// Variance that GNSS altitude noise adds to the grade (ingest's estimate), %^2; None when unknown.
    pub grade_noise_var_pct2: Option<f64>,
}

/// One mission's part of the mission models.
#[derive(Clone, Debug, Default)]
pub struct MissionPart {
    /// Length, m.
    pub length_m: f64,
    /// Standstills in this mission's own distance.
    pub standstills: Vec<Standstill>,
    /// Mass samples in this mission's own distance.
    pub mass: Vec<MassSample>,
}

/// Owned estimator inputs of one mission or of a pool.
#[derive(Clone, Debug, Default)]
pub struct RoadInputs {
    /// Output name (mission stem or pool name).
    pub name: String,
    /// Grid spacing L_s, m.
    pub spacing_m: f64,
    /// Passing time of each cell, ns (the MCAP plots use it as log time).
    pub t_ns: Vec<u64>,
    /// Vehicle speed, m/s.
    pub speed_mps: Option<Vec<f64>>,
    /// Speed limit, m/s.
    pub speed_limit_mps: Option<Vec<f64>>,
    /// Grade, %.
    pub grade_pct: Option<Vec<f64>>,
    /// Measured altitude, m: the grid altitude of missions whose grade comes from GNSS (ingest's
    /// `grade_noise_var_pct2` not 0); None for exact profiles (imported VECTO cycles), whose grade is fitted.
    pub altitude_m: Option<Vec<f64>>,
    /// Curvature, 1/m.
    pub curvature_1pm: Option<Vec<f64>>,
    /// Road-type code (class index).
    pub road_type_code: Option<Vec<f64>>,
    /// Gross combination mass, kg.
    pub mass_kg: Option<Vec<f64>>,
    /// Map point events in grid distance.
    pub events: Vec<PointEvent>,
    /// Standstills in grid distance.
    pub standstills: Vec<Standstill>,
    /// Per-mission parts for the mission models.
    pub parts: Vec<MissionPart>,
    /// Sources.
    pub sources: Vec<SourceMission>,
    /// What the conversion changed or dropped.
    pub notes: Vec<String>,
}

impl RoadInputs {
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.t_ns.len()
    }

    /// The estimator's grid view.
    pub fn grid(&self) -> RoadGrid<'_> {
        RoadGrid {
            spacing_m: self.spacing_m,
            n_cells: self.n_cells(),
            speed_limit_mps: self.speed_limit_mps.as_deref(),
            grade_pct: self.grade_pct.as_deref(),
            altitude_m: self.altitude_m.as_deref(),
            curvature_1pm: self.curvature_1pm.as_deref(),
            road_type_code: self.road_type_code.as_deref(),
            ground_type_code: None,
            roughness: None,
        }
    }

    /// `(name, values)` of every grid signal present, in a fixed order.
    pub fn signals(&self) -> Vec<(&'static str, &[f64])> {
        let all = [
            ("speed_mps", &self.speed_mps),
            ("speed_limit_mps", &self.speed_limit_mps),
            ("grade_pct", &self.grade_pct),
            ("curvature_1pm", &self.curvature_1pm),
            ("road_type_code", &self.road_type_code),
            ("mass_kg", &self.mass_kg),
        ];
        all.into_iter().filter_map(|(n, v)| v.as_deref().map(|v| (n, v))).collect()
    }
}

/// Replace invalid cells by NaN; returns how many were replaced.
fn sanitise(v: &mut [f64], ok: impl Fn(f64) -> bool) -> usize {
    let mut n = 0;
    for x in v.iter_mut() {
        if !x.is_nan() && !ok(*x) {
            *x = f64::NAN;
            n += 1;
        }
    }
    n
}

fn point_kind(k: EventKind) -> Option<PointEventKind> {
    Some(match k {
        EventKind::StopSign => PointEventKind::StopSign,
        EventKind::GiveWay => PointEventKind::GiveWay,
        EventKind::TrafficLight => PointEventKind::TrafficLight,
        EventKind::SpeedBump => PointEventKind::SpeedBump,
        _ => return None,
    })
}

/// Converts one mission OC (read from `path`) into estimator inputs.
pub fn from_mission(oc: &MissionOc, path: &str, cfg: &EstimateRoadConfig) -> RoadInputs {
    let s = &oc.summary;
    let g = &oc.grid;
    let n = g.len();
    let n_classes = cfg.road_types.len() as f64;
    let mut notes = Vec::new();
    let mut take = |sig: GridSignal, ok: &dyn Fn(f64) -> bool, what: &str| -> Option<Vec<f64>> {
        let mut v = g.get(sig)?.to_vec();
        let bad = sanitise(&mut v, ok);
        if bad > 0 {
            notes.push(format!("{}: {bad} cell(s) {what}: set to missing", sig.name()));
        }
        Some(v)
    };
    let finite = |x: f64| x.is_finite();
    let speed_mps = take(GridSignal::SpeedMps, &|x| x.is_finite() && x >= 0.0, "not finite or negative");
    let speed_limit_mps = take(GridSignal::SpeedLimitMps, &|x| x.is_finite() && x > 0.0, "not finite or <= 0");
    let grade_pct = take(GridSignal::GradePct, &finite, "infinite");
    // Exact profiles (ingest reports no grade noise: imported VECTO cycles) keep the grade fit.
    let altitude_m = if s.grade_noise_var_pct2 == 0.0 { None } else { take(GridSignal::AltitudeM, &finite, "infinite") };
    let curvature_1pm = take(GridSignal::CurvatureInvM, &finite, "infinite");
    let road_type_code = take(
        GridSignal::RoadTypeCode,
        &|x| x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x < n_classes,
        "not a road-type class index (0..number of road_types)",
    );
    let mass_kg = take(GridSignal::MassKg, &|x| x.is_finite() && x > 0.0, "not finite or <= 0");
    let ls = g.spacing_m;
    let length_m = n as f64 * ls;

    let mut standstills = Vec::new();
    let mut events = Vec::new();
    let mut skipped = 0usize;
    for e in &oc.events {
        let dist_ok = e.dist_m.is_finite() && e.dist_m >= 0.0;
        match e.kind {
            EventKind::RoadStop | EventKind::MissionStop => {
                if dist_ok && e.duration_s.is_finite() && e.duration_s > 0.0 {
                    standstills.push(Standstill { dist_m: e.dist_m, duration_s: e.duration_s, is_mission_stop: e.kind == EventKind::MissionStop });
                } else {
                    skipped += 1;
                }
            }
            k => {
                if let Some(kind) = point_kind(k) {
                    if dist_ok {
                        events.push(PointEvent { dist_m: e.dist_m, kind, standstill_s: None, recommended_speed_mps: None });
                    } else {
                        skipped += 1;
                    }
                }
            }
        }
    }
    if skipped > 0 {
        notes.push(format!("{skipped} event(s) with a non-finite or negative distance or duration: skipped"));
    }
    let passed = mark_passing(&mut events, &standstills, speed_mps.as_deref(), ls, cfg);
    if passed > 0 {
        notes.push(format!(
            "{passed} map event(s) passed without stopping: passing speed as recommended speed (give way, traffic light also standstill 0 s)"
        ));
    }
    let mass: Vec<MassSample> = mass_kg
        .as_deref()
        .map(|v| v.iter().enumerate().filter(|(_, m)| m.is_finite()).map(|(k, &m)| MassSample { dist_m: k as f64 * ls, mass_kg: m }).collect())
        .unwrap_or_default();
    let source = SourceMission {
        path: path.to_string(),
        customer: s.id.customer.clone(),
        vehicle: s.id.vehicle.clone(),
        log: s.id.log.clone(),
        mission_index: s.id.index,
        start_ns: s.start_ns,
        n_cells: n,
        first_cell: 0,
        mission_offset_m: 0.0,
        grade_noise_var_pct2: s.grade_noise_var_pct2.is_finite().then_some(s.grade_noise_var_pct2),
    };
    RoadInputs {
        name: s.id.stem(),
        spacing_m: ls,
        t_ns: g.t_ns.clone(),
        speed_mps,
        speed_limit_mps,
        grade_pct,
        altitude_m,
        curvature_1pm,
        road_type_code,
        mass_kg,
        parts: vec![MissionPart { length_m, standstills: standstills.clone(), mass }],
        events,
        standstills,
        sources: vec![source],
        notes,
    }
}

/// The passing rule of the module docs; returns how many events it marked.
fn mark_passing(events: &mut [PointEvent], standstills: &[Standstill], speed: Option<&[f64]>, ls: f64, cfg: &EstimateRoadConfig) -> usize {
    let Some(speed) = speed else { return 0 };
    let r = cfg.events.match_radius_m;
    let mut n = 0;
    for e in events.iter_mut() {
        if standstills.iter().any(|s| (s.dist_m - e.dist_m).abs() <= r) {
            continue;
        }
        let a = ((e.dist_m - r) / ls).floor().max(0.0) as usize;
        let b = (((e.dist_m + r) / ls).floor() as usize + 1).min(speed.len());
        let v = speed.get(a..b).unwrap_or(&[]).iter().copied().filter(|x| x.is_finite()).fold(f64::INFINITY, f64::min);
        if !(v.is_finite() && v >= cfg.events.min_passing_speed_mps) {
            continue;
        }
        match e.kind {
            PointEventKind::GiveWay | PointEventKind::TrafficLight => {
                e.standstill_s = Some(0.0);
                e.recommended_speed_mps = Some(v);
            }
            PointEventKind::SpeedBump => e.recommended_speed_mps = Some(v),
            PointEventKind::StopSign => continue,
        }
        n += 1;
    }
    n
}

fn concat(parts: &[RoadInputs], get: impl Fn(&RoadInputs) -> &Option<Vec<f64>>) -> Option<Vec<f64>> {
    if parts.iter().all(|p| get(p).is_none()) {
        return None;
    }
    let mut out = Vec::new();
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            out.push(f64::NAN);
        }
        match get(p) {
            Some(v) => out.extend_from_slice(v),
            None => out.extend(std::iter::repeat_n(f64::NAN, p.n_cells())),
        }
    }
    Some(out)
}

/// Pools missions (same spacing, checked by the caller) end to end with a NaN cell between them.
pub fn pool(name: &str, mut parts: Vec<RoadInputs>) -> RoadInputs {
    parts.sort_by(|a, b| a.sources.first().map(|s| (s.start_ns, &s.path)).cmp(&b.sources.first().map(|s| (s.start_ns, &s.path))));
    let spacing_m = parts.first().map_or(0.0, |p| p.spacing_m);
    let mut out = RoadInputs {
        name: name.to_string(),
        spacing_m,
        speed_mps: concat(&parts, |p| &p.speed_mps),
        speed_limit_mps: concat(&parts, |p| &p.speed_limit_mps),
        grade_pct: concat(&parts, |p| &p.grade_pct),
        altitude_m: concat(&parts, |p| &p.altitude_m),
        curvature_1pm: concat(&parts, |p| &p.curvature_1pm),
        road_type_code: concat(&parts, |p| &p.road_type_code),
        mass_kg: concat(&parts, |p| &p.mass_kg),
        ..Default::default()
    };
    let mut mission_offset = 0.0;
    for (i, p) in parts.into_iter().enumerate() {
        if i > 0 {
            let last = out.t_ns.last().copied().unwrap_or(0);
            out.t_ns.push(last);
        }
        let first_cell = out.t_ns.len();
        let off = first_cell as f64 * spacing_m;
        out.t_ns.extend_from_slice(&p.t_ns);
        out.events.extend(p.events.iter().map(|e| PointEvent { dist_m: e.dist_m + off, ..*e }));
        out.standstills.extend(p.standstills.iter().map(|s| Standstill { dist_m: s.dist_m + off, ..*s }));
        for mut s in p.sources {
            s.first_cell += first_cell;
            s.mission_offset_m += mission_offset;
            out.notes.extend(p.notes.iter().map(|n| format!("{}: {n}", s.path)));
            out.sources.push(s);
        }
        mission_offset += p.parts.iter().map(|m| m.length_m).sum::<f64>();
        out.parts.extend(p.parts);
    }
    out
}
