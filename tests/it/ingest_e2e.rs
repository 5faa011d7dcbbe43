//! End to end: a scripted log with known truth goes through `ingest`, and the mission files
//! read back through the stage contract.

use crate::support::logs as common;

use common::*;
use opcycle::ingest::{IngestConfig, ingest_file};
use opcycle::mcapio::contract::read_mission;
use opcycle::oc::{EventKind, GridSignal};

fn var(v: &[f64]) -> f64 {
    let x: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / x.len() as f64
}

#[test]
fn scripted_log_gives_two_missions_with_known_truth() {
    let dir = tmpdir("e2e");
    let s = Script::default();
    let recs = records(&s);
    let log = dir.join("in/log-1.mcap");
    write_log(&log, &s, &recs);
    let cfg = IngestConfig::default();
    let rep = ingest_file(&log, None, &cfg, &[], &dir.join("out")).unwrap();
    assert_eq!((rep.customer.as_str(), rep.vehicle.as_str(), rep.identity_source.as_str()), ("acme", "truck-7", "metadata"));
    assert_eq!(rep.missions.len(), 2, "{:#?}", rep.missions);
    let a = read_mission(&rep.missions[0].output).unwrap();
    let b = read_mission(&rep.missions[1].output).unwrap();
    assert_eq!(a.summary.end_reason, "key_off");
    assert_eq!(b.summary.end_reason, "end_of_log");
    // Distances: truth 12,000 m and 5,000 m; wheel integration of 10 Hz samples and the odometer agree.
    assert!((a.summary.distance_m - 12_000.0).abs() < 30.0, "{}", a.summary.distance_m);
    assert!((b.summary.distance_m - 5_000.0).abs() < 30.0, "{}", b.summary.distance_m);
    assert!((a.summary.distance_odometer_m - 12_000.0).abs() < 15.0, "{}", a.summary.distance_odometer_m);
    assert!((a.summary.distance_gnss_m - 12_000.0).abs() / 12_000.0 < 0.01, "{}", a.summary.distance_gnss_m);
    // Stops: one 30 s road stop and one 400 s mission stop in A, none in B (departure/arrival idles excluded).
    let kinds: Vec<_> = a.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds.iter().filter(|k| **k == EventKind::RoadStop).count(), 1, "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == EventKind::MissionStop).count(), 1, "{kinds:?}");
    let rs = a.events.iter().find(|e| e.kind == EventKind::RoadStop).unwrap();
    assert!((rs.dist_m - 6000.0).abs() < 25.0 && (rs.duration_s - 30.0).abs() <= 2.0, "{rs:?}");
    assert!((rs.lat_deg - (LAT0 + 6000.0 / 111_195.0)).abs() < 1e-4);
    assert_eq!(b.events.iter().filter(|e| matches!(e.kind, EventKind::RoadStop | EventKind::MissionStop)).count(), 0);
    // Grid: 10 m spacing, grade 3 % on the hill and 0 elsewhere, from noisy GNSS altitude.
    assert_eq!(a.grid.spacing_m, 10.0);
    assert_eq!(a.grid.len(), (a.summary.distance_m / 10.0).floor() as usize + 1);
    let g = a.grid.get(GridSignal::GradePct).unwrap();
    let mean = |lo: usize, hi: usize| g[lo..hi].iter().sum::<f64>() / (hi - lo) as f64;
    assert!((mean(230, 370) - 3.0).abs() < 0.15, "{}", mean(230, 370));
    assert!(mean(500, 1100).abs() < 0.15, "{}", mean(500, 1100));
    // Topography variance: truth 9 * (1/6) * (5/6) = 1.25 %^2 (ramp edges smoothed over 300 m).
    // GNSS noise (1.5 m) adds about 0.3-0.45 %^2; the reported noise variance removes it.
    let v = var(g);
    let noise = a.summary.grade_noise_var_pct2;
    assert!(noise > 0.2 && noise < 0.7, "noise estimate {noise}");
    assert!((v - noise - 1.25).abs() < 0.2, "grade variance {v}, noise estimate {noise}");
    // Passing times increase; curvature is ~0 on the straight road (VDC2 resolution 1/8192 rad/s).
    assert!(a.grid.t_ns.windows(2).all(|w| w[0] <= w[1]));
    let c = a.grid.get(GridSignal::CurvatureInvM).unwrap();
    // Yaw rate is sent throughout, so nearly every cell has a curvature (all-NaN must fail).
    let finite = c.iter().filter(|x| x.is_finite()).count();
    assert!(finite as f64 >= 0.95 * c.len() as f64, "{finite} of {} curvature cells finite", c.len());
    assert!(c.iter().filter(|x| x.is_finite()).all(|x| x.abs() < 1e-4));
    // Time series cover the mission; the track is on the map.
    assert!(a.time.t_ns.len() as f64 >= a.summary.duration_s() - 1.0);
    assert!(!a.track.is_empty());
}

#[test]
fn same_input_gives_byte_identical_output() {
    let dir = tmpdir("determinism");
    let s = Script::default();
    let log = dir.join("in/log-1.mcap");
    write_log(&log, &s, &records(&s));
    let cfg = IngestConfig::default();
    let r1 = ingest_file(&log, None, &cfg, &[], &dir.join("o1")).unwrap();
    let r2 = ingest_file(&log, None, &cfg, &[], &dir.join("o2")).unwrap();
    assert_eq!(r1.missions.len(), r2.missions.len());
    assert!(!r1.missions.is_empty(), "the script has missions: two empty runs must not pass");
    for (a, b) in r1.missions.iter().zip(&r2.missions) {
        assert_eq!(std::fs::read(&a.output).unwrap(), std::fs::read(&b.output).unwrap());
    }
}

#[test]
fn decoded_float64_multi_array_topics_are_mapped_by_index() {
    use opcycle::ingest::config::DecodedMapping;
    use opcycle::mcapio::ros2;
    use opcycle::mcapio::write::{OutMcap, OutOptions};
    let dir = tmpdir("array");
    let p = dir.join("acme/truck-1/arr.mcap");
    let mut out = OutMcap::create(&p, OutOptions::default()).unwrap();
    let ch = out.ros2_channel("/telematics/values", ros2::FLOAT64_MULTI_ARRAY).unwrap();
    for i in 0..300u64 {
        // [engine rpm, speed km/h, ambient F]
        out.write(ch, T0_NS + i * 500_000_000, &ros2::encode_f64_array(&[1200.0, 54.0, 50.0])).unwrap();
    }
    out.finish().unwrap();
    let mut cfg = IngestConfig::default();
    for (field, signal, unit) in [("1", "wheel_speed_mps", "km/h"), ("2", "ambient_temp_c", "F"), ("0", "engine_speed_rpm", "rpm")] {
        cfg.decoded.push(DecodedMapping {
            topic: "/telematics/values".into(),
            field: field.into(),
            signal: signal.into(),
            unit: unit.into(),
            scale: 1.0,
        });
    }
    cfg.validate().unwrap();
    let rep = ingest_file(&p, Some(&dir), &cfg, &[], &dir.join("out")).unwrap();
    assert_eq!((rep.customer.as_str(), rep.vehicle.as_str()), ("acme", "truck-1"));
    let m = read_mission(&rep.missions[0].output).unwrap();
    // 149.5 s at 15 m/s.
    assert!((m.summary.distance_m - 2242.5).abs() < 1.0, "{}", m.summary.distance_m);
    let t = m.time.get(opcycle::oc::Signal::AmbientTempC).unwrap();
    // 150 s of 2 Hz samples: every 1 s bin of the mission has a temperature (all-NaN must fail).
    let finite = t.iter().filter(|x| x.is_finite()).count();
    assert!(finite >= 145, "{finite} finite temperature bins of {}", t.len());
    assert!(t.iter().filter(|x| x.is_finite()).all(|x| (x - 10.0).abs() < 1e-9));
    // A mapped topic with an unreadable encoding is an error naming the topic.
    cfg.decoded[0].topic = "/can0/frames".into();
    let s = Script::default();
    let log = dir.join("in/log-1.mcap");
    write_log(&log, &s, &records(&s));
    let err = ingest_file(&log, None, &cfg, &[], &dir.join("out2")).unwrap_err().to_string();
    assert!(err.contains("/can0/frames") && err.contains("not readable"), "{err}");
}

#[test]
fn curvature_from_yaw_rate_and_from_gnss_heading_agree_with_the_circle() {
    // A left-turning circle of 300 m radius: curvature +1/300 1/m, from VDC2 and without it.
    for yaw in [true, false] {
        let dir = tmpdir(&format!("circle{yaw}"));
        let s = Script { circle_radius_m: Some(300.0), yaw, alt_noise_m: 0.5, ..Default::default() };
        let log = dir.join("in/log-1.mcap");
        write_log(&log, &s, &records(&s));
        let rep = ingest_file(&log, None, &IngestConfig::default(), &[], &dir.join("out")).unwrap();
        let a = read_mission(&rep.missions[0].output).unwrap();
        let c = a.grid.get(GridSignal::CurvatureInvM).unwrap();
        let mid: Vec<f64> = c[20..1180].iter().copied().filter(|x| x.is_finite()).collect();
        let mean = mid.iter().sum::<f64>() / mid.len() as f64;
        let tol = if yaw { 0.01 } else { 0.05 };
        assert!((mean * 300.0 - 1.0).abs() < tol, "yaw {yaw}: mean curvature {mean} (1/{})", 1.0 / mean);
        // Track length on the circle (chords of 30 m on a 300 m radius lose 0.1 %).
        assert!((a.summary.distance_gnss_m / a.summary.distance_m - 1.0).abs() < 0.01, "{}", a.summary.distance_gnss_m);
    }
}
