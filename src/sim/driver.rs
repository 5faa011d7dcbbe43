//! Driver model: follows a segment of a VECTO cycle with VECTO's acceleration and deceleration limits.
//!
//! - Target speed and grade hold from a cycle row to the next (right-continuous piecewise constant).
//! - Look-ahead braking: a braking envelope is computed backwards from every lower target speed, stop
//!   and the segment end with the deceleration limit `d(v)` of the `.vacc` file, using the braking
//!   distance `D(v) = integral_0^v u / d(u) du`: the highest speed from which the truck can still brake to
//!   `v_end` within `x` metres is `D^-1(D(v_end) + x)`. The driver asks for the speed
//!   `min(target, envelope)` one step ahead, limited by the acceleration limit `a(v)`; the truck's full
//!   load limits it further (heavy trucks slow down on climbs). VECTO's look-ahead coasting is not
//!   modelled: the driver brakes instead of coasting.
//! - At a stop (VECTO `<stop>` rows, rows with target 0, and extra stops the caller adds) the truck comes
//!   to rest (the last 0.3 m are snapped), stands in neutral with the engine idling for the stop time,
//!   applies the stop's payload change and drives on. The segment ends at rest at its end.

use super::SimError;
use super::maps::AccelLimits;
use super::vehicle::{StepInput, StepOutput, TruckParams, TruckState, step};
use crate::formats::vecto::VectoPoint;

/// A point where the truck must stand still.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleStop {
    /// Position relative to the segment start, m.
    pub s_m: f64,
    /// Standstill time, s.
    pub duration_s: f64,
    /// Payload change applied during the stop, kg (loading > 0, unloading < 0).
    pub payload_change_kg: f64,
    /// Caller's tag (e.g. index of a mission stop); `None` for stops of the cycle itself.
    pub tag: Option<usize>,
}

/// A cycle segment ready to drive: breakpoints relative to the segment start.
#[derive(Clone, Debug, PartialEq)]
pub struct DrivingCycle {
    /// Breakpoints, m, strictly increasing, first 0.
    pub s_m: Vec<f64>,
    /// Target speed on `[s_m[k], s_m[k+1])`, m/s.
    pub v_mps: Vec<f64>,
    /// Grade on `[s_m[k], s_m[k+1])`, %.
    pub grade_pct: Vec<f64>,
    /// Segment length, m.
    pub length_m: f64,
    /// Stops sorted by position (the end of the segment is an implicit final stop).
    pub stops: Vec<CycleStop>,
}

fn interval(s_bp: &[f64], s: f64) -> usize {
    s_bp.partition_point(|&x| x <= s).saturating_sub(1)
}

impl DrivingCycle {
    /// Cuts `[from_m, to_m)` out of a parsed VECTO cycle and adds `extra_stops` (positions relative to
    /// `from_m`, e.g. loading stops). A cycle stop exactly at `from_m` is kept (the truck waits first).
    pub fn from_vecto(points: &[VectoPoint], from_m: f64, to_m: f64, extra_stops: &[CycleStop]) -> Result<DrivingCycle, SimError> {
        let (first, last) = match (points.first(), points.last()) {
            (Some(a), Some(b)) => (a.s_m, b.s_m),
            _ => return Err(SimError::BadCycle { msg: "no points".into() }),
        };
        if !(from_m.is_finite() && to_m.is_finite()) || from_m < first || to_m > last + 1e-9 || to_m - from_m < 10.0 {
            return Err(SimError::BadCycle {
                msg: format!("segment {from_m}..{to_m} m must lie in the cycle's {first}..{last} m and be >= 10 m long"),
            });
        }
        let length = to_m - from_m;
        let mut stops: Vec<CycleStop> = Vec::new();
        // Rows in the segment, last row at or before from_m first.
        let start = points.partition_point(|p| p.s_m <= from_m).saturating_sub(1);
        let mut rows: Vec<(f64, f64, f64)> = Vec::new(); // (rel s, v kmh (0 = take next), grade)
        for p in &points[start..] {
            if p.s_m >= to_m {
                break;
            }
            let rel = (p.s_m - from_m).max(0.0);
            if (p.stop_s > 0.0 || p.v_kmh <= 0.0) && p.s_m >= from_m {
                stops.push(CycleStop { s_m: rel, duration_s: p.stop_s, payload_change_kg: 0.0, tag: None });
            }
            match rows.last_mut() {
                Some(r) if (r.0 - rel).abs() < 1e-9 => *r = (rel, p.v_kmh, p.grade_pct),
                _ => rows.push((rel, p.v_kmh, p.grade_pct)),
            }
        }
        // A stop row's interval takes the next positive target speed (or the previous one at the end).
        let mut s_bp = Vec::with_capacity(rows.len());
        let mut v = Vec::with_capacity(rows.len());
        let mut g = Vec::with_capacity(rows.len());
        for k in 0..rows.len() {
            let mut vk = rows[k].1;
            if vk <= 0.0 {
                vk = rows[k + 1..]
                    .iter()
                    .map(|r| r.1)
                    .find(|&x| x > 0.0)
                    .or_else(|| rows[..k].iter().rev().map(|r| r.1).find(|&x| x > 0.0))
                    .unwrap_or(5.0);
            }
            s_bp.push(rows[k].0);
            v.push(vk / 3.6);
            g.push(rows[k].2);
        }
        for e in extra_stops {
            if !(e.s_m.is_finite() && e.duration_s.is_finite() && e.payload_change_kg.is_finite())
                || e.s_m < 0.0
                || e.s_m > length
                || e.duration_s < 0.0
            {
                return Err(SimError::BadCycle { msg: format!("extra stop {e:?} must lie in 0..={length} m with duration >= 0") });
            }
            stops.push(*e);
        }
        stops.sort_by(|a, b| a.s_m.total_cmp(&b.s_m));
        Ok(DrivingCycle { s_m: s_bp, v_mps: v, grade_pct: g, length_m: length, stops })
    }

    /// Target speed at `s_m`, m/s.
    pub fn target_at(&self, s_m: f64) -> f64 {
        self.v_mps.get(interval(&self.s_m, s_m)).copied().unwrap_or(0.0)
    }

    /// Grade at `s_m`, %.
    pub fn grade_at(&self, s_m: f64) -> f64 {
        self.grade_pct.get(interval(&self.s_m, s_m)).copied().unwrap_or(0.0)
    }
}

/// Braking distance table `D(v)` for the deceleration limit.
struct BrakeCurve {
    v: Vec<f64>,
    d: Vec<f64>,
}

impl BrakeCurve {
    fn new(lim: &AccelLimits) -> BrakeCurve {
        let dv = 0.02;
        let mut v = vec![0.0];
        let mut d = vec![0.0];
        let mut x = 0.0;
        while x < 60.0 {
            let mid = x + dv / 2.0;
            let dec = lim.decel_max(mid).max(0.05);
            let next = d.last().copied().unwrap_or(0.0) + mid * dv / dec;
            x += dv;
            v.push(x);
            d.push(next);
        }
        BrakeCurve { v, d }
    }
    fn dist(&self, v: f64) -> f64 {
        super::maps::interp_clamped(&self.v, &self.d, v)
    }
    /// Highest speed that can brake to `v_end` within `x_m`.
    fn speed_from(&self, v_end: f64, x_m: f64) -> f64 {
        super::maps::interp_clamped(&self.d, &self.v, self.dist(v_end) + x_m.max(0.0))
    }
}

/// One simulated time step as recorded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSample {
    /// Time since the segment start, s.
    pub t_s: f64,
    /// Distance since the segment start, m.
    pub dist_m: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Cycle target speed here, m/s.
    pub target_mps: f64,
    /// Grade here, %.
    pub grade_pct: f64,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Standing at a stop (index into `DrivingCycle::stops`).
    pub at_stop: Option<usize>,
    /// Outputs of the step that starts at `t_s`.
    pub out: StepOutput,
}

/// A stop as it happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRecord {
    /// Index into `DrivingCycle::stops`.
    pub index: usize,
    /// Position, m from the segment start.
    pub s_m: f64,
    /// Arrival time, s from the segment start.
    pub arrive_s: f64,
    /// Departure time, s.
    pub depart_s: f64,
}

/// Result of [`simulate_cycle`].
#[derive(Clone, Debug, PartialEq)]
pub struct DriveSummary {
    /// Time to the end of the segment, s.
    pub duration_s: f64,
    /// Distance driven, m.
    pub distance_m: f64,
    /// Fuel used, g.
    pub fuel_g: f64,
    /// Payload at the end, kg.
    pub final_payload_kg: f64,
    /// Stops in order.
    pub stops: Vec<StopRecord>,
}

/// Options of [`simulate_cycle`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveOptions {
    /// Time step, s.
    pub dt_s: f64,
    /// Air density, kg/m^3.
    pub air_density_kgpm3: f64,
    /// Payload at the start, kg.
    pub payload_kg: f64,
    /// Give up after this simulated time, s.
    pub max_time_s: f64,
}

/// Drives `cycle` from rest to rest; `sink` receives one sample per time step (the first at t = 0).
pub fn simulate_cycle(
    truck: &TruckParams,
    limits: &AccelLimits,
    cycle: &DrivingCycle,
    opts: &DriveOptions,
    sink: &mut dyn FnMut(&SimSample),
) -> Result<DriveSummary, SimError> {
    let dt = opts.dt_s;
    let ok = dt > 0.0 && dt <= 1.0 && opts.air_density_kgpm3 > 0.0 && opts.payload_kg >= 0.0;
    if !ok {
        return Err(SimError::BadParam { what: "drive options", msg: format!("{opts:?}: need 0 < dt <= 1 s, air density > 0, payload >= 0") });
    }
    let brake = BrakeCurve::new(limits);
    // Envelope at each breakpoint (stops inserted as zero constraints).
    let n = cycle.s_m.len();
    let mut env = vec![0.0; n + 1]; // env[n] = 0 at the end
    let mut stop_k = cycle.stops.len();
    let mut next_pos = cycle.length_m;
    let mut next_v = 0.0;
    for k in (0..n).rev() {
        let s0 = cycle.s_m[k];
        let mut s_hi = next_pos;
        let mut v_hi = next_v;
        // The nearest stop in [s0, next_pos) (if any) is the binding constraint ahead of s0.
        while stop_k > 0 && cycle.stops[stop_k - 1].s_m >= s0 {
            s_hi = cycle.stops[stop_k - 1].s_m;
            v_hi = 0.0;
            stop_k -= 1;
        }
        env[k] = cycle.v_mps[k].min(brake.speed_from(v_hi, s_hi - s0));
        next_pos = s0;
        next_v = env[k];
    }
    // Envelope at any position: from the next constraint (breakpoint or stop) ahead.
    let envelope = |s: f64, next_stop: Option<f64>| -> f64 {
        let k = interval(&cycle.s_m, s);
        let (s_next, v_next) = if k + 1 < n { (cycle.s_m[k + 1], env[k + 1]) } else { (cycle.length_m, 0.0) };
        let mut v = cycle.v_mps.get(k).copied().unwrap_or(0.0).min(brake.speed_from(v_next, s_next - s));
        if let Some(ss) = next_stop
            && ss >= s
        {
            v = v.min(brake.speed_from(0.0, ss - s));
        }
        v.min(brake.speed_from(0.0, cycle.length_m - s))
    };

    let mut st = TruckState { speed_mps: 0.0, gear: 0, dist_m: 0.0, payload_kg: opts.payload_kg, since_shift_s: 0.0 };
    let mut t = 0.0;
    let mut fuel_g = 0.0;
    let mut next_stop = 0usize;
    let mut standing: Option<(usize, f64)> = None; // (stop index, remaining s)
    let mut records: Vec<StopRecord> = Vec::new();
    let stand_input = StepInput { dt_s: dt, grade_pct: 0.0, accel_request_mps2: 0.0, neutral: true, air_density_kgpm3: opts.air_density_kgpm3 };
    loop {
        if t > opts.max_time_s {
            return Err(SimError::NotFinished { dist_m: st.dist_m, length_m: cycle.length_m, t_s: t, limit_s: opts.max_time_s });
        }
        let s = st.dist_m;
        if standing.is_none() && st.speed_mps < 1.0 {
            if let Some(stp) = cycle.stops.get(next_stop)
                && stp.s_m - s < 0.3
            {
                st.dist_m = st.dist_m.max(stp.s_m);
                st.speed_mps = 0.0;
                st.gear = 0;
                records.push(StopRecord { index: next_stop, s_m: st.dist_m, arrive_s: t, depart_s: t });
                standing = Some((next_stop, stp.duration_s));
                next_stop += 1;
            } else if cycle.length_m - s < 0.3 {
                st.dist_m = st.dist_m.max(cycle.length_m);
                st.speed_mps = 0.0;
                let (_, out) = step(truck, TruckState { gear: 0, ..st }, &StepInput { grade_pct: cycle.grade_at(s), ..stand_input });
                sink(&SimSample {
                    t_s: t,
                    dist_m: st.dist_m,
                    speed_mps: 0.0,
                    target_mps: 0.0,
                    grade_pct: cycle.grade_at(s),
                    payload_kg: st.payload_kg,
                    at_stop: None,
                    out,
                });
                break;
            }
        }
        if let Some((idx, remaining)) = standing {
            if remaining <= 1e-9 {
                let stp = cycle.stops.get(idx).copied();
                st.payload_kg = (st.payload_kg + stp.map(|x| x.payload_change_kg).unwrap_or(0.0)).max(0.0);
                if let Some(r) = records.last_mut() {
                    r.depart_s = t;
                }
                standing = None;
            } else {
                let g = cycle.grade_at(s);
                let (ns, out) = step(truck, st, &StepInput { grade_pct: g, ..stand_input });
                sink(&SimSample {
                    t_s: t,
                    dist_m: s,
                    speed_mps: 0.0,
                    target_mps: cycle.target_at(s),
                    grade_pct: g,
                    payload_kg: st.payload_kg,
                    at_stop: Some(idx),
                    out,
                });
                fuel_g += out.fuel_rate_gph * dt / 3600.0;
                st = TruckState { speed_mps: 0.0, dist_m: s, ..ns };
                standing = Some((idx, remaining - dt));
                t += dt;
                continue;
            }
        }
        let v = st.speed_mps;
        let s_pred = s + v * dt;
        let ns_pos = cycle.stops.get(next_stop).map(|x| x.s_m);
        let target = cycle.target_at(s_pred);
        let mut v_des = envelope(s_pred, ns_pos);
        let to_rest = ns_pos.unwrap_or(f64::INFINITY).min(cycle.length_m) - s;
        if to_rest > 0.3 {
            v_des = v_des.max(0.5f64.min(target));
        }
        let a_req = ((v_des - v) / dt).clamp(-3.0, limits.accel_max(v));
        let g = cycle.grade_at(s);
        let inp = StepInput { dt_s: dt, grade_pct: g, accel_request_mps2: a_req, neutral: false, air_density_kgpm3: opts.air_density_kgpm3 };
        let (ns, out) = step(truck, st, &inp);
        sink(&SimSample {
            t_s: t,
            dist_m: s,
            speed_mps: v,
            target_mps: cycle.target_at(s),
            grade_pct: g,
            payload_kg: st.payload_kg,
            at_stop: None,
            out,
        });
        fuel_g += out.fuel_rate_gph * dt / 3600.0;
        st = ns;
        t += dt;
    }
    Ok(DriveSummary { duration_s: t, distance_m: st.dist_m, fuel_g, final_payload_kg: st.payload_kg, stops: records })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::vehicle::tests::test_truck;

    fn vacc() -> AccelLimits {
        AccelLimits::parse("v,acc,dec\n0,1,-1\n25,1,-1\n50,0.642857143,-1\n60,0.5,-0.5\n120,0.5,-0.5\n").unwrap()
    }

    fn pts(rows: &[(f64, f64, f64, f64)]) -> Vec<VectoPoint> {
        rows.iter().map(|&(s_m, v_kmh, grade_pct, stop_s)| VectoPoint { s_m, v_kmh, grade_pct, stop_s }).collect()
    }

    #[test]
    fn reaches_target_and_stops_where_the_cycle_says() {
        let p = pts(&[
            (0.0, 0.0, 0.0, 2.0),
            (1.0, 60.0, 0.0, 0.0),
            (1500.0, 0.0, 0.0, 30.0),
            (1501.0, 40.0, 0.5, 0.0),
            (2000.0, 20.0, 0.0, 0.0),
            (3000.0, 20.0, 0.0, 0.0),
        ]);
        let extra = [CycleStop { s_m: 2500.0, duration_s: 60.0, payload_change_kg: -5000.0, tag: Some(7) }];
        let c = DrivingCycle::from_vecto(&p, 0.0, 3000.0, &extra).unwrap();
        assert_eq!(c.stops.len(), 3);
        let opts = DriveOptions { dt_s: 0.02, air_density_kgpm3: 1.2, payload_kg: 15000.0, max_time_s: 3600.0 };
        let mut samples = Vec::new();
        let sum = simulate_cycle(&test_truck(), &vacc(), &c, &opts, &mut |s| samples.push(*s)).unwrap();
        // Reaches 60 km/h between the start and the first stop, never exceeds a target.
        let vmax = samples.iter().filter(|s| s.dist_m < 1500.0).map(|s| s.speed_mps).fold(0.0, f64::max);
        assert!((vmax - 60.0 / 3.6).abs() < 0.05, "vmax {vmax}");
        assert!(samples.iter().all(|s| s.speed_mps <= s.target_mps + 0.05 || s.target_mps == 0.0));
        // 40 km/h reached after the stop; the limit 20 km/h from 2000 m holds (braked ahead).
        assert!(samples.iter().any(|s| (s.speed_mps - 40.0 / 3.6).abs() < 0.05));
        assert!(samples.iter().filter(|s| s.dist_m >= 2000.0).all(|s| s.speed_mps <= 20.0 / 3.6 + 0.05));
        // Stops where the cycle says, for as long as it says.
        assert_eq!(sum.stops.len(), 3);
        let want = [(0.0, 2.0), (1500.0, 30.0), (2500.0, 60.0)];
        for (r, (s, d)) in sum.stops.iter().zip(want) {
            assert!((r.s_m - s).abs() < 0.31, "{r:?}");
            assert!((r.depart_s - r.arrive_s - d).abs() < 0.021, "{r:?}");
        }
        assert!((sum.distance_m - 3000.0).abs() < 0.31);
        assert_eq!(sum.final_payload_kg, 10000.0);
        // Acceleration limit from the .vacc respected.
        assert!(samples.iter().all(|s| s.out.accel_mps2 <= vacc().accel_max(s.speed_mps) + 1e-9));
        // Driving deceleration stays near the limit (no emergency braking except the last 0.3 m snap).
        assert!(samples.iter().all(|s| s.out.accel_mps2 >= -1.5), "{:?}", samples.iter().map(|s| s.out.accel_mps2).fold(0.0, f64::min));
        // The standstill samples idle in neutral.
        assert!(samples.iter().filter(|s| s.at_stop.is_some()).all(|s| s.out.gear == 0 && s.speed_mps == 0.0 && s.out.fuel_rate_gph > 0.0));
    }

    #[test]
    fn segment_cut_and_errors() {
        let p = pts(&[
            (0.0, 0.0, 0.0, 1.0),
            (1.0, 80.0, 1.0, 0.0),
            (100.0, 80.0, -1.0, 0.0),
            (200.0, 80.0, 2.0, 0.0),
            (200.0, 80.0, 3.0, 0.0),
            (400.0, 0.0, 0.0, 1.0),
        ]);
        let c = DrivingCycle::from_vecto(&p, 50.0, 300.0, &[]).unwrap();
        assert_eq!(c.s_m, vec![0.0, 50.0, 150.0]);
        assert_eq!(c.grade_pct, vec![1.0, -1.0, 3.0]);
        assert!(c.stops.is_empty());
        assert!(DrivingCycle::from_vecto(&p, 50.0, 500.0, &[]).is_err());
        assert!(DrivingCycle::from_vecto(&p, 50.0, 55.0, &[]).is_err());
    }
}
