//! Agreement of the road estimators with statsmodels / scipy (tests/python/ref_road.py).
//! Python: `$OPCYCLE_PYTHON` (default `python3`) with numpy, scipy, statsmodels; a missing module fails.

use crate::support::road as common;

use opcycle::models::ar1;
use opcycle::models::road::Fit;
use opcycle::models::road::curviness::{CurveRules, fit_curves, simulate_curves};
use opcycle::models::road::events::fit_intensity;
use opcycle::models::road::topography::{fit_topography, fit_topography_segments, simulate_topography, topography_from_hill};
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
    let lengths: Vec<f64> = curves.iter().map(|c| c.length_m).collect();
    let shifted: Vec<f64> = curves.iter().map(|c| c.radius_m - cv.r_turn_m).collect();
    let starts: Vec<f64> = curves.iter().map(|c| c.start_m).collect();
    let gaps: Vec<f64> = starts.windows(2).map(|w| w[1] - w[0]).collect();
    let y1: Vec<f64> = y.iter().map(|v| v + 1.0).collect();

    let dir = crate::support::tmpdir("ref_road");
    let (inp, out) = (dir.join("in.json"), dir.join("out.json"));
    let input = json!({
        "ar": x,
        "segments": [x, y1],
        "lognorm": {"curve_length": lengths, "radius_shifted": shifted},
        "expon": {"gaps": gaps},
    });
    std::fs::write(&inp, serde_json::to_vec(&input).unwrap()).unwrap();
    crate::support::python::run("ref_road.py", &[inp.to_str().unwrap(), out.to_str().unwrap()]);
    let r: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();

    // Deterministic estimators: 1e-10 relative (notes sect. 5).
    let Fit::Fitted { params: t, .. } = fit_topography(&x, 10.0, 10).unwrap() else { panic!() };
    assert!(rel(t.phi, get(&r, &["autoreg", "phi"])) < 1e-10, "{t:?} {r}");
    assert!(rel(t.c_pct, get(&r, &["autoreg", "c"])) < 1e-9);
    assert!(rel(t.sigma2_e_pct2, get(&r, &["autoreg", "sigma2"])) < 1e-10);
    let yw = ar1::fit_yule_walker(&x).unwrap();
    assert!(rel(yw.phi, get(&r, &["yule_walker", "phi"])) < 1e-10);
    assert!(rel(yw.sigma2_e.sqrt(), get(&r, &["yule_walker", "sigma"])) < 1e-10);
    // Gap handling: NaN-split pooling equals OLS on the stacked within-segment pairs.
    let Fit::Fitted { params: g, n_used, .. } = fit_topography(&gapped, 10.0, 10).unwrap() else { panic!() };
    assert_eq!(n_used as usize, x.len() + y.len() - 2);
    assert_eq!(g.n_segments, 2);
    assert!(rel(g.phi, get(&r, &["pooled_ols", "phi"])) < 1e-10);
    assert!(rel(g.c_pct, get(&r, &["pooled_ols", "c"])) < 1e-9);
    assert!(rel(g.sigma2_e_pct2, get(&r, &["pooled_ols", "sigma2"])) < 1e-10);
    let Fit::Fitted { params: g2, .. } = fit_topography_segments(&[&x, &y1], 10.0, 10).unwrap() else { panic!() };
    assert_eq!(g, g2);
    // Log-normal MLE (scipy closed form with floc=0): 1e-8 relative (scipy's own rounding).
    assert!(rel(cv.mu_l, get(&r, &["lognorm", "curve_length", "mu"])) < 1e-8);
    assert!(rel(cv.sigma_l, get(&r, &["lognorm", "curve_length", "sigma"])) < 1e-8);
    assert!(rel(cv.mu_c, get(&r, &["lognorm", "radius_shifted", "mu"])) < 1e-8);
    assert!(rel(cv.sigma_c, get(&r, &["lognorm", "radius_shifted", "sigma"])) < 1e-8);
    // Exponential gaps: the reported mean gap is expon.fit(floc=0)'s scale.
    let Fit::Fitted { params: pi, .. } = fit_intensity(&starts, 1.0e6, 2) else { panic!() };
    assert!(rel(pi.mean_gap_m.unwrap(), get(&r, &["expon", "gaps", "scale"])) < 1e-10);
    println!(
        "relative differences: AutoReg phi {:.1e} c {:.1e} sigma2 {:.1e}; yule_walker phi {:.1e}; pooled OLS phi {:.1e}; \
         lognorm mu_L {:.1e} sigma_L {:.1e} mu_C {:.1e}; expon scale {:.1e}",
        rel(t.phi, get(&r, &["autoreg", "phi"])),
        rel(t.c_pct, get(&r, &["autoreg", "c"])),
        rel(t.sigma2_e_pct2, get(&r, &["autoreg", "sigma2"])),
        rel(yw.phi, get(&r, &["yule_walker", "phi"])),
        rel(g.phi, get(&r, &["pooled_ols", "phi"])),
        rel(cv.mu_l, get(&r, &["lognorm", "curve_length", "mu"])),
        rel(cv.sigma_l, get(&r, &["lognorm", "curve_length", "sigma"])),
        rel(cv.mu_c, get(&r, &["lognorm", "radius_shifted", "mu"])),
        rel(pi.mean_gap_m.unwrap(), get(&r, &["expon", "gaps", "scale"]))
    );
    std::fs::remove_dir_all(&dir).ok();
}
