//! Drives a dOC ([`SimRoute`]) with the interpretive driver and a [`VehicleSpec`] truck: the core of
//! `opcycle sim`. Pure and deterministic: no files, no threads, no random numbers.
//!
//! **Driver, tactical part** (thesis Sect. 2.4: the driver reacts to the dOC and sets his reference
//! speed). At every point the raw desired speed is the lowest of
//! - the legal speed limit (Table 2.2, piecewise constant);
//! - the curve speed `sqrt(a_lat / |kappa|)` from the lateral-acceleration limit
//!   `DriverSpec::lateral_accel_mps2` and the curvature (linear);
//! - the speed of the traffic stream, the dOC's fundamental diagram at the density where the dOC has
//!   one (Greenshields `v_e = v_f (1 - rho / rho_c)`, eq. 2.39, or Greenberg, Underwood, triangular:
//!   `models::traffic::diagram`; never below `DriverSpec::min_traffic_kmh`);
//! - at events: 0 at stops (mission stops, road stops, stop signs, red lights, give-way signs with a
//!   standstill time), `speed_bump_kmh` over a bump, `give_way_kmh` at a give-way sign without one.
//!
//! A preview turns it into the desired speed: a backward pass over the route with the braking
//! distance of the `.vacc` deceleration limit `d(v)`, `D(v) = int_0^v u / d(u) du` (as the sample
//! generator's driver), so the driver brakes in time for every lower speed ahead. Each point records
//! what limited it ([`Limit`]).
//!
//! **Driver, operational part**: the requested acceleration is `(v_des(s + v dt) - v) / dt`, at
//! most the `.vacc` acceleration limit `a(v)` and at least -3 m/s^2; the truck's full-load torque
//! limits it further. Stops: the truck comes to rest (the last 0.3 m are snapped), stands in neutral
//! with the engine idling for the stop time, takes the stop's cargo change, and drives on.
//!
//! **Truck** (backward-facing, explicit Euler step `dt`): at speed `v` on grade `alpha`,
//! - `F_grade = m g sin(alpha)`, `F_roll = sum_i f_r,i s_i m g cos(alpha)` per axle with load
//!   share `s_i` (eq. 2.11 with zero slip; x [`WET_ROLLING_FACTOR`] where it rains),
//! - `F_air = rho C_d A |v_rel| v_rel / 2`, `v_rel = v - w . e_heading` (eq. 2.11; the wind
//!   component along the heading), `rho = p / (R T)` (eq. 2.13),
//! - `F_inertia = m* a` with `m* = m + sum J_w / r^2 + J_e (i_g i_a / r)^2` (eq. 2.6 with zero
//!   slip, plus the engine's inertia reflected through the gear),
//! - the wheel force `F = F_grade + F_roll + F_air + F_inertia + F_brake` comes from the driveline:
//!   axle and gearbox each lose `c0 + c1 n_in + c2 |T_in|` on their input side, the retarder its
//!   drag loss (`.vrlm`) on the propeller shaft, a slipping clutch
//!   below idle speed loses `T (w_e - w_in)`; the engine gives `T_e = T_in + (P_aux + P_pto) / w_e`
//!   (eq. 2.12) between its motoring and full-load curves. Below the motoring torque the fuel is cut
//!   and the retarder (up to its torque) and then the service brake take the rest.
//! - Fuel from the scattered fuel map ([`GridFuelMap`]); CO2 by [`CO2_KG_PER_KG_DIESEL`].
//!
//! Energy per run is booked per term at the step's start speed, so engine work equals the sum of
//! the road-load terms, the driveline and brake losses, auxiliaries and PTO to rounding
//! (`SimSummary::energy_balance_residual_j`).

use super::SimError;
use super::fuelgrid::GridFuelMap;
use super::maps::{AccelLimits, interp_clamped};
use super::route::{PointKind, SimRoute};
use super::vehicle::{G_MPS2, R_AIR_J_PER_KG_K};
use super::vehspec::{LossyRatio, SpecError, VehicleSpec};

/// CO2 per fuel mass for diesel, kg/kg: 3.13, VECTO's value for diesel B7 (the EU CO2 certification
/// of heavy-duty vehicles, Regulation (EU) 2017/2400, Annex IV Part B fuel table, together with the
/// density 836 kg/m^3 that [`super::vehicle::DIESEL_DENSITY_KG_PER_L`] uses). Stated from that
/// regulation's table as recalled, not re-checked against the text here.
pub const CO2_KG_PER_KG_DIESEL: f64 = 3.13;
/// Rolling-resistance factor on a wet road (precipitation above 0.1 mm/h): +10 %. An assumption
/// (water on the road adds rolling loss; no source in the thesis gives a number).
pub const WET_ROLLING_FACTOR: f64 = 1.10;

/// What limits the desired speed at a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum Limit {
    /// Legal speed limit.
    Legal = 0,
    /// Curve speed from the lateral-acceleration limit.
    Curve = 1,
    /// Speed of the traffic stream (eq. 2.39).
    Traffic = 2,
    /// Speed at an event (bump, give way).
    Event = 3,
    /// Braking for a stop or the end of the route.
    Stop = 4,
    /// Braking ahead of a lower desired speed.
    Preview = 5,
}

impl Limit {
    /// Name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Legal => "legal",
            Limit::Curve => "curve",
            Limit::Traffic => "traffic",
            Limit::Event => "event",
            Limit::Stop => "stop",
            Limit::Preview => "preview",
        }
    }
}

/// Options of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Time step, s; `1 / dt_s` must be an integer (the trace is per second).
    pub dt_s: f64,
    /// Payload override, kg (None: the route's, else the vehicle's reference payload).
    pub payload_kg: Option<f64>,
    /// Resolution of the desired-speed profile, m.
    pub profile_step_m: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { dt_s: 0.5, payload_kg: None, profile_step_m: 2.0 }
    }
}

/// The vehicle prepared for simulation (curves as tables, fuel map on a grid).
#[derive(Clone, Debug)]
pub struct Truck {
    /// The specification.
    pub spec: VehicleSpec,
    fuel: GridFuelMap,
    fl_rpm: Vec<f64>,
    fl_full: Vec<f64>,
    fl_drag: Vec<f64>,
    max_rpm: f64,
    limits: AccelLimits,
    brake: BrakeCurve,
    /// Total ratio per gear (gear 1 first).
    total_ratio: Vec<f64>,
    j_wheels_over_r2: f64,
    crr_eff: f64,
}

impl Truck {
    /// Validates the spec and prepares the tables.
    pub fn new(spec: &VehicleSpec) -> Result<Truck, SpecError> {
        spec.validate()?;
        let e = &spec.engine;
        let fl_rpm: Vec<f64> = e.full_load.iter().map(|r| r[0]).collect();
        let limits = AccelLimits {
            speed_mps: spec.driver.vacc.iter().map(|r| r[0] / 3.6).collect(),
            accel_mps2: spec.driver.vacc.iter().map(|r| r[1]).collect(),
            decel_mps2: spec.driver.vacc.iter().map(|r| -r[2]).collect(),
        };
        let brake = BrakeCurve::new(&limits);
        let r = spec.wheel_radius_m;
        Ok(Truck {
            fuel: GridFuelMap::from_points(&e.fuel_map, 121, 161),
            max_rpm: fl_rpm[fl_rpm.len() - 1],
            fl_full: e.full_load.iter().map(|r| r[1]).collect(),
            fl_drag: e.full_load.iter().map(|r| r[2]).collect(),
            fl_rpm,
            limits,
            brake,
            total_ratio: spec.gearbox.gears.iter().map(|g| g.ratio * spec.axle.ratio).collect(),
            j_wheels_over_r2: spec.axles.iter().map(|a| a.wheel_inertia_kgm2).sum::<f64>() / (r * r),
            crr_eff: spec.axles.iter().map(|a| a.crr * a.load_share).sum(),
            spec: spec.clone(),
        })
    }

    /// Full-load torque at `rpm`, Nm.
    #[inline]
    pub fn full_nm(&self, rpm: f64) -> f64 {
        interp_clamped(&self.fl_rpm, &self.fl_full, rpm)
    }

    /// Motoring torque at `rpm`, Nm (<= 0).
    #[inline]
    pub fn drag_nm(&self, rpm: f64) -> f64 {
        interp_clamped(&self.fl_rpm, &self.fl_drag, rpm)
    }

    /// Fuel flow at `rpm`, `torque_nm`, g/h.
    #[inline]
    pub fn fuel_gph(&self, rpm: f64, torque_nm: f64) -> f64 {
        self.fuel.fuel_gph(rpm, torque_nm)
    }

    /// Effective rolling coefficient `sum_i f_r,i s_i`.
    pub fn crr_eff(&self) -> f64 {
        self.crr_eff
    }

    /// Effective mass `m*` in `gear` (0: neutral), kg (eq. 2.6 plus the reflected engine inertia).
    pub fn m_star(&self, mass_kg: f64, gear: u8) -> f64 {
        let r = self.spec.wheel_radius_m;
        let eng = if gear == 0 { 0.0 } else { self.spec.engine.inertia_kgm2 * self.total_ratio[usize::from(gear) - 1].powi(2) / (r * r) };
        mass_kg + self.j_wheels_over_r2 + eng
    }

    fn n_gears(&self) -> u8 {
        self.total_ratio.len() as u8
    }

    #[inline]
    fn rpm_kin(&self, v: f64, gear: u8) -> f64 {
        v / self.spec.wheel_radius_m * self.total_ratio[usize::from(gear) - 1] * (60.0 / std::f64::consts::TAU)
    }

    /// Largest and smallest (engine-braking) wheel force in `gear` at `v` with `p_extra_w` of aux
    /// and PTO load and `reserve` of the full-load torque held back, N.
    fn force_range(&self, v: f64, gear: u8, p_extra_w: f64, reserve: f64) -> (f64, f64) {
        let rpm_k = self.rpm_kin(v, gear);
        let rpm_e = rpm_k.max(self.spec.engine.idle_rpm);
        let w_e = rpm_e * std::f64::consts::TAU / 60.0;
        let t_extra = p_extra_w / w_e;
        let g = &self.spec.gearbox.gears[usize::from(gear) - 1];
        let a = &self.spec.axle;
        let n_prop = rpm_k / g.ratio;
        // The retarder's drag loss `l_ret` sits on the propeller shaft, between gearbox and axle.
        let fwd = |t_gin: f64, l_ret: f64| {
            let t_prop = inv_loss_pos(g, rpm_k, t_gin) * g.ratio - l_ret;
            inv_loss_pos(a, n_prop, t_prop) * a.ratio / self.spec.wheel_radius_m
        };
        let bwd = |t_gin: f64, l_ret: f64| {
            let t_prop = inv_loss_neg(g, rpm_k, t_gin) * g.ratio - l_ret;
            inv_loss_neg(a, n_prop, t_prop) * a.ratio / self.spec.wheel_radius_m
        };
        let l_ret = self.spec.retarder.drag_loss_nm(n_prop);
        let f_max = fwd(self.full_nm(rpm_e) * (1.0 - reserve) - t_extra, l_ret).max(0.0);
        let f_min = if rpm_k < self.spec.engine.idle_rpm { 0.0 } else { bwd(self.drag_nm(rpm_e) - t_extra, l_ret).min(0.0) };
        (f_max, f_min)
    }

    /// Gear choice: keeps the current gear for `min_shift_interval_s` while its engine speed lies in
    /// `[shift_down_rpm, shift_up_rpm]` and it delivers `f_req` with the torque reserve; else the highest
    /// such gear; if none qualifies, the gear with the most force that does not over-rev. Below 1 m/s:
    /// gear 1 (or 2 if engaged).
    fn choose_gear(&self, v: f64, f_req: f64, p_extra: f64, cur: u8, since: f64) -> u8 {
        let gb = &self.spec.gearbox;
        let n = self.n_gears();
        if v < 1.0 {
            return if cur >= 1 && cur <= 2.min(n) { cur } else { 1 };
        }
        let valid = |g: u8| {
            let rpm = self.rpm_kin(v, g);
            rpm >= gb.shift_down_rpm && rpm <= gb.shift_up_rpm && (f_req <= 0.0 || self.force_range(v, g, p_extra, gb.torque_reserve).0 >= f_req)
        };
        if cur >= 1 && cur <= n && since < gb.min_shift_interval_s && valid(cur) {
            return cur;
        }
        if let Some(g) = (1..=n).rev().find(|&g| valid(g)) {
            return g;
        }
        let mut best = 1u8;
        let mut best_f = f64::NEG_INFINITY;
        for g in 1..=n {
            if self.rpm_kin(v, g) > self.max_rpm {
                continue;
            }
            let f = self.force_range(v, g, p_extra, 0.0).0;
            if f > best_f {
                best_f = f;
                best = g;
            }
        }
        best
    }
}

/// Output torque magnitude / ratio for a positive input torque through a lossy ratio: solves
/// `T_in = x + loss(n, |x|)` for `x >= 0` (x = T_out / ratio).
#[inline]
fn inv_loss_pos(r: &LossyRatio, n_in: f64, t_in: f64) -> f64 {
    let c = r.loss_const_nm + r.loss_per_krpm_nm * n_in * 1e-3;
    if t_in <= c {
        // Not even the loss is covered: solve on the negative side (x < 0).
        return inv_loss_neg(r, n_in, t_in);
    }
    (t_in - c) / (1.0 + r.loss_frac)
}

/// Same for the braking side: solves `T_in = x + loss(n, |x|)` for `x < 0`.
#[inline]
fn inv_loss_neg(r: &LossyRatio, n_in: f64, t_in: f64) -> f64 {
    let c = r.loss_const_nm + r.loss_per_krpm_nm * n_in * 1e-3;
    if t_in >= c {
        return inv_loss_pos(r, n_in, t_in);
    }
    (t_in - c) / (1.0 - r.loss_frac)
}

/// Braking distance table `D(v)` for the deceleration limit.
#[derive(Clone, Debug)]
struct BrakeCurve {
    v: Vec<f64>,
    d: Vec<f64>,
}

impl BrakeCurve {
    fn new(lim: &AccelLimits) -> BrakeCurve {
        let dv = 0.02;
        let mut v = vec![0.0];
        let mut d = vec![0.0];
        for k in 0..3000 {
            let mid = (k as f64 + 0.5) * dv;
            let dec = lim.decel_max(mid).max(0.05);
            let next = d[d.len() - 1] + mid * dv / dec;
            v.push((k + 1) as f64 * dv);
            d.push(next);
        }
        BrakeCurve { v, d }
    }
    /// `D(v)`: the table is uniform in v (step 0.02 m/s), so the index is direct.
    #[inline]
    fn dist(&self, v: f64) -> f64 {
        let x = (v / 0.02).max(0.0);
        let i = x as usize;
        if i + 1 >= self.v.len() {
            return self.d[self.d.len() - 1];
        }
        let w = x - i as f64;
        self.d[i] + (self.d[i + 1] - self.d[i]) * w
    }
    /// Highest speed that can brake to `v_end` within `x_m`.
    #[inline]
    fn speed_from(&self, v_end: f64, x_m: f64) -> f64 {
        interp_clamped(&self.d, &self.v, self.dist(v_end) + x_m.max(0.0))
    }
}

/// The desired-speed profile of one route for one driver.
#[derive(Clone, Debug)]
pub struct Profile {
    ds: f64,
    /// Raw desired speed per profile point, m/s.
    raw: Vec<f64>,
    /// Desired speed after the preview, per profile point, m/s.
    env: Vec<f64>,
    /// What limits `raw`, per profile point.
    raw_why: Vec<Limit>,
    /// What limits `env`, per profile point.
    why: Vec<Limit>,
    /// Stops (positions, m) in order.
    stops: Vec<usize>,
}

/// Builds the desired-speed profile (tactical part; see the module doc).
pub fn desired_profile(truck: &Truck, route: &SimRoute, step_m: f64) -> Profile {
    let d = &truck.spec.driver;
    let ds = step_m.clamp(0.1, route.spacing_m.max(0.1));
    let np = (route.length_m / ds).ceil() as usize + 1;
    let mut raw = Vec::with_capacity(np);
    let mut why = Vec::with_capacity(np);
    let floor = d.min_traffic_kmh / 3.6;
    for j in 0..np {
        let s = (j as f64 * ds).min(route.length_m);
        let i = route.idx(s);
        let mut v = route.speed_limit_mps[i];
        let mut w = Limit::Legal;
        let k = route.lin(&route.curvature_1pm, s).abs();
        if k > 1e-9 {
            let vc = (d.lateral_accel_mps2 / k).sqrt();
            if vc < v {
                v = vc;
                w = Limit::Curve;
            }
        }
        if let Some(vt) = route.traffic.as_ref().and_then(|t| t.stream_speed_kmph(i)) {
            let ve = (vt / 3.6).max(floor);
            if ve < v {
                v = ve;
                w = Limit::Traffic;
            }
        }
        raw.push(v);
        why.push(w);
    }
    // Point events: slow-downs at their profile point; stops recorded.
    let mut stops = Vec::new();
    for (k, p) in route.points.iter().enumerate() {
        let standstill = match p.kind {
            PointKind::MissionStop | PointKind::RoadStop | PointKind::StopSign => true,
            PointKind::TrafficLight | PointKind::GiveWay => p.duration_s > 0.0,
            PointKind::SpeedBump => false,
        };
        if standstill {
            stops.push(k);
            continue;
        }
        let vp = match p.kind {
            PointKind::SpeedBump => d.speed_bump_kmh / 3.6,
            PointKind::GiveWay => d.give_way_kmh / 3.6,
            _ => continue,
        };
        let j = ((p.s_m / ds).round() as usize).min(np - 1);
        if vp < raw[j] {
            raw[j] = vp;
            why[j] = Limit::Event;
        }
    }
    // Backward pass with the braking distance; stops and the end are zeros at their exact position.
    let raw_why = why.clone();
    let mut env = raw.clone();
    env[np - 1] = 0.0;
    why[np - 1] = Limit::Stop;
    let mut si = stops.len();
    for j in (0..np - 1).rev() {
        let s = j as f64 * ds;
        // Shortcut (same result): with no stop in (s, s + ds] and the next point no slower than this
        // one's raw speed, the braking curve cannot bind here.
        let stop_here = si > 0 && route.points[stops[si - 1]].s_m >= s;
        if !stop_here && env[j + 1] >= env[j] {
            continue;
        }
        let mut v = truck.brake.speed_from(env[j + 1], ds);
        let mut w = if why[j + 1] == Limit::Stop { Limit::Stop } else { Limit::Preview };
        while si > 0 && route.points[stops[si - 1]].s_m >= s {
            let vs = truck.brake.speed_from(0.0, route.points[stops[si - 1]].s_m - s);
            if vs < v {
                v = vs;
                w = Limit::Stop;
            }
            si -= 1;
        }
        if v < env[j] {
            env[j] = v;
            why[j] = w;
        }
    }
    Profile { ds, raw, env, raw_why, why, stops }
}

impl Profile {
    /// Desired speed at `s` with the exact braking curve to the next stop at `next_stop_m`, and what
    /// limits it.
    #[inline]
    fn at(&self, truck: &Truck, s: f64, next_stop_m: f64, length_m: f64) -> (f64, Limit) {
        let j = ((s / self.ds) as usize).min(self.env.len() - 1);
        let (mut v, mut w) = (self.raw[j], self.raw_why[j]);
        // Each braking curve is evaluated only where it can bind (same result, fewer searches).
        if j + 1 < self.env.len() && self.env[j + 1] < v {
            let vb = truck.brake.speed_from(self.env[j + 1], (j + 1) as f64 * self.ds - s);
            if vb < v {
                v = vb;
                w = if self.why[j + 1] == Limit::Stop { Limit::Stop } else { Limit::Preview };
            }
        }
        let to_rest = next_stop_m.min(length_m) - s;
        if truck.brake.dist(v) > to_rest {
            let vs = truck.brake.speed_from(0.0, to_rest);
            if vs < v {
                v = vs;
                w = Limit::Stop;
            }
        }
        (v, w)
    }

    /// Desired speed per profile point (after the preview), m/s.
    pub fn desired(&self) -> &[f64] {
        &self.env
    }
}

/// Energy per term over a run, J (resistances positive when they take energy from the truck).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Energy {
    /// Engine work, net (positive minus motoring), J.
    pub engine_j: f64,
    /// Positive engine work only, J.
    pub engine_positive_j: f64,
    /// Grade term, J (negative downhill).
    pub grade_j: f64,
    /// Rolling resistance, J.
    pub roll_j: f64,
    /// Aerodynamic drag, J.
    pub air_j: f64,
    /// Inertial term `m* a v`, J (net kinetic energy change; near 0 from rest to rest).
    pub inertia_j: f64,
    /// Gearbox, axle and clutch losses, J.
    pub driveline_loss_j: f64,
    /// Service brake, J.
    pub service_brake_j: f64,
    /// Retarder, J.
    pub retarder_j: f64,
    /// Auxiliaries, J.
    pub aux_j: f64,
    /// PTO, J.
    pub pto_j: f64,
}

impl Energy {
    /// Engine work minus every booked term: zero to rounding.
    pub fn residual_j(&self) -> f64 {
        self.engine_j
            - (self.grade_j
                + self.roll_j
                + self.air_j
                + self.inertia_j
                + self.driveline_loss_j
                + self.service_brake_j
                + self.retarder_j
                + self.aux_j
                + self.pto_j)
    }
}

/// Summary of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SimSummary {
    /// Distance driven, m.
    pub distance_m: f64,
    /// Trip time including stops, s.
    pub trip_time_s: f64,
    /// Time standing (stops and standstill), s.
    pub standing_s: f64,
    /// Fuel, g.
    pub fuel_g: f64,
    /// Fuel, L.
    pub fuel_l: f64,
    /// Fuel per distance, L/100 km.
    pub l_per_100km: f64,
    /// CO2, kg (fuel mass x [`CO2_KG_PER_KG_DIESEL`]).
    pub kg_co2: f64,
    /// Mean speed over the trip, km/h.
    pub mean_speed_kmh: f64,
    /// Payload at the start and at the end, kg.
    pub payload_start_kg: f64,
    /// Payload at the end, kg.
    pub payload_end_kg: f64,
    /// Share of distance where full load limited the acceleration below the driver's request.
    pub share_power_limited: f64,
    /// Share of distance more than 1 m/s below the desired speed.
    pub share_below_desired: f64,
    /// Share of the route's distance where the traffic stream (eq. 2.39) set the raw desired speed
    /// (below the legal and curve speeds); 0 without traffic.
    pub share_traffic_limited: f64,
    /// Number of standstills at stops.
    pub stops: usize,
    /// Energy per term.
    pub energy: Energy,
    /// Largest |engine work - booked terms| of a single step, J (rounding).
    pub max_step_residual_j: f64,
}

/// One row of the per-second trace (values at the start of the step at `t_s`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    /// Time, s.
    pub t_s: f64,
    /// Distance, m.
    pub s_m: f64,
    /// Speed, m/s.
    pub v_mps: f64,
    /// Desired speed, m/s.
    pub v_des_mps: f64,
    /// What limited the desired speed ([`Limit`] as u8); 6: standing at a stop.
    pub limit: u8,
    /// Full load limited the acceleration (1) or not (0).
    pub power_limited: u8,
    /// Gear (0: neutral).
    pub gear: u8,
    /// Engine speed, rpm.
    pub engine_rpm: f64,
    /// Engine torque, Nm.
    pub engine_nm: f64,
    /// Grade power `F_grade v`, W.
    pub p_grade_w: f64,
    /// Rolling power, W.
    pub p_roll_w: f64,
    /// Aerodynamic power, W.
    pub p_air_w: f64,
    /// Inertial power, W.
    pub p_inertia_w: f64,
    /// Brake power (service + retarder), W.
    pub p_brake_w: f64,
    /// Fuel rate, g/h.
    pub fuel_gph: f64,
    /// Cumulative fuel, g.
    pub fuel_cum_g: f64,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Grade, %.
    pub grade_pct: f64,
}

/// Result of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// Summary.
    pub summary: SimSummary,
    /// Per-second trace.
    pub trace: Vec<TraceRow>,
}

/// One step's physics (exposed for the analytic tests).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOut {
    /// Realised acceleration, m/s^2.
    pub a: f64,
    /// Gear used.
    pub gear: u8,
    /// Engine speed, rpm.
    pub rpm: f64,
    /// Engine torque, Nm.
    pub t_e: f64,
    /// Fuel, g/h.
    pub fuel_gph: f64,
    /// Road-load forces, N.
    pub f_grade: f64,
    /// Rolling, N.
    pub f_roll: f64,
    /// Air, N.
    pub f_air: f64,
    /// Inertia `m* a`, N.
    pub f_inertia: f64,
    /// Service brake, N.
    pub f_service: f64,
    /// Retarder, N.
    pub f_retarder: f64,
    /// Driveline loss power, W.
    pub p_loss: f64,
    /// Engine power, W.
    pub p_engine: f64,
    /// Full load limited the acceleration.
    pub power_limited: bool,
}

/// Conditions of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEnv {
    /// Grade, %.
    pub grade_pct: f64,
    /// Air density, kg/m^3.
    pub rho: f64,
    /// Wind component against the direction of travel (head wind > 0), m/s.
    pub head_wind_mps: f64,
    /// Rolling factor (1 dry).
    pub roll_factor: f64,
    /// PTO power, W.
    pub pto_w: f64,
}

/// One step's forces and engine state at speed `v` for the requested acceleration; `neutral` coasts
/// with the clutch open (the service brake takes any request below the coasting deceleration).
#[allow(clippy::too_many_arguments)]
pub fn step_physics(truck: &Truck, mass_kg: f64, v: f64, a_req: f64, neutral: bool, cur_gear: u8, since_shift_s: f64, env: &StepEnv) -> StepOut {
    let sp = &truck.spec;
    let alpha = (env.grade_pct / 100.0).atan();
    let f_grade = mass_kg * G_MPS2 * alpha.sin();
    let f_roll = if v > 0.0 || a_req > 0.0 { truck.crr_eff * env.roll_factor * mass_kg * G_MPS2 * alpha.cos() } else { 0.0 };
    let v_rel = v + env.head_wind_mps;
    let f_air = if v > 0.0 { 0.5 * env.rho * sp.cd_a_m2 * v_rel.abs() * v_rel } else { 0.0 };
    let resist = f_grade + f_roll + f_air;
    let p_extra = sp.aux_power_w + env.pto_w;
    let idle = sp.engine.idle_rpm;
    let w_idle = idle * std::f64::consts::TAU / 60.0;
    let holding = v <= 0.0 && a_req <= 0.0;
    let mut out = StepOut { f_grade, f_roll, f_air, ..Default::default() };
    let neutral_out = |mut o: StepOut, m_star: f64| {
        let a_coast = -resist / m_star;
        let a = if holding || (v <= 0.0 && a_coast < 0.0) { 0.0 } else { a_coast.min(a_req) };
        o.a = a;
        o.gear = 0;
        o.rpm = idle;
        o.t_e = p_extra / w_idle;
        o.p_engine = p_extra;
        o.f_inertia = m_star * a;
        // Brake force closes the balance F = 0 = resist + m* a + F_brake (a standing truck: the brake
        // holds and no road-load term does work because v = 0).
        o.f_service = if v > 0.0 { (-resist - m_star * a).max(0.0) } else { 0.0 };
        o.fuel_gph = truck.fuel_gph(idle, o.t_e);
        o
    };
    if neutral || holding {
        return neutral_out(out, truck.m_star(mass_kg, 0));
    }
    let m_star_cur = truck.m_star(mass_kg, cur_gear.max(1));
    let gear = truck.choose_gear(v, resist + m_star_cur * a_req, p_extra, cur_gear, since_shift_s);
    let m_star = truck.m_star(mass_kg, gear);
    let f_req = resist + m_star * a_req;
    let (f_max, f_min) = truck.force_range(v, gear, p_extra, 0.0);
    let rpm_k = truck.rpm_kin(v, gear);
    if rpm_k < idle && f_req < 0.0 {
        // Clutch open while braking at crawling speed.
        return neutral_out(out, truck.m_star(mass_kg, 0));
    }
    let (f_drive, a, brake) = if f_req > f_max {
        out.power_limited = true;
        (f_max, (f_max - resist) / m_star, 0.0)
    } else if f_req < f_min {
        (f_min, a_req, f_min - f_req)
    } else {
        (f_req, a_req, 0.0)
    };
    // Backward through the driveline.
    let g = &sp.gearbox.gears[usize::from(gear) - 1];
    let ax = &sp.axle;
    let r = sp.wheel_radius_m;
    let tau = std::f64::consts::TAU / 60.0;
    let n_prop = rpm_k / g.ratio;
    let t_w = f_drive * r;
    let x_a = t_w / ax.ratio;
    let l_a = ax.loss_nm(n_prop, x_a.abs());
    let l_r = sp.retarder.drag_loss_nm(n_prop);
    let t_prop = x_a + l_a + l_r;
    let x_g = t_prop / g.ratio;
    let l_g = g.loss_nm(rpm_k, x_g.abs());
    let t_gin = x_g + l_g;
    let rpm_e = rpm_k.max(idle);
    let w_e = rpm_e * tau;
    let t_e = t_gin + p_extra / w_e;
    let slip = t_gin * (w_e - rpm_k * tau);
    out.p_loss = (l_a + l_r) * n_prop * tau + l_g * rpm_k * tau + slip;
    out.a = a;
    out.gear = gear;
    out.rpm = rpm_e;
    out.t_e = t_e;
    out.p_engine = t_e * w_e;
    out.f_inertia = m_star * a;
    // Brake split: retarder first.
    let ret = &sp.retarder;
    let f_ret_max = ret.max_torque_nm * (n_prop / ret.full_from_rpm).min(1.0) * ax.ratio / r;
    out.f_retarder = brake.min(f_ret_max);
    out.f_service = brake - out.f_retarder;
    let drag = truck.drag_nm(rpm_e);
    out.fuel_gph = if t_e <= drag + 1e-9 { 0.0 } else { truck.fuel_gph(rpm_e, t_e) };
    out
}

/// Drives `route` with `truck` (see the module doc). Errors: bad options, or a grade the truck
/// cannot climb (named with its position).
pub fn simulate(truck: &Truck, route: &SimRoute, opts: &SimOptions) -> Result<SimResult, SimError> {
    let dt = opts.dt_s;
    let per_s = (1.0 / dt).round();
    if !(dt > 0.0 && dt <= 1.0 && ((1.0 / dt) - per_s).abs() < 1e-9) {
        return Err(SimError::BadParam { what: "sim options", msg: format!("dt_s = {dt}: need 0 < dt <= 1 with 1/dt an integer") });
    }
    let per_s = per_s as u64;
    if route.grade_pct.len() < 2 || route.speed_limit_mps.len() != route.grade_pct.len() || route.length_m.is_nan() || route.length_m <= 0.0 {
        return Err(SimError::BadCycle { msg: format!("route has {} grid points and length {} m", route.grade_pct.len(), route.length_m) });
    }
    let sp = &truck.spec;
    let empty = sp.mass.empty_kg();
    let payload0 = opts.payload_kg.or(route.payload_kg).unwrap_or(sp.mass.reference_payload_kg);
    if !(payload0.is_finite() && payload0 >= 0.0) {
        return Err(SimError::BadParam { what: "payload", msg: format!("{payload0} kg must be >= 0") });
    }
    let fixed_payload = opts.payload_kg.is_some();
    let prof = desired_profile(truck, route, opts.profile_step_m);
    let stops: Vec<_> = prof.stops.iter().map(|&k| route.points[k]).collect();
    let total_stop_s: f64 = stops.iter().map(|p| p.duration_s).sum();
    // A truck that cannot get on: three times the time the raw desired speed (legal, curve and traffic
    // speeds; at least 1 m/s) would take, plus the stops and an hour. The traffic stream can set the
    // desired speed down to `min_traffic_kmh`, so the legal speeds alone would cut a jam short.
    let t_desired: f64 = prof.raw.iter().map(|v| prof.ds / v.max(1.0)).sum();
    let max_time = 3.0 * t_desired + total_stop_s + 3600.0;

    let mut payload = payload0;
    let (mut v, mut s, mut gear, mut since) = (0.0f64, 0.0f64, 0u8, 0.0f64);
    let mut t_steps: u64 = 0;
    let mut next_stop = 0usize;
    let mut standing: Option<(usize, f64)> = None;
    let mut e = Energy::default();
    let (mut fuel_g, mut standing_s, mut d_lim, mut d_below, mut max_res) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
    let mut n_stops = 0usize;
    let mut trace = Vec::with_capacity((route.length_m / 15.0) as usize + total_stop_s as usize + 16);
    let env_at = |s: f64| -> StepEnv {
        let i = route.idx(s);
        let t = route.lin(&route.temp_c, s);
        let p = route.lin(&route.pressure_kpa, s);
        let rho = p * 1000.0 / (R_AIR_J_PER_KG_K * (t + 273.15));
        let head = match &route.wind_en_mps {
            Some(w) if route.heading_rad[i].is_finite() => {
                let h = route.heading_rad[i];
                -(w[i][0] * h.sin() + w[i][1] * h.cos())
            }
            _ => 0.0,
        };
        let wet = route.precip_mm_h.as_ref().is_some_and(|p| p[i] > 0.1);
        StepEnv {
            grade_pct: route.lin(&route.grade_pct, s),
            rho,
            head_wind_mps: head,
            roll_factor: if wet { WET_ROLLING_FACTOR } else { 1.0 },
            pto_w: route.pto_w.as_ref().map_or(0.0, |p| route.lin(p, s).max(0.0)),
        }
    };
    loop {
        let t = t_steps as f64 * dt;
        if t > max_time {
            return Err(SimError::NotFinished { dist_m: s, length_m: route.length_m, t_s: t, limit_s: max_time });
        }
        if standing.is_none() && v < 1.0 {
            if let Some(stp) = stops.get(next_stop)
                && stp.s_m - s < 0.3
            {
                s = s.max(stp.s_m);
                v = 0.0;
                gear = 0;
                standing = Some((next_stop, stp.duration_s));
                next_stop += 1;
                n_stops += 1;
            } else if route.length_m - s < 0.3 {
                s = s.max(route.length_m);
                break;
            }
        }
        let mass = empty + payload;
        let env = env_at(s);
        let record = t_steps.is_multiple_of(per_s);
        if let Some((idx, remaining)) = standing {
            if remaining <= 1e-9 {
                if !fixed_payload {
                    payload = (payload + stops[idx].payload_change_kg).clamp(0.0, sp.mass.max_payload_kg());
                }
                standing = None;
                continue;
            }
            let o = step_physics(truck, mass, 0.0, 0.0, true, 0, since, &env);
            book(&mut e, &o, 0.0, dt, &env, sp.aux_power_w, &mut max_res);
            if record {
                trace.push(row(t, s, 0.0, 0.0, 6, &o, fuel_g, payload, &env));
            }
            fuel_g += o.fuel_gph * dt / 3600.0;
            standing_s += dt;
            standing = Some((idx, remaining - dt));
            t_steps += 1;
            continue;
        }
        let next_stop_m = stops.get(next_stop).map_or(f64::INFINITY, |p| p.s_m);
        let (mut v_des, lim) = prof.at(truck, s + v * dt, next_stop_m, route.length_m);
        if next_stop_m.min(route.length_m) - s > 0.3 {
            v_des = v_des.max(0.5f64.min(prof.raw[((s / prof.ds) as usize).min(prof.raw.len() - 1)]));
        }
        let a_req = ((v_des - v) / dt).clamp(-3.0, truck.limits.accel_max(v));
        let o = step_physics(truck, mass, v, a_req, false, gear, since, &env);
        if o.power_limited && v < 0.5 && o.a <= 0.0 {
            return Err(SimError::BadCycle {
                msg: format!(
                    "the truck ({:.0} kg) cannot climb the {:.1} % grade at {:.0} m: full load in gear {} gives no acceleration",
                    mass, env.grade_pct, s, o.gear
                ),
            });
        }
        book(&mut e, &o, v, dt, &env, sp.aux_power_w, &mut max_res);
        if record {
            trace.push(row(t, s, v, v_des, lim as u8, &o, fuel_g, payload, &env));
        }
        fuel_g += o.fuel_gph * dt / 3600.0;
        let v_new = (v + o.a * dt).max(0.0);
        let ds = 0.5 * (v + v_new) * dt;
        if o.power_limited {
            d_lim += ds;
        }
        if v_des - v > 1.0 {
            d_below += ds;
        }
        if v <= 0.0 && v_new <= 0.0 {
            standing_s += dt;
        }
        since = if o.gear == gear { since + dt } else { 0.0 };
        gear = o.gear;
        v = v_new;
        s += ds;
        t_steps += 1;
    }
    let trip = t_steps as f64 * dt;
    let fuel_l = fuel_g / 1000.0 / super::vehicle::DIESEL_DENSITY_KG_PER_L;
    let summary = SimSummary {
        distance_m: s,
        trip_time_s: trip,
        standing_s,
        fuel_g,
        fuel_l,
        l_per_100km: fuel_l / (s / 100_000.0),
        kg_co2: fuel_g / 1000.0 * CO2_KG_PER_KG_DIESEL,
        mean_speed_kmh: s / trip * 3.6,
        payload_start_kg: payload0,
        payload_end_kg: payload,
        share_power_limited: d_lim / s,
        share_below_desired: d_below / s,
        share_traffic_limited: prof.raw_why.iter().filter(|w| **w == Limit::Traffic).count() as f64 / prof.raw_why.len().max(1) as f64,
        stops: n_stops,
        energy: e,
        max_step_residual_j: max_res,
    };
    Ok(SimResult { summary, trace })
}

#[allow(clippy::too_many_arguments)]
fn row(t: f64, s: f64, v: f64, v_des: f64, limit: u8, o: &StepOut, fuel_cum: f64, payload: f64, env: &StepEnv) -> TraceRow {
    TraceRow {
        t_s: t,
        s_m: s,
        v_mps: v,
        v_des_mps: v_des,
        limit,
        power_limited: u8::from(o.power_limited),
        gear: o.gear,
        engine_rpm: o.rpm,
        engine_nm: o.t_e,
        p_grade_w: o.f_grade * v,
        p_roll_w: o.f_roll * v,
        p_air_w: o.f_air * v,
        p_inertia_w: o.f_inertia * v,
        p_brake_w: (o.f_service + o.f_retarder) * v,
        fuel_gph: o.fuel_gph,
        fuel_cum_g: fuel_cum,
        payload_kg: payload,
        grade_pct: env.grade_pct,
    }
}

fn book(e: &mut Energy, o: &StepOut, v: f64, dt: f64, env: &StepEnv, aux_w: f64, max_res: &mut f64) {
    let pe = o.p_engine * dt;
    e.engine_j += pe;
    e.engine_positive_j += pe.max(0.0);
    let terms = [
        o.f_grade * v * dt,
        o.f_roll * v * dt,
        o.f_air * v * dt,
        o.f_inertia * v * dt,
        o.p_loss * dt,
        o.f_service * v * dt,
        o.f_retarder * v * dt,
        aux_w * dt,
        env.pto_w * dt,
    ];
    e.grade_j += terms[0];
    e.roll_j += terms[1];
    e.air_j += terms[2];
    e.inertia_j += terms[3];
    e.driveline_loss_j += terms[4];
    e.service_brake_j += terms[5];
    e.retarder_j += terms[6];
    e.aux_j += terms[7];
    e.pto_j += terms[8];
    let res = (pe - terms.iter().sum::<f64>()).abs();
    if res > *max_res {
        *max_res = res;
    }
}

#[cfg(test)]
#[path = "docsim_tests.rs"]
mod tests;
