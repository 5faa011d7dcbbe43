//! Assembly of the mission part `M_s` of the sOC (thesis eq. 2.14; the mission parameters of Table 2.2:
//! mission stops, cargo weight, power take-off) from one mission or pooled over several.
//!
//! Pooling: missions are laid end to end in distance (mission `i` starts where `i - 1` ended). Mission stops
//! keep their standstill times and get offset locations; the intensity is `n / sum of lengths`. Cargo legs
//! are cut at every mission stop *and* at every mission boundary (ingest ends a mission at a key-off or a
//! long standstill, where the load may change too); a change event is reported at either. PTO samples are
//! joined in time with each mission shifted to start one sample step after the previous one ended, so idle
//! time between missions is not counted.

use serde::{Deserialize, Serialize};

use super::{CargoProfile, MassSample, MissionRules, MissionStops, PtoSummary, cargo_changes, fit_cargo, fit_mission_stops, fit_pto};
use crate::models::road::{Fit, RoadEstimateError, Standstill, UsedUnit};

/// The mission inputs of one mission, as plain views.
#[derive(Clone, Copy, Debug, Default)]
pub struct MissionInput<'a> {
    /// Mission length, m.
    pub length_m: f64,
    /// Logged standstills (`is_mission_stop` marks loading, unloading, breaks).
    pub standstills: &'a [Standstill],
    /// Mass samples over distance (gross combination weight).
    pub mass: &'a [MassSample],
    /// Power take-off samples `(t_s, power_kw)` when logged.
    pub pto: Option<(&'a [f64], &'a [f64])>,
}

/// The mission sOC `M_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionSoc {
    /// Total mission length the models refer to, m.
    pub length_m: f64,
    /// Number of missions pooled.
    pub n_missions: usize,
    /// Mission stops (locations, standstill times; Poisson intensity, log-normal and uniform durations).
    pub stops: MissionStops,
    /// Cargo weight as a function of distance with change events.
    pub cargo: Fit<CargoProfile>,
    /// Power take-off (where logged).
    pub pto: Fit<PtoSummary>,
    /// Curb mass used for the payloads, kg (None: payloads not computed).
    pub curb_mass_kg: Option<f64>,
}

/// Fit the mission sOC from one or more missions (pooled as described in the module docs).
pub fn fit_mission_soc(missions: &[MissionInput<'_>], curb_mass_kg: Option<f64>, rules: &MissionRules) -> Result<MissionSoc, RoadEstimateError> {
    let mut offset = 0.0;
    let mut standstills = Vec::new();
    let mut legs = Vec::new();
    let mut n_mass = 0u64;
    let mut cargo_reasons = Vec::new();
    let (mut pto_t, mut pto_p) = (Vec::new(), Vec::new());
    for (i, m) in missions.iter().enumerate() {
        if !(m.length_m.is_finite() && m.length_m >= 0.0) {
            return Err(RoadEstimateError::InvalidArgument {
                model: "mission",
                what: "length_m",
                detail: format!("mission {i}: length must be finite and >= 0, got {}", m.length_m),
            });
        }
        standstills.extend(m.standstills.iter().map(|s| Standstill { dist_m: s.dist_m + offset, ..*s }));
        let stops: Vec<f64> = m.standstills.iter().filter(|s| s.is_mission_stop).map(|s| s.dist_m).collect();
        match fit_cargo(m.mass, &stops, m.length_m, curb_mass_kg, rules)? {
            Fit::Fitted { params, n_used, .. } => {
                n_mass += n_used;
                legs.extend(params.legs.into_iter().map(|mut l| {
                    l.start_m += offset;
                    l.end_m += offset;
                    l
                }));
            }
            Fit::NotFitted { reason } => cargo_reasons.push(format!("mission {i}: {reason}")),
        }
        if let Some((t, p)) = m.pto
            && !t.is_empty()
        {
            let step = t.windows(2).map(|w| w[1] - w[0]).find(|d| *d > 0.0).unwrap_or(1.0);
            let shift = pto_t.last().map_or(0.0, |last: &f64| last + step - t[0]);
            pto_t.extend(t.iter().map(|x| x + shift));
            pto_p.extend_from_slice(p);
        }
        offset += m.length_m;
    }
    let stops = fit_mission_stops(&standstills, offset, rules)?;
    let cargo = if legs.is_empty() {
        Fit::not_fitted(if cargo_reasons.is_empty() { "no missions".to_string() } else { cargo_reasons.join("; ") })
    } else {
        let changes = cargo_changes(&legs, rules.min_change_kg);
        Fit::Fitted { params: CargoProfile { legs, changes }, n_used: n_mass, unit: UsedUnit::Samples }
    };
    let pto = if pto_t.is_empty() {
        Fit::not_fitted("power take-off not logged (no PTO power signal in the mission data)")
    } else {
        fit_pto(&pto_t, &pto_p, rules)?
    };
    Ok(MissionSoc { length_m: offset, n_missions: missions.len(), stops, cargo, pto, curb_mass_kg })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ss(d: f64, t: f64, mission: bool) -> Standstill {
        Standstill { dist_m: d, duration_s: t, is_mission_stop: mission }
    }

    /// Two missions pooled: stops offset by the first mission's length, cargo cut at the stop and at the
    /// boundary (load 30 t, unload to 15 t at the stop, reload to 40 t between missions), PTO joined in time.
    #[test]
    fn pooled_missions_by_hand() {
        let a_ss = [ss(1000.0, 600.0, true), ss(500.0, 10.0, false)];
        let b_ss = [ss(2000.0, 1200.0, true)];
        let a_mass: Vec<MassSample> =
            (0..30).map(|k| MassSample { dist_m: k as f64 * 100.0, mass_kg: if k < 10 { 30_000.0 } else { 15_000.0 } }).collect();
        let b_mass: Vec<MassSample> = (0..40).map(|k| MassSample { dist_m: k as f64 * 100.0, mass_kg: 40_000.0 }).collect();
        let (t, p) = ([0.0, 1.0, 2.0, 3.0], [0.0, 10.0, 10.0, 0.0]);
        let m = [
            MissionInput { length_m: 3000.0, standstills: &a_ss, mass: &a_mass, pto: Some((&t, &p)) },
            MissionInput { length_m: 4000.0, standstills: &b_ss, mass: &b_mass, pto: Some((&t, &p)) },
        ];
        let soc = fit_mission_soc(&m, Some(14_000.0), &MissionRules::default()).unwrap();
        assert_eq!(soc.length_m, 7000.0);
        assert_eq!(soc.stops.locations_m, vec![1000.0, 5000.0]);
        assert_eq!(soc.stops.durations_s, vec![600.0, 1200.0]);
        let i = soc.stops.intensity.params().unwrap();
        assert!((i.intensity_1pm - 2.0 / 7000.0).abs() < 1e-15);
        let c = soc.cargo.params().unwrap();
        let bounds: Vec<(f64, f64)> = c.legs.iter().map(|l| (l.start_m, l.end_m)).collect();
        assert_eq!(bounds, vec![(0.0, 1000.0), (1000.0, 3000.0), (3000.0, 5000.0), (5000.0, 7000.0)]);
        let d: Vec<(f64, f64)> = c.changes.iter().map(|c| (c.dist_m, c.delta_kg)).collect();
        assert_eq!(d, vec![(1000.0, -15_000.0), (3000.0, 25_000.0)]);
        assert_eq!(c.legs[0].payload_kg, Some(16_000.0));
        let pto = soc.pto.params().unwrap();
        // 2 x (5 + 10 + 5) kWs over 7 s of joined time (the join adds one 1 s step at zero power).
        assert!((pto.energy_kwh - 40.0 / 3600.0).abs() < 1e-12, "{pto:?}");
        assert_eq!(pto.n_active_periods, 2);
    }

    #[test]
    fn nothing_logged_is_not_fitted_with_reasons() {
        let m = [MissionInput { length_m: 5000.0, ..Default::default() }];
        let soc = fit_mission_soc(&m, None, &MissionRules::default()).unwrap();
        assert!(matches!(&soc.cargo, Fit::NotFitted { reason } if reason.contains("no mass samples")));
        assert!(matches!(&soc.pto, Fit::NotFitted { reason } if reason.contains("not logged")));
        assert!(matches!(&soc.stops.intensity, Fit::NotFitted { reason } if reason.contains("0 events")));
        let bad = [MissionInput { length_m: f64::NAN, ..Default::default() }];
        assert!(fit_mission_soc(&bad, None, &MissionRules::default()).is_err());
    }
}
