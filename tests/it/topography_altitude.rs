//! Known truth for the topography from noisy GNSS altitude (issue 13): an AR(1) grade on a 10 m grid
//! (eq. 2.22-2.24) is integrated to altitude, GNSS fixes every 20 m get white noise (0.5, 1.5, 3 m) and
//! optionally a slowly varying bias, ingest's own local-linear smoother (`ingest::road::altitude_grade`, window
//! 300 m) turns them into the grid's altitude and grade, and the road estimator fits the state-space model
//! (`estimate::road::topography_kalman`) from the altitude. Tolerances are 4 of the fit's own reported standard
//! errors (failure probability about 6e-5 per check if the SEs are right); the SEs themselves are checked by
//! replication (spread of the estimates over seeds against the mean reported SE).

use opcycle::ingest::road::altitude_grade;
use opcycle::models::road::Fit;
use opcycle::models::road::topography::{
    Topography, TopographyMethod, fit_topography, fit_topography_altitude, simulate_topography, topography_from_hill,
};
use opcycle::oc::GnssFix;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

const LS: f64 = 10.0;
const WINDOW: f64 = 300.0;
const FIX_SPACING: f64 = 20.0;

#[derive(Clone, Copy)]
enum Bias {
    None,
    /// Amplitude m, period m (over distance).
    Sine(f64, f64),
    /// Gauss-Markov (OU over distance): standard deviation m, correlation distance m.
    GaussMarkov(f64, f64),
}

struct Case {
    /// The exact grade on the grid (no noise, no outages): the oracle's data.
    g_true: Vec<f64>,
    grade: Vec<f64>,
    altitude: Vec<f64>,
    truth: Topography,
}

/// `length_m` of road, a GNSS outage of 2 km every 100 km (no fixes: NaN altitude and grade on the grid).
fn simulate(seed: u64, hill_m: f64, var: f64, noise_m: f64, bias: Bias, length_m: f64) -> Case {
    let mut rng = StdRng::seed_from_u64(seed);
    let truth = topography_from_hill(hill_m, var, 0.2, LS);
    let n = (length_m / LS) as usize;
    let g = simulate_topography(&truth, n, &mut rng);
    let mut h = Vec::with_capacity(n + 1);
    h.push(150.0);
    for k in 0..n {
        h.push(h[k] + LS * g[k] / 100.0);
    }
    let nd = Normal::new(0.0, noise_m).unwrap();
    let sd = Normal::new(0.0, 1.0).unwrap();
    let (mut fd, mut fixes) = (Vec::new(), Vec::new());
    let mut b = match bias {
        Bias::GaussMarkov(s, _) => s * sd.sample(&mut rng),
        _ => 0.0,
    };
    let n_fix = ((n as f64 * LS) / FIX_SPACING) as usize;
    for j in 0..n_fix {
        let d = j as f64 * FIX_SPACING;
        if let Bias::GaussMarkov(s, corr) = bias {
            let r = (-FIX_SPACING / corr).exp();
            b = r * b + s * (1.0 - r * r).sqrt() * sd.sample(&mut rng);
        }
        let km = d / 1000.0;
        if (km % 100.0) > 50.0 && (km % 100.0) < 52.0 {
            continue;
        }
        let k = ((d / LS) as usize).min(n - 1);
        let true_alt = h[k] + (d - k as f64 * LS) * g[k] / 100.0;
        let bias_m = match bias {
            Bias::None => 0.0,
            Bias::Sine(a, p) => a * (2.0 * std::f64::consts::PI * d / p).sin(),
            Bias::GaussMarkov(..) => b,
        };
        fd.push(d);
        fixes.push(GnssFix {
            t_ns: j as u64,
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: true_alt + bias_m + nd.sample(&mut rng),
            valid: true,
            horiz_std_m: 1.0,
        });
    }
    let (altitude, grade, _) = altitude_grade(&fd, &fixes, n, LS, WINDOW);
    Case { g_true: g, grade, altitude, truth }
}

fn fit(c: &Case) -> Topography {
    match fit_topography_altitude(&[c.altitude.as_slice()], &[c.grade.as_slice()], LS, WINDOW, WINDOW, 50).unwrap() {
        Fit::Fitted { params, .. } => params,
        Fit::NotFitted { reason } => panic!("not fitted: {reason}"),
    }
}

fn ols(c: &Case) -> Topography {
    fit_topography(&c.grade, LS, 50).unwrap().params().copied().expect("OLS fitted")
}

/// Two checks per parameter (phi, sigma_Y^2, L_h, mean), each |z| < 4 (failure probability about 6e-5 per
/// check for a normal z):
/// * against the *oracle*: the OLS fit of eq. 2.22 to the exact grade of the same realisation (no noise, no
///   outages), in units of the altitude fit's reported SE. This is what the altitude noise must not spoil: the
///   OLS fit on the GNSS-derived grade is many of these SEs away (printed beside it).
/// * against the *population* truth, in units of the noise-free AR(1)'s asymptotic SE at the truth for the
///   n cells (`(1 - phi^2) / n` for phi, `2 (1 + phi^2) / (n (1 - phi^2)) sigma_Y^4`, `sigma_Y^2 (1 + phi) /
///   (n (1 - phi))`; L_h by the delta method), with phi's first-order small-sample bias `-(1 + 3 phi) / n`
///   (Kendall 1954) added. A lower bound on the spread of any estimator from noisy altitude, so strict.
///   Why not the fit's own SE here (as first written): with L_h 3 km (phi 0.99978, correlation distance 45 km)
///   a 400 km mission holds about 9 correlation distances; the realised grade's own sample variance was 0.36
///   for a population 1.0 (seed 110), and the fit's SE, evaluated at its (low) estimate, is then small too:
///   even the noise-free oracle was 6 of those SEs from the population value. The fit itself was within 0.1
///   SE of the oracle there.
fn check(label: &str, m: &Topography, c: &Case, extra_var: f64) {
    let t = &c.truth;
    assert_eq!(m.method, TopographyMethod::AltitudeKalman);
    let o = fit_topography(&c.g_true, LS, 50).unwrap().params().copied().expect("oracle fitted");
    let n = c.g_true.len() as f64;
    let p2 = t.phi * t.phi;
    let se_phi = ((1.0 - p2) / n).sqrt();
    let se_var = (2.0 * (1.0 + p2) / (n * (1.0 - p2))).sqrt() * t.variance_pct2;
    let se_mean = (t.variance_pct2 * (1.0 + t.phi) / (n * (1.0 - t.phi))).sqrt();
    let phi_expected = t.phi - (1.0 + 3.0 * t.phi) / n;
    let lh_expected = opcycle::models::road::topography::hill_length_m(phi_expected, LS);
    // Delta method at the truth: dL_h/dphi = L_h 2 / (sqrt(1 - phi^2) (pi - 2 asin phi)) (eq. 2.23).
    let slope = lh_expected * 2.0 / ((1.0 - phi_expected * phi_expected).sqrt() * (std::f64::consts::PI - 2.0 * phi_expected.asin()));
    let se_lh = slope * se_phi;
    let zo = [
        (m.phi - o.phi) / m.phi_se,
        (m.variance_pct2 - o.variance_pct2 - extra_var) / m.variance_se_pct2,
        (m.hill_length_m - o.hill_length_m) / m.hill_length_se_m,
        (m.mean_pct - o.mean_pct) / m.mean_se_pct,
    ];
    let zt = [
        (m.phi - phi_expected) / se_phi,
        (m.variance_pct2 - t.variance_pct2 - extra_var) / se_var,
        (m.hill_length_m - lh_expected) / se_lh,
        (m.mean_pct - t.mean_pct) / se_mean,
    ];
    println!(
        "{label}: phi {:.6} (se {:.2e}, oracle {:.6}, truth {:.6}) var {:.4} (se {:.4}, oracle {:.4}, truth {:.4}) \
         L_h {:.0} m (se {:.0}, oracle {:.0}, truth {:.0}) mean {:.3} (se {:.3}, oracle {:.3}, truth {:.3}) noise {:.3} m^2\n    \
         z vs oracle {:+.2} {:+.2} {:+.2} {:+.2}; z vs truth {:+.2} {:+.2} {:+.2} {:+.2}",
        m.phi,
        m.phi_se,
        o.phi,
        t.phi,
        m.variance_pct2,
        m.variance_se_pct2,
        o.variance_pct2,
        t.variance_pct2,
        m.hill_length_m,
        m.hill_length_se_m,
        o.hill_length_m,
        t.hill_length_m,
        m.mean_pct,
        m.mean_se_pct,
        o.mean_pct,
        t.mean_pct,
        m.altitude.unwrap().noise_var_m2,
        zo[0],
        zo[1],
        zo[2],
        zo[3],
        zt[0],
        zt[1],
        zt[2],
        zt[3]
    );
    for (k, what) in ["phi", "variance", "L_h", "mean"].into_iter().enumerate() {
        assert!(zo[k].abs() < 4.0, "{label}: {what} {:+.2} reported SEs from the noise-free oracle", zo[k]);
        assert!(zt[k].abs() < 4.0, "{label}: {what} {:+.2} asymptotic SEs from the population truth", zt[k]);
    }
}

/// White noise 0.5, 1.5 and 3 m; hills 0.5-3 km; 400 km each (2 outages). The OLS fit on the smoothed grade is
/// printed beside it: it is the biased estimator the issue describes.
#[test]
fn white_noise_and_long_hills() {
    let mut seed = 100;
    for (hill, var) in [(500.0, 2.0), (1000.0, 1.0), (2400.0, 0.19), (3000.0, 1.0)] {
        for noise in [0.5, 1.5, 3.0] {
            seed += 1;
            let c = simulate(seed, hill, var, noise, Bias::None, 400_000.0);
            let m = fit(&c);
            let o = ols(&c);
            println!("  OLS on the grid grade: phi {:.5} var {:.4} L_h {:.0} m", o.phi, o.variance_pct2, o.hill_length_m);
            check(&format!("L_h {hill} m, var {var}, noise {noise} m"), &m, &c, 0.0);
        }
    }
}

/// Slowly varying bias: a 3 m sine of 20 km period adds the grade variance `(2 pi A / P x 100)^2 / 2`
/// = 0.0044 %^2, within the tolerance; a Gauss-Markov bias (2 m, 10 km correlation distance, a GNSS
/// receiver's vertical error at motorway speed) is printed with its effect.
#[test]
fn slowly_varying_bias() {
    let sine_var = (2.0 * std::f64::consts::PI * 3.0 / 20_000.0 * 100.0).powi(2) / 2.0;
    for (i, (hill, var)) in [(1000.0, 1.0), (2400.0, 0.19)].into_iter().enumerate() {
        let c = simulate(300 + i as u64, hill, var, 1.5, Bias::Sine(3.0, 20_000.0), 400_000.0);
        check(&format!("sine bias, L_h {hill}"), &fit(&c), &c, sine_var);
        let c = simulate(400 + i as u64, hill, var, 1.5, Bias::GaussMarkov(2.0, 10_000.0), 400_000.0);
        let m = fit(&c);
        println!(
            "Gauss-Markov bias, L_h {hill}: phi {:.6} (truth {:.6}) var {:.4} (se {:.4}, truth {var}) L_h {:.0} (truth {hill}) noise {:.3}",
            m.phi,
            c.truth.phi,
            m.variance_pct2,
            m.variance_se_pct2,
            m.hill_length_m,
            m.altitude.unwrap().noise_var_m2
        );
    }
}

/// The reported standard errors against the spread over 40 seeds (L_h 1 km, 1 %^2, 1.5 m noise, 300 km).
/// The sample standard deviation of 40 estimates has a relative sampling error of about 1 / sqrt(78) = 11 %;
/// the accepted ratio 0.65-1.5 is about 3.5 of those either side (the upper side wider: the SE of a
/// variance is itself variable from seed to seed).
#[test]
fn standard_errors_match_replication() {
    let (mut phi, mut var, mut lh) = (Vec::new(), Vec::new(), Vec::new());
    let (mut se_phi, mut se_var, mut se_lh) = (0.0, 0.0, 0.0);
    let reps = 40;
    for seed in 0..reps {
        let c = simulate(1000 + seed, 1000.0, 1.0, 1.5, Bias::None, 300_000.0);
        let m = fit(&c);
        phi.push(m.phi);
        var.push(m.variance_pct2);
        lh.push(m.hill_length_m);
        se_phi += m.phi_se / reps as f64;
        se_var += m.variance_se_pct2 / reps as f64;
        se_lh += m.hill_length_se_m / reps as f64;
    }
    let sd = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    for (what, v, se) in [("phi", &phi, se_phi), ("variance", &var, se_var), ("L_h", &lh, se_lh)] {
        let ratio = sd(v) / se;
        println!("{what}: spread over {reps} seeds {:.4e}, mean reported SE {se:.4e}, ratio {ratio:.3}", sd(v));
        assert!((0.65..1.5).contains(&ratio), "{what}: spread / SE = {ratio}");
    }
}
