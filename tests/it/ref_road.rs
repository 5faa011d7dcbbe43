//! Agreement of the road estimators with statsmodels / scipy (tests/python/ref_road.py).
//! Python: `$OPCYCLE_PYTHON` (default `python3`) with numpy, scipy, statsmodels; a missing module fails.

use crate::support::road as common;

use opcycle::models::ar1;
use opcycle::models::road::Fit;
use opcycle::models::road::curviness::{CurveRules, fit_curves, simulate_curves};
use opcycle::models::road::events::fit_intensity;
use opcycle::models::road::topography::{fit_topography, fit_topography_ols, fit_topography_segments, simulate_topography, topography_from_hill};
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde_json::{Value, json};

use crate::support::python::rel;

fn get(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64().unwrap_or_else(|| panic!("missing {path:?} in python output"))
}

#[test]
fn agrees_with_statsmodels_and_scipy() {
    let mut rng = StdRng::seed_from_u64(2024);
    let topo = topography_from_hill(300.0, 3.0, 0.4, 10.0);
    let x = simulate_topography(&topo, 5000, &mut rng);
    let y = simulate_topography(&topo, 3000, &mut rng);
    let mut gapped = x.clone();
    gapped.push(f64::NAN);
    gapped.extend(y.iter().map(|v| v + 1.0));
    let curves = simulate_curves(&common::curviness_truth(), 1.0e6, &mut rng).unwrap();
    let Fit::Fitted { params: cv, .. } = fit_curves(&curves, 1.0e6, &CurveRules::default()) else { panic!() };
    // The truncated log-normals (`curviness` module doc): log L truncated below at log 20 m, log(R - r_turn)
    // above at log(1000 m - r_turn) (never below the largest value).
    let rules = CurveRules::default();
    let log_len: Vec<f64> = curves.iter().map(|c| c.length_m.ln()).collect();
    let log_rad: Vec<f64> = curves.iter().map(|c| (c.radius_m - cv.r_turn_m).ln()).collect();
    let hi_rad = (rules.max_radius_m - cv.r_turn_m).ln().max(log_rad.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let starts: Vec<f64> = curves.iter().map(|c| c.start_m).collect();
    let gaps: Vec<f64> = starts.windows(2).map(|w| w[1] - w[0]).collect();
    let y1: Vec<f64> = y.iter().map(|v| v + 1.0).collect();

    let dir = crate::support::tmpdir("ref_road");
    let (inp, out) = (dir.join("in.json"), dir.join("out.json"));
    let input = json!({
        "ar": x,
        "segments": [x, y1],
        "truncnorm": {
            "curve_length": {"x": log_len, "lo": rules.min_length_m.ln(), "hi": null},
            "radius_shifted": {"x": log_rad, "lo": null, "hi": hi_rad},
        },
        "expon": {"gaps": gaps},
    });
    std::fs::write(&inp, serde_json::to_vec(&input).unwrap()).unwrap();
    crate::support::python::run("ref_road.py", &[inp.to_str().unwrap(), out.to_str().unwrap()]);
    let r: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();

    // Deterministic estimators: 1e-10 relative (notes sect. 5). The topography's grade estimator is
    // Yule-Walker (statsmodels `yule_walker(method="adjusted")`); the OLS it replaced equals `AutoReg`.
    let Fit::Fitted { params: t, .. } = fit_topography(&x, 10.0, 10).unwrap() else { panic!() };
    assert!(rel(t.phi, get(&r, &["yule_walker_adjusted", "phi"])) < 1e-10, "{t:?} {r}");
    assert!(rel(t.sigma2_e_pct2.sqrt(), get(&r, &["yule_walker_adjusted", "sigma"])) < 1e-10);
    let yw = ar1::fit_yule_walker(&x).unwrap();
    assert!(rel(yw.phi, get(&r, &["yule_walker", "phi"])) < 1e-10);
    assert!(rel(yw.sigma2_e.sqrt(), get(&r, &["yule_walker", "sigma"])) < 1e-10);
    let Fit::Fitted { params: o, .. } = fit_topography_ols(&[&x], 10.0, 10).unwrap() else { panic!() };
    assert!(rel(o.phi, get(&r, &["autoreg", "phi"])) < 1e-10, "{o:?} {r}");
    assert!(rel(o.c_pct, get(&r, &["autoreg", "c"])) < 1e-9);
    assert!(rel(o.sigma2_e_pct2, get(&r, &["autoreg", "sigma2"])) < 1e-10);
    // Gap handling: NaN-split pooling equals OLS on the stacked within-segment pairs.
    let Fit::Fitted { params: go, .. } = fit_topography_ols(&[&gapped], 10.0, 10).unwrap() else { panic!() };
    assert!(rel(go.phi, get(&r, &["pooled_ols", "phi"])) < 1e-10);
    assert!(rel(go.c_pct, get(&r, &["pooled_ols", "c"])) < 1e-9);
    assert!(rel(go.sigma2_e_pct2, get(&r, &["pooled_ols", "sigma2"])) < 1e-10);
    let Fit::Fitted { params: g, n_used, .. } = fit_topography(&gapped, 10.0, 10).unwrap() else { panic!() };
    assert_eq!(n_used as usize, x.len() + y.len() - 2);
    assert_eq!(g.n_segments, 2);
    let Fit::Fitted { params: g2, .. } = fit_topography_segments(&[&x, &y1], 10.0, 10).unwrap() else { panic!() };
    assert_eq!(g, g2);
    // Pooled Yule-Walker (the topography's grade estimator) = the same moments in numpy: 1e-10 relative.
    assert!(rel(g.phi, get(&r, &["pooled_yw", "phi"])) < 1e-10, "{g:?}");
    assert!(rel(g.variance_pct2, get(&r, &["pooled_yw", "variance"])) < 1e-10);
    assert!(rel(g.mean_pct, get(&r, &["pooled_yw", "mean"])) < 1e-9);
    // Truncated log-normal MLE against scipy truncnorm minimised: 1e-6 relative (both optimisers stop at a
    // gradient tolerance; the log-likelihoods agree to 1e-9).
    assert!(rel(cv.mu_l, get(&r, &["truncnorm", "curve_length", "mu"])) < 1e-6, "{cv:?} {r}");
    assert!(rel(cv.sigma_l, get(&r, &["truncnorm", "curve_length", "sigma"])) < 1e-6);
    assert!(rel(cv.mu_c, get(&r, &["truncnorm", "radius_shifted", "mu"])) < 1e-6);
    assert!(rel(cv.sigma_c, get(&r, &["truncnorm", "radius_shifted", "sigma"])) < 1e-6);
    // Exponential gaps: the reported mean gap is expon.fit(floc=0)'s scale.
    let Fit::Fitted { params: pi, .. } = fit_intensity(&starts, 1.0e6, 2) else { panic!() };
    assert!(rel(pi.mean_gap_m.unwrap(), get(&r, &["expon", "gaps", "scale"])) < 1e-10);
    println!(
        "relative differences: AutoReg phi {:.1e} c {:.1e} sigma2 {:.1e}; yule_walker phi {:.1e}; pooled OLS phi {:.1e}; pooled YW phi {:.1e}; \
         truncnorm mu_L {:.1e} sigma_L {:.1e} mu_C {:.1e}; expon scale {:.1e}",
        rel(o.phi, get(&r, &["autoreg", "phi"])),
        rel(o.c_pct, get(&r, &["autoreg", "c"])),
        rel(o.sigma2_e_pct2, get(&r, &["autoreg", "sigma2"])),
        rel(t.phi, get(&r, &["yule_walker_adjusted", "phi"])),
        rel(go.phi, get(&r, &["pooled_ols", "phi"])),
        rel(g.phi, get(&r, &["pooled_yw", "phi"])),
        rel(cv.mu_l, get(&r, &["truncnorm", "curve_length", "mu"])),
        rel(cv.sigma_l, get(&r, &["truncnorm", "curve_length", "sigma"])),
        rel(cv.mu_c, get(&r, &["truncnorm", "radius_shifted", "mu"])),
        rel(pi.mean_gap_m.unwrap(), get(&r, &["expon", "gaps", "scale"]))
    );
    std::fs::remove_dir_all(&dir).ok();
}
