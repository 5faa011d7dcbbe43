//! One synthetic dOC from an sOC: the road and mission sampled over distance, the time base from a
//! VECTO-style target speed, the route, weather and traffic over time, assembled into the same
//! [`MissionOc`] that ingest produces (plus the series the mission contract has no place for).
//!
//! Target speed and time base (ours): a dOC describes the road, not a driver, so the `speed_mps` grid
//! signal is the *target* speed a VECTO cycle would hold (`<v>`): the speed limit (or `default_speed_kmh`
//! where the sOC has none), lowered to the recommended speed at a give way, traffic light or speed bump
//! that is passed, and 0 in the cell of a stop (a sign with a standstill mark of at least 1 s, a road stop,
//! a mission stop). The passing time of the grid points integrates `L_s / v` at the target speed (the speed
//! limit across stop cells) plus the standstill times. `moving_s` is the moving part of that time.

use super::SynthError;
use super::mission::{SampledMission, mirror_mission, reference_mission, sample_mission, sample_pto};
use super::road::{SampledRoad, mirror_road, sample_road};
use super::route::{Route, RouteOrigin, integrate_route};
use super::traffic::{TrafficRoadTypes, doc_traffic, resolve_traffic_map, series_name};
use super::weather::{SampledWeather, WeatherSettings, sample_traffic, sample_weather, season_and_start};
use crate::models::mission::MissionSoc;
use crate::models::road::{PointEventKind, RoadSoc};
use crate::models::season::Season;
use crate::models::traffic::TrafficSoc;
use crate::models::weather::WeatherSoc;
use crate::oc::{DistanceGrid, DocTraffic, Event, EventKind, GnssFix, GridSignal, MissionId, MissionOc, MissionSummary, TimeSeries};

/// A sign's standstill mark below this is a pass, not a stop, s (below any logged standstill).
pub const MIN_STOP_S: f64 = 1.0;

/// What a synthesis draws from.
#[derive(Clone, Copy, Debug)]
pub struct SynthInputs<'a> {
    /// Road sOC.
    pub road: &'a RoadSoc,
    /// Mission sOC.
    pub mission: &'a MissionSoc,
    /// Weather sOC and its local offset from UTC, s.
    pub weather: Option<(&'a WeatherSoc, i64)>,
    /// Traffic sOC and its local offset from UTC, s.
    pub traffic: Option<(&'a TrafficSoc, i64)>,
    /// Reference mission: fixes distance, mission stops, cargo and start time (Fig. 3.2).
    pub reference: Option<&'a MissionOc>,
}

/// Settings of a synthesis (the `[synth]` table after validation).
#[derive(Clone, Debug, PartialEq)]
pub struct SynthSettings {
    /// Run seed.
    pub seed: u64,
    /// Mission distance, m (None: the reference's, else the road sOC's length).
    pub distance_m: Option<f64>,
    /// Weather and traffic duration, days (None: the mission's duration).
    pub days: Option<f64>,
    /// Base start, Unix s (a reference's start replaces it).
    pub start_s: i64,
    /// Route origin.
    pub origin: RouteOrigin,
    /// Altitude at the start, m (a reference's first altitude replaces it).
    pub start_altitude_m: f64,
    /// Target speed where the sOC has no speed limit, km/h.
    pub default_speed_kmh: f64,
    /// Weather sampler settings.
    pub weather: WeatherSettings,
    /// One GNSS track point per this many grid points.
    pub track_every: usize,
    /// Detector road type -> road-model class names (`[synth] traffic_road_types`; empty: same names).
    pub traffic_road_types: TrafficRoadTypes,
    /// Identity written into the dOCs: customer, vehicle, log stem.
    pub customer: String,
    /// Vehicle.
    pub vehicle: String,
    /// Log stem (dOC i is `<log>.m<i>`, its mirror `<log>-mirror.m<i>`).
    pub log: String,
}

/// A series over time that the mission contract has no signal for (weather, traffic, PTO).
#[derive(Clone, Debug, PartialEq)]
pub struct TimeTopic {
    /// Topic name, e.g. `/weather/temperature_c`.
    pub topic: String,
    /// Times, ns since the Unix epoch.
    pub t_ns: Vec<u64>,
    /// Values.
    pub values: Vec<f64>,
}

/// Per-dOC figures for the report.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DocStats {
    /// Length, m.
    pub length_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Road stops (at signs and unclassified).
    pub road_stops: usize,
    /// Mission stops.
    pub mission_stops: usize,
    /// Map point events.
    pub point_events: usize,
    /// Curves.
    pub curves: usize,
    /// Distance-weighted grade variance, %^2 (None without grade).
    pub grade_variance_pct2: Option<f64>,
    /// Season drawn.
    pub season: Option<String>,
}

/// One synthetic dOC.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthDoc {
    /// dOC index.
    pub index: u64,
    /// True for the mirrored twin of dOC `index`.
    pub mirror: bool,
    /// The dOC in the mission OC data model.
    pub oc: MissionOc,
    /// Extra grid series (name, one value per grid point): roughness, ground type, heading, wind.
    pub grid_extra: Vec<(String, Vec<f64>)>,
    /// Series over time.
    pub series: Vec<TimeTopic>,
    /// The traffic model that applies the `/traffic/...` density series (None: no traffic).
    pub traffic: Option<DocTraffic>,
    /// Absent models, `part.model: reason`.
    pub absent: Vec<String>,
    /// Report figures.
    pub stats: DocStats,
}

fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().max(0.0) as u64
}

/// Linear interpolation of hourly `v` (at `t_s`) at time `t`, held at the ends.
fn interp(t_s: &[i64], v: &[f64], t: f64) -> f64 {
    if t_s.is_empty() || v.len() != t_s.len() {
        return f64::NAN;
    }
    let x = (t - t_s[0] as f64) / 3600.0;
    if x <= 0.0 {
        return v[0];
    }
    let k = x.floor() as usize;
    if k + 1 >= v.len() {
        return v[v.len() - 1];
    }
    let f = x - k as f64;
    v[k] * (1.0 - f) + v[k + 1] * f
}

/// The number of grid cells of a dOC and the distance it stands for.
pub fn n_cells(inp: &SynthInputs<'_>, set: &SynthSettings) -> Result<usize, SynthError> {
    let ls = inp.road.spacing_m;
    let d = set.distance_m.or_else(|| inp.reference.map(|r| r.summary.distance_m)).unwrap_or(inp.road.length_m);
    if !(d.is_finite() && d >= ls && ls > 0.0) {
        return Err(SynthError::Usage(format!("mission distance {d} m is not at least one grid cell of {ls} m")));
    }
    Ok((d / ls).floor() as usize)
}

/// Sample dOC `index` (and its mirror when `mirror`).
pub fn synthesize(inp: &SynthInputs<'_>, set: &SynthSettings, index: u64, mirror: bool) -> Result<Vec<SynthDoc>, SynthError> {
    let n = n_cells(inp, set)?;
    let ls = inp.road.spacing_m;
    let road = sample_road(inp.road, n, set.seed, index)?;
    let mission = match inp.reference {
        Some(r) => {
            let mut m = reference_mission(r, ls, n);
            if !inp.mission.pto.is_fitted() {
                m.absent.push("mission.pto: not in the mission sOC".into());
            }
            m
        }
        None => sample_mission(inp.mission, ls, n, set.seed, index),
    };
    let (base_start, fixed) = match inp.reference {
        Some(r) => ((r.summary.start_ns / 1_000_000_000) as i64, true),
        None => (set.start_s, false),
    };
    let offset = inp.weather.map_or(0, |w| w.1);
    let (season, start_s) = season_and_start(inp.weather.map(|w| w.0), offset, base_start, fixed, set.seed, index);
    let start_alt = inp
        .reference
        .and_then(|r| r.grid.get(GridSignal::AltitudeM).and_then(|a| a.iter().copied().find(|x| x.is_finite())))
        .unwrap_or(set.start_altitude_m);
    let mut out = vec![assemble(inp, set, index, false, &road, &mission, season, start_s, start_alt)?];
    if mirror {
        let r2 = mirror_road(&road);
        let m2 = mirror_mission(&mission, n as f64 * ls);
        let end_alt = altitude(&road, start_alt).last().copied().unwrap_or(start_alt);
        out.push(assemble(inp, set, index, true, &r2, &m2, season, start_s, end_alt)?);
    }
    Ok(out)
}

/// Altitude at the grid points by integrating the grade (linear between points, Table 2.2). A run whose
/// road type has no topography model (grade NaN) is taken as level, so the altitude after it stays known.
fn altitude(road: &SampledRoad, start_alt: f64) -> Vec<f64> {
    let Some(g) = &road.grade_pct else {
        return Vec::new();
    };
    let mut a = Vec::with_capacity(g.len() + 1);
    let mut h = start_alt;
    a.push(h);
    for x in g {
        if x.is_finite() {
            h += x / 100.0 * road.spacing_m;
        }
        a.push(h);
    }
    a
}

struct Stop {
    dist_m: f64,
    duration_s: f64,
    kind: EventKind,
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    inp: &SynthInputs<'_>,
    set: &SynthSettings,
    index: u64,
    mirror: bool,
    road: &SampledRoad,
    mission: &SampledMission,
    season: Option<Season>,
    start_s: i64,
    start_alt: f64,
) -> Result<SynthDoc, SynthError> {
    let n = road.n_cells;
    let ls = road.spacing_m;
    let vdef = set.default_speed_kmh / 3.6;
    let vlim: Vec<f64> = match &road.speed_limit_mps {
        Some(v) => v.iter().map(|x| if x.is_finite() && *x > 0.0 { *x } else { vdef }).collect(),
        None => vec![vdef; n],
    };
    let mut target = vlim.clone();
    let cell = |x: f64| ((x / ls).floor().max(0.0) as usize).min(n.saturating_sub(1));
    // Stops: signs with a standstill, unclassified road stops, mission stops.
    let mut stops: Vec<Stop> = Vec::new();
    for e in &road.events {
        match (e.kind.can_stop(), e.standstill_s) {
            (true, Some(t)) if t >= MIN_STOP_S => stops.push(Stop { dist_m: e.dist_m, duration_s: t, kind: EventKind::RoadStop }),
            _ => {
                if let Some(v) = e.recommended_speed_mps.filter(|v| *v > 0.0) {
                    let k = cell(e.dist_m);
                    target[k] = target[k].min(v);
                }
            }
        }
    }
    stops.extend(road.road_stops.iter().map(|s| Stop { dist_m: s.dist_m, duration_s: s.duration_s, kind: EventKind::RoadStop }));
    stops.extend(mission.stops.iter().map(|s| Stop { dist_m: s.dist_m, duration_s: s.duration_s, kind: EventKind::MissionStop }));
    stops.sort_by(|a, b| a.dist_m.total_cmp(&b.dist_m));
    let mut stop_time = vec![0.0; n];
    for s in &stops {
        let k = cell(s.dist_m);
        stop_time[k] += s.duration_s;
        target[k] = 0.0;
    }
    // Time base.
    let v_move: Vec<f64> = (0..n).map(|k| if target[k] > 0.0 { target[k] } else { vlim[k] }).collect();
    let mut t = Vec::with_capacity(n + 1);
    let mut tt = start_s as f64;
    let mut moving = 0.0;
    for k in 0..n {
        t.push(tt);
        moving += ls / v_move[k];
        tt += ls / v_move[k] + stop_time[k];
    }
    let end_s = tt;
    // Arrival time at distance x inside its cell (stops of the cell before x count).
    let time_at = |x: f64, before_stops: f64| -> f64 {
        let k = cell(x);
        t[k] + (x - k as f64 * ls).max(0.0) / v_move[k] + before_stops
    };
    let route: Route = integrate_route(road.curvature_1pm.as_deref(), n, ls, &set.origin);

    // Weather and traffic over time.
    let duration_s = match set.days {
        Some(d) => d * 86_400.0,
        None => end_s - start_s as f64,
    };
    let hours = (duration_s / 3600.0).ceil().max(0.0) as usize + 1;
    let mut absent = road.absent.clone();
    absent.extend(mission.absent.iter().cloned());
    let weather: Option<SampledWeather> = match (inp.weather, season) {
        (Some((w, off)), Some(s)) => Some(sample_weather(w, s, off, start_s, hours, &set.weather, set.seed, index)?),
        (Some((w, _)), None) => {
            absent.push(format!(
                "weather.seasons: {}",
                match &w.seasons {
                    crate::models::fit::Fit::NotFitted { reason } => reason.clone(),
                    _ => String::new(),
                }
            ));
            None
        }
        (None, _) => {
            absent.push("weather: no weather sOC given".into());
            None
        }
    };
    let mut series = Vec::new();
    if let Some(w) = &weather {
        absent.extend(w.absent.iter().cloned());
        let t_ns: Vec<u64> = w.t_s.iter().map(|&x| ns(x as f64)).collect();
        let list: [(&str, &Option<Vec<f64>>); 9] = [
            ("temperature_c", &w.temp_c),
            ("humidity_pct", &w.rh_pct),
            ("pressure_hpa", &w.pressure_hpa),
            ("precipitation_mm_per_h", &w.precip_mm),
            ("wind_speed_10m_mps", &w.wind_speed_10m_mps),
            ("wind_direction_deg", &w.wind_dir_deg),
            ("wind_speed_mps", &w.wind_speed_mps),
            ("wind_east_mps", &w.wind_east_mps),
            ("wind_north_mps", &w.wind_north_mps),
        ];
        for (name, v) in list {
            if let Some(v) = v {
                series.push(TimeTopic { topic: format!("/weather/{name}"), t_ns: t_ns.clone(), values: v.clone() });
            }
        }
    }
    let mut traffic = None;
    match (inp.traffic, season) {
        (Some((tr, off)), Some(s)) => {
            let map = resolve_traffic_map(inp.road, tr, &set.traffic_road_types)?;
            let (ts, ab) = sample_traffic(tr, s, off, start_s, duration_s, set.seed, index);
            absent.extend(ab);
            traffic = doc_traffic(tr, &map, &ts, road.road_type.as_deref(), &mut absent);
            for x in ts {
                series.push(TimeTopic {
                    topic: format!("/traffic/{}/density_veh_per_km", series_name(&x.road_type, x.speed_limit_kmph)),
                    t_ns: x.t_s.iter().map(|&v| ns(v)).collect(),
                    values: x.density_veh_per_km,
                });
            }
        }
        (Some(_), None) => absent.push("traffic: no season (the weather sOC's seasonal distribution is needed to pick the season's model)".into()),
        (None, _) => absent.push("traffic: no traffic sOC given".into()),
    }
    let pto = sample_pto(inp.mission, end_s - start_s as f64, set.seed, index);
    if !pto.is_empty() {
        series.push(TimeTopic {
            topic: "/mission/pto_power_kw".into(),
            t_ns: (0..pto.len()).map(|k| ns(start_s as f64 + k as f64)).collect(),
            values: pto,
        });
    }

    // Grid signals in GridSignal::ALL order.
    let mut signals: Vec<(GridSignal, Vec<f64>)> = vec![(GridSignal::SpeedMps, target.clone())];
    let alt = altitude(road, start_alt);
    if let Some(g) = &road.grade_pct {
        signals.push((GridSignal::AltitudeM, alt[..n].to_vec()));
        signals.push((GridSignal::GradePct, g.clone()));
    }
    if let Some(c) = &road.curvature_1pm {
        signals.push((GridSignal::CurvatureInvM, c.clone()));
    }
    if let Some(v) = &road.speed_limit_mps {
        signals.push((GridSignal::SpeedLimitMps, v.clone()));
    }
    if let Some(v) = &road.road_type {
        signals.push((GridSignal::RoadTypeCode, v.clone()));
    }
    if let Some(v) = &mission.mass_kg {
        signals.push((GridSignal::MassKg, v.clone()));
    }
    let mut grid_extra: Vec<(String, Vec<f64>)> = Vec::new();
    if let Some(w) = &weather {
        if let Some(v) = &w.temp_c {
            signals.push((GridSignal::AmbientTempC, t.iter().map(|&x| interp(&w.t_s, v, x)).collect()));
        }
        if let Some(v) = &w.pressure_hpa {
            signals.push((GridSignal::PressureKpa, t.iter().map(|&x| interp(&w.t_s, v, x) / 10.0).collect()));
        }
        if let (Some(e), Some(nn)) = (&w.wind_east_mps, &w.wind_north_mps) {
            // Head wind: the air's velocity against the direction of travel; cross wind: from the left > 0.
            let (mut head, mut cross) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for (&tk, h) in t.iter().zip(&route.heading_deg) {
                let (we, wn) = (interp(&w.t_s, e, tk), interp(&w.t_s, nn, tk));
                let psi = h.to_radians();
                let (ue, un) = (psi.sin(), psi.cos());
                head.push(-(we * ue + wn * un));
                cross.push(we * un - wn * ue);
            }
            grid_extra.push(("head_wind_mps".into(), head));
            grid_extra.push(("cross_wind_mps".into(), cross));
        }
    }
    signals.push((GridSignal::LatitudeDeg, route.lat_deg.clone()));
    signals.push((GridSignal::LongitudeDeg, route.lon_deg.clone()));
    grid_extra.push(("heading_deg".into(), route.heading_deg.clone()));
    if let Some(v) = &road.roughness {
        grid_extra.push(("roughness".into(), v.clone()));
    }
    if let Some(v) = &road.ground_type {
        grid_extra.push(("ground_type_code".into(), v.clone()));
    }

    // Events.
    let at = |x: f64| {
        let k = cell(x);
        (route.lat_deg[k], route.lon_deg[k])
    };
    let mut events: Vec<Event> = Vec::new();
    let mut before = vec![0.0; n];
    for s in &stops {
        let k = cell(s.dist_m);
        let (lat, lon) = at(s.dist_m);
        events.push(Event {
            kind: s.kind,
            start_ns: ns(time_at(s.dist_m, before[k])),
            duration_s: s.duration_s,
            dist_m: s.dist_m,
            lat_deg: lat,
            lon_deg: lon,
        });
        before[k] += s.duration_s;
    }
    for e in &road.events {
        let kind = match e.kind {
            PointEventKind::StopSign => EventKind::StopSign,
            PointEventKind::GiveWay => EventKind::GiveWay,
            PointEventKind::TrafficLight => EventKind::TrafficLight,
            PointEventKind::SpeedBump => EventKind::SpeedBump,
        };
        let (lat, lon) = at(e.dist_m);
        events.push(Event { kind, start_ns: ns(time_at(e.dist_m, 0.0)), duration_s: 0.0, dist_m: e.dist_m, lat_deg: lat, lon_deg: lon });
    }
    events.sort_by(|a, b| a.start_ns.cmp(&b.start_ns).then(a.dist_m.total_cmp(&b.dist_m)));
    let every = set.track_every.max(1);
    let track: Vec<GnssFix> = (0..n)
        .step_by(every)
        .map(|k| GnssFix {
            t_ns: ns(t[k]),
            lat_deg: route.lat_deg[k],
            lon_deg: route.lon_deg[k],
            alt_m: alt.get(k).copied().unwrap_or(f64::NAN),
            valid: true,
            horiz_std_m: f64::NAN,
        })
        .collect();
    let road_stops = stops.iter().filter(|s| s.kind == EventKind::RoadStop).count();
    let mission_stops = stops.len() - road_stops;
    let length_m = n as f64 * ls;
    let log = if mirror { format!("{}-mirror", set.log) } else { set.log.clone() };
    let summary = MissionSummary {
        id: MissionId { customer: set.customer.clone(), vehicle: set.vehicle.clone(), log, index: index as usize },
        start_ns: ns(start_s as f64),
        end_ns: ns(end_s),
        distance_m: length_m,
        distance_wheel_m: f64::NAN,
        distance_odometer_m: f64::NAN,
        distance_gnss_m: f64::NAN,
        distance_source: "synthetic".into(),
        moving_s: moving,
        road_stops,
        mission_stops,
        grade_noise_var_pct2: 0.0,
        end_reason: "synthetic".into(),
        warnings: Vec::new(),
        vin: None,
    };
    let grade_variance_pct2 = road.grade_pct.as_ref().filter(|g| !g.is_empty()).map(|g| {
        let m = g.iter().sum::<f64>() / g.len() as f64;
        g.iter().map(|x| (x - m).powi(2)).sum::<f64>() / g.len() as f64
    });
    let stats = DocStats {
        length_m,
        duration_s: end_s - start_s as f64,
        road_stops,
        mission_stops,
        point_events: road.events.len(),
        curves: road.curves.len(),
        grade_variance_pct2,
        season: season.map(|s| ["DJF", "MAM", "JJA", "SON"][s.index()].to_string()),
    };
    let oc = MissionOc {
        summary,
        grid: DistanceGrid { spacing_m: ls, t_ns: t.iter().map(|&x| ns(x)).collect(), signals },
        time: TimeSeries { step_s: 1.0, ..Default::default() },
        events,
        track,
    };
    Ok(SynthDoc { index, mirror, oc, grid_extra, series, traffic, absent, stats })
}
