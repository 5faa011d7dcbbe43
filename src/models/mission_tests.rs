use super::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

/// Known truth: 0.2 mission stops per km over 5000 km, durations LogNormal(ln 1200 s, 0.7); 5 seeds.
/// Tolerance 4 s.e.: intensity sqrt(n)/L, mu sigma/sqrt(n), sigma sigma/sqrt(2n).
#[test]
fn known_truth_mission_stops() {
    let truth = MissionStops {
        locations_m: vec![],
        durations_s: vec![],
        intensity: fit_intensity(&[0.0, 1.0], 1.0e4, 1).into_params_for_test(2e-4),
        duration_lognormal: Fit::Fitted { params: LogNormalParams { mu: 1200f64.ln(), sigma: 0.7 }, n_used: 0, unit: UsedUnit::Events },
        duration_bounds: Fit::not_fitted("-"),
    };
    for seed in 50..55u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut ss = simulate_mission_stops(&truth, 5.0e6, &mut rng);
        ss.push(Standstill { dist_m: 10.0, duration_s: 20.0, is_mission_stop: false });
        let m = fit_mission_stops(&ss, 5.0e6, &MissionRules::default()).unwrap();
        let i = m.intensity.params().unwrap();
        assert!((i.intensity_1pm - 2e-4).abs() < 4.0 * i.intensity_se_1pm, "seed {seed}");
        let n = m.durations_s.len() as f64;
        assert_eq!(n as usize, ss.len() - 1);
        let d = m.duration_lognormal.params().unwrap();
        assert!((d.mu - 1200f64.ln()).abs() < 4.0 * 0.7 / n.sqrt(), "seed {seed}: {d:?}");
        assert!((d.sigma - 0.7).abs() < 4.0 * 0.7 / (2.0 * n).sqrt(), "seed {seed}: {d:?}");
    }
    assert!(!fit_mission_stops(&[], 1e5, &MissionRules::default()).unwrap().intensity.is_fitted());
}

trait IntoParams {
    fn into_params_for_test(self, l: f64) -> Fit<PoissonIntensity>;
}
impl IntoParams for Fit<PoissonIntensity> {
    fn into_params_for_test(self, l: f64) -> Fit<PoissonIntensity> {
        match self {
            Fit::Fitted { mut params, n_used, unit } => {
                params.intensity_1pm = l;
                Fit::Fitted { params, n_used, unit }
            }
            f => f,
        }
    }
}

/// Known truth: legs 40 t / 25 t / 12 t cut at stops at 30 km and 70 km, noise s.d. 800 kg, a sample every
/// 50 m; 5 seeds. Tolerance 4 s.e. of a median, 1.2533 sd / sqrt(n).
#[test]
fn known_truth_cargo() {
    let leg = |a: f64, b: f64, m: f64| CargoLeg { start_m: a, end_m: b, mass_kg: Some(m), payload_kg: None, mad_kg: None, n_samples: 0 };
    let truth = CargoProfile { legs: vec![leg(0.0, 3e4, 40e3), leg(3e4, 7e4, 25e3), leg(7e4, 1e5, 12e3)], changes: vec![] };
    for seed in 60..65u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let ms = simulate_mass_samples(&truth, 50.0, 800.0, &mut rng);
        let Fit::Fitted { params: p, .. } = fit_cargo(&ms, &[3e4, 7e4], 1e5, Some(15e3), &MissionRules::default()).unwrap() else { panic!() };
        assert_eq!(p.legs.len(), 3);
        for (l, t) in p.legs.iter().zip(&truth.legs) {
            let se = 1.2533 * 800.0 / (l.n_samples as f64).sqrt();
            assert!((l.mass_kg.unwrap() - t.mass_kg.unwrap()).abs() < 4.0 * se, "seed {seed}: {l:?}");
        }
        assert_eq!(p.changes.len(), 2);
        assert!((p.changes[0].delta_kg + 15e3).abs() < 500.0 && p.changes[1].dist_m == 7e4);
        assert!((p.legs[0].payload_kg.unwrap() - 25e3).abs() < 500.0);
        assert!((p.mass_at(5e4).unwrap() - 25e3).abs() < 500.0);
    }
    assert!(!fit_cargo(&[], &[], 1e5, None, &MissionRules::default()).unwrap().is_fitted());
    let bad = [MassSample { dist_m: 0.0, mass_kg: f64::NAN }];
    assert!(fit_cargo(&bad, &[], 1e5, None, &MissionRules::default()).is_err());
}

/// Known truth: PTO on periods Exp(mean 300 s) at 20 kW, off Exp(mean 900 s), 1 s steps over 200 h; the mean
/// period estimates have relative s.e. 1/sqrt(periods) (tolerance 4 s.e. + 1 s for the time grid).
#[test]
fn known_truth_pto() {
    let truth = PtoSummary {
        active_fraction: 0.25,
        energy_kwh: 0.0,
        mean_active_power_kw: 20.0,
        max_power_kw: 20.0,
        n_active_periods: 0,
        mean_active_period_s: 300.0,
        mean_inactive_period_s: Some(900.0),
    };
    let mut rng = StdRng::seed_from_u64(70);
    let p = simulate_pto(&truth, 720_000.0, 1.0, &mut rng);
    let t: Vec<f64> = (0..p.len()).map(|i| i as f64).collect();
    let Fit::Fitted { params: s, .. } = fit_pto(&t, &p, &MissionRules::default()).unwrap() else { panic!() };
    let k = s.n_active_periods as f64;
    assert!((s.mean_active_period_s - 300.0).abs() < 4.0 * 300.0 / k.sqrt() + 1.0, "{s:?}");
    assert!((s.mean_inactive_period_s.unwrap() - 900.0).abs() < 4.0 * 900.0 / k.sqrt() + 1.0, "{s:?}");
    assert!((s.mean_active_power_kw - 20.0).abs() < 0.5);
    assert!((s.active_fraction - 0.25).abs() < 0.05);
    assert!(!fit_pto(&[], &[], &MissionRules::default()).unwrap().is_fitted());
    assert!(fit_pto(&[0.0, 1.0], &[1.0], &MissionRules::default()).is_err());
}
