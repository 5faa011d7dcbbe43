//! Coverage of the per-road-type topography intervals (issue 13: "a nominal 95 % interval contains the
//! true value in 93-97 % of known-truth replications"): the simulated test-inversion intervals of
//! `models::road::topography_interval` on independent known-truth roads, against the Wald intervals of
//! the asymptotic SEs (printed for comparison).

use rayon::prelude::*;

use opcycle::estimate::road::{EstimateRoadConfig, fit_document, inputs};
use opcycle::models::road::topography::Topography;
use opcycle::models::road::topography_interval::IntervalMethod;
use opcycle::synth::core::{SynthInputs, synthesize};
use opcycle::synth::truth::{truth, truth_settings};

fn fitted_topographies(seed: u64, km: f64, cfg: &EstimateRoadConfig) -> Vec<(String, Option<Topography>)> {
    let (road, mission) = truth();
    let inp = SynthInputs { road: &road, mission: &mission, weather: None, traffic: None, reference: None };
    let oc = synthesize(&inp, &truth_settings(seed, km * 1000.0, "topo"), 0, false).unwrap().remove(0).oc;
    // The road types from the generator's own class signal: with the speed limits the estimator would
    // re-derive them by eq. 2.21 from the limits drawn, and the truth's motorway (no speed-sign model of its
    // own, so the global 30-90 km/h chain) would be split over all three types, mixing their topographies.
    let mut inp = inputs::from_mission(&oc, "truth", cfg);
    inp.speed_limit_mps = None;
    let doc = fit_document(&inp, false, cfg).unwrap();
    doc.road.per_road_type.iter().map(|t| (t.name.clone(), t.topography.params().copied())).collect()
}

/// Default: 40 roads of 120 km (each road type 20-60 km, 3-17 hill lengths of urban road to 30-80 of
/// rural), 6 families (phi and sigma_Y^2 of urban, rural and motorway road): about 230 intervals. The
/// bound 0.91-0.99 on the pooled share: a 95 % interval's binomial SE over 230 is 1.4 %, and intervals
/// a quarter too narrow would cover about 89 %. `OPCYCLE_TOPO_ROADS=400` runs the check whose figures are
/// in the session note.
#[test]
fn topography_intervals_cover_the_truth() {
    let roads: u64 = std::env::var("OPCYCLE_TOPO_ROADS").ok().and_then(|v| v.parse().ok()).unwrap_or(40);
    let km = 120.0;
    let cfg = EstimateRoadConfig::default();
    let (road, _) = truth();
    let truth_of = |name: &str| road.per_road_type.iter().find(|t| t.name == name).and_then(|t| t.topography.params().copied()).unwrap();
    let fits: Vec<Vec<(String, Option<Topography>)>> = (0..roads).into_par_iter().map(|r| fitted_topographies(5000 + r, km, &cfg)).collect();
    // (family, covered by the simulated interval, covered by the Wald interval, estimate, interval width)
    let mut rows: Vec<(String, bool, bool, f64, f64)> = Vec::new();
    let mut lh: Vec<(String, bool)> = Vec::new();
    for road_fits in &fits {
        for (name, t) in road_fits {
            let Some(t) = t else { continue };
            let Some(iv) = t.intervals else { panic!("{name}: no intervals in a grade fit") };
            assert_eq!(iv.method, IntervalMethod::Simulated);
            let tr = truth_of(name);
            let inside = |x: f64, ci: [f64; 2]| ci[0] <= x && x <= ci[1];
            rows.push((
                format!("{name} phi"),
                inside(tr.phi, iv.phi_ci95),
                (t.phi - tr.phi).abs() <= 1.96 * t.phi_se,
                t.phi,
                iv.phi_ci95[1] - iv.phi_ci95[0],
            ));
            rows.push((
                format!("{name} variance"),
                inside(tr.variance_pct2, iv.variance_ci95_pct2),
                (t.variance_pct2 - tr.variance_pct2).abs() <= 1.96 * t.variance_se_pct2,
                t.variance_pct2,
                iv.variance_ci95_pct2[1] - iv.variance_ci95_pct2[0],
            ));
            lh.push((name.clone(), inside(tr.hill_length_m, iv.hill_length_ci95_m)));
        }
    }
    let mut families: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    families.sort();
    families.dedup();
    for f in &families {
        let of: Vec<&(String, bool, bool, f64, f64)> = rows.iter().filter(|r| &r.0 == f).collect();
        let n = of.len() as f64;
        let mean = of.iter().map(|r| r.3).sum::<f64>() / n;
        let sd = (of.iter().map(|r| (r.3 - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        println!(
            "{f}: simulated interval covers {:.1} %, Wald (estimate +- 1.96 SE) {:.1} %, of {}; mean estimate {mean:.5}, \
             spread over roads {sd:.4e}, mean interval width / 3.92 {:.4e}",
            100.0 * of.iter().filter(|r| r.1).count() as f64 / n,
            100.0 * of.iter().filter(|r| r.2).count() as f64 / n,
            of.len(),
            of.iter().map(|r| r.4).sum::<f64>() / n / 3.92
        );
    }
    let hl = lh.iter().filter(|r| r.1).count() as f64 / lh.len() as f64;
    println!("hill length (all road types): {:.1} % of {}", 100.0 * hl, lh.len());
    let share = rows.iter().filter(|r| r.1).count() as f64 / rows.len() as f64;
    let wald = rows.iter().filter(|r| r.2).count() as f64 / rows.len() as f64;
    println!("all: simulated {:.1} %, Wald {:.1} % of {}", 100.0 * share, 100.0 * wald, rows.len());
    assert!(rows.len() as u64 >= 5 * roads, "{} intervals from {roads} roads", rows.len());
    assert!((0.91..=0.99).contains(&share), "coverage {share}");
}
