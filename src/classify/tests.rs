//! Known-truth tests of the mission labels and the matrix rules on hand-made missions.

use super::*;
use crate::models::road::topography::{simulate_topography, topography_from_hill};
use crate::oc::{DistanceGrid, GridSignal, MissionId, MissionOc, MissionSummary, TimeSeries};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn mission(log: &str, grade: Vec<f64>, extra: Vec<(GridSignal, Vec<f64>)>, distance_m: f64, duration_s: f64, noise: f64) -> MissionOc {
    let n = grade.len();
    let mut signals = vec![(GridSignal::GradePct, grade)];
    signals.extend(extra);
    MissionOc {
        summary: MissionSummary {
            id: MissionId { customer: "c".into(), vehicle: "v".into(), log: log.into(), index: 0 },
            start_ns: 1_000_000_000,
            end_ns: 1_000_000_000 + (duration_s * 1e9) as u64,
            distance_m,
            distance_wheel_m: distance_m,
            distance_odometer_m: f64::NAN,
            distance_gnss_m: f64::NAN,
            distance_source: "wheel".into(),
            moving_s: duration_s / 2.0,
            road_stops: 3,
            mission_stops: 1,
            grade_noise_var_pct2: noise,
            end_reason: "end_of_log".into(),
            warnings: vec![],
            vin: None,
        },
        grid: DistanceGrid { spacing_m: 10.0, t_ns: (0..n as u64).collect(), signals },
        time: TimeSeries::default(),
        events: vec![],
        track: vec![],
    }
}

fn ar1_grade(var: f64, n: usize, seed: u64) -> Vec<f64> {
    let m = topography_from_hill(500.0, var, 0.0, 10.0);
    simulate_topography(&m, n, &mut StdRng::seed_from_u64(seed))
}

#[test]
fn labels_of_a_known_mission() {
    let n = 20_000; // 200 km
    let grade = ar1_grade(9.0, n, 7);
    let limit: Vec<f64> = (0..n)
        .map(|i| {
            if i < n / 4 {
                50.0 / 3.6
            } else if i < n / 2 {
                80.0 / 3.6
            } else {
                f64::NAN
            }
        })
        .collect();
    let road: Vec<f64> = (0..n)
        .map(|i| {
            if i < n / 4 {
                0.0
            } else if i < n / 2 {
                1.0
            } else {
                2.0
            }
        })
        .collect();
    let mass: Vec<f64> = (0..n).map(|i| if i < n / 2 { 15_000.0 } else { 39_000.0 }).collect();
    let oc = mission(
        "a",
        grade,
        vec![(GridSignal::SpeedLimitMps, limit), (GridSignal::RoadTypeCode, road), (GridSignal::MassKg, mass)],
        200_000.0,
        3.0 * 3600.0,
        1.0,
    );
    let c = classify_mission(&oc, &ClassifyConfig::default());
    let t = c.topography.as_ref().expect("topography");
    assert!((t.variance_raw_pct2 - 9.0).abs() < 2.0, "{}", t.variance_raw_pct2);
    assert!((t.variance_corrected_pct2 - (t.variance_raw_pct2 - 1.0)).abs() < 1e-12);
    assert_eq!(t.class, GtaClass::from_variance(t.variance_corrected_pct2).unwrap());
    assert!((t.hill_length_m - 500.0).abs() < 60.0, "{}", t.hill_length_m);
    assert_eq!((c.distance_bin, c.duration_bin), (4, 2));
    assert!((c.stops_per_km - 4.0 / 200.0).abs() < 1e-12 && (c.road_stops_per_km - 3.0 / 200.0).abs() < 1e-12);
    assert!((c.moving_speed_kmh - 200.0 / 1.5).abs() < 1e-9);
    assert_eq!(c.road_type_share, vec![0.25, 0.25, 0.5, 0.0, 0.0]);
    // Bands <=50, 50-70, 70-90, >90, unknown: 50 km/h is in the first (inclusive), 80 in the third.
    assert_eq!(c.speed_band_share, vec![0.25, 0.0, 0.25, 0.0, 0.5]);
    let w = c.weight.expect("weight");
    assert!((w.mean_kg - 27_000.0).abs() < 1e-9 && w.p95_kg == 39_000.0 && w.class == 2);
}

#[test]
fn raw_basis_and_missing_grade() {
    let cfg = ClassifyConfig { variance: VarianceBasis::Raw, ..Default::default() };
    let c = classify_mission(&mission("a", ar1_grade(2.0, 5000, 1), vec![], 50_000.0, 3600.0, 0.5), &cfg);
    let t = c.topography.unwrap();
    assert_eq!(t.variance_pct2, t.variance_raw_pct2);
    assert_eq!(t.class, t.class_raw);
    let mut oc = mission("b", vec![f64::NAN; 100], vec![], 1000.0, 100.0, f64::NAN);
    let c = classify_mission(&oc, &cfg);
    assert!(c.topography.is_none() && c.topography_note.contains("grade known on 0 %"), "{}", c.topography_note);
    oc.grid.signals.clear();
    let c = classify_mission(&oc, &cfg);
    assert!(c.topography_note.contains("no grade"));
    assert!(c.weight.is_none());
    assert_eq!(c.road_type_share[4], 1.0);
}

/// Class range: the band [raw - 2 noise, raw] spans the classes between its ends.
#[test]
fn class_range_spans_the_noise_band() {
    let c = classify_mission(&mission("a", ar1_grade(7.0, 20_000, 3), vec![], 200_000.0, 3600.0, 1.0), &ClassifyConfig::default());
    let t = c.topography.unwrap();
    assert_eq!(t.class_high, t.class_raw);
    assert_eq!(t.class_low, GtaClass::from_variance((t.variance_raw_pct2 - 2.0).max(0.0)).unwrap());
    assert!(t.class_low <= t.class && t.class <= t.class_high);
}

fn labelled(log: &str, var: f64, km: f64, h: f64, start: u64) -> MissionClass {
    let mut c = classify_mission(&mission(log, ar1_grade(4.0, 300, start), vec![], km * 1000.0, h * 3600.0, 0.0), &ClassifyConfig::default());
    let t = c.topography.as_mut().unwrap();
    t.variance_pct2 = var;
    t.class = GtaClass::from_variance(var).unwrap();
    c.start_ns = start;
    c
}

#[test]
fn matrix_counts_modes_and_references() {
    let cfg = ClassifyConfig::default();
    let mut ms = vec![
        labelled("p1", 3.0, 10.0, 0.5, 1),
        labelled("p2", 3.2, 12.0, 0.6, 2),
        labelled("p3", 5.0, 20.0, 0.7, 3),
        labelled("p4", 4.0, 60.0, 2.5, 4),
        labelled("h1", 8.0, 67.0, 2.2, 5),
        labelled("h2", 9.0, 15.0, 0.5, 6),
        labelled("v1", 20.0, 39.0, 0.9, 7),
    ];
    let mut none = labelled("x", 1.0, 5.0, 0.1, 8);
    none.topography = None;
    ms.push(none);
    let m = build_matrix("c", &ms, &cfg);
    assert_eq!(m.cells.len(), 4 * 5 * 5);
    assert_eq!(m.unclassified, 1);
    assert_eq!(m.count(GtaClass::PFlat, 0, 0), 3);
    assert_eq!(m.count(GtaClass::PFlat, 3, 3), 0);
    assert_eq!(m.count(GtaClass::PFlat, 2, 2), 1);
    assert_eq!(m.count(GtaClass::VHilly, 1, 0), 1);
    assert_eq!(m.cells.iter().map(|c| c.count).sum::<usize>(), 7);
    // Mode cells: P-FLAT (0,0) with 3; HILLY has a tie (2,2) vs (0,0): the shorter cell wins.
    let modes: Vec<(GtaClass, usize, usize, usize)> = m.mode_cells.iter().map(|c| (c.class, c.distance_bin, c.duration_bin, c.count)).collect();
    assert_eq!(modes, vec![(GtaClass::PFlat, 0, 0, 3), (GtaClass::Hilly, 0, 0, 1), (GtaClass::VHilly, 1, 0, 1)]);
    assert_eq!(m.overall_mode.map(|c| (c.class, c.count)), Some((GtaClass::PFlat, 3)));
    // References: one per class present, then the mode cell's.
    let refs: Vec<(ReferenceRole, &str)> = m.references.iter().map(|r| (r.role, r.id.log.as_str())).collect();
    // P-FLAT median (3.6, 16, 0.65): p2 (3.2, 12, 0.6) is nearest after MAD scaling; the mode cell's
    // nearest-to-median is p2 too, so the next one (p1) is taken.
    assert_eq!(refs[0], (ReferenceRole::Class, "p2"));
    assert_eq!(refs[1].0, ReferenceRole::Class);
    assert_eq!(refs[2], (ReferenceRole::Class, "v1"));
    assert_eq!(refs[3], (ReferenceRole::ModeCell, "p1"));
    assert_eq!(refs.len(), 4);
}

/// The class and the road sOC rest on one topography estimate (issue 13): on short missions (3 to 20 km,
/// two to a dozen 1.2 km hills, a gap in the middle) the sOC's grade fit and the class report the same phi
/// and sigma_Y^2 (the sample variance), where the first version's OLS implied a variance up to several times
/// off (printed).
#[test]
fn class_and_soc_report_one_topography() {
    for (seed, n) in [(1u64, 300usize), (2, 800), (3, 2000)] {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut g = simulate_topography(&topography_from_hill(1200.0, 4.0, 0.2, 10.0), n, &mut rng);
        g[n / 2] = f64::NAN;
        let t = super::mission::topography_ar1(&g, 10.0).unwrap();
        let crate::models::road::Fit::Fitted { params: s, .. } = crate::models::road::topography::fit_topography(&g, 10.0, 10).unwrap() else {
            panic!("seed {seed}: sOC topography not fitted")
        };
        eprintln!("{} km: class sigma_Y^2 {:.3}, sOC {:.3}, OLS {:.3}", n / 100, t.variance_pct2, s.variance_pct2, t.variance_ols_pct2);
        assert!((t.variance_pct2 - s.variance_pct2).abs() <= 1e-12 * s.variance_pct2, "seed {seed}");
        assert!((t.phi - s.phi).abs() <= 1e-12, "seed {seed}");
        assert!((t.hill_length_m - s.hill_length_m).abs() <= 1e-9 * s.hill_length_m, "seed {seed}");
    }
}
