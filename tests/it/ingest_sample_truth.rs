//! The sample fleet against the generator's truth: missions, distances, stops and map events; and, as a
//! regression test, the committed sample logs are exactly what the generator makes (reproducible).

use crate::support::logs as common;

use opcycle::ingest::{IngestConfig, ingest_file};
use opcycle::mcapio::contract::read_mission;
use opcycle::oc::{EventKind, GridSignal};
use opcycle::samplegen::{LogItem, MapEventKind, StopCause, generate, sample_fleet};

fn lib() -> opcycle::samplegen::CycleLibrary {
    opcycle::samplegen::run::load_library(&crate::support::data()).unwrap()
}

fn map_kind(k: MapEventKind) -> EventKind {
    match k {
        MapEventKind::StopSign => EventKind::StopSign,
        MapEventKind::TrafficLight => EventKind::TrafficLight,
        MapEventKind::GiveWay => EventKind::GiveWay,
        MapEventKind::SpeedBump => EventKind::SpeedBump,
    }
}

#[test]
fn ingested_sample_logs_match_the_truth() {
    let lib = lib();
    let dir = common::tmpdir("truth");
    let cfg = IngestConfig::default();
    for spec in sample_fleet() {
        // The map events the generator sent (time, kind): the truth the ingested events are counted against.
        let mut sent: Vec<(u64, EventKind)> = Vec::new();
        let truth = generate(&spec, &lib, &mut |item| {
            if let LogItem::MapEvent { t_ns, kind, .. } = item {
                sent.push((t_ns, map_kind(kind)));
            }
        })
        .unwrap();
        let log = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs"))
            .join(&spec.customer)
            .join(&spec.vehicle)
            .join(format!("{}.mcap", spec.log_id));
        let rep = ingest_file(&log, None, &cfg, &[], &dir).unwrap();
        assert_eq!(rep.missions.len(), truth.missions.len(), "{}", spec.log_id);
        assert_eq!((rep.customer.as_str(), rep.identity_source.as_str()), (spec.customer.as_str(), "metadata"));
        for (m, t) in rep.missions.iter().zip(&truth.missions) {
            let oc = read_mission(&m.output).unwrap();
            let s = &oc.summary;
            let rel = (s.distance_m - t.distance_m) / t.distance_m;
            eprintln!(
                "{} m{}: distance {:.0} m (truth {:.0}, {:+.2} %), odometer {:.0}, gnss {:.0}; duration {:.0} s (truth {:.0}); noise {:.3} %^2",
                spec.log_id,
                s.id.index,
                s.distance_m,
                t.distance_m,
                100.0 * rel,
                s.distance_odometer_m,
                s.distance_gnss_m,
                s.duration_s(),
                t.duration_s,
                s.grade_noise_var_pct2
            );
            assert!(rel.abs() < 0.01, "{}: distance {} vs truth {}", spec.log_id, s.distance_m, t.distance_m);
            assert!((s.distance_odometer_m - t.distance_m).abs() < 15.0, "{}: VDHR has 5 m resolution", spec.log_id);
            assert!((s.distance_gnss_m - t.distance_m).abs() / t.distance_m < 0.03, "{}: GNSS {}", spec.log_id, s.distance_gnss_m);
            // The mission spans at least the truth's driving time.
            assert!(s.start_ns <= t.drive_start_ns + 2_000_000_000 && s.end_ns + 2_000_000_000 >= t.drive_end_ns, "{}", spec.log_id);
            // Every true stop of at least 5 s is found at its time, with the right kind by the
            // documented rule (stops merged into the departure or arrival standstill excepted).
            let inner = |st: &&opcycle::samplegen::StopTruth| {
                st.arrive_ns > t.drive_start_ns + 1_000_000_000 && st.depart_ns + 1_000_000_000 < t.drive_end_ns
            };
            for st in t.stops.iter().filter(inner).filter(|st| (st.depart_ns - st.arrive_ns) as f64 * 1e-9 >= 5.0) {
                let dur = (st.depart_ns - st.arrive_ns) as f64 * 1e-9;
                let want = if dur >= cfg.mission_stop_min_s { EventKind::MissionStop } else { EventKind::RoadStop };
                let found = oc.events.iter().find(|e| e.kind == want && e.start_ns.abs_diff(st.arrive_ns) < 3_000_000_000);
                let Some(e) = found else {
                    panic!("{}: {:?} stop of {dur:.0} s at {} not found as {want:?}: {:?}", spec.log_id, st.cause, st.arrive_ns, oc.events);
                };
                assert!((e.duration_s - dur).abs() <= 3.0, "{e:?} vs {dur}");
                if matches!(st.cause, StopCause::Mission { .. }) {
                    assert_eq!(want, EventKind::MissionStop, "the sample's loading stops are all >= 120 s");
                }
                if e.lat_deg.is_finite() {
                    let d = opcycle::ingest::gnss::haversine_m(e.lat_deg, e.lon_deg, st.lat_deg, st.lon_deg);
                    assert!(d < 30.0, "{}: stop placed {d:.0} m off", spec.log_id);
                }
            }
            // Map events (the sample's signs and lights) are carried into the mission: exactly the ones the
            // generator sent while this mission drove, kind by kind, at their times.
            let map_kinds = [EventKind::StopSign, EventKind::TrafficLight, EventKind::GiveWay, EventKind::SpeedBump];
            let mut got: Vec<(u64, EventKind)> = oc.events.iter().filter(|e| map_kinds.contains(&e.kind)).map(|e| (e.start_ns, e.kind)).collect();
            let mut want: Vec<(u64, EventKind)> = sent.iter().copied().filter(|e| e.0 >= t.drive_start_ns && e.0 <= t.drive_end_ns).collect();
            got.sort_by_key(|e| e.0);
            want.sort_by_key(|e| e.0);
            assert_eq!(got, want, "{} m{}: map events", spec.log_id, s.id.index);
            // One per stop of the cycle (each cycle stop is a sign or a light), plus the speed bumps.
            let n_cycle = t.stops.iter().filter(|st| matches!(st.cause, StopCause::Cycle(_))).count();
            let n_bumps = want.iter().filter(|e| e.1 == EventKind::SpeedBump).count();
            assert_eq!(want.len(), n_cycle + n_bumps, "{}: {} map events for {n_cycle} cycle stops", spec.log_id, want.len());
            // Grade is there wherever the receiver gives altitude.
            let has_alt = !spec.gnss.altitude_missing;
            assert_eq!(oc.grid.get(GridSignal::GradePct).is_some(), has_alt, "{}", spec.log_id);
        }
    }
}

/// REGRESSION test: the committed sample logs are the generator's output when they were last made, byte for
/// byte; it proves the generator did not change, not that it is right (the test above checks the ingested
/// logs against the generator's truth).
#[test]
fn regression_committed_sample_logs_are_what_the_generator_makes() {
    let lib = lib();
    let dir = common::tmpdir("regen");
    for spec in sample_fleet() {
        let rel = std::path::Path::new(&spec.customer).join(&spec.vehicle).join(format!("{}.mcap", spec.log_id));
        let dest = dir.join(&rel);
        opcycle::samplegen::run::write_generated(&spec, &lib, &dest, opcycle::samplegen::run::sample_gnss_encoding(&spec.customer)).unwrap();
        let committed = std::fs::read(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs")).join(&rel)).unwrap();
        assert!(std::fs::read(&dest).unwrap() == committed, "{} differs from `opcycle gen-samples` output: regenerate sample_logs", rel.display());
    }
    let total: u64 = walk_sizes(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs")));
    assert!(total < 20_000_000, "sample_logs is {total} bytes");
}

fn walk_sizes(d: &std::path::Path) -> u64 {
    std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| {
            let p = e.path();
            if p.is_dir() { walk_sizes(&p) } else { e.metadata().unwrap().len() }
        })
        .sum()
}
