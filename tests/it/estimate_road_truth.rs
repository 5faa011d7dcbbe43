//! Known truth through the whole stage: synthetic missions from the sOC simulators are written as mission OC
//! files (the ingest contract), estimated per mission and pooled, and the fitted parameters are compared with
//! the truth. Tolerance: 4 asymptotic standard errors (as in the estimators' own known-truth tests), on
//! 3 seeds; failure probability per check about 6e-5.

use crate::support::road as common;

use opcycle::estimate::road::{EstimateRoadConfig, RoadSocDocument, run};
use opcycle::mcapio::contract::write_mission;
use opcycle::models::road::PointEventKind;
use opcycle::oc::{DistanceGrid, Event, EventKind, GridSignal, MissionId, MissionOc, MissionSummary, TimeSeries};
use rand::SeedableRng;
use rand::rngs::StdRng;

const T0: u64 = 1_700_000_000_000_000_000;

/// A mission OC of `length_m` from the simulators: constant speed 20 m/s (so map events are passed without
/// stopping), mass 40 t then 25 t after a mission stop at 60 %.
fn mission(seed: u64, index: usize, length_m: f64) -> MissionOc {
    let mut rng = StdRng::seed_from_u64(seed);
    let s = common::synthetic_mission(length_m, 10.0, &mut rng);
    let n = s.grade_pct.len();
    let start = T0 + index as u64 * 86_400_000_000_000;
    let t_ns: Vec<u64> = (0..n).map(|k| start + k as u64 * 500_000_000).collect();
    let mass: Vec<f64> = (0..n).map(|k| if (k as f64) < 0.6 * n as f64 { 40_000.0 } else { 25_000.0 }).collect();
    let grid = DistanceGrid {
        spacing_m: 10.0,
        t_ns: t_ns.clone(),
        signals: vec![
            (GridSignal::SpeedMps, vec![20.0; n]),
            (GridSignal::GradePct, s.grade_pct.clone()),
            (GridSignal::CurvatureInvM, s.curvature_1pm.clone()),
            (GridSignal::SpeedLimitMps, s.speed_limit_mps.clone()),
            (GridSignal::MassKg, mass),
        ],
    };
    let at = |d: f64| t_ns[((d / 10.0) as usize).min(n - 1)];
    let mut events: Vec<Event> = s
        .events
        .iter()
        .map(|e| Event {
            kind: match e.kind {
                PointEventKind::StopSign => EventKind::StopSign,
                PointEventKind::GiveWay => EventKind::GiveWay,
                PointEventKind::TrafficLight => EventKind::TrafficLight,
                PointEventKind::SpeedBump => EventKind::SpeedBump,
            },
            start_ns: at(e.dist_m),
            duration_s: 0.0,
            dist_m: e.dist_m,
            lat_deg: f64::NAN,
            lon_deg: f64::NAN,
        })
        .collect();
    // The synthetic mission stops are at 25 % and 60 %; keep the one at 60 % (the cargo change).
    for ss in s.standstills.iter().filter(|x| x.dist_m > 0.5 * length_m) {
        events.push(Event {
            kind: EventKind::MissionStop,
            start_ns: at(ss.dist_m),
            duration_s: ss.duration_s,
            dist_m: ss.dist_m,
            lat_deg: f64::NAN,
            lon_deg: f64::NAN,
        });
    }
    events.sort_by_key(|e| e.start_ns);
    let id = MissionId { customer: "truth".into(), vehicle: "T1".into(), log: format!("seed{seed}"), index: 0 };
    MissionOc {
        summary: MissionSummary {
            id,
            start_ns: start,
            end_ns: t_ns[n - 1],
            distance_m: length_m,
            distance_wheel_m: length_m,
            distance_odometer_m: f64::NAN,
            distance_gnss_m: f64::NAN,
            distance_source: "wheel".into(),
            moving_s: n as f64 * 0.5,
            road_stops: 0,
            mission_stops: 1,
            grade_noise_var_pct2: f64::NAN,
            end_reason: "end_of_log".into(),
            warnings: vec![],
            vin: None,
        },
        grid,
        time: TimeSeries { step_s: 1.0, ..Default::default() },
        events,
        track: vec![],
    }
}

fn check(doc: &RoadSocDocument, tag: &str) {
    let truth_topo = opcycle::models::road::topography::topography_from_hill(400.0, 2.5, 0.0, 10.0);
    let t = doc.road.topography.params().unwrap_or_else(|| panic!("{tag}: {:?}", doc.road.topography));
    let n = doc.road.topography_n();
    let p = truth_topo.phi;
    let se_phi = ((1.0 - p * p) / n).sqrt();
    assert!((t.phi - p).abs() < 4.0 * se_phi, "{tag}: phi {} vs {p}", t.phi);
    let se_v = (2.0 * (1.0 + p * p) / (n * (1.0 - p * p))).sqrt() * 2.5;
    assert!((t.variance_pct2 - 2.5).abs() < 4.0 * se_v, "{tag}: sigma_Y^2 {} se {se_v}", t.variance_pct2);
    // Speed signs: mean lengths 800 / 1500 / 3000 m (relative s.e. 1/sqrt(exits)).
    let c = doc.road.speed_signs.params().unwrap();
    for (i, l) in [800.0, 1500.0, 3000.0].into_iter().enumerate() {
        let exits: u64 = c.counts[i].iter().sum();
        let got = c.mean_length_m[i].unwrap();
        assert!((got - l).abs() < 4.0 * l / (exits as f64).sqrt(), "{tag}: L_m{i} {got} vs {l}");
    }
    // Point events: intensities 0.3 stop signs, 0.4 traffic lights per km; lights passed at 20 m/s without
    // stopping (standstill 0 s, recommended speed 20 m/s by the passing rule).
    for (m, per_km) in [(&doc.road.stop_signs, 0.3), (&doc.road.traffic_lights, 0.4), (&doc.road.give_way, 0.5)] {
        let i = m.params().unwrap_or_else(|| panic!("{tag}: {m:?}")).intensity;
        assert!((i.intensity_per_km - per_km).abs() < 4.0 * i.intensity_se_1pm * 1000.0, "{tag}: {i:?}");
    }
    let tl = doc.road.traffic_lights.params().unwrap();
    // Every light passed: pass probability 1 (the zero of the zero-inflated wait), no stop to fit a wait to.
    let pp = tl.pass.params().unwrap();
    assert_eq!((pp.pass_probability, pp.n_stopped), (1.0, 0));
    assert!(!tl.standstill_s.is_fitted());
    let v = tl.recommended_speed_mps.params().unwrap();
    assert_eq!((v.min, v.max), (20.0, 20.0));
    // Stop signs get no mark from a pass (a real stop would have been logged).
    assert!(!doc.road.stop_signs.params().unwrap().standstill_s.is_fitted());
    // Curviness: 1 curve per km of straight road.
    let cv = doc.road.curviness.params().unwrap();
    let sl = doc.road.traffic_lights.params().unwrap().intensity.intensity_per_km;
    println!(
        "{tag}: L_h {:.0} m (truth 400), sigma_Y^2 {:.3} (2.5), L_m {:.0}/{:.0}/{:.0} m (800/1500/3000), lights {sl:.3}/km (0.4), curves {:.3}/km straight (1.0)",
        t.hill_length_m,
        t.variance_pct2,
        c.mean_length_m[0].unwrap(),
        c.mean_length_m[1].unwrap(),
        c.mean_length_m[2].unwrap(),
        cv.intensity_per_km
    );
    assert!((cv.intensity_1pm - 1e-3).abs() < 4.0 * cv.intensity_se_1pm, "{tag}: {cv:?}");
    // Mission: one stop per mission, cargo 40 t -> 25 t there (and back to 40 t at a pool boundary).
    let cargo = doc.mission.cargo.params().unwrap();
    let drops = cargo.changes.iter().filter(|c| (c.delta_kg + 15_000.0).abs() < 1e-9).count();
    assert_eq!(drops, doc.sources.len(), "{tag}: {:?}", cargo.changes);
    assert_eq!(doc.mission.stops.durations_s, vec![2700.0; doc.sources.len()]);
}

trait TopoN {
    fn topography_n(&self) -> f64;
}
impl TopoN for opcycle::models::road::RoadSoc {
    fn topography_n(&self) -> f64 {
        match &self.topography {
            opcycle::models::road::Fit::Fitted { n_used, .. } => *n_used as f64,
            _ => 0.0,
        }
    }
}

#[test]
fn known_truth_per_mission_and_pooled() {
    let dir = common::temp_dir("estimate_road_truth");
    let mut files = Vec::new();
    for (i, seed) in [11u64, 12, 13].into_iter().enumerate() {
        let p = dir.join(format!("oc/seed{seed}.m0.oc.mcap"));
        write_mission(&p, &mission(seed, i, 150_000.0)).unwrap();
        files.push(p);
    }
    let rep = run(&files, &dir.join("est"), Some("truth-pool"), &EstimateRoadConfig::default()).unwrap();
    assert!(rep.all_ok(), "{rep:?}");
    for f in rep.files.iter().chain(rep.pooled.iter()) {
        let doc: RoadSocDocument = serde_json::from_slice(&std::fs::read(&f.outputs[0]).unwrap()).unwrap();
        check(&doc, &f.input);
    }
    let pooled: RoadSocDocument = serde_json::from_slice(&std::fs::read(&rep.pooled.as_ref().unwrap().outputs[0]).unwrap()).unwrap();
    assert_eq!(pooled.road.topography.params().unwrap().n_segments, 3);
    std::fs::remove_dir_all(&dir).ok();
}
