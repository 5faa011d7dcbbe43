//! Known-truth tests of the VECTO import: a hand-made cycle, the posted-limit rule, bad cycles.

use super::*;

fn p(s_m: f64, v_kmh: f64, grade_pct: f64, stop_s: f64) -> VectoPoint {
    VectoPoint { s_m, v_kmh, grade_pct, stop_s }
}

#[test]
fn known_small_cycle() {
    // 0: stop 10 s, then 36 km/h (10 m/s) at 2 % to 100 m, 72 km/h at -1 % to 200 m, stop 200 s at 200 m.
    let pts = [p(0.0, 0.0, 2.0, 10.0), p(1.0, 36.0, 2.0, 0.0), p(100.0, 72.0, -1.0, 0.0), p(200.0, 0.0, -1.0, 200.0), p(201.0, 72.0, 0.0, 0.0)];
    let id = MissionId { customer: "c".into(), vehicle: "v".into(), log: "cyc".into(), index: 0 };
    let imp = VectoImport {
        id,
        start_ns: 1_000_000_000_000,
        spacing_m: 10.0,
        start_alt_m: 50.0,
        mission_stop_min_s: 180.0,
        speed_limits: SpeedLimitRule::Target,
    };
    let oc = vecto_mission(&pts, &imp).unwrap();
    assert_eq!(oc.grid.len(), 20);
    let g = oc.grid.get(GridSignal::GradePct).unwrap();
    assert_eq!((g[0], g[9], g[10], g[19]), (2.0, 2.0, -1.0, -1.0));
    let h = oc.grid.get(GridSignal::AltitudeM).unwrap();
    assert!((h[10] - 52.0).abs() < 1e-12 && (h[19] - 51.1).abs() < 1e-12);
    let v = oc.grid.get(GridSignal::SpeedLimitMps).unwrap();
    assert!((v[0] - 10.0).abs() < 1e-12 && (v[10] - 20.0).abs() < 1e-12);
    // Point 10 (100 m): 10 s stop + 1 m and 99 m at 10 m/s = 20 s.
    assert_eq!(oc.grid.t_ns[10] - imp.start_ns, 20_000_000_000);
    assert_eq!((oc.summary.road_stops, oc.summary.mission_stops), (1, 1));
    assert_eq!(oc.events[1].kind, EventKind::MissionStop);
    assert_eq!(oc.events[1].start_ns - imp.start_ns, 25_000_000_000);
    assert!((oc.summary.duration_s() - (25.0 + 200.0 + 0.05)).abs() < 1e-6);
    assert!((oc.summary.moving_s - 15.05).abs() < 1e-9);
    assert_eq!(oc.summary.distance_m, 201.0);
}

/// The posted-limit rule by hand, then on the shipped cycles: the speed-sign states are posted limits
/// (UrbanDelivery's 74 distinct target speeds on the grid become 5 limits) where the target rule kept every target.
#[test]
fn targets_snap_to_posted_limits() {
    let r = SpeedLimitRule::default();
    for (v, l) in [(7.0, 30.0), (34.9, 30.0), (36.9, 50.0), (53.0, 50.0), (56.0, 60.0), (66.0, 70.0), (85.0, 80.0), (85.1, 90.0), (150.0, 110.0)] {
        assert_eq!(r.limit_kmh(v), l, "{v} km/h");
    }
    assert_eq!(SpeedLimitRule::Target.limit_kmh(36.9), 36.9);
    let data = crate::io::data::data_dir().join("vecto/cycles");
    for (cycle, want) in
        [("UrbanDelivery", vec![30, 50, 60, 70, 80]), ("RegionalDelivery", vec![30, 50, 60, 70, 80]), ("LongHaul", vec![30, 50, 70, 80])]
    {
        let text = std::fs::read_to_string(data.join(format!("{cycle}.vdri"))).expect("VECTO cycle (set OPCYCLE_DATA)");
        let pts = crate::formats::vecto::parse_vdri(&text).unwrap();
        let id = MissionId { customer: "c".into(), vehicle: "v".into(), log: cycle.into(), index: 0 };
        let mut imp = VectoImport { id, start_ns: 0, spacing_m: 10.0, start_alt_m: 0.0, mission_stop_min_s: 180.0, speed_limits: r.clone() };
        let states = |oc: &MissionOc| {
            let mut s: Vec<i64> = oc.grid.get(GridSignal::SpeedLimitMps).unwrap().iter().map(|v| (v * 3.6 * 10.0).round() as i64).collect();
            s.sort_unstable();
            s.dedup();
            s
        };
        let posted = states(&vecto_mission(&pts, &imp).unwrap());
        assert_eq!(posted, want.iter().map(|v| v * 10).collect::<Vec<i64>>(), "{cycle}");
        imp.speed_limits = SpeedLimitRule::Target;
        let targets = states(&vecto_mission(&pts, &imp).unwrap());
        eprintln!("{cycle}: {} target speeds -> {} posted limits {want:?}", targets.len(), posted.len());
        assert!(targets.len() > posted.len());
    }
}

#[test]
fn rejects_short_or_still_cycles() {
    let id = MissionId { customer: "c".into(), vehicle: "v".into(), log: "cyc".into(), index: 0 };
    let mut imp =
        VectoImport { id, start_ns: 0, spacing_m: 10.0, start_alt_m: 0.0, mission_stop_min_s: 180.0, speed_limits: SpeedLimitRule::default() };
    assert!(matches!(vecto_mission(&[p(0.0, 50.0, 0.0, 0.0), p(15.0, 50.0, 0.0, 0.0)], &imp), Err(VectoMissionError::TooShort { .. })));
    imp.speed_limits = SpeedLimitRule::Posted { limits_kmh: vec![50.0, f64::NAN], tolerance_kmh: 5.0 };
    let e = vecto_mission(&[p(0.0, 50.0, 0.0, 0.0), p(100.0, 50.0, 0.0, 0.0)], &imp).unwrap_err().to_string();
    assert!(e.contains("posted limits") && e.contains("NaN"), "{e}");
    assert!(matches!(vecto_mission(&[p(0.0, 0.0, 0.0, 0.0), p(50.0, 0.0, 0.0, 0.0)], &imp), Err(VectoMissionError::NoSpeed)));
}
