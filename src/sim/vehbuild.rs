//! Builds [`VehicleSpec`]s from real vehicle data (texts in, spec out; no I/O): VECTO generic
//! vehicles (`.vveh`, `.vgbx`, `.veng`, `.vmap`, `.vfld`, `.vtlm`, `.vacc`), NREL FASTSim vehicle
//! YAML, and a larger/smaller engine pair by torque scaling. `examples/make_vehicles.rs` writes the
//! TOMLs under `pipelines/vehicles/` with these functions; each spec's `source` text lists what was
//! taken from the files and what was assumed.
//!
//! Loss maps: VECTO's `.vtlm` gives the torque loss over input speed and input torque. It is fitted
//! by least squares as `loss = c0 + c1 n / 1000 + c2 |T|` over the rows with `|T| <= t_max` (the
//! torque range the engine can put in) and `n <= 2500 rpm`; the fit's RMS error is in the source text.

use super::SimError;
use super::maps::parse_numeric_csv;
use super::vehspec::{AxleSpec, DriverSpec, EngineSpec, GearboxSpec, LossyRatio, MassSpec, RetarderSpec, VehicleSpec};
use serde_json::Value;

/// Driver parameters shared by every shipped vehicle (sources in the field docs of [`DriverSpec`]):
/// - lateral acceleration 2.0 m/s^2: an assumption for a loaded truck (well below the ~3-4 m/s^2
///   rollover threshold of a loaded semi-trailer); no number is given in the thesis;
/// - speed bump 15 km/h, give way 20 km/h, congested-stream floor 5 km/h: assumptions.
pub fn default_driver(vacc: &[[f64; 3]]) -> DriverSpec {
    DriverSpec { vacc: vacc.to_vec(), lateral_accel_mps2: 2.0, speed_bump_kmh: 15.0, give_way_kmh: 20.0, min_traffic_kmh: 5.0 }
}

/// Parses a `.vacc` text into rows `[km/h, acc, dec]`.
pub fn parse_vacc(text: &str) -> Result<Vec<[f64; 3]>, SimError> {
    Ok(parse_numeric_csv(text, "acceleration limits (.vacc)", 3)?.into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// Fits a `.vtlm` loss map (see the module doc). Returns the loss model and its RMS error, Nm.
pub fn fit_loss_map(vtlm: &str, ratio: f64, t_max_nm: f64) -> Result<(LossyRatio, f64), SimError> {
    let rows = parse_numeric_csv(vtlm, "torque loss map (.vtlm)", 3)?;
    let mut s = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    let mut pts = Vec::new();
    for row in &rows {
        let (n, t, l) = (row[0], row[1], row[2]);
        if t.abs() > t_max_nm || n > 2500.0 {
            continue;
        }
        let phi = [1.0, n / 1000.0, t.abs()];
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] += phi[a] * phi[b];
            }
            r[a] += phi[a] * l;
        }
        pts.push((phi, l));
    }
    let c = solve3(s, r).ok_or(SimError::BadParam { what: ".vtlm", msg: "too few distinct rows to fit a loss model".into() })?;
    let rms = (pts.iter().map(|(p, l)| (c[0] + c[1] * p[1] + c[2] * p[2] - l).powi(2)).sum::<f64>() / pts.len().max(1) as f64).sqrt();
    let r6 = |x: f64| (x * 1e6).round() / 1e6;
    Ok((LossyRatio { ratio, loss_const_nm: r6(c[0]), loss_per_krpm_nm: r6(c[1]), loss_frac: r6(c[2]).max(0.0) }, rms))
}

fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-12 {
        return None;
    }
    let mut out = [0.0; 3];
    for c in 0..3 {
        let mut mc = m;
        for row in 0..3 {
            mc[row][c] = r[row];
        }
        out[c] = det(mc) / d;
    }
    Some(out)
}

fn json(text: &str, what: &'static str) -> Result<Value, SimError> {
    let t = text.strip_prefix('\u{feff}').unwrap_or(text);
    let v: Value = serde_json::from_str(t).map_err(|e| SimError::Json { what, msg: e.to_string() })?;
    v.get("Body").cloned().ok_or(SimError::Json { what, msg: "no `Body` object".into() })
}

fn num(v: &Value, key: &str, what: &'static str) -> Result<f64, SimError> {
    let x = v.get(key).ok_or_else(|| SimError::Json { what, msg: format!("missing `{key}`") })?;
    x.as_f64()
        .or_else(|| x.as_str().and_then(|s| s.trim().parse().ok()))
        .filter(|x: &f64| x.is_finite())
        .ok_or_else(|| SimError::Json { what, msg: format!("`{key}` is not a number") })
}

/// Texts of a VECTO vehicle plus the choices the files leave open.
#[derive(Clone, Debug)]
pub struct VectoBuild<'a> {
    /// Name of the spec.
    pub name: &'a str,
    /// Where the files come from (copied into `source`).
    pub origin: &'a str,
    /// `.vveh` JSON.
    pub vveh: &'a str,
    /// `.vgbx` JSON.
    pub vgbx: &'a str,
    /// `.veng` JSON.
    pub veng: &'a str,
    /// `.vmap` CSV.
    pub vmap: &'a str,
    /// `.vfld` CSV.
    pub vfld: &'a str,
    /// `.vacc` CSV.
    pub vacc: &'a str,
    /// Axle loss map.
    pub axle_vtlm: &'a str,
    /// Loss map of the indirect gears.
    pub indirect_vtlm: &'a str,
    /// Loss map of the direct gear (ratio 1).
    pub direct_vtlm: &'a str,
    /// Trailer or body mass, kg.
    pub body_kg: f64,
    /// Reference payload, kg.
    pub reference_payload_kg: f64,
    /// Load shares of the truck's axles and of the trailer axles (appended as one axle group).
    pub load_shares: &'a [f64],
    /// Wheel inertia of the trailer axle group, kg m^2 (0 for a rigid truck).
    pub trailer_inertia_kgm2: f64,
    /// Dynamic radius when the `.vveh` has none (declaration files), m.
    pub rdyn_fallback_m: f64,
    /// Auxiliary power, W (C_d A comes from `Cd` x `CrossSecArea`, or `CdA` in declaration files).
    pub aux_power_w: f64,
    /// Retarder torque, Nm (0: none).
    pub retarder_nm: f64,
    /// Retarder drag-loss map (`.vrlm` text), if any.
    pub retarder_vrlm: Option<&'a str>,
    /// Maximum gross combination mass when the `.vveh`'s `MassMax` is the tractor's own rating, kg.
    pub max_gross_override_kg: Option<f64>,
    /// Extra text for `source` (assumptions specific to this vehicle).
    pub notes: &'a str,
}

/// Builds a spec from a VECTO vehicle (see [`VectoBuild`] for what is chosen).
pub fn from_vecto(b: &VectoBuild<'_>) -> Result<VehicleSpec, SimError> {
    let veh = json(b.vveh, ".vveh")?;
    let gbx = json(b.vgbx, ".vgbx")?;
    let eng = json(b.veng, ".veng")?;
    let fld: Vec<[f64; 3]> =
        parse_numeric_csv(b.vfld, "full-load curve (.vfld)", 3)?.into_iter().map(|r| [r[0], r[1].max(0.0), -r[2].abs()]).collect();
    let map: Vec<[f64; 3]> = parse_numeric_csv(b.vmap, "fuel map (.vmap)", 3)?.into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let vacc = parse_vacc(b.vacc)?;
    let curb = num(&veh, "CurbWeight", ".vveh")? + num(&veh, "CurbWeightExtra", ".vveh").unwrap_or(0.0);
    let max_gross = match b.max_gross_override_kg {
        Some(m) => m,
        None => num(&veh, "MassMax", ".vveh")? * 1000.0,
    };
    let cda = match (num(&veh, "Cd", ".vveh"), num(&veh, "CrossSecArea", ".vveh")) {
        (Ok(cd), Ok(a)) => cd * a,
        _ => num(&veh, "CdA", ".vveh")?,
    };
    let rdyn = num(&veh, "rdyn", ".vveh").unwrap_or(0.0) / 1000.0;
    let rdyn = if rdyn > 0.1 { rdyn } else { b.rdyn_fallback_m };
    let axles = veh
        .get("AxleConfig")
        .and_then(|a| a.get("Axles"))
        .and_then(Value::as_array)
        .ok_or(SimError::Json { what: ".vveh", msg: "no `AxleConfig.Axles`".into() })?;
    let mut specs = Vec::new();
    let mut crr_sum = 0.0;
    for (i, a) in axles.iter().enumerate() {
        let crr = num(a, "RRCISO", ".vveh axle")?;
        crr_sum += crr;
        let twin = a.get("TwinTyres").and_then(Value::as_bool).unwrap_or(false);
        let share = *b.load_shares.get(i).ok_or(SimError::BadParam { what: "load_shares", msg: format!("no share for axle {i}") })?;
        specs.push(AxleSpec { load_share: share, crr, wheel_inertia_kgm2: num(a, "Inertia", ".vveh axle")? * if twin { 4.0 } else { 2.0 } });
    }
    if b.load_shares.len() > axles.len() {
        let crr = crr_sum / axles.len() as f64;
        specs.push(AxleSpec { load_share: b.load_shares[axles.len()..].iter().sum(), crr, wheel_inertia_kgm2: b.trailer_inertia_kgm2 });
    }
    let gears = gbx
        .get("Gears")
        .and_then(Value::as_array)
        .filter(|g| g.len() >= 2)
        .ok_or(SimError::Json { what: ".vgbx", msg: "`Gears` must list the axle and gears".into() })?;
    let t_max = fld.iter().map(|r| r[1]).fold(0.0, f64::max);
    let axle_ratio = num(&gears[0], "Ratio", ".vgbx")?;
    let (axle, axle_rms) = fit_loss_map(b.axle_vtlm, axle_ratio, t_max * 16.0)?;
    let mut gear_specs = Vec::new();
    let mut rms_txt = format!("axle fit RMS {axle_rms:.2} Nm");
    for g in &gears[1..] {
        let ratio = num(g, "Ratio", ".vgbx gear")?;
        let text = if (ratio - 1.0).abs() < 1e-9 { b.direct_vtlm } else { b.indirect_vtlm };
        let (l, rms) = fit_loss_map(text, ratio, t_max)?;
        if gear_specs.is_empty() || (ratio - 1.0).abs() < 1e-9 {
            rms_txt.push_str(&format!(", gear ratio {ratio} fit RMS {rms:.2} Nm"));
        }
        gear_specs.push(l);
    }
    let idle = num(&eng, "IdlingSpeed", ".veng").or_else(|_| num(&veh, "IdlingSpeed", ".vveh"))?;
    let max_rpm = fld.last().map_or(0.0, |r| r[0]);
    let reserve = num(&gbx, "TqReserve", ".vgbx").unwrap_or(20.0) / 100.0;
    let source = format!(
        "{origin}. From the files: curb mass, maximum mass, C_d A, dynamic radius, per-axle RRC and wheel inertia (per wheel, x4 for twin tyres), axle and gear ratios, loss maps (fitted as c0 + c1 n/1000 + c2 |T|: {rms_txt}), the retarder's drag-loss map where the vehicle has one, engine idle speed, inertia, full-load/motoring curve, fuel map, the .vacc driver limits. Assumed: body/trailer {body} kg, reference payload {pl} kg, axle load shares {shares:?}, auxiliary power {aux} W, retarder {ret} Nm, shift band idle + 22 %..90 % of the idle-to-max speed range (as the sample generator), torque reserve {res}, 2 s between shifts. {notes}",
        origin = b.origin,
        body = b.body_kg,
        pl = b.reference_payload_kg,
        shares = b.load_shares,
        aux = b.aux_power_w,
        ret = b.retarder_nm,
        res = reserve,
        notes = b.notes
    );
    Ok(VehicleSpec {
        name: b.name.into(),
        source,
        mass: MassSpec { curb_kg: curb, body_kg: b.body_kg, max_gross_kg: max_gross, reference_payload_kg: b.reference_payload_kg },
        axles: specs,
        cd_a_m2: cda,
        wheel_radius_m: rdyn,
        engine: EngineSpec { idle_rpm: idle, inertia_kgm2: num(&eng, "Inertia", ".veng")?, full_load: fld, fuel_map: map },
        gearbox: GearboxSpec {
            gears: gear_specs,
            shift_down_rpm: idle + 0.22 * (max_rpm - idle),
            shift_up_rpm: idle + 0.90 * (max_rpm - idle),
            torque_reserve: reserve,
            min_shift_interval_s: 2.0,
        },
        axle,
        retarder: RetarderSpec {
            max_torque_nm: b.retarder_nm,
            full_from_rpm: 500.0,
            drag_loss: match b.retarder_vrlm {
                Some(t) => parse_numeric_csv(t, "retarder loss map (.vrlm)", 2)?.into_iter().map(|r| [r[0], r[1]]).collect(),
                None => Vec::new(),
            },
        },
        aux_power_w: b.aux_power_w,
        driver: default_driver(&vacc),
    })
}

/// Scales an engine's torque axis by `k` (full load, motoring, fuel-map torque and fuel flow, and the
/// inertia): the displacement-scaling rule that keeps the map's efficiency at the same speed and the
/// same mean effective pressure (an engine family of `k` times the displacement). `extra_mass_kg`
/// is added to the curb mass. Used for the larger/smaller engine pair.
pub fn scale_engine(base: &VehicleSpec, name: &str, k: f64, extra_mass_kg: f64, note: &str) -> VehicleSpec {
    let mut v = base.clone();
    v.name = name.into();
    v.mass.curb_kg += extra_mass_kg;
    for r in &mut v.engine.full_load {
        r[1] *= k;
        r[2] *= k;
    }
    for p in &mut v.engine.fuel_map {
        p[1] *= k;
        p[2] *= k;
    }
    v.engine.inertia_kgm2 *= k;
    v.source = format!(
        "{note} Derived from `{}` by scaling the engine's torque axis, motoring torque, fuel flow and inertia by {k:.4} (same efficiency at the same speed and mean effective pressure), curb mass {extra_mass_kg:+} kg. Base: {}",
        base.name, base.source
    );
    v
}

/// Reads a scalar or the `data` list of a FASTSim YAML key (the flat `key: value` /
/// `key:\n  v: 1\n  dim: ..\n  data:\n    - x` layout of FASTSim 2/3 vehicle files).
pub fn fastsim_value(yaml: &str, key: &str) -> Option<Vec<f64>> {
    let mut lines = yaml.lines().peekable();
    while let Some(l) = lines.next() {
        let Some(rest) = l.strip_prefix(&format!("{key}:")) else {
            continue;
        };
        let rest = rest.trim();
        if !rest.is_empty() {
            return rest.parse().ok().map(|x| vec![x]);
        }
        let mut in_data = false;
        let mut out = Vec::new();
        while let Some(n) = lines.peek() {
            if !n.starts_with(' ') {
                break;
            }
            let t = n.trim();
            if t == "data:" {
                in_data = true;
            } else if in_data && t.starts_with("- ") {
                out.push(t[2..].trim().parse().ok()?);
            } else if in_data {
                in_data = false;
            }
            lines.next();
        }
        return Some(out);
    }
    None
}

/// FASTSim's class-8 conventional line-haul truck (`Line_Haul_Conv.yaml`) on the powertrain of a
/// VECTO-style truck. FASTSim has no engine speed: its engine is an efficiency over output power
/// fraction `eta(P / P_max)`. Taken from the YAML: C_d, A, glider, engine, fuel-storage and
/// transmission masses (x `comp_mass_multiplier`, as FASTSim adds them), cargo, `fc_max_kw`, the
/// efficiency curve, `wheel_rr_coef`, `wheel_radius_m`, `num_wheels` x `wheel_inertia_kg_m2`,
/// `drive_axle_weight_frac`, `trans_eff`, `aux_kw`. Built (assumed): full-load curve = the
/// `template`'s shape scaled to `fc_max_kw`; fuel map `g/h = 3.6e6 max(P / eta, P_idle) / LHV` (`idle_fc_kw` at zero torque) on the template's
/// speed lines with LHV 42.7 MJ/kg (diesel B7 as VECTO); gear and axle ratios and shift band of the
/// template; losses `(1 - trans_eff)` of the torque on the gearbox, none on the axle; maximum gross
/// mass 36,287 kg (80,000 lb, the US federal limit).
pub fn from_fastsim(yaml: &str, template: &VehicleSpec) -> Result<VehicleSpec, SimError> {
    let get = |k: &str| -> Result<f64, SimError> {
        fastsim_value(yaml, k).and_then(|v| v.first().copied()).ok_or(SimError::BadParam { what: "FASTSim yaml", msg: format!("missing `{k}`") })
    };
    let list = |k: &str| -> Result<Vec<f64>, SimError> {
        fastsim_value(yaml, k).filter(|v| v.len() >= 2).ok_or(SimError::BadParam { what: "FASTSim yaml", msg: format!("missing list `{k}`") })
    };
    let mult = get("comp_mass_multiplier")?;
    // FASTSim's vehicle mass: glider + trans_kg x comp_mass_multiplier + fc_mass_kg + fs_mass_kg (the
    // last two already include the multiplier in the file).
    let curb = get("glider_kg")? + mult * get("trans_kg")? + get("fc_mass_kg").unwrap_or(0.0) + get("fs_mass_kg").unwrap_or(0.0);
    let p_max = get("fc_max_kw")? * 1000.0;
    let perc = list("fc_pwr_out_perc")?;
    let eff = list("fc_eff_map")?;
    let idle = template.engine.idle_rpm;
    let w = |rpm: f64| rpm * std::f64::consts::TAU / 60.0;
    // Template full-load shape scaled so that its peak power equals p_max.
    let p_tpl = template.engine.full_load.iter().map(|r| r[1] * w(r[0])).fold(0.0, f64::max);
    let k = p_max / p_tpl;
    let fld: Vec<[f64; 3]> = template.engine.full_load.iter().map(|r| [r[0], r[1] * k, r[2] * k]).collect();
    let lhv = 42.7e6;
    let mut map = Vec::new();
    let mut speeds: Vec<f64> = template.engine.fuel_map.iter().map(|p| p[0].round()).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let t_full_max = fld.iter().map(|r| r[1]).fold(0.0, f64::max);
    let idle_fc_w = get("idle_fc_kw").unwrap_or(0.0) * 1000.0;
    for &n in &speeds {
        map.push([n, fld.iter().map(|r| r[2]).fold(0.0, f64::min) * 1.05, 0.0]);
        map.push([n, 0.0, 3.6e6 * idle_fc_w.max(0.0) / lhv]);
        for i in 1..=12 {
            let t = t_full_max * 1.02 * i as f64 / 12.0;
            let p = t * w(n);
            let frac = (p / p_max).clamp(0.0, 1.0);
            let e = super::maps::interp_clamped(&perc, &eff, frac).max(0.05);
            map.push([n, t, 3.6e6 * (p / e).max(idle_fc_w) / lhv]);
        }
    }
    let n_wheels = get("num_wheels")?;
    let drive = get("drive_axle_weight_frac")?;
    let rr = get("wheel_rr_coef")?;
    let j = get("wheel_inertia_kg_m2")? * n_wheels;
    let trans_eff = get("trans_eff")?;
    let mut gb = template.gearbox.clone();
    for g in &mut gb.gears {
        *g = LossyRatio { ratio: g.ratio, loss_const_nm: 0.0, loss_per_krpm_nm: 0.0, loss_frac: 1.0 - trans_eff };
    }
    Ok(VehicleSpec {
        name: "fastsim_class8_line_haul".into(),
        source: format!(
            "NREL FASTSim `Line_Haul_Conv.yaml` (Apache-2.0; data/fastsim/). Engine scaled from the template `{}` full-load shape by {k:.4} to {:.0} kW; see `sim::vehbuild::from_fastsim` for the rest.",
            template.name,
            p_max / 1000.0
        ),
        mass: MassSpec { curb_kg: curb, body_kg: 0.0, max_gross_kg: 36_287.0, reference_payload_kg: get("cargo_kg")?.min(36_287.0 - curb) },
        axles: vec![
            AxleSpec { load_share: 1.0 - drive, crr: rr, wheel_inertia_kgm2: j * (1.0 - drive) },
            AxleSpec { load_share: drive, crr: rr, wheel_inertia_kgm2: j * drive },
        ],
        cd_a_m2: get("drag_coef")? * get("frontal_area_m2")?,
        wheel_radius_m: get("wheel_radius_m")?,
        engine: EngineSpec { idle_rpm: idle, inertia_kgm2: template.engine.inertia_kgm2 * k, full_load: fld, fuel_map: map },
        gearbox: gb,
        axle: LossyRatio { ratio: template.axle.ratio, loss_const_nm: 0.0, loss_per_krpm_nm: 0.0, loss_frac: 0.0 },
        retarder: RetarderSpec { drag_loss: Vec::new(), ..template.retarder.clone() },
        aux_power_w: get("aux_kw")? * 1000.0,
        driver: template.driver.clone(),
    })
}
