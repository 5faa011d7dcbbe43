//! The road simulators of the tests: a synthetic mission from every road sub-model's simulator, with the
//! truths it is drawn from.
#![allow(dead_code)]

use opcycle::models::road::curviness::{CurveRules, Curviness, curves_to_grid, simulate_curves};
use opcycle::models::road::events::{PointEventModel, PoissonIntensity, UniformBounds, simulate_point_events};
use opcycle::models::road::markov::{MarkovChain, runs_to_grid, simulate_chain};
use opcycle::models::road::topography::{simulate_topography, topography_from_hill};
use opcycle::models::road::{Fit, PointEvent, PointEventKind, RoadGrid, Standstill, UsedUnit};
use rand::Rng;

fn bounds(min: f64, max: f64) -> Fit<UniformBounds> {
    Fit::Fitted { params: UniformBounds { min, max, min_unbiased: min, max_unbiased: max }, n_used: 0, unit: UsedUnit::Events }
}

/// Point-event model with intensity `per_km` and optional marks.
pub fn event_model(per_km: f64, t: Option<(f64, f64)>, v: Option<(f64, f64)>) -> PointEventModel {
    PointEventModel {
        intensity: PoissonIntensity {
            intensity_1pm: per_km / 1000.0,
            intensity_per_km: per_km,
            intensity_se_1pm: 0.0,
            exposure_m: 0.0,
            n_events: 0,
            mean_gap_m: None,
        },
        pass: Fit::not_fitted("-"),
        standstill_s: t.map_or(Fit::not_fitted("-"), |(a, b)| bounds(a, b)),
        recommended_speed_mps: v.map_or(Fit::not_fitted("-"), |(a, b)| bounds(a, b)),
    }
}

/// Speed-limit chain used for synthesis: 50 / 70 / 90 km/h.
pub fn speed_chain() -> MarkovChain<f64> {
    let l = [800.0, 1500.0, 3000.0];
    MarkovChain {
        states: vec![50.0 / 3.6, 70.0 / 3.6, 90.0 / 3.6],
        counts: vec![vec![0; 3]; 3],
        probabilities: vec![Some(vec![0.0, 0.6, 0.4]), Some(vec![0.5, 0.0, 0.5]), Some(vec![0.3, 0.7, 0.0])],
        exposure_m: vec![0.0; 3],
        censored_runs: vec![0; 3],
        intensity_1pm: l.iter().map(|x| Some(1.0 / x)).collect(),
        mean_length_m: l.iter().map(|x| Some(*x)).collect(),
    }
}

/// Curviness used for synthesis.
pub fn curviness_truth() -> Curviness {
    Curviness {
        intensity_1pm: 1e-3,
        intensity_per_km: 1.0,
        intensity_se_1pm: 0.0,
        intensity_per_total_km: 0.0,
        r_turn_m: 30.0,
        r_turn_se_m: None,
        mu_c: 150f64.ln(),
        mu_c_se: None,
        sigma_c: 0.5,
        sigma_c_se: None,
        mu_l: 120f64.ln(),
        mu_l_se: None,
        sigma_l: 0.4,
        sigma_l_se: None,
        left_fraction: 0.5,
        straight_length_m: 0.0,
        curve_length_m: 0.0,
        n_curves: 0,
        min_radius_m: 0.0,
        rules: CurveRules::default(),
    }
}

/// A synthetic mission on a grid: owned signals, events and standstills.
pub struct Synthetic {
    pub spacing_m: f64,
    pub speed_limit_mps: Vec<f64>,
    pub grade_pct: Vec<f64>,
    pub curvature_1pm: Vec<f64>,
    pub events: Vec<PointEvent>,
    pub standstills: Vec<Standstill>,
}

impl Synthetic {
    /// The mission as the road estimator reads it (speed limit, grade, curvature).
    pub fn grid(&self) -> RoadGrid<'_> {
        RoadGrid {
            spacing_m: self.spacing_m,
            n_cells: self.grade_pct.len(),
            speed_limit_mps: Some(&self.speed_limit_mps),
            grade_pct: Some(&self.grade_pct),
            curvature_1pm: Some(&self.curvature_1pm),
            ..Default::default()
        }
    }
}

/// Simulate a mission of `length_m` on a `spacing_m` grid from every road simulator.
pub fn synthetic_mission<R: Rng>(length_m: f64, spacing_m: f64, rng: &mut R) -> Synthetic {
    let n = (length_m / spacing_m) as usize;
    let runs = simulate_chain(&speed_chain(), length_m, 1, rng).expect("chain");
    let speed_limit_mps = runs_to_grid(&runs, spacing_m, n, |s| s);
    let topo = topography_from_hill(400.0, 2.5, 0.0, spacing_m);
    let grade_pct = simulate_topography(&topo, n, rng);
    let curves = simulate_curves(&curviness_truth(), length_m, rng).expect("curves");
    let curvature_1pm = curves_to_grid(&curves, spacing_m, n);
    let mut events = Vec::new();
    let kinds = [
        (PointEventKind::StopSign, event_model(0.3, Some((2.0, 15.0)), None)),
        (PointEventKind::GiveWay, event_model(0.5, Some((0.0, 10.0)), Some((2.0, 8.0)))),
        (PointEventKind::TrafficLight, event_model(0.4, Some((0.0, 60.0)), Some((3.0, 14.0)))),
        (PointEventKind::SpeedBump, event_model(0.1, None, Some((2.0, 6.0)))),
    ];
    for (k, m) in kinds {
        events.extend(simulate_point_events(&m, k, length_m, rng));
    }
    events.sort_by(|a, b| a.dist_m.total_cmp(&b.dist_m));
    let standstills = vec![
        Standstill { dist_m: 0.25 * length_m, duration_s: 1800.0, is_mission_stop: true },
        Standstill { dist_m: 0.6 * length_m, duration_s: 2700.0, is_mission_stop: true },
    ];
    Synthetic { spacing_m, speed_limit_mps, grade_pct, curvature_1pm, events, standstills }
}
