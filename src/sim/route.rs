//! The dOC as the simulator reads it: road, weather, traffic and mission parameters over distance
//! (thesis Sect. 2.4, Table 2.2), on one regular grid. Pure: built from a [`MissionOc`] (ingested
//! missions, `import-vecto` outputs) or by hand (tests, synthetic dOCs).
//!
//! Interpolation as Table 2.2: grade, curvature, temperature, pressure, PTO power linear; speed
//! limit, wind, precipitation and traffic density right-continuous piecewise constant; events and
//! mission stops at points.

use crate::models::traffic::{Diagram, DiagramKind};
use crate::oc::{EventKind, GridSignal, MissionOc};

/// What happens at a point of the route.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointKind {
    /// Mission stop (loading, unloading, break): standstill and a cargo change.
    MissionStop,
    /// Stop in traffic (a road stop of an ingested mission, a VECTO `<stop>` row).
    RoadStop,
    /// Stop sign: standstill (for its time, at least a halt).
    StopSign,
    /// Traffic light: standstill for its red time (0 s: green, passed at the legal speed).
    TrafficLight,
    /// Give-way sign: standstill for its time, or a slow-down to `DriverSpec::give_way_kmh`.
    GiveWay,
    /// Speed bump: slow-down to `DriverSpec::speed_bump_kmh`.
    SpeedBump,
}

/// One event on the route.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoutePoint {
    /// Position, m from the start.
    pub s_m: f64,
    /// What it is.
    pub kind: PointKind,
    /// Standstill time, s (0: none).
    pub duration_s: f64,
    /// Payload change applied during the standstill, kg (mission stops only).
    pub payload_change_kg: f64,
}

/// Traffic stream along the route: density and fundamental diagram per grid point (eq. 2.39 or
/// another diagram of `models::traffic::diagram`).
#[derive(Clone, Debug, PartialEq)]
pub struct RouteTraffic {
    /// Density, veh/km/lane, per grid point (piecewise constant; NaN: free flow).
    pub density_veh_per_km: Vec<f64>,
    /// Per grid point: the index into `diagrams` of the diagram that applies there.
    pub diagram_of: Vec<u16>,
    /// The diagrams (one per density series of the dOC's traffic model).
    pub diagrams: Vec<Diagram>,
}

impl RouteTraffic {
    /// One diagram for every grid point.
    pub fn uniform(density_veh_per_km: Vec<f64>, diagram: Diagram) -> RouteTraffic {
        RouteTraffic { diagram_of: vec![0; density_veh_per_km.len()], density_veh_per_km, diagrams: vec![diagram] }
    }

    /// Speed of the traffic stream at grid point `i`, km/h (None: free flow there).
    #[inline]
    pub fn stream_speed_kmph(&self, i: usize) -> Option<f64> {
        let rho = *self.density_veh_per_km.get(i)?;
        if !rho.is_finite() {
            return None;
        }
        let d = self.diagrams.get(*self.diagram_of.get(i)? as usize)?;
        Some(d.speed_kmph(rho))
    }
}

/// A Greenshields diagram from its two parameters (v_f km/h, jam density veh/km/lane).
pub fn greenshields(free_flow_speed_kmph: f64, jam_density_veh_per_km: f64) -> Diagram {
    Diagram::Greenshields { free_flow_speed_kmph, jam_density_veh_per_km }
}

/// The diagram a dOC's traffic road type carries (name and named parameters); the error says what is
/// wrong (unknown diagram, a missing, extra or non-positive parameter).
pub fn doc_diagram(r: &crate::oc::DocTrafficRoadType) -> Result<Diagram, String> {
    let kind = DiagramKind::from_name(&r.diagram)
        .ok_or_else(|| format!("fundamental diagram {:?} is not known ({})", r.diagram, DiagramKind::ALL.map(|k| k.name()).join(", ")))?;
    let names = kind.param_names();
    if let Some((extra, _)) = r.params.iter().find(|(n, _)| !names.contains(&n.as_str())) {
        return Err(format!("{}: parameter {extra:?} is not one of {}", kind.name(), names.join(", ")));
    }
    let p: Vec<f64> = names.iter().map(|n| r.param(n).ok_or_else(|| format!("{}: parameter {n} missing", kind.name()))).collect::<Result<_, _>>()?;
    Diagram::from_params(kind, &p)
}

/// The route the simulator drives.
#[derive(Clone, Debug, PartialEq)]
pub struct SimRoute {
    /// Grid spacing, m.
    pub spacing_m: f64,
    /// Length, m (the last grid point lies at `(n - 1) spacing_m`, `length_m` may be shorter).
    pub length_m: f64,
    /// Grade, %, per grid point.
    pub grade_pct: Vec<f64>,
    /// Curvature, 1/m, per grid point (signed).
    pub curvature_1pm: Vec<f64>,
    /// Legal speed limit, m/s, per grid point.
    pub speed_limit_mps: Vec<f64>,
    /// Heading, rad clockwise from north, per grid point (NaN: unknown).
    pub heading_rad: Vec<f64>,
    /// Road-type code (the road model's class index, eq. 2.21), per grid point (NaN: unknown).
    pub road_type_code: Vec<f64>,
    /// Ambient temperature, deg C, per grid point.
    pub temp_c: Vec<f64>,
    /// Pressure, kPa, per grid point.
    pub pressure_kpa: Vec<f64>,
    /// Wind velocity `(east, north)` the air moves towards, m/s, per grid point (None: calm).
    pub wind_en_mps: Option<Vec<[f64; 2]>>,
    /// Precipitation, mm/h, per grid point (None: dry).
    pub precip_mm_h: Option<Vec<f64>>,
    /// Traffic (None: free flow at the legal speed).
    pub traffic: Option<RouteTraffic>,
    /// PTO power, W, per grid point (None: 0).
    pub pto_w: Option<Vec<f64>>,
    /// Payload at the start, kg (None: the vehicle's reference payload).
    pub payload_kg: Option<f64>,
    /// Events and stops sorted by position.
    pub points: Vec<RoutePoint>,
    /// Route on the map: `(lat, lon)` per grid point, empty when unknown.
    pub latlon: Vec<[f64; 2]>,
    /// Notes on what was assumed while building the route (shown in reports).
    pub notes: Vec<String>,
}

pub use crate::oc::DocSeries;

/// ISA sea-level pressure, kPa: the default where the dOC has no pressure.
pub const DEFAULT_PRESSURE_KPA: f64 = 101.325;
/// ISA sea-level temperature, deg C: the default where the dOC has no temperature.
pub const DEFAULT_TEMP_C: f64 = 15.0;

/// Why a mission cannot become a route.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// The grid is too short or has no spacing.
    #[error("dOC grid has {len} points at spacing {spacing_m} m: need at least 2 points and spacing > 0")]
    Grid {
        /// Points.
        len: usize,
        /// Spacing, m.
        spacing_m: f64,
    },
    /// A value is not usable.
    #[error("dOC {field} at grid point {index} ({s_m:.0} m): {msg}")]
    Value {
        /// Field.
        field: &'static str,
        /// Grid point.
        index: usize,
        /// Position, m.
        s_m: f64,
        /// What is wrong.
        msg: String,
    },
}

/// Fills NaN gaps of a grid signal linearly between known neighbours (ends held); all-NaN gives `default`.
fn fill_linear(v: &[f64], default: f64) -> (Vec<f64>, usize) {
    let known: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_finite()).collect();
    if known.is_empty() {
        return (vec![default; v.len()], v.len());
    }
    let mut out = v.to_vec();
    let mut filled = 0;
    for i in 0..v.len() {
        if v[i].is_finite() {
            continue;
        }
        filled += 1;
        let k = known.partition_point(|&j| j < i);
        out[i] = match (k.checked_sub(1).map(|a| known[a]), known.get(k)) {
            (Some(a), Some(&b)) => v[a] + (v[b] - v[a]) * (i - a) as f64 / (b - a) as f64,
            (Some(a), None) => v[a],
            (None, Some(&b)) => v[b],
            (None, None) => default,
        };
    }
    (out, filled)
}

/// Bearing from point a to point b, rad clockwise from north (local flat approximation).
fn bearing(a: [f64; 2], b: [f64; 2]) -> f64 {
    let dn = (b[0] - a[0]).to_radians();
    let de = (b[1] - a[1]).to_radians() * a[0].to_radians().cos();
    if dn == 0.0 && de == 0.0 { f64::NAN } else { de.atan2(dn) }
}

impl SimRoute {
    /// Linear interpolation of a grid signal at `s_m` (clamped at the ends).
    #[inline]
    pub fn lin(&self, v: &[f64], s_m: f64) -> f64 {
        let x = (s_m / self.spacing_m).max(0.0);
        let i = x as usize;
        if i + 1 >= v.len() {
            return v[v.len() - 1];
        }
        let w = x - i as f64;
        v[i] + (v[i + 1] - v[i]) * w
    }

    /// Grid index holding at `s_m` (right-continuous piecewise constant).
    #[inline]
    pub fn idx(&self, s_m: f64) -> usize {
        ((s_m / self.spacing_m).max(0.0) as usize).min(self.speed_limit_mps.len() - 1)
    }

    /// Builds the route of a mission OC. The payload is taken from the dOC's gross-weight signal
    /// against `empty_mass_kg` (the simulated vehicle's empty mass) where it has one; `None` otherwise.
    /// Where the speed limit is unknown it is taken from the road type (urban 50, rural 80, motorway
    /// 85 km/h: EU truck limits, motorway at the 85 km/h speed-limiter setting of Directive 92/6/EEC's
    /// 90 km/h cap minus a margin), else 80 km/h, and a note says so.
    pub fn from_mission(oc: &MissionOc, empty_mass_kg: f64) -> Result<SimRoute, RouteError> {
        let g = &oc.grid;
        let n = g.len();
        if n < 2 || g.spacing_m.is_nan() || g.spacing_m <= 0.0 {
            return Err(RouteError::Grid { len: n, spacing_m: g.spacing_m });
        }
        let mut notes = Vec::new();
        let get = |s: GridSignal| g.get(s).map(|v| v.to_vec()).unwrap_or_else(|| vec![f64::NAN; n]);
        let (grade, filled) = fill_linear(&get(GridSignal::GradePct), 0.0);
        if filled > 0 {
            notes.push(format!("grade unknown at {filled} of {n} grid points: interpolated (0 % where none is known)"));
        }
        for (i, x) in grade.iter().enumerate() {
            if x.abs() > 40.0 {
                return Err(RouteError::Value { field: "grade_pct", index: i, s_m: g.dist_m(i), msg: format!("{x} % is not a road grade") });
            }
        }
        let (curv, _) = fill_linear(&get(GridSignal::CurvatureInvM), 0.0);
        let lim_raw = get(GridSignal::SpeedLimitMps);
        let rt = get(GridSignal::RoadTypeCode);
        let mut limit = Vec::with_capacity(n);
        let mut guessed = 0;
        for i in 0..n {
            let v = lim_raw[i];
            if v.is_finite() && v > 0.0 {
                limit.push(v);
            } else {
                guessed += 1;
                limit.push(match rt[i].round() as i64 {
                    0 => 50.0 / 3.6,
                    2 => 85.0 / 3.6,
                    _ => 80.0 / 3.6,
                });
            }
        }
        if guessed > 0 {
            notes.push(format!("speed limit unknown at {guessed} of {n} grid points: taken from the road type (50/80/85 km/h, 80 without one)"));
        }
        let (temp, tf) = fill_linear(&get(GridSignal::AmbientTempC), DEFAULT_TEMP_C);
        let (pres, pf) = fill_linear(&get(GridSignal::PressureKpa), DEFAULT_PRESSURE_KPA);
        if tf == n || pf == n {
            notes.push("no ambient temperature or pressure: ISA 15 C / 101.325 kPa".into());
        }
        let lat = get(GridSignal::LatitudeDeg);
        let lon = get(GridSignal::LongitudeDeg);
        let latlon: Vec<[f64; 2]> = if lat.iter().zip(&lon).filter(|(a, b)| a.is_finite() && b.is_finite()).count() >= 2 {
            let (la, _) = fill_linear(&lat, 0.0);
            let (lo, _) = fill_linear(&lon, 0.0);
            la.into_iter().zip(lo).map(|(a, b)| [a, b]).collect()
        } else {
            Vec::new()
        };
        let heading: Vec<f64> = if latlon.is_empty() {
            vec![f64::NAN; n]
        } else {
            (0..n).map(|i| if i + 1 < n { bearing(latlon[i], latlon[i + 1]) } else { bearing(latlon[i - 1], latlon[i]) }).collect()
        };
        let length_m = if oc.summary.distance_m.is_finite() && oc.summary.distance_m > 0.0 {
            oc.summary.distance_m.min((n - 1) as f64 * g.spacing_m)
        } else {
            (n - 1) as f64 * g.spacing_m
        };
        // Payload from gross weight: median of the first known values, and after each mission stop.
        let mass = get(GridSignal::MassKg);
        let median_in = |a: f64, b: f64| -> Option<f64> {
            let i0 = ((a / g.spacing_m).max(0.0) as usize).min(n);
            let i1 = ((b / g.spacing_m).max(0.0) as usize).min(n);
            let mut v: Vec<f64> = mass[i0..i1.max(i0)].iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
            if v.is_empty() {
                return None;
            }
            v.sort_by(f64::total_cmp);
            Some(v[v.len() / 2])
        };
        let payload0 = median_in(0.0, 2000.0_f64.min(length_m)).map(|m| (m - empty_mass_kg).max(0.0));
        let mut points = Vec::new();
        let mut last_payload = payload0;
        let mut evs: Vec<_> = oc.events.iter().filter(|e| e.dist_m.is_finite()).collect();
        evs.sort_by(|a, b| a.dist_m.total_cmp(&b.dist_m));
        for (k, e) in evs.iter().enumerate() {
            let dur = if e.duration_s.is_finite() { e.duration_s.max(0.0) } else { 0.0 };
            let kind = match e.kind {
                EventKind::MissionStop => PointKind::MissionStop,
                EventKind::RoadStop => PointKind::RoadStop,
                EventKind::StopSign => PointKind::StopSign,
                EventKind::TrafficLight => PointKind::TrafficLight,
                EventKind::GiveWay => PointKind::GiveWay,
                EventKind::SpeedBump => PointKind::SpeedBump,
                EventKind::GnssOutage | EventKind::GnssJump | EventKind::DataGap => continue,
            };
            let s = e.dist_m.clamp(0.0, length_m);
            let mut change = 0.0;
            if kind == PointKind::MissionStop {
                let next = evs[k + 1..].iter().find(|x| x.kind == EventKind::MissionStop).map_or(length_m, |x| x.dist_m);
                if let (Some(before), Some(after)) = (last_payload, median_in(s + 50.0, (s + 2000.0).min(next))) {
                    let after = (after - empty_mass_kg).max(0.0);
                    change = after - before;
                    last_payload = Some(after);
                }
            }
            points.push(RoutePoint { s_m: s, kind, duration_s: dur, payload_change_kg: change });
        }
        Ok(SimRoute {
            spacing_m: g.spacing_m,
            length_m,
            grade_pct: grade,
            curvature_1pm: curv,
            speed_limit_mps: limit,
            heading_rad: heading,
            road_type_code: rt,
            temp_c: temp,
            pressure_kpa: pres,
            wind_en_mps: None,
            precip_mm_h: None,
            traffic: None,
            pto_w: None,
            payload_kg: payload0,
            points,
            latlon,
            notes,
        })
    }

    /// Applies the series over time a dOC carries beyond the mission OC contract (a synthetic dOC's
    /// `/weather/wind_east_mps`, `/weather/wind_north_mps`, `/weather/precipitation_mm_per_h`,
    /// `/mission/pto_power_kw`, `/traffic/<road type>/density_veh_per_km`; see `mcapio::synth`), each
    /// sampled at every grid point's passing time `grid_t_ns` (the last sample at or before it: the
    /// series are piecewise constant over their step). A series that is absent leaves its field as it
    /// was (calm, dry, no PTO, free flow). Adds a note per series applied.
    ///
    /// Traffic (thesis Sect. 2.3.4, eq. 2.39): at grid point i of road-type code c, the density series
    /// of the traffic road type the dOC's traffic model (`series.traffic`) maps c to, with that road
    /// type's diagram; a grid point whose code no road type claims (or that has none) is free flow. The
    /// notes say whether traffic was applied, on how many grid points, or why not.
    pub fn apply_series(&mut self, grid_t_ns: &[u64], series: &DocSeries) {
        let n = self.grade_pct.len();
        if grid_t_ns.len() != n {
            self.notes.push(format!("dOC series not applied: {} grid times for {n} grid points", grid_t_ns.len()));
            return;
        }
        let sample = |name: &str| -> Option<Vec<f64>> {
            let (t, v) = series.get(name)?;
            if t.is_empty() || t.len() != v.len() {
                return None;
            }
            Some(
                grid_t_ns
                    .iter()
                    .map(|&tk| {
                        let i = t.partition_point(|&x| x <= tk);
                        let x = v[i.saturating_sub(1)];
                        if x.is_finite() { x } else { 0.0 }
                    })
                    .collect(),
            )
        };
        if let (Some(e), Some(nn)) = (sample("/weather/wind_east_mps"), sample("/weather/wind_north_mps")) {
            let mean = e.iter().zip(&nn).map(|(a, b)| a.hypot(*b)).sum::<f64>() / n.max(1) as f64;
            self.wind_en_mps = Some(e.into_iter().zip(nn).map(|(a, b)| [a, b]).collect());
            self.notes.push(format!("wind from the dOC's /weather/wind_*_mps (mean {mean:.1} m/s)"));
        }
        if let Some(p) = sample("/weather/precipitation_mm_per_h") {
            let wet = p.iter().filter(|x| **x > 0.1).count();
            self.precip_mm_h = Some(p);
            self.notes.push(format!("precipitation from the dOC's /weather/precipitation_mm_per_h ({wet} of {n} grid points wet)"));
        }
        if let Some(p) = sample("/mission/pto_power_kw") {
            self.pto_w = Some(p.into_iter().map(|kw| kw * 1000.0).collect());
            self.notes.push("PTO power from the dOC's /mission/pto_power_kw".into());
        }
        self.apply_traffic(grid_t_ns, series, &sample);
    }

    fn apply_traffic(&mut self, grid_t_ns: &[u64], series: &DocSeries, sample: &dyn Fn(&str) -> Option<Vec<f64>>) {
        let n = grid_t_ns.len();
        let has_density = series.topics.keys().any(|k| k.starts_with("/traffic/"));
        let Some(t) = &series.traffic else {
            self.notes.push(if has_density {
                "traffic not applied: the dOC has density series but no traffic model (opcycle.traffic metadata)".into()
            } else {
                "traffic not applied: the dOC carries no traffic model".into()
            });
            return;
        };
        let mut density = vec![f64::NAN; n];
        let mut diagram_of = vec![0u16; n];
        let mut diagrams = Vec::new();
        let mut used = Vec::new();
        // Sect. 2.3.4: density per road type and speed sign. The series of a posted limit apply first,
        // on the grid points of their classes whose legal limit is that limit (within 0.5 km/h); the
        // road type's own series then fills the points left (its other limits, or no limit model).
        let mut order: Vec<&crate::oc::DocTrafficRoadType> = t.road_types.iter().filter(|r| r.speed_limit_kmph.is_some()).collect();
        order.extend(t.road_types.iter().filter(|r| r.speed_limit_kmph.is_none()));
        for r in order {
            let topic = format!("/traffic/{}/density_veh_per_km", r.name);
            let diagram = match doc_diagram(r) {
                Ok(d) => d,
                Err(e) => {
                    self.notes.push(format!("traffic of {} not applied: {e}", r.name));
                    continue;
                }
            };
            let Some(d) = sample(&topic).filter(|_| diagrams.len() < u16::MAX as usize) else {
                self.notes.push(format!("traffic of {} not applied: no {topic} series", r.name));
                continue;
            };
            let k = diagrams.len() as u16;
            diagrams.push(diagram);
            let mut on = 0usize;
            let mut sum = 0.0;
            for i in 0..n {
                let c = self.road_type_code.get(i).copied().unwrap_or(f64::NAN);
                let limit_ok = r.speed_limit_kmph.is_none_or(|l| self.speed_limit_mps.get(i).is_some_and(|v| (v * 3.6 - l).abs() < 0.5));
                if c.is_finite() && c >= 0.0 && r.road_type_codes.contains(&(c.round() as u32)) && density[i].is_nan() && limit_ok {
                    density[i] = d[i];
                    diagram_of[i] = k;
                    on += 1;
                    sum += d[i];
                }
            }
            if on > 0 {
                let which = match r.speed_limit_kmph {
                    Some(l) => format!("the density model of the posted limit {l} km/h"),
                    None if t.road_types.iter().any(|x| x.speed_limit_kmph.is_some() && x.road_type == r.road_type) => {
                        "the road type's density model (fallback: no model of the point's posted limit)".to_string()
                    }
                    None => "the road type's density model".to_string(),
                };
                used.push(format!(
                    "{} on {on} of {n} grid points ({which}; mean density {:.1} veh/km/lane; {})",
                    r.name,
                    sum / on as f64,
                    diagram.describe()
                ));
            }
        }
        if used.is_empty() {
            self.notes.push("traffic not applied: no grid point's road type has a traffic road type in the dOC's traffic model".into());
            return;
        }
        self.notes.push(format!("traffic from the dOC's /traffic/*/density_veh_per_km: {}", used.join("; ")));
        self.traffic = Some(RouteTraffic { density_veh_per_km: density, diagram_of, diagrams });
    }

    /// A flat, straight, calm route at ISA conditions with a constant speed limit (tests, benchmarks).
    pub fn uniform(length_m: f64, spacing_m: f64, limit_mps: f64, grade_pct: f64) -> SimRoute {
        let n = (length_m / spacing_m).ceil() as usize + 1;
        SimRoute {
            spacing_m,
            length_m,
            grade_pct: vec![grade_pct; n],
            curvature_1pm: vec![0.0; n],
            speed_limit_mps: vec![limit_mps; n],
            heading_rad: vec![0.0; n],
            road_type_code: vec![f64::NAN; n],
            temp_c: vec![DEFAULT_TEMP_C; n],
            pressure_kpa: vec![DEFAULT_PRESSURE_KPA; n],
            wind_en_mps: None,
            precip_mm_h: None,
            traffic: None,
            pto_w: None,
            payload_kg: None,
            points: Vec::new(),
            latlon: Vec::new(),
            notes: Vec::new(),
        }
    }
}
