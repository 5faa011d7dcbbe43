//! Sampling the mission part of a dOC (Table 2.2: mission stops, cargo weight, power take-off) from the
//! mission sOC `M_s` (`crate::models::mission`), or taking it from a reference mission, which fixes it a
//! priori (thesis Fig. 3.2).
//!
//! * Mission stops: Poisson locations and log-normal standstill times (`simulate_mission_stops`).
//! * Cargo (ours; the thesis defines no cargo model): the load changes only at a mission stop. The first
//!   leg carries the sOC's first leg mass; at each stop the load changes with probability
//!   `p = changes / leg boundaries` of the sOC's profile, to a mass drawn uniformly from the sOC's other
//!   leg masses. One leg in the sOC: constant mass.
//! * PTO: `simulate_pto` on a 1 s time grid over the mission duration.

use rand::RngExt;

use super::rng::{Stream, stream};
use crate::models::mission::{CargoProfile, MassSample, MissionRules, MissionSoc, fit_cargo, simulate_mission_stops, simulate_pto};
use crate::models::road::{Fit, Standstill};
use crate::oc::{EventKind, GridSignal, MissionOc};

/// The mission part of one dOC.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampledMission {
    /// Mission stops in distance order.
    pub stops: Vec<Standstill>,
    /// Gross mass per grid cell, kg (None: cargo absent).
    pub mass_kg: Option<Vec<f64>>,
    /// Absent models (`mission.<model>: reason`).
    pub absent: Vec<String>,
}

fn reason<T>(f: &Fit<T>) -> String {
    match f {
        Fit::NotFitted { reason } => reason.clone(),
        Fit::Fitted { .. } => String::new(),
    }
}

/// Leg masses of a cargo profile and its change probability per leg boundary.
fn cargo_model(c: &CargoProfile) -> Option<(f64, Vec<f64>, f64)> {
    let masses: Vec<f64> = c.legs.iter().filter_map(|l| l.mass_kg).collect();
    let first = *masses.first()?;
    let boundaries = c.legs.len().saturating_sub(1);
    let p = if boundaries == 0 { 0.0 } else { c.changes.len() as f64 / boundaries as f64 };
    let mut distinct = masses.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    Some((first, distinct, p.clamp(0.0, 1.0)))
}

/// Mass per cell from leg boundaries (stop locations) and leg masses.
fn mass_grid(stops: &[f64], legs: &[f64], spacing_m: f64, n_cells: usize) -> Vec<f64> {
    let mut out = vec![f64::NAN; n_cells];
    let mut j = 0usize;
    for (k, v) in out.iter_mut().enumerate() {
        let x = k as f64 * spacing_m;
        while j < stops.len() && stops[j] <= x {
            j += 1;
        }
        *v = legs.get(j).copied().unwrap_or(f64::NAN);
    }
    out
}

/// Sample the mission part over `n_cells` cells of `spacing_m` from `soc` (streams of (`seed`, `index`)).
pub fn sample_mission(soc: &MissionSoc, spacing_m: f64, n_cells: usize, seed: u64, index: u64) -> SampledMission {
    let length_m = n_cells as f64 * spacing_m;
    let mut out = SampledMission::default();
    let s = &soc.stops;
    if s.intensity.is_fitted() && s.duration_lognormal.is_fitted() {
        out.stops = simulate_mission_stops(s, length_m, &mut stream(seed, index, Stream::MissionStops));
    } else {
        let r = if s.intensity.is_fitted() { reason(&s.duration_lognormal) } else { reason(&s.intensity) };
        out.absent.push(format!("mission.stops: {r}"));
    }
    match soc.cargo.params().and_then(cargo_model) {
        Some((first, masses, p)) => {
            let mut rng = stream(seed, index, Stream::Cargo);
            let mut legs = vec![first];
            for _ in &out.stops {
                let cur = *legs.last().unwrap_or(&first);
                let others: Vec<f64> = masses.iter().copied().filter(|m| *m != cur).collect();
                let change = rng.random::<f64>() < p;
                legs.push(if change && !others.is_empty() { others[rng.random_range(0..others.len())] } else { cur });
            }
            let at: Vec<f64> = out.stops.iter().map(|s| s.dist_m).collect();
            out.mass_kg = Some(mass_grid(&at, &legs, spacing_m, n_cells));
        }
        None => {
            out.absent.push(format!("mission.cargo: {}", if soc.cargo.is_fitted() { "no leg with a mass".to_string() } else { reason(&soc.cargo) }))
        }
    }
    if !soc.pto.is_fitted() {
        out.absent.push(format!("mission.pto: {}", reason(&soc.pto)));
    }
    out
}

/// The mission part fixed by a reference mission: its mission stops (from its events) and its cargo legs
/// (median mass between stops, `fit_cargo`), on a grid of `n_cells` of `spacing_m` (stops beyond the grid
/// are dropped).
pub fn reference_mission(reference: &MissionOc, spacing_m: f64, n_cells: usize) -> SampledMission {
    let length_m = n_cells as f64 * spacing_m;
    let mut out = SampledMission {
        stops: reference
            .events
            .iter()
            .filter(|e| e.kind == EventKind::MissionStop && e.dist_m.is_finite() && e.dist_m >= 0.0 && e.dist_m < length_m)
            .filter(|e| e.duration_s.is_finite() && e.duration_s > 0.0)
            .map(|e| Standstill { dist_m: e.dist_m, duration_s: e.duration_s, is_mission_stop: true })
            .collect(),
        ..Default::default()
    };
    out.stops.sort_by(|a, b| a.dist_m.total_cmp(&b.dist_m));
    let g = &reference.grid;
    let mass: Vec<MassSample> = g
        .get(GridSignal::MassKg)
        .map(|v| {
            v.iter().enumerate().filter(|(_, m)| m.is_finite() && **m > 0.0).map(|(k, &m)| MassSample { dist_m: g.dist_m(k), mass_kg: m }).collect()
        })
        .unwrap_or_default();
    let at: Vec<f64> = out.stops.iter().map(|s| s.dist_m).collect();
    match fit_cargo(&mass, &at, length_m, None, &MissionRules::default()) {
        Ok(Fit::Fitted { params, .. }) => {
            let legs: Vec<f64> = params.legs.iter().map(|l| l.mass_kg.unwrap_or(f64::NAN)).collect();
            let bounds: Vec<f64> = params.legs.iter().skip(1).map(|l| l.start_m).collect();
            out.mass_kg = Some(mass_grid(&bounds, &legs, spacing_m, n_cells));
        }
        Ok(Fit::NotFitted { reason }) => out.absent.push(format!("mission.cargo: reference: {reason}")),
        Err(e) => out.absent.push(format!("mission.cargo: reference: {e}")),
    }
    out
}

/// PTO power on a 1 s grid over `duration_s` (empty when the sOC has no PTO model).
pub fn sample_pto(soc: &MissionSoc, duration_s: f64, seed: u64, index: u64) -> Vec<f64> {
    match soc.pto.params() {
        Some(p) => simulate_pto(p, duration_s, 1.0, &mut stream(seed, index, Stream::Pto)),
        None => Vec::new(),
    }
}

/// The mission mirrored with the road: stops at `L - x` in reverse order, mass per cell reversed.
pub fn mirror_mission(m: &SampledMission, length_m: f64) -> SampledMission {
    let mut stops: Vec<Standstill> = m.stops.iter().map(|s| Standstill { dist_m: (length_m - s.dist_m).max(0.0), ..*s }).collect();
    stops.reverse();
    SampledMission { stops, mass_kg: m.mass_kg.as_ref().map(|v| v.iter().rev().copied().collect()), absent: m.absent.clone() }
}
