//! Estimation of the mission part `M_s` of the sOC (thesis eq. 2.14; dOC mission parameters of Table 2.2:
//! mission stops, cargo weight, power take-off). The thesis defines no sOC mission models ("the current
//! implementation only collects models for the first three categories"), so the choices here are ours:
//!
//! * **Mission stops** (Dirac events with a standstill time): the locations as observed, a Poisson intensity
//!   over distance (as eq. 2.15), and the standstill time as a log-normal (MLE, = scipy
//!   `lognorm.fit(t, floc=0)`; stop durations are positive and right-skewed) plus uniform bounds (eq. 2.16 form).
//! * **Cargo weight** (function of distance, piecewise constant with change events): the load can only change
//!   at a mission stop, so the mission is cut into legs at the mission stops; each leg's mass is the median of
//!   its mass samples (robust to CVW noise, SPN 1760), and a change event is reported at a stop where adjacent
//!   legs differ by at least `min_change_kg`.
//! * **Power take-off** (function of time, where logged): on/off periods (power above a threshold), energy,
//!   mean active power; simulated as alternating exponential on/off periods at the mean active power.

use rand::Rng;
use rand_distr::{Distribution, Exp, LogNormal};
use serde::{Deserialize, Serialize};

use crate::models::road::curviness::fit_lognormal;
use crate::models::road::events::{PoissonIntensity, UniformBounds, fit_intensity, fit_uniform, simulate_poisson_locations};
use crate::models::road::{Fit, RoadEstimateError, Standstill, UsedUnit};

/// Log-normal parameters: `log x ~ N(mu, sigma^2)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogNormalParams {
    /// Mean of log x.
    pub mu: f64,
    /// Standard deviation of log x.
    pub sigma: f64,
}

/// Minimum-data rules of the mission fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionRules {
    /// Fewer mission stops than this: intensity and duration models `NotFitted`. Default 2.
    pub min_stops: u64,
    /// Fewer mass samples in a leg than this: the leg's mass is None. Default 5.
    pub min_mass_samples: usize,
    /// Smallest mass difference between legs reported as a cargo change, kg. Default 500.
    pub min_change_kg: f64,
    /// PTO power above this is "active", kW. Default 0.5.
    pub pto_active_kw: f64,
}

impl Default for MissionRules {
    fn default() -> Self {
        MissionRules { min_stops: 2, min_mass_samples: 5, min_change_kg: 500.0, pto_active_kw: 0.5 }
    }
}

/// Mission stops model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionStops {
    /// Observed stop locations, m from the mission start.
    pub locations_m: Vec<f64>,
    /// Observed standstill times, s.
    pub durations_s: Vec<f64>,
    /// Stops per metre (Poisson over distance).
    pub intensity: Fit<PoissonIntensity>,
    /// Standstill time log-normal.
    pub duration_lognormal: Fit<LogNormalParams>,
    /// Standstill time bounds (uniform MLE and unbiased).
    pub duration_bounds: Fit<UniformBounds>,
}

/// Fit the mission stops (`is_mission_stop` standstills) over a mission of `mission_length_m`.
pub fn fit_mission_stops(standstills: &[Standstill], mission_length_m: f64, rules: &MissionRules) -> Result<MissionStops, RoadEstimateError> {
    for (index, s) in standstills.iter().enumerate() {
        if !(s.dist_m.is_finite() && s.dist_m >= 0.0 && s.duration_s.is_finite() && s.duration_s > 0.0) {
            return Err(RoadEstimateError::InvalidValue {
                model: "mission_stops",
                signal: "standstills",
                index,
                dist_m: s.dist_m,
                value: s.duration_s,
            });
        }
    }
    let stops: Vec<&Standstill> = standstills.iter().filter(|s| s.is_mission_stop).collect();
    let locations_m: Vec<f64> = stops.iter().map(|s| s.dist_m).collect();
    let durations_s: Vec<f64> = stops.iter().map(|s| s.duration_s).collect();
    let n = durations_s.len() as u64;
    let duration_lognormal = if n >= rules.min_stops.max(2) {
        let (mu, sigma) = fit_lognormal(&durations_s);
        Fit::Fitted { params: LogNormalParams { mu, sigma }, n_used: n, unit: UsedUnit::Events }
    } else {
        Fit::not_fitted(format!("{n} mission stops, need at least {}", rules.min_stops.max(2)))
    };
    Ok(MissionStops {
        intensity: fit_intensity(&locations_m, mission_length_m, rules.min_stops),
        duration_bounds: fit_uniform(&durations_s, rules.min_stops),
        duration_lognormal,
        locations_m,
        durations_s,
    })
}

/// Simulate mission stops on `[0, length_m)`: Poisson locations, log-normal durations. Needs fitted intensity and
/// duration models (else an empty list).
pub fn simulate_mission_stops<R: Rng + ?Sized>(model: &MissionStops, length_m: f64, rng: &mut R) -> Vec<Standstill> {
    let (Some(i), Some(d)) = (model.intensity.params(), model.duration_lognormal.params()) else { return Vec::new() };
    let Ok(ln) = LogNormal::new(d.mu, d.sigma) else { return Vec::new() };
    simulate_poisson_locations(i.intensity_1pm, length_m, rng)
        .into_iter()
        .map(|dist_m| Standstill { dist_m, duration_s: ln.sample(rng), is_mission_stop: true })
        .collect()
}

/// One mass sample over distance (e.g. CVW, SPN 1760).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassSample {
    /// Distance from the mission start, m.
    pub dist_m: f64,
    /// Gross combination mass, kg.
    pub mass_kg: f64,
}

/// One leg between mission stops with constant cargo.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CargoLeg {
    /// Leg start, m.
    pub start_m: f64,
    /// Leg end, m.
    pub end_m: f64,
    /// Median gross mass, kg (None with too few samples).
    pub mass_kg: Option<f64>,
    /// Payload = mass - curb mass, kg (when the curb mass is given).
    pub payload_kg: Option<f64>,
    /// Median absolute deviation of the samples, kg.
    pub mad_kg: Option<f64>,
    /// Samples in the leg.
    pub n_samples: usize,
}

/// A cargo change event at a mission stop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CargoChange {
    /// Location (the mission stop), m.
    pub dist_m: f64,
    /// Mass after minus mass before, kg.
    pub delta_kg: f64,
}

/// Cargo weight as a function of distance: legs and change events (Table 2.2 "Function, event").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CargoProfile {
    /// Legs in distance order.
    pub legs: Vec<CargoLeg>,
    /// Change events.
    pub changes: Vec<CargoChange>,
}

impl CargoProfile {
    /// Gross mass at `dist_m` (piecewise constant, right-continuous), if that leg has a mass.
    pub fn mass_at(&self, dist_m: f64) -> Option<f64> {
        self.legs.iter().find(|l| dist_m >= l.start_m && dist_m < l.end_m).and_then(|l| l.mass_kg)
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Fit the cargo profile from mass samples, mission-stop locations and the mission length.
pub fn fit_cargo(
    mass: &[MassSample],
    mission_stops_m: &[f64],
    mission_length_m: f64,
    curb_mass_kg: Option<f64>,
    rules: &MissionRules,
) -> Result<Fit<CargoProfile>, RoadEstimateError> {
    for (index, m) in mass.iter().enumerate() {
        if !(m.dist_m.is_finite() && m.mass_kg.is_finite() && m.mass_kg > 0.0) {
            return Err(RoadEstimateError::InvalidValue { model: "cargo", signal: "mass", index, dist_m: m.dist_m, value: m.mass_kg });
        }
    }
    if mass.is_empty() {
        return Ok(Fit::not_fitted("no mass samples (combination weight not logged)"));
    }
    let mut cuts: Vec<f64> = mission_stops_m.iter().copied().filter(|d| *d > 0.0 && *d < mission_length_m).collect();
    cuts.sort_by(f64::total_cmp);
    let mut bounds = vec![0.0];
    bounds.extend(cuts);
    bounds.push(mission_length_m);
    let mut legs = Vec::new();
    for w in bounds.windows(2) {
        let mut v: Vec<f64> = mass.iter().filter(|m| m.dist_m >= w[0] && m.dist_m < w[1]).map(|m| m.mass_kg).collect();
        let n = v.len();
        let (mass_kg, mad_kg) = if n >= rules.min_mass_samples.max(1) {
            let med = median(&mut v);
            let mut dev: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
            (Some(med), Some(median(&mut dev)))
        } else {
            (None, None)
        };
        legs.push(CargoLeg { start_m: w[0], end_m: w[1], mass_kg, payload_kg: mass_kg.zip(curb_mass_kg).map(|(m, c)| m - c), mad_kg, n_samples: n });
    }
    let changes = cargo_changes(&legs, rules.min_change_kg);
    Ok(Fit::Fitted { params: CargoProfile { legs, changes }, n_used: mass.len() as u64, unit: UsedUnit::Samples })
}

/// Noisy mass samples of a profile every `step_m` (Gaussian noise of s.d. `noise_kg`), for tests and synthesis.
pub fn simulate_mass_samples<R: Rng + ?Sized>(profile: &CargoProfile, step_m: f64, noise_kg: f64, rng: &mut R) -> Vec<MassSample> {
    let end = profile.legs.last().map_or(0.0, |l| l.end_m);
    let nd = rand_distr::Normal::new(0.0, noise_kg.max(0.0)).ok();
    let mut out = Vec::new();
    let mut x = 0.0;
    while x < end && step_m > 0.0 {
        if let Some(m) = profile.mass_at(x) {
            let e = nd.map_or(0.0, |d| d.sample(rng));
            out.push(MassSample { dist_m: x, mass_kg: m + e });
        }
        x += step_m;
    }
    out
}

/// Power take-off summary (where logged).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PtoSummary {
    /// Fraction of logged time with PTO active.
    pub active_fraction: f64,
    /// PTO energy (trapezoidal), kWh.
    pub energy_kwh: f64,
    /// Mean power while active, kW.
    pub mean_active_power_kw: f64,
    /// Largest power, kW.
    pub max_power_kw: f64,
    /// Number of active periods.
    pub n_active_periods: u64,
    /// Mean active period, s.
    pub mean_active_period_s: f64,
    /// Mean inactive period, s (None without a gap between active periods).
    pub mean_inactive_period_s: Option<f64>,
}

/// Summarise PTO output power samples `(t_s, power_kw)` (time ascending).
pub fn fit_pto(t_s: &[f64], power_kw: &[f64], rules: &MissionRules) -> Result<Fit<PtoSummary>, RoadEstimateError> {
    if t_s.len() != power_kw.len() {
        return Err(RoadEstimateError::LengthMismatch { model: "pto", signal: "power_kw", expected: t_s.len(), got: power_kw.len() });
    }
    for i in 0..t_s.len() {
        if !t_s[i].is_finite() || !power_kw[i].is_finite() || (i > 0 && t_s[i] < t_s[i - 1]) {
            return Err(RoadEstimateError::InvalidValue { model: "pto", signal: "t_s/power_kw", index: i, dist_m: f64::NAN, value: power_kw[i] });
        }
    }
    if t_s.len() < 2 {
        return Ok(Fit::not_fitted("power take-off not logged"));
    }
    let (mut e, mut active_t, mut total_t, mut active_e) = (0.0, 0.0, 0.0, 0.0);
    let (mut periods, mut gaps) = (Vec::new(), Vec::new());
    let mut run_start: Option<f64> = None;
    let mut last_end: Option<f64> = None;
    for i in 0..t_s.len() - 1 {
        let dt = t_s[i + 1] - t_s[i];
        let pm = 0.5 * (power_kw[i] + power_kw[i + 1]);
        e += pm * dt;
        total_t += dt;
        let on = power_kw[i] > rules.pto_active_kw;
        if on {
            active_t += dt;
            active_e += pm * dt;
            if run_start.is_none() {
                if let Some(le) = last_end {
                    gaps.push(t_s[i] - le);
                }
                run_start = Some(t_s[i]);
            }
        } else if let Some(s) = run_start.take() {
            periods.push(t_s[i] - s);
            last_end = Some(t_s[i]);
        }
    }
    if let Some(s) = run_start {
        periods.push(t_s[t_s.len() - 1] - s);
    }
    if total_t <= 0.0 {
        return Ok(Fit::not_fitted("power take-off log spans no time"));
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    Ok(Fit::Fitted {
        params: PtoSummary {
            active_fraction: active_t / total_t,
            energy_kwh: e / 3600.0,
            mean_active_power_kw: if active_t > 0.0 { active_e / active_t } else { 0.0 },
            max_power_kw: power_kw.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            n_active_periods: periods.len() as u64,
            mean_active_period_s: mean(&periods).unwrap_or(0.0),
            mean_inactive_period_s: mean(&gaps),
        },
        n_used: t_s.len() as u64,
        unit: UsedUnit::Samples,
    })
}

/// Simulate PTO power on a time grid of `step_s` over `duration_s`: alternating exponential inactive/active
/// periods with the summary's means, constant mean active power when on. Empty when the summary has no
/// active or inactive periods to draw from.
pub fn simulate_pto<R: Rng + ?Sized>(s: &PtoSummary, duration_s: f64, step_s: f64, rng: &mut R) -> Vec<f64> {
    let (Some(off), true) = (s.mean_inactive_period_s, s.mean_active_period_s > 0.0) else { return Vec::new() };
    let (Ok(e_on), Ok(e_off)) = (Exp::new(1.0 / s.mean_active_period_s), Exp::new(1.0 / off)) else { return Vec::new() };
    if step_s.is_nan() || step_s <= 0.0 {
        return Vec::new();
    }
    let n = (duration_s / step_s).floor().max(0.0) as usize;
    let mut out = vec![0.0; n];
    let mut t = e_off.sample(rng);
    while t < duration_s {
        let d = e_on.sample(rng);
        let (a, b) = ((t / step_s).ceil() as usize, ((t + d) / step_s).ceil() as usize);
        for v in out.iter_mut().take(b.min(n)).skip(a) {
            *v = s.mean_active_power_kw;
        }
        t += d + e_off.sample(rng);
    }
    out
}

#[path = "mission_soc.rs"]
mod soc;
pub use soc::{MissionInput, MissionSoc, fit_mission_soc};

/// Cargo change events between consecutive legs: mass differences of at least `min_change_kg`,
/// placed at the start of the later leg (loading positive, unloading negative).
pub fn cargo_changes(legs: &[CargoLeg], min_change_kg: f64) -> Vec<CargoChange> {
    legs.windows(2)
        .filter_map(|p| {
            let d = p[1].mass_kg? - p[0].mass_kg?;
            (d.abs() >= min_change_kg).then_some(CargoChange { dist_m: p[1].start_m, delta_kg: d })
        })
        .collect()
}

#[cfg(test)]
#[path = "mission_tests.rs"]
mod tests;
