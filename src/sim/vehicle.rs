//! Truck parameters, state and the time step with named road-load terms (thesis eq. 2.11-2.13).
//!
//! Sign convention: every road-load term is a resistance, positive when it opposes forward motion:
//! `f_grade_n = m g sin(alpha)` (uphill positive), `f_roll_n = f_r m g cos(alpha)`,
//! `f_air_n = rho C_d A v^2 / 2` (eq. 2.11 with `rho` from eq. 2.13, no wind), and
//! `f_inertia_n = m* a`, the force that accelerates the effective mass `m* = m (1 + chi_m)` (eq. 2.6;
//! the thesis' `F_inertia = -m* dv/dt`, so `f_inertia_n = -F_inertia`). With zero slip the wheel
//! force is `F_x = f_grade_n + f_air_n + f_roll_n + f_inertia_n` and the wheel power `P_d = v F_x`
//! (eq. 2.11 with equality); the engine adds the auxiliary power (eq. 2.12, no PTO).

use super::maps::{FuelMap, FullLoadCurve};

/// Standard gravity, m/s^2.
pub const G_MPS2: f64 = 9.80665;
/// Density of diesel used to turn g/h into L/h: 0.836 kg/L, a typical EN 590 (B7) diesel at 15 C
/// (EN 590 allows 0.820-0.845 kg/L). An assumption of this simulator, not a VECTO value.
pub const DIESEL_DENSITY_KG_PER_L: f64 = 0.836;
/// Specific gas constant of dry air, J/(kg K) (eq. 2.13).
pub const R_AIR_J_PER_KG_K: f64 = 287.05;

/// Air density from pressure and temperature, ideal gas (thesis eq. 2.13), kg/m^3.
pub fn air_density_kgpm3(pressure_kpa: f64, temp_c: f64) -> f64 {
    pressure_kpa * 1000.0 / (R_AIR_J_PER_KG_K * (temp_c + 273.15))
}

/// Parameters of one truck (tractor-trailer or rigid). Build with [`crate::sim::parse_truck`].
#[derive(Clone, Debug, PartialEq)]
pub struct TruckParams {
    /// Model name.
    pub name: String,
    /// Mass without payload (curb mass plus trailer or body), kg.
    pub mass_kg: f64,
    /// Maximum gross combination mass, kg.
    pub max_mass_kg: f64,
    /// Drag coefficient times frontal area (C_d A), m^2.
    pub cda_m2: f64,
    /// Rolling resistance coefficient f_r (eq. 2.11), dimensionless.
    pub crr: f64,
    /// Dynamic wheel radius, m.
    pub wheel_radius_m: f64,
    /// Axle (final drive) ratio.
    pub axle_ratio: f64,
    /// Gearbox ratios, gear 1 first.
    pub gear_ratios: Vec<f64>,
    /// Constant driveline efficiency (gearbox and axle); VECTO's loss maps are not used.
    pub driveline_efficiency: f64,
    /// Sum of the wheel inertias, kg m^2 (enters chi_m, eq. 2.6).
    pub wheel_inertia_kgm2: f64,
    /// Engine rotating inertia, kg m^2 (adds `J (i_g i_a / r)^2` to the effective mass in gear).
    pub engine_inertia_kgm2: f64,
    /// Auxiliary power drawn from the engine, W (eq. 2.12).
    pub aux_power_w: f64,
    /// Engine idle speed, rpm.
    pub idle_rpm: f64,
    /// Engine maximum speed, rpm (end of the full-load curve).
    pub max_rpm: f64,
    /// Lowest engine speed the gear choice accepts, rpm.
    pub shift_down_rpm: f64,
    /// Highest engine speed the gear choice accepts, rpm.
    pub shift_up_rpm: f64,
    /// Fraction of full-load torque kept in reserve by the gear choice (VECTO `TqReserve`/100).
    pub torque_reserve: f64,
    /// Minimum time between gear changes unless the engine leaves its speed range, s.
    pub min_shift_interval_s: f64,
    /// Full-load and drag curve.
    pub full_load: FullLoadCurve,
    /// Fuel map.
    pub fuel_map: FuelMap,
}

impl TruckParams {
    /// Total ratio engine-to-wheel in `gear` (1-based), or `None` in neutral / unknown gear.
    pub fn total_ratio(&self, gear: u8) -> Option<f64> {
        let g = usize::from(gear);
        if g == 0 { None } else { self.gear_ratios.get(g - 1).map(|r| r * self.axle_ratio) }
    }

    /// Kinematic engine speed at `speed_mps` in `gear`, rpm (0 in neutral).
    pub fn engine_rpm_kinematic(&self, speed_mps: f64, gear: u8) -> f64 {
        self.total_ratio(gear).map(|i| speed_mps / self.wheel_radius_m * i * 60.0 / std::f64::consts::TAU).unwrap_or(0.0)
    }

    /// Rotating-mass factor chi_m of eq. 2.6 (zero slip) for total mass `mass_kg`, including the
    /// engine inertia reflected through `gear` (none in neutral).
    pub fn rot_inertia_factor(&self, mass_kg: f64, gear: u8) -> f64 {
        let r2 = self.wheel_radius_m * self.wheel_radius_m;
        let eng = self.total_ratio(gear).map(|i| self.engine_inertia_kgm2 * i * i / r2).unwrap_or(0.0);
        (self.wheel_inertia_kgm2 / r2 + eng) / mass_kg
    }

    /// Number of forward gears.
    pub fn n_gears(&self) -> u8 {
        u8::try_from(self.gear_ratios.len()).unwrap_or(u8::MAX)
    }
}

/// Small, copyable simulation state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruckState {
    /// Vehicle speed, m/s (>= 0).
    pub speed_mps: f64,
    /// Engaged gear, 1-based; 0 = neutral.
    pub gear: u8,
    /// Distance travelled, m.
    pub dist_m: f64,
    /// Payload, kg (total mass = `TruckParams::mass_kg + payload_kg`).
    pub payload_kg: f64,
    /// Time since the last gear change, s.
    pub since_shift_s: f64,
}

/// Inputs of one [`step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInput {
    /// Time step, s (> 0).
    pub dt_s: f64,
    /// Road grade at the vehicle, %.
    pub grade_pct: f64,
    /// Acceleration the driver asks for, m/s^2 (may be limited by traction; braking is unlimited).
    pub accel_request_mps2: f64,
    /// Gearbox in neutral (clutch open): no traction, no engine drag, engine at idle.
    pub neutral: bool,
    /// Air density, kg/m^3 (eq. 2.13).
    pub air_density_kgpm3: f64,
}

/// Road-load terms at the start of a step, N (see the module doc for signs).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RoadLoad {
    /// Grade resistance m g sin(alpha), N.
    pub f_grade_n: f64,
    /// Aerodynamic drag rho C_d A v^2 / 2, N.
    pub f_air_n: f64,
    /// Rolling resistance f_r m g cos(alpha), N (0 at standstill).
    pub f_roll_n: f64,
    /// Inertial force m* a, N.
    pub f_inertia_n: f64,
}

impl RoadLoad {
    /// Sum of all four terms: the wheel force the motion needs, N.
    pub fn total_n(&self) -> f64 {
        self.f_grade_n + self.f_air_n + self.f_roll_n + self.f_inertia_n
    }
}

/// Outputs of one [`step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutput {
    /// Road-load terms (at the start of the step, with the realised acceleration).
    pub road: RoadLoad,
    /// Realised acceleration, m/s^2.
    pub accel_mps2: f64,
    /// Wheel force from the driveline, N (negative: engine braking).
    pub wheel_force_n: f64,
    /// Service-brake force, N (>= 0).
    pub brake_force_n: f64,
    /// Driveline power at the wheels, W (`wheel_force_n` times speed).
    pub wheel_power_w: f64,
    /// Engine speed, rpm.
    pub engine_speed_rpm: f64,
    /// Engine brake torque, Nm.
    pub engine_torque_nm: f64,
    /// Actual engine percent torque as J1939 SPN 513 sends it: indicated torque (brake torque plus
    /// friction) in % of the reference torque; 0 during fuel cut-off.
    pub engine_torque_pct: f64,
    /// Driver's demand engine percent torque (SPN 512), same basis as `engine_torque_pct`.
    pub driver_demand_pct: f64,
    /// Nominal friction percent torque (SPN 514): drag torque magnitude in % of reference torque.
    pub friction_pct: f64,
    /// Fuel mass flow, g/h.
    pub fuel_rate_gph: f64,
    /// Fuel volume flow, L/h (`fuel_rate_gph` / [`DIESEL_DENSITY_KG_PER_L`]).
    pub fuel_rate_lph: f64,
    /// Gear used, 0 = neutral.
    pub gear: u8,
}

/// Available wheel force in `gear` at `speed_mps` with `reserve` of the full-load torque kept back, N.
fn max_wheel_force_n(p: &TruckParams, speed_mps: f64, gear: u8, reserve: f64) -> f64 {
    let Some(i) = p.total_ratio(gear) else { return 0.0 };
    let rpm = p.engine_rpm_kinematic(speed_mps, gear).clamp(p.idle_rpm, p.max_rpm);
    let t_aux = p.aux_power_w / (rpm * std::f64::consts::TAU / 60.0);
    ((p.full_load.full_nm(rpm) * (1.0 - reserve) - t_aux) * i * p.driveline_efficiency / p.wheel_radius_m).max(0.0)
}

/// Simple gear choice by engine speed: the highest gear whose engine speed lies in
/// [`shift_down_rpm`, `shift_up_rpm`] and that delivers `force_n` with the torque reserve; the current
/// gear is kept for `min_shift_interval_s` while it stays valid; below 1 m/s the truck starts in gear 1;
/// if no gear qualifies, the gear with the largest available force.
///
/// [`shift_down_rpm`]: TruckParams::shift_down_rpm
/// [`shift_up_rpm`]: TruckParams::shift_up_rpm
/// [`min_shift_interval_s`]: TruckParams::min_shift_interval_s
pub fn choose_gear(p: &TruckParams, speed_mps: f64, force_n: f64, current: u8, since_shift_s: f64) -> u8 {
    let n = p.n_gears();
    if n == 0 {
        return 0;
    }
    if speed_mps < 1.0 {
        return if current >= 1 && current <= 2.min(n) { current } else { 1 };
    }
    let valid = |g: u8| {
        let rpm = p.engine_rpm_kinematic(speed_mps, g);
        rpm >= p.shift_down_rpm && rpm <= p.shift_up_rpm && (force_n <= 0.0 || max_wheel_force_n(p, speed_mps, g, p.torque_reserve) >= force_n)
    };
    if current >= 1 && current <= n && since_shift_s < p.min_shift_interval_s && valid(current) {
        return current;
    }
    if let Some(g) = (1..=n).rev().find(|&g| valid(g)) {
        return g;
    }
    // Nothing qualifies: the gear with the most force among those not over-revving.
    let mut best = 1u8;
    let mut best_f = f64::NEG_INFINITY;
    for g in 1..=n {
        if p.engine_rpm_kinematic(speed_mps, g) > p.max_rpm {
            continue;
        }
        let f = max_wheel_force_n(p, speed_mps, g, 0.0);
        if f > best_f {
            best_f = f;
            best = g;
        }
    }
    best
}

/// One explicit time step. Gear choice is part of the step unless `input.neutral`.
///
/// In neutral the truck coasts (`a = -(f_grade + f_air + f_roll) / m*`); a request below that is met
/// by the service brakes. In gear, the requested acceleration is limited by the full-load torque; a
/// request below what the engine drag gives is met by the service brakes. At standstill with a
/// request `<= 0` the brakes hold the truck.
pub fn step(p: &TruckParams, s: TruckState, input: &StepInput) -> (TruckState, StepOutput) {
    let m = p.mass_kg + s.payload_kg;
    let v = s.speed_mps.max(0.0);
    let alpha = (input.grade_pct / 100.0).atan();
    let f_grade = m * G_MPS2 * alpha.sin();
    let f_air = 0.5 * input.air_density_kgpm3 * p.cda_m2 * v * v;
    let f_roll = if v > 0.0 || input.accel_request_mps2 > 0.0 { p.crr * m * G_MPS2 * alpha.cos() } else { 0.0 };
    let resist = f_grade + f_air + f_roll;
    let holding = v <= 0.0 && input.accel_request_mps2 <= 0.0;

    let mut gear = if input.neutral || holding {
        0
    } else {
        let m_star0 = m * (1.0 + p.rot_inertia_factor(m, s.gear.max(1)));
        choose_gear(p, v, resist + m_star0 * input.accel_request_mps2, s.gear, s.since_shift_s)
    };
    if p.total_ratio(gear).is_none() {
        gear = 0;
    }
    let m_star = m * (1.0 + p.rot_inertia_factor(m, gear));
    let omega = |rpm: f64| rpm * std::f64::consts::TAU / 60.0;

    let (accel, wheel_force, brake, rpm, t_e, t_req) = match p.total_ratio(gear) {
        None => {
            let rpm = p.idle_rpm;
            let t_aux = p.aux_power_w / omega(rpm);
            let a = if holding {
                0.0
            } else {
                let a_coast = -resist / m_star;
                if v <= 0.0 && a_coast < 0.0 { 0.0 } else { a_coast.min(input.accel_request_mps2) }
            };
            let brake = if holding { 0.0 } else { (-resist - m_star * a).max(0.0) };
            (a, 0.0, brake, rpm, t_aux, t_aux)
        }
        Some(i) => {
            let eta = p.driveline_efficiency;
            let r = p.wheel_radius_m;
            let rpm = p.engine_rpm_kinematic(v, gear).clamp(p.idle_rpm, p.max_rpm);
            let t_aux = p.aux_power_w / omega(rpm);
            let f_req = resist + m_star * input.accel_request_mps2;
            let t_req = if f_req >= 0.0 { f_req * r / (i * eta) + t_aux } else { f_req * r * eta / i + t_aux };
            let t_full = p.full_load.full_nm(rpm);
            let t_drag = p.full_load.drag_nm(rpm);
            if t_req > t_full {
                let fw = (t_full - t_aux) * i * eta / r;
                ((fw - resist) / m_star, fw, 0.0, rpm, t_full, t_req)
            } else if t_req < t_drag {
                let fw = (t_drag - t_aux) * i / (r * eta);
                (input.accel_request_mps2, fw, (fw - f_req).max(0.0), rpm, t_drag, t_req)
            } else {
                (input.accel_request_mps2, f_req, 0.0, rpm, t_req, t_req)
            }
        }
    };
    let dt = input.dt_s;
    let v_new = (v + accel * dt).max(0.0);
    let accel = if dt > 0.0 { (v_new - v) / dt } else { accel };
    let new_gear_time = if gear == s.gear { s.since_shift_s + dt } else { 0.0 };
    let ns = TruckState { speed_mps: v_new, gear, dist_m: s.dist_m + 0.5 * (v + v_new) * dt, payload_kg: s.payload_kg, since_shift_s: new_gear_time };

    let t_drag = p.full_load.drag_nm(rpm);
    let fuel_cut = t_e < 0.0 && rpm > 1.1 * p.idle_rpm;
    let fuel_gph = if fuel_cut { 0.0 } else { p.fuel_map.fuel_gph(rpm, t_e) };
    let t_ref = p.full_load.max_torque_nm().max(1.0);
    let pct = |t: f64| if fuel_cut { 0.0 } else { ((t - t_drag) / t_ref * 100.0).clamp(0.0, 125.0) };
    let out = StepOutput {
        road: RoadLoad { f_grade_n: f_grade, f_air_n: f_air, f_roll_n: f_roll, f_inertia_n: m_star * accel },
        accel_mps2: accel,
        wheel_force_n: wheel_force,
        brake_force_n: brake,
        wheel_power_w: wheel_force * v,
        engine_speed_rpm: rpm,
        engine_torque_nm: t_e,
        engine_torque_pct: pct(t_e),
        driver_demand_pct: pct(t_req.min(p.full_load.full_nm(rpm))),
        friction_pct: (-t_drag / t_ref * 100.0).clamp(0.0, 125.0),
        fuel_rate_gph: fuel_gph,
        fuel_rate_lph: fuel_gph / (DIESEL_DENSITY_KG_PER_L * 1000.0),
        gear,
    };
    (ns, out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn test_truck() -> TruckParams {
        let full_load = FullLoadCurve::parse("n,M,drag\n560,1180,-149\n1000,2300,-160\n1400,2300,-203\n1800,1857,-264\n2100,1100,-320\n").unwrap();
        let fuel_map = FuelMap::parse(
            "n,T,fc\n560,-149,0\n560,0,1256\n560,1180,12869\n1000,-160,0\n1000,0,2865\n1000,2300,46836\n1400,-203,0\n1400,0,4306\n1400,2300,64377\n2100,-320,0\n2100,0,10470\n2100,1100,50653\n",
        )
        .unwrap();
        TruckParams {
            name: "test".into(),
            mass_kg: 14600.0,
            max_mass_kg: 40000.0,
            cda_m2: 6.0,
            crr: 0.006,
            wheel_radius_m: 0.5,
            axle_ratio: 2.6,
            gear_ratios: vec![14.9, 11.6, 9.0, 7.0, 5.6, 4.4, 3.4, 2.65, 2.05, 1.6, 1.28, 1.0],
            driveline_efficiency: 0.95,
            wheel_inertia_kgm2: 200.0,
            engine_inertia_kgm2: 5.0,
            aux_power_w: 0.0,
            idle_rpm: 560.0,
            max_rpm: 2100.0,
            shift_down_rpm: 900.0,
            shift_up_rpm: 1900.0,
            torque_reserve: 0.2,
            min_shift_interval_s: 2.0,
            full_load,
            fuel_map,
        }
    }

    #[test]
    fn coasting_deceleration_matches_road_load_sum() {
        let p = test_truck();
        let s = TruckState { speed_mps: 20.0, gear: 0, dist_m: 0.0, payload_kg: 10000.0, since_shift_s: 10.0 };
        let inp = StepInput { dt_s: 0.01, grade_pct: 1.0, accel_request_mps2: f64::INFINITY, neutral: true, air_density_kgpm3: 1.2 };
        let (ns, out) = step(&p, s, &inp);
        // Hand computation: m = 24600 kg, alpha = atan(0.01).
        let m = 24600.0;
        let a = 0.01f64.atan();
        let f_grade = m * 9.80665 * a.sin(); // 2412.3 N
        let f_roll = 0.006 * m * 9.80665 * a.cos(); // 1447.4 N
        let f_air = 0.5 * 1.2 * 6.0 * 400.0; // 1440 N
        let m_star = m + 200.0 / 0.25; // wheels only in neutral: +800 kg
        let a_exp = -(f_grade + f_roll + f_air) / m_star;
        assert!((out.road.f_air_n - 1440.0).abs() < 1e-9);
        assert!((out.road.f_grade_n - f_grade).abs() < 1e-6 && (f_grade - 2412.3).abs() < 0.1);
        assert!((out.accel_mps2 - a_exp).abs() < 1e-9, "{} vs {a_exp}", out.accel_mps2);
        assert!((a_exp + 0.2086).abs() < 1e-3);
        assert!((ns.speed_mps - (20.0 + a_exp * 0.01)).abs() < 1e-12);
        assert_eq!(out.brake_force_n, 0.0);
        assert_eq!(out.wheel_force_n, 0.0);
        // Sum of named terms is zero when coasting: no driveline force.
        assert!(out.road.total_n().abs() < 1e-6);
    }

    #[test]
    fn steady_speed_on_grade_gives_expected_power() {
        let p = test_truck();
        let v = 80.0 / 3.6;
        let s = TruckState { speed_mps: v, gear: 12, dist_m: 0.0, payload_kg: 20000.0, since_shift_s: 10.0 };
        let inp = StepInput { dt_s: 0.02, grade_pct: 2.0, accel_request_mps2: 0.0, neutral: false, air_density_kgpm3: 1.2 };
        let (ns, out) = step(&p, s, &inp);
        let m = 34600.0;
        let a = 0.02f64.atan();
        let f = m * 9.80665 * (a.sin() + 0.006 * a.cos()) + 0.5 * 1.2 * 6.0 * v * v;
        let p_exp = f * v; // about 235.5 kW
        assert!((out.wheel_power_w - p_exp).abs() < 1e-6 * p_exp, "{} vs {p_exp}", out.wheel_power_w);
        assert!((p_exp - 235_513.0).abs() < 100.0, "{p_exp}");
        assert_eq!(out.accel_mps2, 0.0);
        assert!((ns.speed_mps - v).abs() < 1e-12);
        // Engine torque = wheel torque / (ratio * efficiency); speed from the ratio.
        let gear = out.gear;
        let i = p.total_ratio(gear).unwrap();
        assert!((out.engine_torque_nm - f * 0.5 / (i * 0.95)).abs() < 1e-6);
        assert!(out.engine_speed_rpm > 900.0 && out.engine_speed_rpm < 1900.0);
        assert!(out.fuel_rate_gph > 30_000.0 && out.fuel_rate_gph < 60_000.0, "{}", out.fuel_rate_gph);
        assert!((out.fuel_rate_lph - out.fuel_rate_gph / 836.0).abs() < 1e-9);
    }

    #[test]
    fn traction_limit_and_braking() {
        let p = test_truck();
        let s = TruckState { speed_mps: 10.0, gear: 5, dist_m: 0.0, payload_kg: 25000.0, since_shift_s: 10.0 };
        let inp = StepInput { dt_s: 0.02, grade_pct: 6.0, accel_request_mps2: 1.0, neutral: false, air_density_kgpm3: 1.2 };
        let (_, out) = step(&p, s, &inp);
        assert!(out.accel_mps2 < 1.0);
        assert!((out.engine_torque_nm - p.full_load.full_nm(out.engine_speed_rpm)).abs() < 1e-9);
        let inp = StepInput { accel_request_mps2: -2.0, grade_pct: 0.0, ..inp };
        let (_, out) = step(&p, s, &inp);
        assert!((out.accel_mps2 + 2.0).abs() < 1e-9);
        assert!(out.brake_force_n > 0.0);
        assert_eq!(out.fuel_rate_gph, 0.0);
        assert_eq!(out.engine_torque_pct, 0.0);
    }
}
