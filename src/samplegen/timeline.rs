//! Simulates the missions of a log and lays them out in time: key-on intervals of 20 ms records,
//! the route, the altitude profile, map items and the mission truth.

use super::library::CycleLibrary;
use super::mapdata::{road_type_for_limit, speed_bumps, speed_limits, stop_kind};
use super::route::Route;
use super::types::{AfterMission, GenError, LogItem, LogSpec, MapEventKind, MissionTruth, StopCause, StopTruth};
use crate::sim::driver::DriveOptions;
use crate::sim::vehicle::{StepInput, TruckState, air_density_kgpm3, step};
use crate::sim::{CycleStop, DrivingCycle, SimSample, TruckParams, simulate_cycle};
use rand::rngs::StdRng;

/// Simulation and record step, s.
pub(crate) const DT_S: f64 = 0.02;
/// Record step, ns.
pub(crate) const DT_NS: u64 = 20_000_000;

/// What the CAN/GNSS emitters need at one 20 ms instant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rec {
    pub log_dist_m: f64,
    pub speed_mps: f64,
    pub accel_mps2: f64,
    pub gear: u8,
    pub rpm: f64,
    pub torque_pct: f64,
    pub demand_pct: f64,
    pub friction_pct: f64,
    pub fuel_lph: f64,
    pub brake_n: f64,
    pub gross_mass_kg: f64,
    pub mission: usize,
    pub parking: bool,
}

/// A key-on interval: records every 20 ms from `t0_ns`.
pub(crate) struct Interval {
    pub t0_ns: u64,
    pub recs: Vec<Rec>,
}

impl Interval {
    pub(crate) fn end_ns(&self) -> u64 {
        self.t0_ns + self.recs.len() as u64 * DT_NS
    }
}

pub(crate) struct Timeline {
    pub intervals: Vec<Interval>,
    pub missions: Vec<MissionTruth>,
    pub route: Route,
    /// (route distance m, altitude m) breakpoints, linear between.
    pub altitude: Vec<(f64, f64)>,
    pub map_items: Vec<LogItem>,
    pub total_distance_m: f64,
}

impl Timeline {
    pub(crate) fn alt_at(&self, s_m: f64) -> f64 {
        let k = self.altitude.partition_point(|p| p.0 <= s_m);
        match (k.checked_sub(1).and_then(|i| self.altitude.get(i)), self.altitude.get(k)) {
            (Some(a), Some(b)) if b.0 > a.0 => a.1 + (b.1 - a.1) * (s_m - a.0) / (b.0 - a.0),
            (Some(a), _) => a.1,
            (None, Some(b)) => b.1,
            (None, None) => 0.0,
        }
    }
}

/// ISA pressure at altitude, scaled to the given sea-level pressure, kPa.
pub(crate) fn pressure_kpa(sea_level_kpa: f64, alt_m: f64) -> f64 {
    sea_level_kpa * (1.0 - 2.255_77e-5 * alt_m).max(0.1).powf(5.255_88)
}

fn idle_rec(truck: &TruckParams, log_dist_m: f64, payload_kg: f64, mission: usize, air: f64) -> Rec {
    let st = TruckState { speed_mps: 0.0, gear: 0, dist_m: 0.0, payload_kg, since_shift_s: 0.0 };
    let (_, o) = step(truck, st, &StepInput { dt_s: DT_S, grade_pct: 0.0, accel_request_mps2: 0.0, neutral: true, air_density_kgpm3: air });
    Rec {
        log_dist_m,
        speed_mps: 0.0,
        accel_mps2: 0.0,
        gear: 0,
        rpm: o.engine_speed_rpm,
        torque_pct: o.engine_torque_pct,
        demand_pct: o.driver_demand_pct,
        friction_pct: o.friction_pct,
        fuel_lph: o.fuel_rate_lph,
        brake_n: 0.0,
        gross_mass_kg: truck.mass_kg + payload_kg,
        mission,
        parking: true,
    }
}

fn n_steps(s: f64) -> usize {
    (s.max(0.0) / DT_S).round() as usize
}

struct SimMission {
    cycle: DrivingCycle,
    samples: Vec<SimSample>,
    fuel_g: f64,
    stops: Vec<crate::sim::StopRecord>,
    distance_m: f64,
}

pub(crate) fn build(spec: &LogSpec, lib: &CycleLibrary, rng_route: &mut StdRng, cvw_err: &[f64]) -> Result<Timeline, GenError> {
    let id = || spec.log_id.clone();
    let truck = lib.truck(spec.truck).ok_or_else(|| GenError::UnknownTruck { log_id: id(), truck: spec.truck })?;
    let air = air_density_kgpm3(pressure_kpa(spec.sea_level_pressure_kpa, spec.start_alt_m), spec.ambient_temp_c);
    // 1. Simulate.
    let mut sims: Vec<SimMission> = Vec::new();
    for (i, m) in spec.missions.iter().enumerate() {
        let pts = lib.cycle(&m.cycle).ok_or_else(|| GenError::UnknownCycle { log_id: id(), mission: i, cycle: m.cycle.clone() })?;
        let extra: Vec<CycleStop> = m
            .stops
            .iter()
            .enumerate()
            .map(|(k, s)| CycleStop { s_m: s.at_m, duration_s: s.duration_s, payload_change_kg: s.payload_change_kg, tag: Some(k) })
            .collect();
        let cycle = DrivingCycle::from_vecto(pts, m.from_m, m.to_m, &extra).map_err(|source| GenError::Sim { log_id: id(), mission: i, source })?;
        let stop_time: f64 = cycle.stops.iter().map(|s| s.duration_s).sum();
        let opts = DriveOptions { dt_s: DT_S, air_density_kgpm3: air, payload_kg: m.payload_kg, max_time_s: cycle.length_m + stop_time + 3600.0 };
        let mut samples = Vec::new();
        let sum = simulate_cycle(truck, lib.accel_limits(), &cycle, &opts, &mut |s| samples.push(*s)).map_err(|source| GenError::Sim {
            log_id: id(),
            mission: i,
            source,
        })?;
        sims.push(SimMission { cycle, samples, fuel_g: sum.fuel_g, stops: sum.stops, distance_m: sum.distance_m });
    }
    // 2. Lay out in time.
    let mut intervals: Vec<Interval> = Vec::new();
    let mut missions: Vec<MissionTruth> = Vec::new();
    let mut open: Option<Interval> = None;
    let mut t = spec.start_unix_ns;
    let mut log_s = 0.0;
    let mut key_on_at_mission = vec![false; spec.missions.len()];
    for (i, (m, sim)) in spec.missions.iter().zip(&sims).enumerate() {
        let iv = open.get_or_insert_with(|| {
            key_on_at_mission[i] = true;
            Interval { t0_ns: t, recs: Vec::new() }
        });
        let start_ns = t;
        let idle0 = idle_rec(truck, log_s, m.payload_kg, i, air);
        let n0 = n_steps(m.warmup_idle_s);
        iv.recs.extend(std::iter::repeat_n(idle0, n0));
        t += n0 as u64 * DT_NS;
        let drive_start_ns = t;
        let err = cvw_err.get(i).copied().unwrap_or(0.0);
        for s in &sim.samples {
            let at_mission_stop = s.at_stop.and_then(|k| sim.cycle.stops.get(k)).is_some_and(|c| c.tag.is_some());
            iv.recs.push(Rec {
                log_dist_m: log_s + s.dist_m,
                speed_mps: s.speed_mps,
                accel_mps2: s.out.accel_mps2,
                gear: s.out.gear,
                rpm: s.out.engine_speed_rpm,
                torque_pct: s.out.engine_torque_pct,
                demand_pct: s.out.driver_demand_pct,
                friction_pct: s.out.friction_pct,
                fuel_lph: s.out.fuel_rate_lph,
                brake_n: s.out.brake_force_n,
                gross_mass_kg: truck.mass_kg + s.payload_kg,
                mission: i,
                parking: at_mission_stop,
            });
        }
        t += sim.samples.len() as u64 * DT_NS;
        let drive_end_ns = drive_start_ns + (sim.samples.len().saturating_sub(1)) as u64 * DT_NS;
        let final_payload = sim.samples.last().map(|s| s.payload_kg).unwrap_or(m.payload_kg);
        let idle1 = idle_rec(truck, log_s + sim.distance_m, final_payload, i, air);
        let (idle_s, off_s, close) = match m.after {
            AfterMission::End { idle_s } => (idle_s, 0.0, true),
            AfterMission::KeyOff { idle_s, off_s } => (idle_s, off_s, true),
            AfterMission::Idle { idle_s } => (idle_s, 0.0, i + 1 == spec.missions.len()),
        };
        let n1 = n_steps(idle_s).max(1);
        iv.recs.extend(std::iter::repeat_n(idle1, n1));
        t += n1 as u64 * DT_NS;
        let end_ns = t;
        if close && let Some(iv) = open.take() {
            intervals.push(iv);
        }
        t += (off_s.max(0.0) * 1e9).round() as u64;
        let stops = sim
            .stops
            .iter()
            .filter_map(|r| {
                let c = sim.cycle.stops.get(r.index)?;
                let cause = match c.tag {
                    Some(_) => StopCause::Mission { payload_change_kg: c.payload_change_kg },
                    None => StopCause::Cycle(stop_kind(c.duration_s)),
                };
                Some(StopTruth {
                    cause,
                    s_m: r.s_m,
                    log_dist_m: log_s + r.s_m,
                    arrive_ns: drive_start_ns + n_steps(r.arrive_s) as u64 * DT_NS,
                    depart_ns: drive_start_ns + n_steps(r.depart_s) as u64 * DT_NS,
                    lat_deg: f64::NAN,
                    lon_deg: f64::NAN,
                })
            })
            .collect();
        missions.push(MissionTruth {
            cycle: m.cycle.clone(),
            from_m: m.from_m,
            to_m: m.to_m,
            start_ns,
            drive_start_ns,
            drive_end_ns,
            end_ns,
            distance_m: sim.distance_m,
            duration_s: (drive_end_ns - drive_start_ns) as f64 / 1e9,
            log_dist_start_m: log_s,
            payload_start_kg: m.payload_kg,
            gross_mass_start_kg: truck.mass_kg + m.payload_kg,
            cvw_error_rel: err,
            fuel_l: sim.fuel_g / (crate::sim::vehicle::DIESEL_DENSITY_KG_PER_L * 1000.0),
            grade_profile: sim.cycle.s_m.iter().copied().zip(sim.cycle.grade_pct.iter().copied()).collect(),
            stops,
        });
        log_s += sim.distance_m;
    }
    if let Some(iv) = open.take() {
        intervals.push(iv);
    }
    // 3. Route and altitude.
    let starts: Vec<f64> = missions.iter().map(|m| m.log_dist_start_m).collect();
    let speed_at = |s: f64| {
        let k = starts.partition_point(|&x| x <= s).saturating_sub(1);
        sims.get(k).map(|sm| sm.cycle.target_at(s - starts[k]) * 3.6).unwrap_or(50.0)
    };
    let route = Route::generate(log_s, spec.start_lat_deg, spec.start_lon_deg, &speed_at, rng_route);
    let mut altitude = vec![(0.0, spec.start_alt_m)];
    let mut alt = spec.start_alt_m;
    for (m, sim) in missions.iter().zip(&sims) {
        let c = &sim.cycle;
        for k in 0..c.s_m.len() {
            let s1 = c.s_m.get(k + 1).copied().unwrap_or(c.length_m);
            alt += c.grade_pct[k] / 100.0 * (s1 - c.s_m[k]);
            altitude.push((m.log_dist_start_m + s1, alt));
        }
    }
    // 4. Map items and stop positions.
    let mut map_items: Vec<LogItem> = Vec::new();
    let mut last_limit = f64::NAN;
    for (i, (m, sim)) in missions.iter_mut().zip(&sims).enumerate() {
        let time_at = |s_rel: f64| {
            let k = sim.samples.partition_point(|x| x.dist_m < s_rel);
            m.drive_start_ns + k as u64 * DT_NS
        };
        for (j, (s, lim)) in speed_limits(&sim.cycle).into_iter().enumerate() {
            if lim == last_limit && !(j == 0 && key_on_at_mission[i]) {
                continue;
            }
            let t_ns = if j == 0 { m.start_ns } else { time_at(s) };
            map_items.push(LogItem::MapAttr { t_ns, speed_limit_kmh: lim, road_type: road_type_for_limit(lim) });
            last_limit = lim;
        }
        for st in &mut m.stops {
            let p = route.pose(st.log_dist_m);
            (st.lat_deg, st.lon_deg) = route.to_geodetic(p.x_m, p.y_m);
            if let StopCause::Cycle(kind) = st.cause {
                map_items.push(LogItem::MapEvent { t_ns: st.arrive_ns, kind, lat_deg: st.lat_deg, lon_deg: st.lon_deg });
            }
        }
        for s in speed_bumps(&sim.cycle) {
            let p = route.pose(m.log_dist_start_m + s);
            let (lat_deg, lon_deg) = route.to_geodetic(p.x_m, p.y_m);
            map_items.push(LogItem::MapEvent { t_ns: time_at(s), kind: MapEventKind::SpeedBump, lat_deg, lon_deg });
        }
    }
    map_items.sort_by_key(LogItem::t_ns);
    Ok(Timeline { intervals, missions, route, altitude, map_items, total_distance_m: log_s })
}
