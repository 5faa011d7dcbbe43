//! End-to-end: a synthetic mission from the simulators -> `fit_road_soc` -> JSON and back.

use crate::support::json::{PARSE_ULP, assert_same};
use crate::support::road as common;

use opcycle::models::road::{Fit, RoadEstimateError, RoadFitConfig, RoadGrid, RoadSoc, Standstill, fit_road_soc};
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde_json::Value;

fn grid(s: &common::Synthetic) -> RoadGrid<'_> {
    s.grid()
}

#[test]
fn full_road_soc_round_trips_through_json() {
    let mut rng = StdRng::seed_from_u64(99);
    let mut s = common::synthetic_mission(500_000.0, 10.0, &mut rng);
    // A GNSS outage: grade and curvature unknown over 2 km.
    for k in 20_000..20_200 {
        s.grade_pct[k] = f64::NAN;
        s.curvature_1pm[k] = f64::NAN;
    }
    let soc = fit_road_soc(&grid(&s), &s.events, &s.standstills, &RoadFitConfig::default()).unwrap();
    assert!(soc.road_type.is_fitted() && soc.speed_signs.is_fitted());
    for m in [&soc.stop_signs, &soc.give_way, &soc.traffic_lights, &soc.speed_bumps] {
        assert!(m.is_fitted(), "{m:?}");
    }
    assert!(soc.stop_signs.params().unwrap().standstill_s.is_fitted());
    assert!(!soc.stop_signs.params().unwrap().recommended_speed_mps.is_fitted());
    assert!(!soc.speed_bumps.params().unwrap().standstill_s.is_fitted());
    assert!(!soc.unclassified_stops.is_fitted());
    assert!(!soc.ground_type.is_fitted() && !soc.roughness.is_fitted());
    let t = soc.topography.params().unwrap();
    assert_eq!(t.n_segments, 2);
    // Topography and speed signs against the synthesis truth (hill 400 m, sigma_Y^2 2.5 %^2; mean runs
    // 800 / 1500 / 3000 m), 3 s.e. each (the topography's own s.e.; a run length's L / sqrt(runs)).
    let truth = opcycle::models::road::topography::topography_from_hill(400.0, 2.5, 0.0, 10.0);
    assert!((t.phi - truth.phi).abs() < 3.0 * t.phi_se, "phi {} vs {} (se {})", t.phi, truth.phi, t.phi_se);
    assert!((t.variance_pct2 - 2.5).abs() < 3.0 * t.variance_se_pct2, "sigma_Y^2 {} (se {})", t.variance_pct2, t.variance_se_pct2);
    let chain = soc.speed_signs.params().unwrap();
    for (i, l) in [800.0, 1500.0, 3000.0].into_iter().enumerate() {
        let runs: u64 = chain.counts[i].iter().sum();
        let got = chain.mean_length_m[i].unwrap();
        assert!((got - l).abs() < 3.0 * l / (runs as f64).sqrt(), "L_m[{i}] {got} vs {l} ({runs} runs)");
    }
    // Intensities within 3 s.e. of the synthesis truth (stop signs 0.3 per km, curves 1 per straight km): the
    // estimators' s.e., checked against the spread over 40 seeds in `estimate_road_truth.rs`.
    let st = soc.stop_signs.params().unwrap().intensity;
    assert!((st.intensity_per_km - 0.3).abs() < 3.0 * st.intensity_se_1pm * 1000.0, "{st:?}");
    let cv = soc.curviness.params().unwrap();
    assert!((cv.intensity_1pm - 1e-3).abs() < 3.0 * cv.intensity_se_1pm, "{cv:?}");
    // Per road type: the 50 km/h state is urban, 70 rural, 90 motorway; all three appear.
    assert_eq!(soc.per_road_type.len(), 3);
    for rt in &soc.per_road_type {
        assert!(rt.topography.is_fitted(), "{}: {:?}", rt.name, rt.topography);
        assert!(rt.length_m > 0.0);
    }
    let total: f64 = soc.per_road_type.iter().map(|r| r.length_m).sum();
    assert!((total - soc.length_m).abs() < 1e-6);
    // One speed limit per road type here: no within-type speed-sign changes -> NotFitted with a reason.
    assert!(!soc.per_road_type[0].speed_signs.is_fitted());

    let js = serde_json::to_string_pretty(&soc).unwrap();
    // Deserialising proves no NaN/infinity was written (serde_json writes those as null, which an f64 rejects).
    let back: RoadSoc = serde_json::from_str(&js).unwrap();
    let (a, b): (Value, Value) = (serde_json::from_str(&js).unwrap(), serde_json::to_value(&back).unwrap());
    // JSON round trip: the model read back is the one written.
    assert_same(&a, &b, PARSE_ULP, 0.0, "road sOC");
    assert!(js.contains("\"status\": \"not_fitted\"") && js.contains("\"status\": \"fitted\""));
}

#[test]
fn without_map_events_standstills_feed_unclassified_stops() {
    let mut rng = StdRng::seed_from_u64(5);
    let s = common::synthetic_mission(50_000.0, 10.0, &mut rng);
    let ss: Vec<Standstill> =
        (0..20).map(|i| Standstill { dist_m: 2000.0 * i as f64 + 500.0, duration_s: 5.0 + i as f64, is_mission_stop: i % 7 == 0 }).collect();
    let soc = fit_road_soc(&grid(&s), &[], &ss, &RoadFitConfig::default()).unwrap();
    let Fit::Fitted { params: u, n_used, .. } = &soc.unclassified_stops else { panic!("{:?}", soc.unclassified_stops) };
    assert_eq!(*n_used, 17);
    assert_eq!(u.standstill_s.params().unwrap().min, 6.0);
    assert!(matches!(&soc.stop_signs, Fit::NotFitted { reason } if reason.contains("no map events")));
}

#[test]
fn bad_grids_are_errors_missing_signals_are_not_fitted() {
    let g = [0.0; 10];
    let bad = RoadGrid { spacing_m: 10.0, n_cells: 11, grade_pct: Some(&g), ..Default::default() };
    assert!(matches!(fit_road_soc(&bad, &[], &[], &RoadFitConfig::default()), Err(RoadEstimateError::LengthMismatch { .. })));
    let mut gi = g;
    gi[3] = f64::INFINITY;
    let bad = RoadGrid { spacing_m: 10.0, n_cells: 10, grade_pct: Some(&gi), ..Default::default() };
    assert!(matches!(fit_road_soc(&bad, &[], &[], &RoadFitConfig::default()), Err(RoadEstimateError::InvalidValue { index: 3, .. })));
    let code = [0.0, 1.5];
    let bad = RoadGrid { spacing_m: 10.0, n_cells: 2, ground_type_code: Some(&code), ..Default::default() };
    let e = fit_road_soc(&bad, &[], &[], &RoadFitConfig::default()).unwrap_err().to_string();
    assert!(e.contains("ground") && e.contains("1.5"), "{e}");
    let empty = RoadGrid { spacing_m: 10.0, n_cells: 0, ..Default::default() };
    let soc = fit_road_soc(&empty, &[], &[], &RoadFitConfig::default()).unwrap();
    assert!(!soc.road_type.is_fitted() && !soc.topography.is_fitted() && !soc.curviness.is_fitted());
    assert!(soc.per_road_type.is_empty());
    let e = fit_road_soc(&RoadGrid { spacing_m: 0.0, ..Default::default() }, &[], &[], &RoadFitConfig::default()).unwrap_err().to_string();
    assert!(e.contains("spacing"), "{e}");
}
