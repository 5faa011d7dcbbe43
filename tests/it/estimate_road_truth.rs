//! Known truth through the whole stage: synthetic missions from the sOC simulators are written as mission OC
//! files (the ingest contract), estimated per mission and pooled, and the fitted parameters are compared with
//! the truth. Tolerance: 3 standard errors as the estimators report them, on 3 seeds; the reported standard
//! errors are checked against their formulas here and against the spread of the estimates over 40 seeds
//! (`standard_errors_match_the_spread`), so an inflated standard error cannot widen the bounds.

use crate::support::road as common;

use opcycle::estimate::road::{EstimateRoadConfig, RoadSocDocument, run};
use opcycle::mcapio::contract::write_mission;
use opcycle::models::road::{Fit, PointEventKind};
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

/// `got` within 3 standard errors of `truth` (0.27 % a check for a correct estimator; 3 missions of 500 km,
/// so on sigma_Y^2 3 se is 17 % per mission and 10 % on the pool, on the run lengths 26-30 % and 15-17 %). The standard errors are the estimators' own, each checked
/// against its formula here and against the spread over 40 seeds in `standard_errors_match_the_spread`.
fn within_3se(tag: &str, what: &str, got: f64, truth: f64, se: f64) {
    let z = (got - truth) / se;
    assert!(se > 0.0 && z.abs() < 3.0, "{tag}: {what} {got} vs truth {truth}: {z:.2} se (se {se})");
}

/// The speed-sign chain's mean run lengths (800 / 1500 / 3000 m): exponential runs, so the mean length of
/// the `exits` completed runs of a state has se L / sqrt(exits).
fn run_length_se(l: f64, exits: u64) -> f64 {
    l / (exits as f64).sqrt()
}

fn check(doc: &RoadSocDocument, tag: &str) {
    let truth_topo = opcycle::models::road::topography::topography_from_hill(400.0, 2.5, 0.0, 10.0);
    let t = doc.road.topography.params().unwrap_or_else(|| panic!("{tag}: {:?}", doc.road.topography));
    let n = doc.road.topography_n();
    // The reported standard errors are the documented asymptotic formulas at the estimate (not inflated).
    let p = t.phi;
    assert!((t.phi_se - ((1.0 - p * p) / n).sqrt()).abs() < 1e-12, "{tag}: phi se {}", t.phi_se);
    let se_v = (2.0 * (1.0 + p * p) / (n * (1.0 - p * p))).sqrt() * t.variance_pct2;
    assert!((t.variance_se_pct2 - se_v).abs() < 1e-12 * se_v, "{tag}: sigma_Y^2 se {} vs {se_v}", t.variance_se_pct2);
    within_3se(tag, "phi", t.phi, truth_topo.phi, t.phi_se);
    within_3se(tag, "sigma_Y^2", t.variance_pct2, 2.5, t.variance_se_pct2);
    within_3se(tag, "L_h", t.hill_length_m, 400.0, t.hill_length_se_m);
    // Speed signs: mean lengths 800 / 1500 / 3000 m.
    let c = doc.road.speed_signs.params().unwrap();
    for (i, l) in [800.0, 1500.0, 3000.0].into_iter().enumerate() {
        let exits: u64 = c.counts[i].iter().sum();
        within_3se(tag, &format!("L_m[{i}] ({exits} runs)"), c.mean_length_m[i].unwrap(), l, run_length_se(l, exits));
    }
    // Point events: intensities 0.3 stop signs, 0.5 give-way signs, 0.4 traffic lights per km (Poisson: se
    // sqrt(n) / exposure); lights passed at 20 m/s without stopping (standstill 0 s, recommended speed
    // 20 m/s by the passing rule).
    for (name, m, per_km) in
        [("stop signs", &doc.road.stop_signs, 0.3), ("lights", &doc.road.traffic_lights, 0.4), ("give way", &doc.road.give_way, 0.5)]
    {
        let i = m.params().unwrap_or_else(|| panic!("{tag}: {m:?}")).intensity;
        let se = (i.n_events as f64).sqrt() / i.exposure_m;
        assert!((i.intensity_se_1pm - se).abs() < 1e-12 * se, "{tag}: {name} se {} vs {se}", i.intensity_se_1pm);
        within_3se(tag, name, i.intensity_1pm, per_km / 1000.0, i.intensity_se_1pm);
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
        "{tag}: phi {:.5} (truth {:.5}, se {:.5}), L_h {:.0} m (400, se {:.0}), sigma_Y^2 {:.3} (2.5, se {:.3}), L_m {:.0}/{:.0}/{:.0} m (800/1500/3000), \
         lights {sl:.3}/km (0.4), curves {:.3}/km straight (1.0, se {:.3})",
        t.phi,
        truth_topo.phi,
        t.phi_se,
        t.hill_length_m,
        t.hill_length_se_m,
        t.variance_pct2,
        t.variance_se_pct2,
        c.mean_length_m[0].unwrap(),
        c.mean_length_m[1].unwrap(),
        c.mean_length_m[2].unwrap(),
        cv.intensity_per_km,
        cv.intensity_se_1pm * 1000.0
    );
    let se = (cv.n_curves as f64).sqrt() / cv.straight_length_m;
    assert!((cv.intensity_se_1pm - se).abs() < 1e-12 * se, "{tag}: curve intensity se {} vs {se}", cv.intensity_se_1pm);
    within_3se(tag, "curve intensity", cv.intensity_1pm, 1e-3, cv.intensity_se_1pm);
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
            Fit::Fitted { n_used, .. } => *n_used as f64,
            _ => 0.0,
        }
    }
}

#[test]
fn known_truth_per_mission_and_pooled() {
    let dir = crate::support::tmpdir("estimate_road_truth");
    let mut files = Vec::new();
    for (i, seed) in [11u64, 12, 13].into_iter().enumerate() {
        let p = dir.join(format!("oc/seed{seed}.m0.oc.mcap"));
        write_mission(&p, &mission(seed, i, 500_000.0)).unwrap();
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

/// Spread over seeds: 40 synthetic missions of 200 km through the road estimator (`fit_road_soc`, the core
/// the stage runs per mission). For every estimate with a standard error, the spread (sd) of the 40
/// estimates agrees with the mean reported (or formula) se within 3 standard errors of a sample sd,
/// 3 / sqrt(2 (R - 1)) = 34 % (an se inflated 2x gives a ratio of 0.5 and fails), and the mean of the 40
/// estimates is the truth within 3 sd / sqrt(R) (= 0.47 se) plus the estimator's known O(1/n) bias: for
/// the AR(1) OLS phi, -(1 + 3 phi) / n (Marriott and Pope 1954), and for sigma_Y^2 = sigma_e^2 / (1 - phi^2)
/// that bias carried through, with the second-order term of 1 / (1 - phi^2): relative
/// (1 + 3 phi^2 - 2 phi (1 + 3 phi)) / (n (1 - phi^2)) (-0.8 % at phi 0.988, n 20000).
#[test]
fn standard_errors_match_the_spread() {
    use opcycle::models::road::{RoadFitConfig, fit_road_soc};
    let (reps, length_m) = (40usize, 200_000.0);
    let truth_topo = opcycle::models::road::topography::topography_from_hill(400.0, 2.5, 0.0, 10.0);
    let phi = truth_topo.phi;
    // Per quantity: (estimates, standard errors); the truth and the known bias are below.
    let mut est: std::collections::BTreeMap<&str, (Vec<f64>, Vec<f64>)> = Default::default();
    let mut n_topo = 0.0;
    for seed in 0..reps as u64 {
        let mut rng = StdRng::seed_from_u64(1000 + seed);
        let s = common::synthetic_mission(length_m, 10.0, &mut rng);
        let soc = fit_road_soc(&s.grid(), &s.events, &s.standstills, &RoadFitConfig::default()).unwrap();
        let mut push = |k: &'static str, v: f64, se: f64| {
            let e = est.entry(k).or_default();
            e.0.push(v);
            e.1.push(se);
        };
        let Fit::Fitted { params: t, n_used, .. } = &soc.topography else { panic!("seed {seed}: {:?}", soc.topography) };
        n_topo = *n_used as f64;
        push("phi", t.phi, t.phi_se);
        push("sigma_Y^2", t.variance_pct2, t.variance_se_pct2);
        let c = soc.speed_signs.params().unwrap();
        for (i, (k, l)) in [("L_m[0]", 800.0), ("L_m[1]", 1500.0), ("L_m[2]", 3000.0)].into_iter().enumerate() {
            push(k, c.mean_length_m[i].unwrap(), run_length_se(l, c.counts[i].iter().sum()));
        }
        for (k, m) in [("stop signs", &soc.stop_signs), ("give way", &soc.give_way), ("lights", &soc.traffic_lights)] {
            let i = m.params().unwrap().intensity;
            push(k, i.intensity_1pm, i.intensity_se_1pm);
        }
        let cv = soc.curviness.params().unwrap();
        push("curves", cv.intensity_1pm, cv.intensity_se_1pm);
    }
    let var_bias = (1.0 + 3.0 * phi * phi - 2.0 * phi * (1.0 + 3.0 * phi)) / (n_topo * (1.0 - phi * phi));
    let truth = |k: &str| match k {
        "phi" => phi - (1.0 + 3.0 * phi) / n_topo,
        "sigma_Y^2" => 2.5 * (1.0 + var_bias),
        "L_m[0]" => 800.0,
        "L_m[1]" => 1500.0,
        "L_m[2]" => 3000.0,
        "stop signs" => 0.3e-3,
        "give way" => 0.5e-3,
        "lights" => 0.4e-3,
        "curves" => 1e-3,
        _ => unreachable!("{k}"),
    };
    let r = reps as f64;
    for (k, (v, se)) in &est {
        let mean = v.iter().sum::<f64>() / r;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (r - 1.0)).sqrt();
        let se_mean = se.iter().sum::<f64>() / r;
        let want = truth(k);
        println!("{k}: mean {mean:.6} (truth with bias {want:.6}), spread {sd:.6}, mean se {se_mean:.6}, ratio {:.3}", sd / se_mean);
        assert!((sd / se_mean - 1.0).abs() < 3.0 / (2.0 * (r - 1.0)).sqrt(), "{k}: spread {sd} vs se {se_mean}");
        assert!((mean - want).abs() < 3.0 * sd / r.sqrt(), "{k}: mean {mean} vs {want} (sd {sd}, {:.2} sd/sqrt(R))", (mean - want) / (sd / r.sqrt()));
    }
}
