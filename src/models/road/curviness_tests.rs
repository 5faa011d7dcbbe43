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
        mu_l: 120f64.ln(),
        sigma_l: 0.4,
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
