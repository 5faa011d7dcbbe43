//! Tests of the dOC simulator on a hand-made truck whose every number is known.

use super::*;
use crate::models::traffic::Diagram;
use crate::sim::route::{PointKind, RoutePoint, RouteTraffic, SimRoute};
use crate::sim::vehspec::*;

/// A 40 t-class truck with a smooth (bilinear-exact) fuel map and simple losses.
pub(crate) fn spec() -> VehicleSpec {
    let mut fuel_map = Vec::new();
    for n in [500.0, 800.0, 1100.0, 1400.0, 1700.0, 2000.0, 2200.0] {
        for t in [-400.0f64, 0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0] {
            // Willans-like: friction part plus 1/eta of the indicated power (eta 0.45, LHV 42.7 MJ/kg).
            let p = (t.max(0.0_f64) * n * std::f64::consts::TAU / 60.0) / 0.45;
            let fric = 2000.0 + 2.0 * n;
            fuel_map.push([n, t, if t < 0.0 { 0.0 } else { fric + 3.6e6 * p / 42.7e6 }]);
        }
    }
    VehicleSpec {
        name: "test".into(),
        source: "hand-made".into(),
        mass: MassSpec { curb_kg: 7100.0, body_kg: 7500.0, max_gross_kg: 40_000.0, reference_payload_kg: 19_300.0 },
        axles: vec![
            AxleSpec { load_share: 0.2, crr: 0.0055, wheel_inertia_kgm2: 29.8 },
            AxleSpec { load_share: 0.25, crr: 0.0063, wheel_inertia_kgm2: 59.6 },
            AxleSpec { load_share: 0.55, crr: 0.0059, wheel_inertia_kgm2: 89.4 },
        ],
        cd_a_m2: 6.3,
        wheel_radius_m: 0.49,
        engine: EngineSpec {
            idle_rpm: 560.0,
            inertia_kgm2: 5.0,
            full_load: vec![
                [560.0, 1200.0, -150.0],
                [1000.0, 2300.0, -170.0],
                [1400.0, 2300.0, -200.0],
                [1900.0, 1800.0, -280.0],
                [2100.0, 1200.0, -320.0],
            ],
            fuel_map,
        },
        gearbox: GearboxSpec {
            gears: [14.93, 11.64, 9.02, 7.04, 5.64, 4.4, 3.39, 2.65, 2.05, 1.6, 1.28, 1.0]
                .iter()
                .map(|&r| LossyRatio { ratio: r, loss_const_nm: 6.0, loss_per_krpm_nm: 2.0, loss_frac: 0.02 })
                .collect(),
            shift_down_rpm: 900.0,
            shift_up_rpm: 1900.0,
            torque_reserve: 0.2,
            min_shift_interval_s: 2.0,
        },
        axle: LossyRatio { ratio: 2.59, loss_const_nm: 30.0, loss_per_krpm_nm: 10.0, loss_frac: 0.015 },
        retarder: RetarderSpec { max_torque_nm: 3000.0, full_from_rpm: 500.0, drag_loss: vec![[0.0, 10.0], [1000.0, 12.0], [2000.0, 18.0]] },
        aux_power_w: 6000.0,
        driver: DriverSpec {
            vacc: vec![[0.0, 1.0, -1.0], [25.0, 1.0, -1.0], [50.0, 0.642857143, -1.0], [60.0, 0.5, -0.5], [120.0, 0.5, -0.5]],
            lateral_accel_mps2: 2.0,
            speed_bump_kmh: 15.0,
            give_way_kmh: 20.0,
            min_traffic_kmh: 5.0,
        },
    }
}

fn truck() -> Truck {
    Truck::new(&spec()).unwrap()
}

/// A 20 km route with hills, a curve, a bump, two stops (one with cargo), ISA air.
fn hilly_route(amp_pct: f64) -> SimRoute {
    let mut r = SimRoute::uniform(20_000.0, 10.0, 80.0 / 3.6, 0.0);
    for (i, g) in r.grade_pct.iter_mut().enumerate() {
        *g = amp_pct * (i as f64 * 10.0 / 1500.0 * std::f64::consts::TAU).sin();
    }
    for (i, k) in r.curvature_1pm.iter_mut().enumerate() {
        if (700..760).contains(&i) {
            *k = 1.0 / 150.0;
        }
    }
    for l in r.speed_limit_mps[1200..1500].iter_mut() {
        *l = 50.0 / 3.6;
    }
    r.points = vec![
        RoutePoint { s_m: 5000.0, kind: PointKind::SpeedBump, duration_s: 0.0, payload_change_kg: 0.0 },
        RoutePoint { s_m: 9000.0, kind: PointKind::StopSign, duration_s: 0.0, payload_change_kg: 0.0 },
        RoutePoint { s_m: 15_000.0, kind: PointKind::MissionStop, duration_s: 600.0, payload_change_kg: -8000.0 },
    ];
    r
}

fn run(t: &Truck, r: &SimRoute, dt: f64, payload: Option<f64>) -> SimResult {
    simulate(t, r, &SimOptions { dt_s: dt, payload_kg: payload, profile_step_m: 2.0 }).unwrap()
}

#[test]
fn energy_balance_per_step_and_per_run() {
    let t = truck();
    let r = hilly_route(3.0);
    let res = run(&t, &r, 0.5, None);
    let s = &res.summary;
    let e = &s.energy;
    // Each step books engine work against every term at the same speed: the residual is rounding
    // (engine work ~1e9 J, f64 relative precision ~1e-16 per operation, ~1e5 steps).
    assert!(e.residual_j().abs() < 1e-6 * e.engine_positive_j, "{e:?}");
    assert!(s.max_step_residual_j < 1e-6, "{}", s.max_step_residual_j);
    // Named terms are all present and of the right sign.
    assert!(e.roll_j > 0.0 && e.air_j > 0.0 && e.driveline_loss_j > 0.0 && e.service_brake_j + e.retarder_j > 0.0 && e.aux_j > 0.0);
    assert!((e.aux_j - 6000.0 * s.trip_time_s).abs() < 1e-6 * e.aux_j, "aux {} over {} s", e.aux_j, s.trip_time_s);
    // Rest to rest the inertial term is the kinetic energy lost in the snapped last 0.3 m of each stop
    // (< 1/2 m* (1 m/s)^2 each) plus the Euler error: small against the engine work.
    assert!(e.inertia_j.abs() < 0.005 * e.engine_positive_j, "inertia {} vs engine {}", e.inertia_j, e.engine_positive_j);
    // The grade term is m g dh: the sine hills give 0 net climb over whole periods; the route ends
    // at 20 km = 13.33 periods, with mass changing at 15 km. Compare against the same integral done
    // on the route grid with the payload the truck carried.
    let mut want = 0.0;
    let m0 = 14_600.0 + 19_300.0;
    for i in 0..2000 {
        let s0 = i as f64 * 10.0;
        let m = if s0 < 15_000.0 { m0 } else { m0 - 8000.0 };
        let g = 0.5 * (r.grade_pct[i] + r.grade_pct[i + 1]) / 100.0;
        want += m * 9.80665 * g.atan().sin() * 10.0;
    }
    assert!((e.grade_j - want).abs() < 0.01 * e.engine_positive_j, "grade {} vs {want}", e.grade_j);
    assert_eq!(s.stops, 2);
    assert_eq!(s.payload_end_kg, 11_300.0);
    assert!((s.distance_m - 20_000.0).abs() < 0.31);
    // Standing: 600 s at the mission stop, plus the 0 s stop sign.
    assert!(s.standing_s >= 600.0 && s.standing_s < 602.0, "{}", s.standing_s);
}

#[test]
fn constant_speed_on_constant_grade_matches_force_balance() {
    let t = truck();
    let r = SimRoute::uniform(30_000.0, 10.0, 72.0 / 3.6, 1.5);
    let res = run(&t, &r, 0.5, Some(20_000.0));
    // Mid-route the truck cruises at the limit.
    let row = res.trace.iter().find(|x| x.s_m > 15_000.0).unwrap();
    let v = 20.0;
    assert!((row.v_mps - v).abs() < 1e-9, "{}", row.v_mps);
    let m = 14_600.0 + 20_000.0;
    let a = 0.015f64.atan();
    let crr = 0.2 * 0.0055 + 0.25 * 0.0063 + 0.55 * 0.0059;
    let rho = 101.325e3 / (287.05 * 288.15);
    let f = m * 9.80665 * a.sin() + crr * m * 9.80665 * a.cos() + 0.5 * rho * 6.3 * v * v;
    let p_road = row.p_grade_w + row.p_roll_w + row.p_air_w;
    assert!((p_road - f * v).abs() < 1e-6 * f * v, "{p_road} vs {}", f * v);
    assert_eq!(row.p_inertia_w, 0.0);
    // Engine torque through the loss chain, by hand.
    let ig = [14.93, 11.64, 9.02, 7.04, 5.64, 4.4, 3.39, 2.65, 2.05, 1.6, 1.28, 1.0][usize::from(row.gear) - 1];
    let n_e = v / 0.49 * ig * 2.59 * 60.0 / std::f64::consts::TAU;
    let n_p = n_e / ig;
    let x_a = f * 0.49 / 2.59;
    let l_ret = if n_p <= 1000.0 { 10.0 + 2.0 * n_p / 1000.0 } else { 12.0 + 6.0 * (n_p - 1000.0) / 1000.0 };
    let t_p = x_a + 30.0 + 10.0 * n_p / 1000.0 + 0.015 * x_a + l_ret;
    let x_g = t_p / ig;
    let t_in = x_g + 6.0 + 2.0 * n_e / 1000.0 + 0.02 * x_g;
    let t_e = t_in + 6000.0 / (n_e * std::f64::consts::TAU / 60.0);
    assert!((row.engine_nm - t_e).abs() < 1e-9 * t_e, "{} vs {t_e}", row.engine_nm);
    assert!((row.engine_rpm - n_e).abs() < 1e-9 * n_e);
    // The fuel map here is bilinear-exact on its grid lines only; the fuel rate must equal the
    // grid map at the engine point.
    assert_eq!(row.fuel_gph, t.fuel_gph(n_e, t_e));
}

#[test]
fn coast_down_matches_the_integrated_equation_of_motion() {
    // Neutral on a flat road: m* dv/dt = -(A + B v^2), A = crr m g, B = rho C_d A / 2, whose solution
    // is v(t) = sqrt(A/B) tan(atan(v0 sqrt(B/A)) - sqrt(A B) t / m*).
    let t = truck();
    let m = 30_000.0;
    let env = StepEnv { grade_pct: 0.0, rho: 1.2, head_wind_mps: 0.0, roll_factor: 1.0, pto_w: 0.0 };
    let crr = t.crr_eff();
    let (a_, b_) = (crr * m * 9.80665, 0.5 * 1.2 * 6.3);
    let ms = t.m_star(m, 0);
    let v0: f64 = 25.0;
    let exact = |tt: f64| (a_ / b_).sqrt() * ((v0 * (b_ / a_).sqrt()).atan() - (a_ * b_).sqrt() * tt / ms).tan();
    let dt = 0.01;
    let mut v = v0;
    let mut tt = 0.0;
    while tt < 150.0 - 1e-9 {
        let o = step_physics(&t, m, v, f64::INFINITY, true, 0, 0.0, &env);
        assert!(o.f_service.abs() < 1e-6, "{}", o.f_service);
        assert!((o.f_inertia + o.f_roll + o.f_air).abs() < 1e-9 * o.f_roll);
        v += o.a * dt;
        tt += dt;
    }
    // Euler's global error is O(dt): |dv/dt| <= 0.14 m/s^2 and its derivative 2 B v |a| / m* <= 1e-3
    // m/s^3 here (A = 1746 N, B = 3.78 kg/m, m* = 30,745 kg, v <= 25 m/s), so the error after 150 s
    // is below 150 s x dt x 1e-3 / 2 = 7.5e-4 m/s.
    let want = exact(150.0);
    assert!(want > 5.0 && want < 20.0, "{want}");
    assert!((v - want).abs() < 1e-3, "{v} vs {want}");
}

#[test]
fn step_size_converges() {
    let t = truck();
    let r = hilly_route(3.0);
    let a = run(&t, &r, 0.5, None).summary;
    let b = run(&t, &r, 0.125, None).summary;
    let rel = (a.fuel_g - b.fuel_g).abs() / b.fuel_g;
    assert!(rel < 0.005, "fuel {} vs {} ({rel})", a.fuel_g, b.fuel_g);
    assert!((a.trip_time_s - b.trip_time_s).abs() < 0.01 * b.trip_time_s);
}

#[test]
fn sensitivities_have_the_right_sign() {
    let t = truck();
    let base_r = hilly_route(2.0);
    let base = run(&t, &base_r, 0.5, Some(19_300.0)).summary.l_per_100km;
    // +10 % gross mass.
    let heavy = run(&t, &base_r, 0.5, Some(19_300.0 + 0.1 * (14_600.0 + 19_300.0))).summary.l_per_100km;
    assert!(heavy > base * 1.02, "mass: {heavy} vs {base}");
    // Head wind 5 m/s: route heads north (0 rad), wind blows south.
    let mut w = base_r.clone();
    w.wind_en_mps = Some(vec![[0.0, -5.0]; w.grade_pct.len()]);
    let windy = run(&t, &w, 0.5, Some(19_300.0)).summary.l_per_100km;
    assert!(windy > base * 1.03, "wind: {windy} vs {base}");
    // A tail wind lowers it.
    w.wind_en_mps = Some(vec![[0.0, 5.0]; w.grade_pct.len()]);
    assert!(run(&t, &w, 0.5, Some(19_300.0)).summary.l_per_100km < base);
    // Winter air: -10 C, 103 kPa (density +12 %).
    let mut c = base_r.clone();
    c.temp_c.iter_mut().for_each(|x| *x = -10.0);
    c.pressure_kpa.iter_mut().for_each(|x| *x = 103.0);
    let cold = run(&t, &c, 0.5, Some(19_300.0)).summary.l_per_100km;
    assert!(cold > base * 1.01, "winter: {cold} vs {base}");
    // Hillier: grade amplitude 2 % -> 4 %.
    let hilly = run(&t, &hilly_route(4.0), 0.5, Some(19_300.0)).summary.l_per_100km;
    assert!(hilly > base * 1.05, "hills: {hilly} vs {base}");
    // Congested traffic: density alternating between free (5 veh/km) and dense (90 veh/km) every
    // 500 m on Greenshields v_f 90 km/h, k_j 120 veh/km: stop-and-go between 80 and 22.5 km/h.
    let mut tr = base_r.clone();
    let dens: Vec<f64> = (0..tr.grade_pct.len()).map(|i| if (i / 50) % 2 == 0 { 5.0 } else { 90.0 }).collect();
    tr.traffic = Some(RouteTraffic::uniform(dens, Diagram::Greenshields { free_flow_speed_kmph: 90.0, jam_density_veh_per_km: 120.0 }));
    let jam = run(&t, &tr, 0.5, Some(19_300.0));
    assert!(jam.summary.l_per_100km > base * 1.2, "traffic: {} vs {base}", jam.summary.l_per_100km);
    assert!(jam.trace.iter().any(|x| x.limit == Limit::Traffic as u8));
    let pct = |x: f64| 100.0 * (x - base) / base;
    println!(
        "sensitivity (20 km hilly route, 2 % sine hills, 19.3 t): base {base:.2} l/100km; +10 % mass {:+.1} %, 5 m/s head wind {:+.1} %, winter air {:+.1} %, 4 % hills {:+.1} %, stop-and-go traffic {:+.1} %",
        pct(heavy),
        pct(windy),
        pct(cold),
        pct(hilly),
        pct(jam.summary.l_per_100km)
    );
}

#[test]
fn desired_speed_respects_curves_bumps_and_stops() {
    let t = truck();
    let r = hilly_route(0.0);
    let res = run(&t, &r, 0.5, None);
    // In the 150 m radius curve (7.0-7.6 km): v <= sqrt(2 * 150) = 17.3 m/s.
    let vc = (2.0f64 * 150.0).sqrt();
    for x in res.trace.iter().filter(|x| x.s_m > 7010.0 && x.s_m < 7590.0) {
        assert!(x.v_mps <= vc + 0.05, "{} m: {}", x.s_m, x.v_mps);
    }
    assert!(res.trace.iter().any(|x| x.limit == Limit::Curve as u8));
    // At the bump (5 km) about 15 km/h.
    let near = res.trace.iter().filter(|x| (x.s_m - 5000.0).abs() < 10.0).map(|x| x.v_mps).fold(f64::INFINITY, f64::min);
    assert!(near < 15.0 / 3.6 + 0.6, "{near}");
    // At the 50 km/h zone (12-15 km) the truck has slowed before it.
    for x in res.trace.iter().filter(|x| x.s_m > 12_000.0 && x.s_m < 14_990.0) {
        assert!(x.v_mps <= 50.0 / 3.6 + 0.05, "{} m: {}", x.s_m, x.v_mps);
    }
    // Standstill at the stop sign (9 km) and at the mission stop (15 km).
    assert!(res.trace.iter().any(|x| (x.s_m - 15_000.0).abs() < 0.31 && x.v_mps == 0.0 && x.limit == 6));
}

#[test]
fn a_grade_the_truck_cannot_climb_is_an_error_naming_the_point() {
    let t = truck();
    let mut r = SimRoute::uniform(5000.0, 10.0, 50.0 / 3.6, 0.0);
    // 60 %: m g sin(alpha) = 39.6 t x 9.81 x 0.514 = 200 kN, above the 181 kN that 2,300 Nm give in
    // first gear (14.93 x 2.59 / 0.49 m) before losses.
    for g in r.grade_pct[200..260].iter_mut() {
        *g = 60.0;
    }
    let e = simulate(&t, &r, &SimOptions { payload_kg: Some(25_000.0), ..Default::default() }).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("cannot climb"), "{msg}");
    let at: f64 = msg.split(" at ").nth(1).and_then(|x| x.split(" m").next()).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN);
    assert!((1990.0..2600.0).contains(&at), "{msg}");
}

#[test]
fn validation_names_the_field() {
    let mut s = spec();
    s.engine.fuel_map.clear();
    assert!(Truck::new(&s).unwrap_err().field == "engine.fuel_map");
    let mut s = spec();
    s.mass.body_kg = -1.0;
    assert_eq!(Truck::new(&s).unwrap_err().field, "mass.body_kg");
    let mut s = spec();
    // Full load above the map: raise the torque at 1400 rpm to 2700 Nm (the map stops at 2500).
    s.engine.full_load[2][1] = 2700.0;
    let e = Truck::new(&s).unwrap_err();
    assert_eq!(e.field, "engine.full_load[2]");
    assert!(e.msg.contains("2700"), "{}", e.msg);
}

#[test]
fn a_docs_wind_rain_and_pto_series_reach_the_route_and_cost_fuel() {
    use crate::sim::route::DocSeries;
    let t = truck();
    let base = SimRoute::uniform(5000.0, 10.0, 22.0, 0.0);
    let n = base.grade_pct.len();
    // Passing times 0.5 s per grid point; a head wind (heading 0 = north, air moving south) from
    // grid point 100 on, rain from point 200, 20 kW PTO throughout.
    let grid_t: Vec<u64> = (0..n as u64).map(|k| k * 500_000_000).collect();
    let mut s = DocSeries::default();
    s.topics.insert("/weather/wind_east_mps".into(), (vec![0, grid_t[100]], vec![0.0, 0.0]));
    s.topics.insert("/weather/wind_north_mps".into(), (vec![0, grid_t[100]], vec![0.0, -8.0]));
    s.topics.insert("/weather/precipitation_mm_per_h".into(), (vec![grid_t[200]], vec![2.0]));
    s.topics.insert("/mission/pto_power_kw".into(), (vec![0], vec![20.0]));
    let mut r = base.clone();
    r.apply_series(&grid_t, &s);
    let w = r.wind_en_mps.as_ref().expect("wind applied");
    assert_eq!(w[99], [0.0, 0.0]);
    assert_eq!(w[100], [0.0, -8.0], "a sample applies from its time on");
    let p = r.precip_mm_h.as_ref().expect("rain applied");
    assert_eq!((p[199], p[200]), (2.0, 2.0), "before its first sample a series holds its first value");
    assert_eq!(r.pto_w.as_ref().unwrap()[0], 20_000.0);
    assert_eq!(r.notes.len(), 4, "{:?}", r.notes);
    assert!(r.traffic.is_none() && r.notes[3] == "traffic not applied: the dOC carries no traffic model", "{:?}", r.notes);
    let calm = run(&t, &base, 0.5, None).summary.fuel_l;
    let windy = run(&t, &r, 0.5, None).summary.fuel_l;
    assert!(windy > calm * 1.05, "head wind, wet road and PTO cost fuel: {calm} -> {windy}");
    // Mismatched lengths: nothing applied, and the route says so.
    let mut r2 = base.clone();
    r2.apply_series(&grid_t[..10], &s);
    assert!(r2.wind_en_mps.is_none() && r2.notes[0].contains("not applied"));
}

/// The dOC's traffic model places each density series on the grid points of its road-type codes, at
/// each point's passing time, with its own diagram; other codes stay free flow.
#[test]
fn a_docs_traffic_reaches_the_grid_points_of_its_road_types() {
    use crate::oc::{DocSeries, DocTraffic, DocTrafficRoadType};
    let t = truck();
    let mut r = SimRoute::uniform(5000.0, 10.0, 22.0, 0.0);
    let n = r.grade_pct.len();
    // Codes: urban (0) on the first 100 points, motorway (2) on the next 200, rural (1) after.
    r.road_type_code = (0..n)
        .map(|i| {
            if i < 100 {
                0.0
            } else if i < 300 {
                2.0
            } else {
                1.0
            }
        })
        .collect();
    let grid_t: Vec<u64> = (0..n as u64).map(|k| k * 1_000_000_000).collect();
    let mut s = DocSeries::default();
    // Motorway density 10 veh/km until t = 200 s, then 80; urban 40 throughout.
    s.topics.insert("/traffic/mainline/density_veh_per_km".into(), (vec![0, 200_000_000_000], vec![10.0, 80.0]));
    s.topics.insert("/traffic/city/density_veh_per_km".into(), (vec![0], vec![40.0]));
    let gs = |name: &str, vf: f64, kj: f64, codes: Vec<u32>| DocTrafficRoadType {
        name: name.into(),
        road_type: name.into(),
        diagram: "greenshields".into(),
        params: vec![("free_flow_speed_kmph".into(), vf), ("jam_density_veh_per_km".into(), kj)],
        speed_limit_kmph: None,
        road_type_codes: codes,
    };
    s.traffic = Some(DocTraffic {
        classes: vec!["urban".into(), "rural".into(), "motorway".into()],
        road_types: vec![gs("mainline", 100.0, 100.0, vec![2]), gs("city", 50.0, 80.0, vec![0])],
    });
    let free = r.clone();
    r.apply_series(&grid_t, &s);
    let tr = r.traffic.as_ref().expect("traffic applied");
    // Exact up to float rounding of 1 - rho / rho_jam.
    let at = |i: usize| tr.stream_speed_kmph(i).unwrap_or(f64::NAN);
    assert!((at(50) - 25.0).abs() < 1e-12, "urban: 50 (1 - 40/80), got {}", at(50));
    assert!((at(150) - 90.0).abs() < 1e-12, "motorway before 200 s: 100 (1 - 10/100), got {}", at(150));
    assert!((at(250) - 20.0).abs() < 1e-12, "motorway after 200 s: 100 (1 - 80/100), got {}", at(250));
    assert_eq!(tr.stream_speed_kmph(400), None, "rural: no traffic road type, free flow");
    assert!(r.notes.iter().any(|x| x.contains("mainline on 200 of") && x.contains("city on 100 of")), "{:?}", r.notes);
    let a = run(&t, &free, 0.5, None).summary;
    let b = run(&t, &r, 0.5, None).summary;
    assert!(b.trip_time_s > a.trip_time_s * 1.2, "traffic slows the truck: {} -> {} s", a.trip_time_s, b.trip_time_s);
    // A model without any road type on this grid: not applied, and said so.
    let mut s2 = s.clone();
    if let Some(t) = s2.traffic.as_mut() {
        t.road_types.iter_mut().for_each(|x| x.road_type_codes = vec![7]);
    }
    let mut r2 = free.clone();
    r2.apply_series(&grid_t, &s2);
    assert!(r2.traffic.is_none() && r2.notes.iter().any(|x| x.starts_with("traffic not applied: no grid point")), "{:?}", r2.notes);

    // Sect. 2.3.4, density per speed sign: a mainline series at the posted limit 79.2 km/h (22 m/s,
    // the limit of the first 2,000 m here) applies there; beyond, where the limit is 90 km/h, the road
    // type's pooled series is the fallback; the notes say which applied where. An Underwood diagram
    // (v_f 100, k_c 50): v(10) = 100 exp(-0.2), v(40) = 100 exp(-0.8).
    let mut r3 = free.clone();
    r3.road_type_code = vec![2.0; n];
    for i in 200..n {
        r3.speed_limit_mps[i] = 25.0;
    }
    let mut s3 = DocSeries::default();
    s3.topics.insert("/traffic/mainline/density_veh_per_km".into(), (vec![0], vec![10.0]));
    s3.topics.insert("/traffic/mainline_at_79p2kmph/density_veh_per_km".into(), (vec![0], vec![40.0]));
    let uw = |name: &str, limit: Option<f64>| DocTrafficRoadType {
        name: name.into(),
        road_type: "mainline".into(),
        diagram: "underwood".into(),
        params: vec![("critical_density_veh_per_km".into(), 50.0), ("free_flow_speed_kmph".into(), 100.0)],
        speed_limit_kmph: limit,
        road_type_codes: vec![2],
    };
    s3.traffic = Some(DocTraffic {
        classes: vec!["urban".into(), "rural".into(), "motorway".into()],
        road_types: vec![uw("mainline", None), uw("mainline_at_79p2kmph", Some(79.2))],
    });
    r3.apply_series(&grid_t, &s3);
    let tr3 = r3.traffic.as_ref().expect("traffic applied");
    assert!((tr3.stream_speed_kmph(100).unwrap() - 100.0 * (-0.8f64).exp()).abs() < 1e-12);
    assert!((tr3.stream_speed_kmph(300).unwrap() - 100.0 * (-0.2f64).exp()).abs() < 1e-12);
    assert!(r3.notes.iter().any(|x| x.contains("mainline_at_79p2kmph on 200 of") && x.contains("posted limit 79.2 km/h")), "{:?}", r3.notes);
    assert!(r3.notes.iter().any(|x| x.contains("fallback: no model of the point's posted limit")), "{:?}", r3.notes);
    // An unknown diagram or a missing parameter is not applied, and said so.
    let mut s4 = s3.clone();
    if let Some(t) = s4.traffic.as_mut() {
        t.road_types[0].diagram = "s3".into();
        t.road_types[1].params.pop();
    }
    let mut r4 = free.clone();
    r4.road_type_code = vec![2.0; n];
    r4.apply_series(&grid_t, &s4);
    assert!(r4.notes.iter().any(|x| x.contains("\"s3\" is not known")), "{:?}", r4.notes);
    assert!(r4.notes.iter().any(|x| x.contains("parameter free_flow_speed_kmph missing")), "{:?}", r4.notes);
    // Density series without a model: not applied, and said so.
    s2.traffic = None;
    let mut r3 = free;
    r3.apply_series(&grid_t, &s2);
    assert!(r3.traffic.is_none() && r3.notes.iter().any(|x| x.contains("no traffic model (opcycle.traffic")), "{:?}", r3.notes);
}
