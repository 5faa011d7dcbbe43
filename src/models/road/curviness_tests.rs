use super::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn truth() -> Curviness {
    Curviness {
        intensity_1pm: 1e-3,
        intensity_per_km: 1.0,
        intensity_se_1pm: 0.0,
        intensity_per_total_km: 0.0,
        r_turn_m: 30.0,
        r_turn_se_m: None,
        mu_c: 150f64.ln(),
        mu_c_se: None,
        sigma_c: 0.5,
        sigma_c_se: None,
        mu_l: 120f64.ln(),
        mu_l_se: None,
        sigma_l: 0.4,
        sigma_l_se: None,
        left_fraction: 0.5,
        straight_length_m: 0.0,
        curve_length_m: 0.0,
        n_curves: 0,
        min_radius_m: 0.0,
        rules: CurveRules::default(),
    }
}

#[test]
fn detection_by_hand() {
    // 1 m grid: left curve R=100 cells 10..40 with a 5-cell dip at 20..25, then a right curve 60..70 (10 m,
    // shorter than 20 m: dropped), a NaN splits 80..110 into two left curves of 15 and 15 cells (dropped).
    let mut c = vec![0.0; 120];
    for (k, v) in c.iter_mut().enumerate() {
        if (10..40).contains(&k) && !(20..25).contains(&k) {
            *v = 0.01;
        }
        if (60..70).contains(&k) {
            *v = -0.02;
        }
        if (80..110).contains(&k) {
            *v = 0.005;
        }
    }
    c[95] = f64::NAN;
    let curves = detect_curves(&c, 1.0, &CurveRules::default()).unwrap();
    assert_eq!(curves.len(), 1);
    assert_eq!(curves[0].start_m, 10.0);
    assert_eq!(curves[0].length_m, 30.0);
    assert!((curves[0].radius_m - 1.0 / (0.01 * 25.0 / 30.0)).abs() < 1e-9);
    assert_eq!(curves[0].direction, 1);
    c[30] = f64::INFINITY;
    assert!(detect_curves(&c, 1.0, &CurveRules::default()).is_err());
}

/// Known truth, 5 seeds, 2000 km on a 2 m grid (~1800 curves). Tolerances: 4 asymptotic s.e.: intensity
/// `sqrt(n)/straight`; r_turn and mu_C from the observed information of the 3-parameter log-normal; sigma_C
/// `sigma/sqrt(2n)` times 2 (inflated by the correlation with r_turn); mu_L `sigma_L/sqrt(n)`, sigma_L
/// `sigma_L/sqrt(2n)`, each plus 0.01 for the detection bias: 2 m quantisation of ~120 m lengths and the
/// ~1 % of curves that follow a same-sign curve within 20 m and are merged with it (measured sigma_L 0.402-0.422
/// for truth 0.4).
#[test]
fn known_truth_curviness() {
    let t = truth();
    for seed in 30..35u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let curves = simulate_curves(&t, 2.0e6, &mut rng).unwrap();
        let g = curves_to_grid(&curves, 2.0, 1_000_000);
        let Fit::Fitted { params: m, .. } = fit_curviness(&g, 2.0, &CurveRules::default()).unwrap() else { panic!() };
        let n = m.n_curves as f64;
        assert!((m.intensity_1pm - 1e-3).abs() < 4.0 * m.intensity_se_1pm, "seed {seed}: {m:?}");
        let se_r = m.r_turn_se_m.expect("r_turn s.e.");
        assert!((m.r_turn_m - 30.0).abs() < 4.0 * se_r, "seed {seed}: r_turn {} se {se_r}", m.r_turn_m);
        let se_mu = m.mu_c_se.expect("mu s.e.");
        assert!((m.mu_c - t.mu_c).abs() < 4.0 * se_mu, "seed {seed}: mu_c {} se {se_mu}", m.mu_c);
        assert!((m.sigma_c - 0.5).abs() < 8.0 * 0.5 / (2.0 * n).sqrt(), "seed {seed}: sigma_c {}", m.sigma_c);
        assert!((m.mu_l - t.mu_l).abs() < 4.0 * 0.4 / n.sqrt() + 0.01, "seed {seed}: mu_l {}", m.mu_l);
        assert!((m.sigma_l - 0.4).abs() < 4.0 * 0.4 / (2.0 * n).sqrt() + 0.01, "seed {seed}: sigma_l {}", m.sigma_l);
        assert!((m.left_fraction - 0.5).abs() < 4.0 * (0.25 / n).sqrt());
    }
}

#[test]
fn plain_lognormal_gives_r_turn_zero_or_small() {
    // Radii from an ordinary log-normal (r_turn = 0): the profile should put r_turn near 0.
    let mut t = truth();
    t.r_turn_m = 0.0;
    let mut rng = StdRng::seed_from_u64(7);
    let curves = simulate_curves(&t, 2.0e6, &mut rng).unwrap();
    let r: Vec<f64> = curves.iter().map(|c| c.radius_m).collect();
    let rt = fit_r_turn(&r);
    let min = r.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(rt < 0.5 * min, "r_turn {rt} vs min radius {min}");
}

/// Known truth with the detector's cut in play: radii 20 + LN(ln 400, 0.8) (13 % beyond 1000 m) and lengths
/// LN(ln 40, 0.6) (12 % below 20 m), 0.5 curves per km of straight, drawn *without* the cut (the road has
/// gentle and short bends too), 8000 km on a 2 m grid, detected with the default rules (~3000 curves kept).
/// The truncated MLE recovers the parent parameters within 4 of its standard errors (observed information;
/// plus 0.01 on the length parameters for the 2 m quantisation and the ~0.5 % of curves merged with a
/// same-sign neighbour across a straight under 20 m). The untruncated fit of the first version is off by
/// more than 4 of them (the bias this fixes: mu_L +0.14, mu_C -0.18; about 8 and 10 s.e. here). Simulated
/// from the fit, every curve is one the detector keeps, and the detected radii and lengths of the
/// simulation match the record's (two-sample KS on 8000 km each: D printed, p above 0.001).
#[test]
fn truncated_known_truth_and_same_cut_in_simulation() {
    let mut t = truth();
    t.intensity_1pm = 0.5e-3;
    t.r_turn_m = 20.0;
    t.mu_c = 400f64.ln();
    t.sigma_c = 0.8;
    t.mu_l = 40f64.ln();
    t.sigma_l = 0.6;
    t.rules = CurveRules { max_radius_m: f64::INFINITY, min_length_m: 0.0, ..CurveRules::default() };
    let rules = CurveRules::default();
    let (ls, n_cells) = (2.0, 4_000_000usize);
    let mut rng = StdRng::seed_from_u64(41);
    let road = simulate_curves(&t, ls * n_cells as f64, &mut rng).unwrap();
    assert!(road.iter().any(|c| c.radius_m > 1000.0) && road.iter().any(|c| c.length_m < 20.0));
    let detected = detect_curves(&curves_to_grid(&road, ls, n_cells), ls, &rules).unwrap();
    let known = ls * n_cells as f64;
    let Fit::Fitted { params: m, .. } = fit_curves(&detected, known, &rules) else { panic!() };
    let (se_r, se_mc, se_sc) = (m.r_turn_se_m.unwrap(), m.mu_c_se.unwrap(), m.sigma_c_se.unwrap());
    let (se_ml, se_sl) = (m.mu_l_se.unwrap(), m.sigma_l_se.unwrap());
    eprintln!(
        "truncated curviness: {} curves; r_turn {:.1} ({se_r:.1}), mu_C {:.4} ({se_mc:.4}) truth {:.4}, sigma_C {:.4} ({se_sc:.4}), mu_L {:.4} ({se_ml:.4}) truth {:.4}, sigma_L {:.4} ({se_sl:.4})",
        m.n_curves, m.r_turn_m, m.mu_c, t.mu_c, m.sigma_c, m.mu_l, t.mu_l, m.sigma_l
    );
    assert!((m.r_turn_m - 20.0).abs() < 4.0 * se_r, "r_turn {} se {se_r}", m.r_turn_m);
    assert!((m.mu_c - t.mu_c).abs() < 4.0 * se_mc, "mu_c {}", m.mu_c);
    assert!((m.sigma_c - 0.8).abs() < 4.0 * se_sc, "sigma_c {}", m.sigma_c);
    assert!((m.mu_l - t.mu_l).abs() < 4.0 * se_ml + 0.01, "mu_l {}", m.mu_l);
    assert!((m.sigma_l - 0.6).abs() < 4.0 * se_sl + 0.01, "sigma_l {}", m.sigma_l);
    // The untruncated fit (plain log-normals of the detected curves) is biased by the cut.
    let (mu_l_naive, _) = fit_lognormal(&detected.iter().map(|c| c.length_m).collect::<Vec<_>>());
    let (mu_c_naive, _) = fit_lognormal(&detected.iter().map(|c| c.radius_m - m.r_turn_m).collect::<Vec<_>>());
    assert!((mu_l_naive - t.mu_l).abs() > 4.0 * se_ml && (mu_c_naive - t.mu_c).abs() > 4.0 * se_mc, "{mu_l_naive} {mu_c_naive}");
    // Simulated with the same cut: every curve within it; detected like the record.
    let sim = simulate_curves(&m, known, &mut rng).unwrap();
    assert!(sim.iter().all(|c| c.radius_m <= rules.max_radius_m && c.length_m >= rules.min_length_m));
    let again = detect_curves(&curves_to_grid(&sim, ls, n_cells), ls, &rules).unwrap();
    let (dr, pr) = crate::models::special::ks_two_sample(
        &detected.iter().map(|c| c.radius_m).collect::<Vec<_>>(),
        &again.iter().map(|c| c.radius_m).collect::<Vec<_>>(),
    );
    let (dl, pl) = crate::models::special::ks_two_sample(
        &detected.iter().map(|c| c.length_m).collect::<Vec<_>>(),
        &again.iter().map(|c| c.length_m).collect::<Vec<_>>(),
    );
    eprintln!("re-simulated vs record: radius KS D {dr:.4} p {pr:.3}; length KS D {dl:.4} p {pl:.3}; {} vs {} curves", again.len(), detected.len());
    assert!(pr > 1e-3 && pl > 1e-3, "radius p {pr}, length p {pl}");
}

/// The truncated-normal MLE equals scipy's `truncnorm` fit on the same sample (values from
/// `scipy.optimize.minimize` of `-truncnorm.logpdf(x, (a - mu) / s, (b - mu) / s, mu, s).sum()`, printed
/// below) and reduces to the sample mean and s.d. without truncation.
#[test]
fn truncated_normal_mle() {
    let x = [0.3, -0.2, 1.1, 0.7, 0.05, 0.9, -0.6, 0.45, 1.4, 0.2, -0.1, 0.8];
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|y| (y - m) * (y - m)).sum::<f64>() / n;
    let plain = fit_truncated_normal(n, m, v, f64::NEG_INFINITY, f64::INFINITY).unwrap();
    assert!((plain.mu - m).abs() < 1e-15 && (plain.sigma - v.sqrt()).abs() < 1e-15);
    // scipy (Nelder-Mead then BFGS, gtol 1e-12): (mu, sigma, loglik).
    let cases = [
        (f64::NEG_INFINITY, 1.5, 0.487_891_018_484_846_2, 0.625_671_853_833_409_4, -9.643_400_360_957_168),
        (-0.7, f64::INFINITY, 0.357_585_409_920_319_7, 0.616_668_170_076_378_9, -9.710_727_823_825_028),
    ];
    for (lo, hi, mu, sigma, ll) in cases {
        let f = fit_truncated_normal(n, m, v, lo, hi).unwrap();
        // 1e-6: BFGS with central-difference gradients stops at gtol 1e-10 of the per-sample objective.
        assert!((f.mu - mu).abs() < 1e-6 && (f.sigma - sigma).abs() < 1e-6 && (f.loglik - ll).abs() < 1e-9, "[{lo}, {hi}]: {f:?}");
    }
}
