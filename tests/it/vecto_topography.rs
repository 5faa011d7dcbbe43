//! Topography of the VECTO mission cycles (data: EU VECTO cycles, EUPL-1.1, via TUMFTM/TruckBatteryDesign;
//! see data/SOURCES.md). Reads the bundled `data/` (or `$OPCYCLE_DATA`).
//!
//! The raw distance-weighted grade variance (notes sect. 6: LongHaul 2.36, RegionalDelivery 3.06,
//! UrbanDelivery 5.03 %^2) is compared with the AR(1) amplitude sigma_Y^2 (eq. 2.24) fitted on a 10 m grid.

use crate::support::vecto::{NOTES_GRADE_VARIANCE, grade_variance, profile_moments};

use opcycle::models::road::Fit;
use opcycle::models::road::grid::{distance_weighted_moments, resample_piecewise_constant};
use opcycle::models::road::topography::{fit_topography, fit_topography_segments_with};
use opcycle::models::road::topography_interval::IntervalRules;

/// (s_m, grade_pct) of a cycle.
fn read_vdri(name: &str) -> (Vec<f64>, Vec<f64>) {
    let p = crate::support::vecto::cycle(name);
    (p.iter().map(|x| x.s_m).collect(), p.iter().map(|x| x.grade_pct).collect())
}

/// For each cycle: raw variance within 0.01 of the notes' figure (RegionalDelivery gives 3.0545 with the
/// forward step convention used here, 3.0560 if each grade is held over the step *before* it; the notes' 3.06
/// matches the latter rounding, LongHaul and UrbanDelivery match either to 2 decimals); fitted sigma_Y^2 within 5 % of the raw
/// variance (the AR(1) implied variance of a series equals its sample variance up to end effects and the
/// 10 m cell averaging: measured 0.3 %, 0.3 %, 1.1 %) and the 10 m grid's own sample variance within 2 % of
/// the raw one (cell averaging removes sub-10 m variation only: 0.01 %, 0.2 %, 1.1 %; UrbanDelivery has the
/// shortest, steepest grade steps).
#[test]
fn vecto_grade_variance() {
    for (name, _) in NOTES_GRADE_VARIANCE {
        let (s, g) = read_vdri(name);
        let (mean, raw) = distance_weighted_moments(&s, &g).unwrap();
        // The code's moments are the direct formula's, and those are the notes' figure.
        let (m_direct, v_direct) = profile_moments(&s, &g);
        assert!((mean - m_direct).abs() < 1e-12 && (raw - v_direct).abs() < 1e-12 * v_direct, "{name}: {mean} {raw} vs {m_direct} {v_direct}");
        assert_eq!(grade_variance(name), v_direct);
        let grid = resample_piecewise_constant(&s, &g, 10.0).unwrap();
        let Fit::Fitted { params: t, n_used, .. } = fit_topography(&grid, 10.0, 100).unwrap() else { panic!("{name}") };
        println!(
            "{name}: raw distance-weighted var {raw:.4} %^2 (mean {mean:.4} %), 10 m grid var {:.4}, AR(1) sigma_Y^2 {:.4} %^2, \
             phi {:.5}, sigma_e^2 {:.5}, L_h {:.0} m, mean {:.4} %, n {n_used}",
            t.sample_variance_pct2, t.variance_pct2, t.phi, t.sigma2_e_pct2, t.hill_length_m, t.mean_pct
        );
        assert!((t.sample_variance_pct2 - raw).abs() / raw < 0.02, "{name}: grid var {}", t.sample_variance_pct2);
        assert!((t.variance_pct2 - raw).abs() / raw < 0.05, "{name}: sigma_Y^2 {} vs raw {raw}", t.variance_pct2);
    }
}

/// The same through the whole `estimate road` stage: LongHaul imported as road signals (grade on a 10 m grid
/// in a mission OC file) gives the same topography as the direct fit, sigma_Y^2 within 5 % of the raw 2.36.
#[test]
fn vecto_long_haul_through_the_stage() {
    use opcycle::estimate::road::{EstimateRoadConfig, RoadSocDocument, run};
    use opcycle::mcapio::contract::write_mission;
    use opcycle::oc::{DistanceGrid, GridSignal, MissionId, MissionOc, MissionSummary, TimeSeries};
    let (s, g) = read_vdri("LongHaul");
    let (_, raw) = distance_weighted_moments(&s, &g).unwrap();
    let grid = resample_piecewise_constant(&s, &g, 10.0).unwrap();
    let n = grid.len();
    let t0 = 1_700_000_000_000_000_000u64;
    let oc = MissionOc {
        summary: MissionSummary {
            id: MissionId { customer: "vecto".into(), vehicle: "LongHaul".into(), log: "LongHaul".into(), index: 0 },
            start_ns: t0,
            end_ns: t0 + n as u64 * 400_000_000,
            distance_m: n as f64 * 10.0,
            distance_wheel_m: f64::NAN,
            distance_odometer_m: f64::NAN,
            distance_gnss_m: f64::NAN,
            distance_source: "wheel".into(),
            moving_s: 0.0,
            road_stops: 0,
            mission_stops: 0,
            grade_noise_var_pct2: f64::NAN,
            end_reason: "end_of_log".into(),
            warnings: vec![],
            vin: None,
        },
        grid: DistanceGrid {
            spacing_m: 10.0,
            t_ns: (0..n as u64).map(|k| t0 + k * 400_000_000).collect(),
            signals: vec![(GridSignal::GradePct, grid.clone())],
        },
        time: TimeSeries { step_s: 1.0, ..Default::default() },
        events: vec![],
        track: vec![],
    };
    let dir = crate::support::tmpdir("vecto_stage");
    let p = dir.join("LongHaul.m0.oc.mcap");
    write_mission(&p, &oc).unwrap();
    let rep = run(&[p], &dir.join("est"), None, &EstimateRoadConfig::default()).unwrap();
    assert!(rep.all_ok(), "{rep:?}");
    let doc: RoadSocDocument = serde_json::from_slice(&std::fs::read(&rep.files[0].outputs[0]).unwrap()).unwrap();
    let t = doc.road.topography.params().unwrap();
    // The stage's fit is the pooled Yule-Walker with the default simulated intervals.
    let Fit::Fitted { params: direct, .. } = fit_topography_segments_with(&[&grid], 10.0, 50, &IntervalRules::default()).unwrap() else { panic!() };
    assert_eq!(t, &direct);
    println!(
        "LongHaul through the stage: sigma_Y^2 {:.4} %^2 vs raw {raw:.4}, L_h {:.0} m at L_s {} m",
        t.variance_pct2, t.hill_length_m, t.spacing_m
    );
    assert!((t.variance_pct2 - raw).abs() / raw < 0.05 && (raw - grade_variance("LongHaul")).abs() < 1e-12 * raw);
    assert!(!doc.road.speed_signs.is_fitted() && !doc.road.curviness.is_fitted());
    std::fs::remove_dir_all(&dir).ok();
}
