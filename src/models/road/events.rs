//! Stop signs, give way signs, traffic lights and speed bumps: marked Poisson processes over distance
//! (thesis Sect. 2.3.2, eq. 2.15-2.17, Appendix A.3).
//!
//! * Location: Poisson process with intensity `lambda_s` (events per metre), gaps `X_{k+1} - X_k ~ Exp(lambda_s)`
//!   (eq. 2.15). MLE over an observed stretch of length L with n events: `lambda_s = n / L` (standard error
//!   `sqrt(n) / L`). The mean inter-event gap (= scipy `expon.fit(gaps, floc=0)` scale) is reported too.
//! * Marks: standstill time `T_k ~ U(t_min, t_max)` (eq. 2.16) and recommended speed `V_k ~ U(v_min, v_max)`
//!   (eq. 2.17). At give way signs and traffic lights the standstill mark is **zero-inflated** (ours: the
//!   thesis's uniform cannot hold the many passes without stopping, which the input stores as a 0 s mark):
//!   `T_k = 0` with the pass probability `p` (MLE `n_0 / n`, binomial s.e. `sqrt(p (1 - p) / n)`), else
//!   `T_k ~ U(t_min, t_max)` fitted to the positive marks only. Fitting U(0, t_max) to all marks would put the
//!   point mass at 0 into the uniform (t_min always 0, a third of the passes turned into short stops).
//!   The recommended speed is the passing speed of the events passed (that is where the input has it), and
//!   the simulator gives it to the simulated passes (a stopping event has none). Stop signs always stop and
//!   speed bumps never do: their pass probability is `NotFitted` and their marks are as in Table 2.1.
//!   The MLE of a uniform's bounds is the sample min/max (biased inwards by (b-a)/(n+1));
//!   the unbiased variant `a = (n min - max)/(n-1)`, `b = (n max - min)/(n-1)` is reported alongside.
//!   Thesis parameter sets (Table 2.1): stop sign = intensity + t bounds (3), give way and traffic light
//!   = intensity + t and v bounds (5), speed bump = intensity + v bounds (3). Marks not given in the data are
//!   `NotFitted`.
//!
//! Source rule: map events are used where present. A map event of a stopping kind without its own standstill
//! gets the nearest non-mission [`Standstill`] within `match_radius_m` (each standstill used once). When the
//! data contain no map events at all, the non-mission standstills form an "unclassified stops" model
//! (intensity + standstill bounds) and the four sign models are `NotFitted`.

use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp};
use serde::{Deserialize, Serialize};

use super::{Fit, PointEvent, PointEventKind, RoadEstimateError, Standstill, UsedUnit};

/// Poisson intensity over distance (eq. 2.15).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoissonIntensity {
    /// Intensity lambda_s, events per metre.
    pub intensity_1pm: f64,
    /// The same, events per km.
    pub intensity_per_km: f64,
    /// Asymptotic standard error of `intensity_1pm`, 1/m (`sqrt(n) / L`).
    pub intensity_se_1pm: f64,
    /// Observed road length L, m.
    pub exposure_m: f64,
    /// Number of events n.
    pub n_events: u64,
    /// Mean gap between consecutive events, m (scipy `expon.fit(gaps, floc=0)` scale); None with < 2 events.
    pub mean_gap_m: Option<f64>,
}

/// Bounds of a uniform distribution (eq. 2.16 / 2.17), MLE and unbiased.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UniformBounds {
    /// MLE lower bound (sample minimum).
    pub min: f64,
    /// MLE upper bound (sample maximum).
    pub max: f64,
    /// Unbiased lower bound `(n min - max) / (n - 1)`.
    pub min_unbiased: f64,
    /// Unbiased upper bound `(n max - min) / (n - 1)`.
    pub max_unbiased: f64,
}

/// The point mass at 0 of a zero-inflated standstill mark: the share of events passed without stopping.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PassProbability {
    /// Probability p of passing without stopping (MLE `n_passed / (n_passed + n_stopped)`).
    pub pass_probability: f64,
    /// Binomial standard error `sqrt(p (1 - p) / n)`.
    pub pass_probability_se: f64,
    /// Events with a 0 s mark (passed).
    pub n_passed: u64,
    /// Events with a positive standstill mark (stopped).
    pub n_stopped: u64,
}

/// A fitted point-event model (one of stop signs, give way, traffic lights, speed bumps, unclassified stops).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointEventModel {
    /// Location intensity (eq. 2.15).
    pub intensity: PoissonIntensity,
    /// Probability of passing without stopping (the zero of the zero-inflated standstill mark; give way and
    /// traffic lights only, `NotFitted` for the kinds that always or never stop).
    pub pass: Fit<PassProbability>,
    /// Standstill time bounds of the events that stop, s (eq. 2.16; positive marks only).
    pub standstill_s: Fit<UniformBounds>,
    /// Recommended speed bounds, m/s (eq. 2.17).
    pub recommended_speed_mps: Fit<UniformBounds>,
}

/// Minimum-data rules for the point-event models.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventRules {
    /// Fewer events than this gives `NotFitted` for the intensity (and the model). Default 2.
    pub min_events: u64,
    /// Fewer marks than this gives `NotFitted` for uniform bounds (>= 2 for the unbiased variant). Default 3.
    pub min_marks: u64,
    /// Radius to attach a logged standstill to a map event, m. Default 30.
    pub match_radius_m: f64,
}

impl Default for EventRules {
    fn default() -> Self {
        EventRules { min_events: 2, min_marks: 3, match_radius_m: 30.0 }
    }
}

/// Intensity MLE `n / L` (eq. 2.15) from event distances within an exposure of `exposure_m` metres.
pub fn fit_intensity(dists_m: &[f64], exposure_m: f64, min_events: u64) -> Fit<PoissonIntensity> {
    let n = dists_m.len() as u64;
    if exposure_m.is_nan() || exposure_m <= 0.0 {
        return Fit::not_fitted("no observed road length");
    }
    if n < min_events.max(1) {
        return Fit::not_fitted(format!(
            "{n} events in {:.1} km, need at least {} (95 % upper bound on the intensity: {:.3} per km)",
            exposure_m / 1000.0,
            min_events.max(1),
            3.0 / exposure_m * 1000.0
        ));
    }
    let mut d = dists_m.to_vec();
    d.sort_by(f64::total_cmp);
    let mean_gap_m = (d.len() >= 2).then(|| (d[d.len() - 1] - d[0]) / (d.len() - 1) as f64);
    let l = n as f64 / exposure_m;
    Fit::Fitted {
        params: PoissonIntensity {
            intensity_1pm: l,
            intensity_per_km: l * 1000.0,
            intensity_se_1pm: (n as f64).sqrt() / exposure_m,
            exposure_m,
            n_events: n,
            mean_gap_m,
        },
        n_used: n,
        unit: UsedUnit::Events,
    }
}

/// Pass probability of a zero-inflated standstill mark from `n_passed` 0 s marks and `n_stopped` positive ones.
pub fn fit_pass(n_passed: u64, n_stopped: u64, min_n: u64) -> Fit<PassProbability> {
    let n = n_passed + n_stopped;
    if n < min_n.max(1) {
        return Fit::not_fitted(format!("{n} standstill marks (passed or stopped), need at least {}", min_n.max(1)));
    }
    let p = n_passed as f64 / n as f64;
    Fit::Fitted {
        params: PassProbability { pass_probability: p, pass_probability_se: (p * (1.0 - p) / n as f64).sqrt(), n_passed, n_stopped },
        n_used: n,
        unit: UsedUnit::Events,
    }
}

/// Uniform bounds (eq. 2.16 / 2.17): MLE = sample min/max, plus the unbiased variant.
pub fn fit_uniform(x: &[f64], min_n: u64) -> Fit<UniformBounds> {
    let n = x.len() as u64;
    if n < min_n.max(2) {
        return Fit::not_fitted(format!("{n} marks, need at least {}", min_n.max(2)));
    }
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let nf = n as f64;
    Fit::Fitted {
        params: UniformBounds { min, max, min_unbiased: (nf * min - max) / (nf - 1.0), max_unbiased: (nf * max - min) / (nf - 1.0) },
        n_used: n,
        unit: UsedUnit::Events,
    }
}

fn check_events(events: &[PointEvent]) -> Result<(), RoadEstimateError> {
    for (index, e) in events.iter().enumerate() {
        let marks = [Some(e.dist_m), e.standstill_s, e.recommended_speed_mps];
        for v in marks.into_iter().flatten() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RoadEstimateError::InvalidValue { model: "point_events", signal: "events", index, dist_m: e.dist_m, value: v });
            }
        }
    }
    Ok(())
}

/// Fit one kind's marked Poisson model from map events (already filtered to the stretch of `exposure_m`).
pub fn fit_point_events(
    events: &[PointEvent],
    kind: PointEventKind,
    exposure_m: f64,
    rules: &EventRules,
) -> Result<Fit<PointEventModel>, RoadEstimateError> {
    check_events(events)?;
    let of_kind: Vec<&PointEvent> = events.iter().filter(|e| e.kind == kind).collect();
    let dists: Vec<f64> = of_kind.iter().map(|e| e.dist_m).collect();
    let t: Vec<f64> = of_kind.iter().filter_map(|e| e.standstill_s).collect();
    let v: Vec<f64> = of_kind.iter().filter_map(|e| e.recommended_speed_mps).collect();
    Ok(assemble(fit_intensity(&dists, exposure_m, rules.min_events), kind.can_pass(), &t, &v, rules))
}

/// `zero_inflated`: 0 s marks are passes (pass probability), the uniform is fitted to the positive marks;
/// otherwise every mark is a standstill time and the pass probability is `NotFitted`.
fn assemble(intensity: Fit<PoissonIntensity>, zero_inflated: bool, t: &[f64], v: &[f64], rules: &EventRules) -> Fit<PointEventModel> {
    let (pass, stops): (Fit<PassProbability>, Vec<f64>) = if zero_inflated {
        let stops: Vec<f64> = t.iter().copied().filter(|x| *x > 0.0).collect();
        (fit_pass((t.len() - stops.len()) as u64, stops.len() as u64, rules.min_marks), stops)
    } else {
        (Fit::not_fitted("this kind always stops or never does (Table 2.1): no pass probability"), t.to_vec())
    };
    match intensity {
        Fit::Fitted { params, n_used, unit } => Fit::Fitted {
            params: PointEventModel {
                intensity: params,
                pass,
                standstill_s: fit_uniform(&stops, rules.min_marks),
                recommended_speed_mps: fit_uniform(v, rules.min_marks),
            },
            n_used,
            unit,
        },
        Fit::NotFitted { reason } => Fit::NotFitted { reason },
    }
}

/// Give map events of a stopping kind without a standstill time the duration of the nearest non-mission
/// standstill within `radius_m` (greedy by distance, each standstill used at most once).
pub fn attach_standstills(events: &[PointEvent], standstills: &[Standstill], radius_m: f64) -> Vec<PointEvent> {
    let mut out = events.to_vec();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, e) in events.iter().enumerate() {
        if e.standstill_s.is_some() || !e.kind.can_stop() {
            continue;
        }
        for (j, s) in standstills.iter().enumerate() {
            let d = (s.dist_m - e.dist_m).abs();
            if !s.is_mission_stop && d <= radius_m {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_e, mut used_s) = (vec![false; events.len()], vec![false; standstills.len()]);
    for (_, i, j) in pairs {
        if !used_e[i] && !used_s[j] {
            used_e[i] = true;
            used_s[j] = true;
            out[i].standstill_s = Some(standstills[j].duration_s);
        }
    }
    out
}

/// Fallback without map events: non-mission standstills as one "unclassified stops" marked Poisson model
/// (intensity + standstill bounds; no recommended speed).
pub fn fit_unclassified_stops(standstills: &[Standstill], exposure_m: f64, rules: &EventRules) -> Result<Fit<PointEventModel>, RoadEstimateError> {
    super::input::check_nonneg("unclassified_stops", "standstills", standstills.iter().map(|s| (s.dist_m, s.duration_s)))?;
    let road: Vec<&Standstill> = standstills.iter().filter(|s| !s.is_mission_stop).collect();
    let d: Vec<f64> = road.iter().map(|s| s.dist_m).collect();
    let t: Vec<f64> = road.iter().map(|s| s.duration_s).collect();
    Ok(assemble(fit_intensity(&d, exposure_m, rules.min_events), false, &t, &[], rules))
}

/// Draw event locations on `[0, length_m)` from a Poisson process with intensity `intensity_1pm` (eq. 2.15).
pub fn simulate_poisson_locations<R: Rng + ?Sized>(intensity_1pm: f64, length_m: f64, rng: &mut R) -> Vec<f64> {
    let Ok(exp) = Exp::new(intensity_1pm) else { return Vec::new() };
    if intensity_1pm.is_nan() || intensity_1pm <= 0.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut x = exp.sample(rng);
    while x < length_m {
        out.push(x);
        x += exp.sample(rng);
    }
    out
}

fn draw_uniform<R: Rng + ?Sized>(b: &Fit<UniformBounds>, rng: &mut R) -> Option<f64> {
    b.params().map(|u| u.min + (u.max - u.min) * rng.random::<f64>())
}

/// Simulate a point-event model over `[0, length_m)`: Poisson locations, uniform marks (MLE bounds) where
/// fitted. With a fitted pass probability the standstill mark is zero-inflated: a pass (probability p) gets
/// a 0 s mark and a recommended (passing) speed, a stop a standstill time from the uniform and no speed.
pub fn simulate_point_events<R: Rng + ?Sized>(model: &PointEventModel, kind: PointEventKind, length_m: f64, rng: &mut R) -> Vec<PointEvent> {
    simulate_poisson_locations(model.intensity.intensity_1pm, length_m, rng)
        .into_iter()
        .map(|dist_m| {
            let (standstill_s, recommended_speed_mps) = match model.pass.params() {
                Some(p) if rng.random::<f64>() < p.pass_probability => (Some(0.0), draw_uniform(&model.recommended_speed_mps, rng)),
                Some(_) => (draw_uniform(&model.standstill_s, rng), None),
                None => (draw_uniform(&model.standstill_s, rng), draw_uniform(&model.recommended_speed_mps, rng)),
            };
            PointEvent { dist_m, kind, standstill_s, recommended_speed_mps }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    fn bounds(min: f64, max: f64) -> Fit<UniformBounds> {
        Fit::Fitted { params: UniformBounds { min, max, min_unbiased: min, max_unbiased: max }, n_used: 0, unit: UsedUnit::Events }
    }

    /// Known truth, 5 seeds, 2000 km, 0.5 traffic lights per km, passed without stopping with probability 0.4
    /// (0 s mark, V ~ U(3, 12) m/s), else T ~ U(5, 40) s. Intensity tolerance: 4 standard errors (`sqrt(n)/L`,
    /// ~3 % here); pass probability 4 binomial s.e. `sqrt(p (1 - p) / n)`. Bounds: the MLE min exceeds the
    /// true a by an Exp((m+1)/(b-a)) amount (mean (b-a)/(m+1), m the marks it is fitted to: stops for T, passes
    /// for V); tolerance 7 (b-a)/(m+1) fails with probability e^-7. The zero-inflation keeps t_min at the
    /// stops' 5 s instead of the 0 s of the passes.
    #[test]
    fn known_truth_marked_poisson() {
        let truth = PointEventModel {
            intensity: PoissonIntensity {
                intensity_1pm: 0.5e-3,
                intensity_per_km: 0.5,
                intensity_se_1pm: 0.0,
                exposure_m: 0.0,
                n_events: 0,
                mean_gap_m: None,
            },
            pass: fit_pass(4, 6, 1),
            standstill_s: bounds(5.0, 40.0),
            recommended_speed_mps: bounds(3.0, 12.0),
        };
        assert_eq!(truth.pass.params().unwrap().pass_probability, 0.4);
        for seed in 10..15u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let ev = simulate_point_events(&truth, PointEventKind::TrafficLight, 2.0e6, &mut rng);
            // A pass carries a 0 s mark and a speed, a stop a positive time and no speed.
            assert!(ev.iter().all(|e| (e.standstill_s == Some(0.0)) == e.recommended_speed_mps.is_some()));
            let Fit::Fitted { params: m, .. } = fit_point_events(&ev, PointEventKind::TrafficLight, 2.0e6, &EventRules::default()).unwrap() else {
                panic!("not fitted")
            };
            let i = m.intensity;
            assert!((i.intensity_1pm - 0.5e-3).abs() < 4.0 * i.intensity_se_1pm, "seed {seed}: {i:?}");
            let p = m.pass.params().unwrap();
            assert_eq!(p.n_passed + p.n_stopped, i.n_events);
            assert!((p.pass_probability - 0.4).abs() < 4.0 * (0.24 / i.n_events as f64).sqrt(), "seed {seed}: {p:?}");
            let ns = (p.n_stopped + 1) as f64;
            let t = m.standstill_s.params().unwrap();
            assert!(t.min >= 5.0 && t.min - 5.0 < 7.0 * 35.0 / ns && t.max <= 40.0 && 40.0 - t.max < 7.0 * 35.0 / ns, "seed {seed}: {t:?}");
            assert!(t.min_unbiased < t.min && t.max_unbiased > t.max);
            let np = (p.n_passed + 1) as f64;
            let v = m.recommended_speed_mps.params().unwrap();
            assert!(v.min >= 3.0 && v.min - 3.0 < 7.0 * 9.0 / np && 12.0 - v.max < 7.0 * 9.0 / np);
            // Simulating the fit reproduces the record's share of passes (4 binomial s.e. of the two samples).
            let again = simulate_point_events(&m, PointEventKind::TrafficLight, 2.0e6, &mut rng);
            let share = |e: &[PointEvent]| e.iter().filter(|x| x.standstill_s == Some(0.0)).count() as f64 / e.len() as f64;
            let se = (0.24 / ev.len() as f64 + 0.24 / again.len() as f64).sqrt();
            assert!((share(&again) - share(&ev)).abs() < 4.0 * se, "seed {seed}");
            // Other kinds: zero events -> NotFitted, never a default.
            let none = fit_point_events(&ev, PointEventKind::StopSign, 2.0e6, &EventRules::default()).unwrap();
            assert!(!none.is_fitted());
        }
    }

    /// Stop signs always stop: their marks all go to the uniform and the pass probability is not fitted.
    #[test]
    fn stop_signs_have_no_pass_probability() {
        let ev: Vec<PointEvent> = (0..10)
            .map(|k| PointEvent {
                dist_m: 100.0 * k as f64,
                kind: PointEventKind::StopSign,
                standstill_s: Some(2.0 + k as f64),
                recommended_speed_mps: None,
            })
            .collect();
        let Fit::Fitted { params: m, .. } = fit_point_events(&ev, PointEventKind::StopSign, 2000.0, &EventRules::default()).unwrap() else {
            panic!()
        };
        assert!(!m.pass.is_fitted());
        let t = m.standstill_s.params().unwrap();
        assert_eq!((t.min, t.max), (2.0, 11.0));
        assert!(!fit_pass(1, 1, 3).is_fitted());
    }

    #[test]
    fn attach_and_fallback() {
        let ev = [
            PointEvent { dist_m: 100.0, kind: PointEventKind::StopSign, standstill_s: None, recommended_speed_mps: None },
            PointEvent { dist_m: 500.0, kind: PointEventKind::SpeedBump, standstill_s: None, recommended_speed_mps: None },
        ];
        let ss = [
            Standstill { dist_m: 110.0, duration_s: 7.0, is_mission_stop: false },
            Standstill { dist_m: 95.0, duration_s: 300.0, is_mission_stop: true },
            Standstill { dist_m: 505.0, duration_s: 3.0, is_mission_stop: false },
        ];
        let a = attach_standstills(&ev, &ss, 30.0);
        assert_eq!(a[0].standstill_s, Some(7.0));
        assert_eq!(a[1].standstill_s, None);
        let Fit::Fitted { params, n_used, .. } = fit_unclassified_stops(&ss, 1000.0, &EventRules { min_marks: 2, ..Default::default() }).unwrap()
        else {
            panic!()
        };
        assert_eq!(n_used, 2);
        assert_eq!(params.standstill_s.params().unwrap().max, 7.0);
        assert!(
            fit_unclassified_stops(&[Standstill { dist_m: -1.0, duration_s: 1.0, is_mission_stop: false }], 1.0, &EventRules::default()).is_err()
        );
    }
}
