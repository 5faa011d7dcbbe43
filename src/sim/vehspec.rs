//! A vehicle for `opcycle sim`: the TOML shape under `pipelines/vehicles/` (serde,
//! `deny_unknown_fields`) and its validation. Plain data, no I/O: the loader in `sim::run` reads the
//! file and passes its name for the error messages.
//!
//! Units are in the field names. Every value's source is given in the file's `source` text (the
//! builders in [`crate::sim::vehbuild`] write it).

use serde::{Deserialize, Serialize};

/// One vehicle (tractor + trailer, or rigid truck + body).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Short name, used in output file names and reports.
    pub name: String,
    /// Where the values come from and what was assumed (free text).
    pub source: String,
    /// Masses.
    pub mass: MassSpec,
    /// Axles, front first; load shares sum to 1.
    pub axles: Vec<AxleSpec>,
    /// Aerodynamic drag area C_d A, m^2 (eq. 2.11).
    pub cd_a_m2: f64,
    /// Dynamic wheel radius, m.
    pub wheel_radius_m: f64,
    /// Engine.
    pub engine: EngineSpec,
    /// Gearbox.
    pub gearbox: GearboxSpec,
    /// Final drive (axle).
    pub axle: LossyRatio,
    /// Retarder (secondary, on the propeller shaft).
    pub retarder: RetarderSpec,
    /// Auxiliary power drawn from the engine, W (eq. 2.12 `P_aux`).
    pub aux_power_w: f64,
    /// Driver limits.
    pub driver: DriverSpec,
}

/// Masses, kg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// Curb mass of the truck or tractor, kg.
    pub curb_kg: f64,
    /// Trailer or body mass, kg.
    pub body_kg: f64,
    /// Maximum gross (combination) mass, kg.
    pub max_gross_kg: f64,
    /// Reference payload, used when neither the dOC nor `--payload-kg` gives one, kg.
    pub reference_payload_kg: f64,
}

impl MassSpec {
    /// Empty mass (curb + body), kg.
    pub fn empty_kg(&self) -> f64 {
        self.curb_kg + self.body_kg
    }
    /// Largest payload, kg.
    pub fn max_payload_kg(&self) -> f64 {
        (self.max_gross_kg - self.empty_kg()).max(0.0)
    }
}

/// One axle (or axle group): its share of the weight, tyre rolling resistance, wheel inertia.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxleSpec {
    /// Share of the gross weight on this axle (static), 0..1.
    pub load_share: f64,
    /// Rolling resistance coefficient f_r of its tyres (eq. 2.11; ISO 28580 RRC).
    pub crr: f64,
    /// Rotating inertia of all wheels on this axle, kg m^2 (eq. 2.6).
    pub wheel_inertia_kgm2: f64,
}

/// Engine: curves, fuel map, idle, inertia.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Idle speed, rpm.
    pub idle_rpm: f64,
    /// Rotating inertia, kg m^2.
    pub inertia_kgm2: f64,
    /// Full-load and motoring curve: rows `[rpm, full-load torque Nm, motoring (drag) torque Nm <= 0]`,
    /// rpm increasing.
    #[serde(default)]
    pub full_load: Vec<[f64; 3]>,
    /// Fuel map: scattered points `[rpm, torque Nm, fuel g/h]` (need not lie on a grid).
    #[serde(default)]
    pub fuel_map: Vec<[f64; 3]>,
}

/// A ratio with a torque loss `loss = const_nm + per_krpm_nm * n_in / 1000 + frac * |T_in|` on its
/// input side (a linear fit to VECTO's `.vtlm` loss maps: see `sim::vehbuild`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossyRatio {
    /// Ratio, input speed over output speed.
    pub ratio: f64,
    /// Constant part of the loss, Nm.
    pub loss_const_nm: f64,
    /// Speed-proportional part of the loss, Nm per 1000 rpm of input speed.
    pub loss_per_krpm_nm: f64,
    /// Torque-proportional part of the loss (dimensionless).
    pub loss_frac: f64,
}

impl LossyRatio {
    /// Torque loss at the input, Nm, for input speed `n_in_rpm` and transmitted input torque magnitude.
    #[inline]
    pub fn loss_nm(&self, n_in_rpm: f64, t_in_abs_nm: f64) -> f64 {
        (self.loss_const_nm + self.loss_per_krpm_nm * n_in_rpm * 1e-3 + self.loss_frac * t_in_abs_nm).max(0.0)
    }
}

/// Gearbox: gears and shift strategy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearboxSpec {
    /// Gears, first gear first.
    pub gears: Vec<LossyRatio>,
    /// Downshift below this engine speed, rpm.
    pub shift_down_rpm: f64,
    /// Upshift above this engine speed, rpm.
    pub shift_up_rpm: f64,
    /// Share of the full-load torque the chosen gear must keep in reserve (VECTO `TqReserve`).
    pub torque_reserve: f64,
    /// Minimum time between shifts while the gear stays usable, s.
    pub min_shift_interval_s: f64,
}

/// Retarder on the propeller shaft (gearbox output).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RetarderSpec {
    /// Largest braking torque, Nm (0: none).
    pub max_torque_nm: f64,
    /// Propeller-shaft speed from which the full torque is available, rpm (linear from 0 below).
    pub full_from_rpm: f64,
    /// Drag loss when not braking: rows `[propeller-shaft rpm, loss torque Nm]` (VECTO `.vrlm`);
    /// empty: none.
    #[serde(default)]
    pub drag_loss: Vec<[f64; 2]>,
}

impl RetarderSpec {
    /// Drag loss torque at propeller-shaft speed `n_rpm`, Nm (linear in the table, clamped).
    #[inline]
    pub fn drag_loss_nm(&self, n_rpm: f64) -> f64 {
        let t = &self.drag_loss;
        if t.is_empty() {
            return 0.0;
        }
        if n_rpm <= t[0][0] {
            return t[0][1];
        }
        for w in t.windows(2) {
            if n_rpm <= w[1][0] {
                return w[0][1] + (w[1][1] - w[0][1]) * (n_rpm - w[0][0]) / (w[1][0] - w[0][0]);
            }
        }
        t[t.len() - 1][1]
    }
}

/// Driver limits of the operational part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSpec {
    /// VECTO `.vacc` rows `[v km/h, max acceleration m/s^2 > 0, max deceleration m/s^2 < 0]`.
    pub vacc: Vec<[f64; 3]>,
    /// Lateral-acceleration limit for curve speed, m/s^2 (`v = sqrt(a_lat / |kappa|)`).
    pub lateral_accel_mps2: f64,
    /// Speed the driver keeps over a speed bump, km/h.
    pub speed_bump_kmh: f64,
    /// Speed the driver slows to at a give-way sign without a standstill, km/h.
    pub give_way_kmh: f64,
    /// Lowest speed of a congested traffic stream the driver follows, km/h (Greenshields gives 0 at
    /// the jam density; a floor keeps the trip finite).
    pub min_traffic_kmh: f64,
}

/// A validation failure: which field or point of the vehicle and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {msg}")]
pub struct SpecError {
    /// Field path, e.g. `engine.fuel_map[12]`.
    pub field: String,
    /// What is wrong.
    pub msg: String,
}

fn err(field: impl Into<String>, msg: impl Into<String>) -> SpecError {
    SpecError { field: field.into(), msg: msg.into() }
}

fn finite_all(rows: &[[f64; 3]], name: &str) -> Result<(), SpecError> {
    for (i, r) in rows.iter().enumerate() {
        if r.iter().any(|x| !x.is_finite()) {
            return Err(err(format!("{name}[{i}]"), format!("{r:?} is not finite")));
        }
    }
    Ok(())
}

impl VehicleSpec {
    /// Checks ranges and that the fuel map covers the full-load curve. No I/O.
    pub fn validate(&self) -> Result<(), SpecError> {
        let m = &self.mass;
        for (f, v) in [("mass.curb_kg", m.curb_kg), ("mass.body_kg", m.body_kg), ("mass.reference_payload_kg", m.reference_payload_kg)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(f, format!("{v} must be >= 0")));
            }
        }
        if m.curb_kg <= 0.0 {
            return Err(err("mass.curb_kg", "must be > 0"));
        }
        if m.max_gross_kg.is_nan() || m.max_gross_kg <= m.empty_kg() {
            return Err(err("mass.max_gross_kg", format!("{} must exceed curb + body = {}", m.max_gross_kg, m.empty_kg())));
        }
        if m.reference_payload_kg > m.max_payload_kg() + 1e-6 {
            return Err(err("mass.reference_payload_kg", format!("{} exceeds the largest payload {}", m.reference_payload_kg, m.max_payload_kg())));
        }
        if self.axles.is_empty() {
            return Err(err("axles", "at least one axle"));
        }
        let mut share = 0.0;
        for (i, a) in self.axles.iter().enumerate() {
            if !(a.load_share.is_finite()
                && a.load_share >= 0.0
                && a.crr.is_finite()
                && a.crr > 0.0
                && a.crr < 0.1
                && a.wheel_inertia_kgm2.is_finite()
                && a.wheel_inertia_kgm2 >= 0.0)
            {
                return Err(err(format!("axles[{i}]"), format!("{a:?}: need load_share >= 0, 0 < crr < 0.1, wheel_inertia_kgm2 >= 0")));
            }
            share += a.load_share;
        }
        if (share - 1.0).abs() > 1e-6 {
            return Err(err("axles", format!("load shares sum to {share}, not 1")));
        }
        for (f, v) in [("cd_a_m2", self.cd_a_m2), ("wheel_radius_m", self.wheel_radius_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(f, format!("{v} must be > 0")));
            }
        }
        if !(self.aux_power_w.is_finite() && self.aux_power_w >= 0.0) {
            return Err(err("aux_power_w", format!("{} must be >= 0", self.aux_power_w)));
        }
        self.validate_engine()?;
        let g = &self.gearbox;
        if g.gears.is_empty() {
            return Err(err("gearbox.gears", "at least one gear"));
        }
        for (i, r) in g.gears.iter().enumerate() {
            check_ratio(r, &format!("gearbox.gears[{i}]"))?;
        }
        check_ratio(&self.axle, "axle")?;
        let e = &self.engine;
        let max_rpm = e.full_load.last().map_or(0.0, |r| r[0]);
        if !(g.shift_down_rpm >= e.idle_rpm && g.shift_up_rpm > g.shift_down_rpm && g.shift_up_rpm <= max_rpm) {
            return Err(err(
                "gearbox",
                format!(
                    "need idle {} <= shift_down_rpm {} < shift_up_rpm {} <= max full-load speed {max_rpm}",
                    e.idle_rpm, g.shift_down_rpm, g.shift_up_rpm
                ),
            ));
        }
        if !(0.0..0.9).contains(&g.torque_reserve) || g.min_shift_interval_s.is_nan() || g.min_shift_interval_s < 0.0 {
            return Err(err("gearbox", "need 0 <= torque_reserve < 0.9 and min_shift_interval_s >= 0"));
        }
        let r = &self.retarder;
        if !(r.max_torque_nm.is_finite() && r.max_torque_nm >= 0.0 && r.full_from_rpm.is_finite() && r.full_from_rpm > 0.0) {
            return Err(err(
                "retarder",
                format!("max_torque_nm {}, full_from_rpm {}: need max_torque_nm >= 0, full_from_rpm > 0", r.max_torque_nm, r.full_from_rpm),
            ));
        }
        for (i, w) in r.drag_loss.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] >= 0.0) || (i > 0 && w[0] <= r.drag_loss[i - 1][0]) {
                return Err(err(format!("retarder.drag_loss[{i}]"), format!("{w:?}: speeds must increase, loss >= 0")));
            }
        }
        let d = &self.driver;
        if d.vacc.is_empty() {
            return Err(err("driver.vacc", "missing: rows [km/h, acc, dec]"));
        }
        finite_all(&d.vacc, "driver.vacc")?;
        for (i, w) in d.vacc.iter().enumerate() {
            if w[1] <= 0.0 || w[2] >= 0.0 || (i > 0 && w[0] <= d.vacc[i - 1][0]) {
                return Err(err(format!("driver.vacc[{i}]"), format!("{w:?}: speeds must increase, acc > 0, dec < 0")));
            }
        }
        for (f, v) in [
            ("driver.lateral_accel_mps2", d.lateral_accel_mps2),
            ("driver.speed_bump_kmh", d.speed_bump_kmh),
            ("driver.give_way_kmh", d.give_way_kmh),
            ("driver.min_traffic_kmh", d.min_traffic_kmh),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(f, format!("{v} must be > 0")));
            }
        }
        Ok(())
    }

    fn validate_engine(&self) -> Result<(), SpecError> {
        let e = &self.engine;
        if !(e.idle_rpm.is_finite() && e.idle_rpm > 0.0 && e.inertia_kgm2.is_finite() && e.inertia_kgm2 >= 0.0) {
            return Err(err("engine", "need idle_rpm > 0 and inertia_kgm2 >= 0"));
        }
        if e.full_load.len() < 2 {
            return Err(err("engine.full_load", "missing: at least two rows [rpm, full-load Nm, drag Nm]"));
        }
        finite_all(&e.full_load, "engine.full_load")?;
        for (i, r) in e.full_load.iter().enumerate() {
            if r[1] < 0.0 || r[2] > 0.0 || (i > 0 && r[0] <= e.full_load[i - 1][0]) {
                return Err(err(format!("engine.full_load[{i}]"), format!("{r:?}: speeds must increase, full load >= 0, drag <= 0")));
            }
        }
        if e.full_load[0][0] > e.idle_rpm + 1e-9 {
            return Err(err("engine.full_load[0]", format!("starts at {} rpm, above idle {} rpm", e.full_load[0][0], e.idle_rpm)));
        }
        if e.fuel_map.len() < 3 {
            return Err(err("engine.fuel_map", "missing: at least three points [rpm, Nm, g/h]"));
        }
        finite_all(&e.fuel_map, "engine.fuel_map")?;
        for (i, p) in e.fuel_map.iter().enumerate() {
            if p[0] <= 0.0 || p[2] < 0.0 {
                return Err(err(format!("engine.fuel_map[{i}]"), format!("{p:?}: speed must be > 0, fuel >= 0")));
            }
        }
        // Coverage: at every full-load point in the driving range the map must reach the full-load
        // torque (1 % or 5 Nm slack) and span its speed.
        let env = upper_envelope(&e.fuel_map);
        let (lo, hi) = (env.first().map_or(0.0, |p| p.0), env.last().map_or(0.0, |p| p.0));
        for (i, r) in e.full_load.iter().enumerate() {
            if r[0] < e.idle_rpm - 1e-9 {
                continue;
            }
            if r[0] < lo - 1.0 || r[0] > hi + 1.0 {
                return Err(err(format!("engine.full_load[{i}]"), format!("{} rpm lies outside the fuel map's speed range {lo}..{hi} rpm", r[0])));
            }
            let t_map = super::maps::interp_clamped(&env.iter().map(|p| p.0).collect::<Vec<_>>(), &env.iter().map(|p| p.1).collect::<Vec<_>>(), r[0]);
            if t_map < r[1] - (0.01 * r[1]).max(5.0) {
                return Err(err(
                    format!("engine.full_load[{i}]"),
                    format!("full-load torque {} Nm at {} rpm lies above the fuel map, which reaches {t_map:.1} Nm there", r[1], r[0]),
                ));
            }
        }
        Ok(())
    }
}

fn check_ratio(r: &LossyRatio, f: &str) -> Result<(), SpecError> {
    let ok = r.ratio.is_finite()
        && r.ratio > 0.0
        && r.loss_const_nm.is_finite()
        && r.loss_per_krpm_nm.is_finite()
        && r.loss_frac.is_finite()
        && (0.0..0.5).contains(&r.loss_frac);
    if ok { Ok(()) } else { Err(err(f, format!("{r:?}: need ratio > 0, finite losses, 0 <= loss_frac < 0.5"))) }
}

/// Highest torque of the fuel map per speed (speeds rounded to 1 rpm), sorted by speed.
pub(crate) fn upper_envelope(map: &[[f64; 3]]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = Vec::new();
    let mut pts: Vec<(f64, f64)> = map.iter().map(|p| (p[0].round(), p[1])).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (n, t) in pts {
        match v.last_mut() {
            Some(l) if l.0 == n => l.1 = l.1.max(t),
            _ => v.push((n, t)),
        }
    }
    v
}
