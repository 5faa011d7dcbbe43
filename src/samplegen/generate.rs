//! The emitter: turns a [`Timeline`](super::timeline) into time-ordered [`LogItem`]s.
//!
//! Every periodic CAN message starts at key-on with a random phase (fixed per log and message) and
//! gets a transmit jitter uniform in 0-150 us per frame; values are taken from the 20 ms simulation
//! record at the frame time (zero-order hold). GNSS fixes are stamped at whole UTC seconds plus a
//! receiver latency of 80-100 ms. Nothing is sent between key-off and key-on.

use super::can_schedule::message_table;
use super::gnss::{GnssNoise, plan};
use super::j1939_encode as enc;
use super::library::CycleLibrary;
use super::timeline::{DT_NS, Rec, Timeline, build, pressure_kpa};
use super::types::{GenError, GnssJump, LogItem, LogSpec, LogTruth};
use crate::oc::{CanFrame, GnssFix};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Independent random streams derived from the log seed (so that changing one part of the model does
/// not shift the others).
fn stream(seed: u64, k: u64) -> StdRng {
    StdRng::seed_from_u64(seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn check_spec(spec: &LogSpec) -> Result<(), GenError> {
    let bad = |msg: String| Err(GenError::BadSpec { log_id: spec.log_id.clone(), msg });
    if spec.missions.is_empty() {
        return bad("no missions".into());
    }
    let finite = [spec.start_lat_deg, spec.start_lon_deg, spec.start_alt_m, spec.odometer_start_m, spec.ambient_temp_c, spec.sea_level_pressure_kpa];
    if finite.iter().any(|x| !x.is_finite()) || spec.start_lat_deg.abs() > 85.0 || spec.sea_level_pressure_kpa <= 50.0 || spec.odometer_start_m < 0.0
    {
        return bad(format!("start values {finite:?} must be finite, |lat| <= 85, pressure > 50 kPa, odometer >= 0"));
    }
    let g = &spec.gnss;
    if !(g.rate_hz > 0.0 && g.rate_hz <= 20.0)
        || g.horiz_noise_m < 0.0
        || g.vert_noise_m < 0.0
        || g.vert_bias_m < 0.0
        || !(g.dropout_s.0 >= 1.0 && g.dropout_s.1.is_finite())
    {
        return bad(format!("GNSS options {g:?} out of range (rate 0-20 Hz, noise >= 0, outages >= 1 s)"));
    }
    for (i, m) in spec.missions.iter().enumerate() {
        let (idle, off) = match m.after {
            super::types::AfterMission::End { idle_s } | super::types::AfterMission::Idle { idle_s } => (idle_s, 0.0),
            super::types::AfterMission::KeyOff { idle_s, off_s } => (idle_s, off_s),
        };
        let vals = [m.from_m, m.to_m, m.payload_kg, m.warmup_idle_s, idle, off];
        if vals.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return bad(format!("mission {i}: {vals:?} must be finite and >= 0"));
        }
        if m.stops.iter().any(|s| !(s.at_m >= 0.0 && s.at_m <= m.to_m - m.from_m && s.duration_s >= 0.0 && s.payload_change_kg.is_finite())) {
            return bad(format!("mission {i}: stops must lie in the segment with durations >= 0"));
        }
    }
    Ok(())
}

/// Values derived once per record for the encoders.
struct Ctx<'a> {
    tl: &'a Timeline,
    spec: &'a LogSpec,
    wheelbase_m: f64,
    wheel_radius_m: f64,
    axle_ratio: f64,
    gear_ratios: &'a [f64],
    max_torque_pct_at: &'a dyn Fn(f64) -> f64,
}

struct Acc {
    fuel_l: f64,
    coolant_c: f64,
    last_fix: (f64, f64),
    counter: u8,
}

fn encode(def_pgn: u32, c: &Ctx<'_>, r: &Rec, t_ns: u64, acc: &mut Acc) -> [u8; 8] {
    let v_kmh = r.speed_mps * 3.6;
    let pose = c.tl.route.pose(r.log_dist_m);
    let kappa = if r.speed_mps > 0.0 { pose.curvature_1pm } else { 0.0 };
    let alt = c.tl.alt_at(r.log_dist_m);
    let t_h = t_ns.saturating_sub(c.spec.start_unix_ns) as f64 / 3.6e12;
    let ambient = c.spec.ambient_temp_c - 0.0065 * (alt - c.spec.start_alt_m) + 1.0 * (std::f64::consts::TAU * t_h / 4.0).sin();
    let driving = r.gear > 0;
    match def_pgn {
        enc::pgn::EEC1 => enc::eec1(u8::from(driving && r.demand_pct > 0.0), r.demand_pct, r.torque_pct, r.rpm, r.torque_pct),
        enc::pgn::EEC2 => {
            let full = (c.max_torque_pct_at)(r.rpm).max(1.0);
            let pedal = if driving { (r.demand_pct / full * 100.0).clamp(0.0, 100.0) } else { 0.0 };
            enc::eec2(pedal, (r.torque_pct / full * 100.0).clamp(0.0, 125.0))
        }
        enc::pgn::EEC3 => enc::eec3(r.friction_pct),
        enc::pgn::CCVS1 => enc::ccvs1(v_kmh, r.parking, r.brake_n > 0.0),
        enc::pgn::LFE1 => {
            let econ = if v_kmh < 2.0 {
                f64::NAN
            } else if r.fuel_lph < 0.05 {
                125.0
            } else {
                v_kmh / r.fuel_lph
            };
            enc::lfe1(r.fuel_lph, econ)
        }
        enc::pgn::ETC2 => {
            let g = i32::from(r.gear);
            let ratio = c.gear_ratios.get(usize::from(r.gear).wrapping_sub(1)).copied().unwrap_or(f64::NAN);
            enc::etc2(g, ratio, g)
        }
        enc::pgn::VDC2 => {
            let steer = 18.0 * (c.wheelbase_m * kappa).atan();
            enc::vdc2(steer, r.speed_mps * kappa, r.speed_mps * r.speed_mps * kappa, r.accel_mps2)
        }
        enc::pgn::EBC1 => enc::ebc1((r.brake_n / (r.gross_mass_kg * 9.80665 * 0.5) * 100.0).clamp(0.0, 100.0)),
        enc::pgn::AMB => enc::amb(pressure_kpa(c.spec.sea_level_pressure_kpa, alt), 21.0, ambient, ambient + 8.0),
        enc::pgn::VDHR => enc::vdhr(c.spec.odometer_start_m + r.log_dist_m, r.log_dist_m),
        enc::pgn::ET1 => enc::et1(acc.coolant_c),
        enc::pgn::CVW => {
            let err = c.tl.missions.get(r.mission).map(|m| m.cvw_error_rel).unwrap_or(0.0);
            enc::cvw(r.gross_mass_kg * (1.0 + err))
        }
        enc::pgn::VP => enc::vp(acc.last_fix.0, acc.last_fix.1),
        enc::pgn::ETC1 => {
            let out_rpm = r.speed_mps / c.wheel_radius_m * c.axle_ratio * 60.0 / std::f64::consts::TAU;
            enc::etc1(driving, out_rpm, if driving { r.rpm } else { 0.0 })
        }
        enc::pgn::HRW => enc::hrw(v_kmh),
        enc::pgn::TCO1 => enc::tco1(v_kmh),
        enc::pgn::EBC2 => enc::ebc2(v_kmh),
        enc::pgn::ERC1 => enc::erc1(0.0),
        enc::pgn::IC1 => enc::ic1(100.0 + 1.5 * r.torque_pct, ambient + 15.0),
        enc::pgn::LFC => enc::lfc(acc.fuel_l, 120_000.0 + acc.fuel_l),
        enc::pgn::VEP1 => enc::vep1(27.8),
        enc::pgn::DD => enc::dd((80.0 - acc.fuel_l / 8.0).max(5.0)),
        _ => {
            acc.counter = acc.counter.wrapping_add(1);
            enc::prop_b(acc.counter, r.rpm, v_kmh)
        }
    }
}

/// Generates one log. Items go to `sink` in non-decreasing time order; returns the truth.
pub fn generate(spec: &LogSpec, cycles: &CycleLibrary, sink: &mut dyn FnMut(LogItem)) -> Result<LogTruth, GenError> {
    check_spec(spec)?;
    let truck = cycles.truck(spec.truck).ok_or_else(|| GenError::UnknownTruck { log_id: spec.log_id.clone(), truck: spec.truck })?;
    let mut rng_misc = stream(spec.seed, 1);
    let cvw_sd = Normal::new(0.0, 0.005).map_err(|e| GenError::BadSpec { log_id: spec.log_id.clone(), msg: e.to_string() })?;
    let cvw_err: Vec<f64> = spec.missions.iter().map(|_| cvw_sd.sample(&mut rng_misc)).collect();
    let mut rng_route = stream(spec.seed, 2);
    let tl = build(spec, cycles, &mut rng_route, &cvw_err)?;
    let on: Vec<(u64, u64)> = tl.intervals.iter().map(|iv| (iv.t0_ns, iv.end_ns())).collect();
    let mut rng_gnss = stream(spec.seed, 3);
    let (outages, mut jumps) = plan(&spec.gnss, &on, &mut rng_gnss);
    let mut jump_done: Vec<u32> = vec![0; jumps.len()];
    let mut noise = GnssNoise::new(spec.gnss, &mut rng_gnss);
    let mut rng_can = stream(spec.seed, 4);
    let defs = message_table(spec.can_profile);
    let phases: Vec<u64> = defs.iter().map(|d| rng_can.random_range(0..u64::from(d.period_ms)) * 1_000_000).collect();
    let t_ref = truck.full_load.max_torque_nm().max(1.0);
    let max_pct = |rpm: f64| (truck.full_load.full_nm(rpm) - truck.full_load.drag_nm(rpm)) / t_ref * 100.0;
    let ctx = Ctx {
        tl: &tl,
        spec,
        wheelbase_m: spec.truck.wheelbase_m(),
        wheel_radius_m: truck.wheel_radius_m,
        axle_ratio: truck.axle_ratio,
        gear_ratios: &truck.gear_ratios,
        max_torque_pct_at: &max_pct,
    };
    let mut acc = Acc { fuel_l: 0.0, coolant_c: spec.ambient_temp_c + 2.0, last_fix: (f64::NAN, f64::NAN), counter: 0 };
    let (mut can_frames, mut gnss_fixes, mut map_items) = (0u64, 0u64, 0u64);
    let mut map_iter = tl.map_items.iter().peekable();
    let gnss_src = defs.len();
    let gnss_period_ns = (1e9 / spec.gnss.rate_hz).round() as u64;
    let mut prev_end: Option<u64> = None;
    let sigma_axis = spec.gnss.horiz_noise_m / std::f64::consts::SQRT_2;
    for iv in &tl.intervals {
        let (t0, t_end) = (iv.t0_ns, iv.end_ns());
        if let Some(pe) = prev_end {
            let off_h = (t0 - pe) as f64 / 3.6e12;
            acc.coolant_c = spec.ambient_temp_c + (acc.coolant_c - spec.ambient_temp_c) * (-off_h).exp();
        }
        let coolant_start = acc.coolant_c;
        let mut heap: BinaryHeap<Reverse<(u64, usize, u64)>> = BinaryHeap::new();
        for (k, ph) in phases.iter().enumerate() {
            heap.push(Reverse((t0 + ph + rng_can.random_range(0..150_000u64), k, 0)));
        }
        let first_fix = t0.div_ceil(gnss_period_ns) * gnss_period_ns;
        heap.push(Reverse((first_fix + rng_gnss.random_range(80_000_000..100_000_000u64), gnss_src, first_fix)));
        let mut last_fix_t: Option<u64> = None;
        while let Some(Reverse((t, k, n))) = heap.pop() {
            if t >= t_end {
                continue;
            }
            while let Some(item) = map_iter.next_if(|it| it.t_ns() <= t) {
                sink(*item);
                map_items += 1;
            }
            let idx = ((t - t0) / DT_NS) as usize;
            let Some(r) = iv.recs.get(idx.min(iv.recs.len().saturating_sub(1))) else { continue };
            if k == gnss_src {
                let nominal = n;
                let dt_s = last_fix_t.map(|p| (nominal - p) as f64 / 1e9).unwrap_or(1.0);
                last_fix_t = Some(nominal);
                let (ex, ey, ez) = noise.next(dt_s, &mut rng_gnss);
                let out = outages.iter().find(|g| t >= g.start_ns && t < g.end_ns);
                let mut fix = None;
                match out {
                    Some(g) if g.silent => acc.last_fix = (f64::NAN, f64::NAN),
                    Some(_) => {
                        acc.last_fix = (f64::NAN, f64::NAN);
                        fix = Some(GnssFix { t_ns: t, lat_deg: f64::NAN, lon_deg: f64::NAN, alt_m: f64::NAN, valid: false, horiz_std_m: f64::NAN });
                    }
                    None => {
                        let p = tl.route.pose(r.log_dist_m);
                        let (mut jx, mut jy) = (0.0, 0.0);
                        for (j, jp) in jumps.iter_mut().enumerate() {
                            if t >= jp.start_ns && jump_done[j] < jp.n_fixes {
                                if jump_done[j] == 0 {
                                    *jp = GnssJump { start_ns: t, ..*jp };
                                }
                                jump_done[j] += 1;
                                jx += jp.east_m;
                                jy += jp.north_m;
                            }
                        }
                        let (lat, lon) = tl.route.to_geodetic(p.x_m + ex + jx, p.y_m + ey + jy);
                        let alt = if spec.gnss.altitude_missing { f64::NAN } else { tl.alt_at(r.log_dist_m) + ez };
                        acc.last_fix = (lat, lon);
                        fix = Some(GnssFix { t_ns: t, lat_deg: lat, lon_deg: lon, alt_m: alt, valid: true, horiz_std_m: sigma_axis });
                    }
                }
                if let Some(f) = fix {
                    sink(LogItem::Gnss(f));
                    gnss_fixes += 1;
                }
                let next = nominal + gnss_period_ns;
                heap.push(Reverse((next + rng_gnss.random_range(80_000_000..100_000_000u64), gnss_src, next)));
                continue;
            }
            let Some(d) = defs.get(k) else { continue };
            if d.pgn == enc::pgn::LFE1 {
                acc.fuel_l += r.fuel_lph * f64::from(d.period_ms) / 3.6e6;
                let t_on_s = (t - t0) as f64 / 1e9;
                acc.coolant_c = 88.0 - (88.0 - coolant_start) * (-t_on_s / 400.0).exp();
            }
            let data = encode(d.pgn, &ctx, r, t, &mut acc);
            sink(LogItem::Can(CanFrame { t_ns: t, id: enc::j1939_id(d.priority, d.pgn, d.source), extended: true, len: 8, data }));
            can_frames += 1;
            let nominal = t0 + phases[k] + (n + 1) * u64::from(d.period_ms) * 1_000_000;
            heap.push(Reverse((nominal + rng_can.random_range(0..150_000u64), k, n + 1)));
        }
        while let Some(item) = map_iter.next_if(|it| it.t_ns() < t_end) {
            sink(*item);
            map_items += 1;
        }
        prev_end = Some(t_end);
    }
    for item in map_iter {
        sink(*item);
        map_items += 1;
    }
    let jumps: Vec<GnssJump> = jumps.into_iter().zip(jump_done).filter(|(_, d)| *d > 0).map(|(j, d)| GnssJump { n_fixes: d, ..j }).collect();
    Ok(LogTruth {
        log_id: spec.log_id.clone(),
        missions: tl.missions.clone(),
        curvature: tl.route.curvature(),
        engine_on: on,
        gnss_outages: outages,
        gnss_jumps: jumps,
        can_frames,
        gnss_fixes,
        map_items,
        total_distance_m: tl.total_distance_m,
    })
}
