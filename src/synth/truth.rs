//! A hand-made known-truth road and mission sOC (10 m grid, three road types with their own speed signs,
//! topography and urban traffic lights; global curviness, stop signs and speed bumps; mission stops and a
//! cargo profile), for the round-trip tests and `examples/bench_synth.rs`. Values are plausible for a
//! regional-delivery truck, not fitted to any data.

use crate::models::mission::{CargoChange, CargoLeg, CargoProfile, LogNormalParams, MissionSoc, MissionStops};
use crate::models::road::curviness::{CurveRules, Curviness};
use crate::models::road::events::{PassProbability, PointEventModel, PoissonIntensity, UniformBounds};
use crate::models::road::markov::MarkovChain;
use crate::models::road::road_type::{RoadTypeClasses, RoadTypeModel, RoadTypeSource};
use crate::models::road::roughness::Roughness;
use crate::models::road::topography::topography_from_hill;
use crate::models::road::{Fit, RoadSoc, RoadTypeSecondary, UsedUnit};

fn fitted<T>(params: T) -> Fit<T> {
    Fit::Fitted { params, n_used: 0, unit: UsedUnit::Samples }
}

fn chain<S: Copy>(states: Vec<S>, p: Vec<Vec<f64>>, mean_m: Vec<f64>) -> MarkovChain<S> {
    let n = states.len();
    MarkovChain {
        states,
        counts: vec![vec![0; n]; n],
        probabilities: p.into_iter().map(Some).collect(),
        exposure_m: mean_m.clone(),
        censored_runs: vec![0; n],
        intensity_1pm: mean_m.iter().map(|l| Some(1.0 / l)).collect(),
        mean_length_m: mean_m.iter().map(|l| Some(*l)).collect(),
    }
}

/// A point-event model of `per_km` events per km; `pass`: probability of passing without stopping (the
/// zero of a zero-inflated standstill mark), `t` and `v` uniform bounds of the standstill and passing speed.
fn poisson(per_km: f64, pass: Option<f64>, t: Option<(f64, f64)>, v: Option<(f64, f64)>) -> PointEventModel {
    let b = |x: Option<(f64, f64)>| match x {
        Some((a, b)) => fitted(UniformBounds { min: a, max: b, min_unbiased: a, max_unbiased: b }),
        None => Fit::not_fitted("truth: no mark"),
    };
    PointEventModel {
        intensity: PoissonIntensity {
            intensity_1pm: per_km / 1000.0,
            intensity_per_km: per_km,
            intensity_se_1pm: 0.0,
            exposure_m: 0.0,
            n_events: 0,
            mean_gap_m: None,
        },
        pass: match pass {
            Some(p) => fitted(PassProbability { pass_probability: p, pass_probability_se: 0.0, n_passed: 0, n_stopped: 0 }),
            None => Fit::not_fitted("truth: always stops or never"),
        },
        standstill_s: b(t),
        recommended_speed_mps: b(v),
    }
}

const KMH: f64 = 1.0 / 3.6;

fn q(kmh: f64) -> f64 {
    crate::models::road::markov::quantise_speed_limit_mps(kmh * KMH)
}

/// Truth curviness: straights Exp(mean 1 km), L ~ LN(ln 150, 0.4), R = 20 + LN(ln 200, 0.4), 55 % left.
pub fn curviness_truth() -> Curviness {
    Curviness {
        intensity_1pm: 1e-3,
        intensity_per_km: 1.0,
        intensity_se_1pm: 0.0,
        intensity_per_total_km: 0.0,
        r_turn_m: 20.0,
        r_turn_se_m: None,
        mu_c: 200f64.ln(),
        mu_c_se: None,
        sigma_c: 0.4,
        sigma_c_se: None,
        mu_l: 150f64.ln(),
        mu_l_se: None,
        sigma_l: 0.4,
        sigma_l_se: None,
        left_fraction: 0.55,
        straight_length_m: 0.0,
        curve_length_m: 0.0,
        n_curves: 0,
        min_radius_m: 0.0,
        rules: CurveRules::default(),
    }
}

fn secondary(class: usize, name: &str, speed: Fit<MarkovChain<f64>>, hill_m: f64, var: f64) -> RoadTypeSecondary {
    RoadTypeSecondary {
        class,
        name: name.into(),
        length_m: 0.0,
        speed_signs: speed,
        stop_signs: Fit::not_fitted("truth"),
        give_way: Fit::not_fitted("truth"),
        traffic_lights: if class == 0 {
            fitted(poisson(1.0, Some(0.4), Some((5.0, 40.0)), Some((4.0, 12.0))))
        } else {
            Fit::not_fitted("truth: none")
        },
        speed_bumps: Fit::not_fitted("truth"),
        topography: fitted(topography_from_hill(hill_m, var, 0.0, 10.0)),
        curviness: Fit::not_fitted("truth: global"),
    }
}

/// A known-truth road and mission sOC on a 10 m grid.
pub fn truth() -> (RoadSoc, MissionSoc) {
    let rt_chain = chain(vec![0usize, 1, 2], vec![vec![0.0, 0.7, 0.3], vec![0.5, 0.0, 0.5], vec![0.2, 0.8, 0.0]], vec![3000.0, 6000.0, 12000.0]);
    let road = RoadSoc {
        spacing_m: 10.0,
        length_m: 200_000.0,
        road_type: fitted(RoadTypeModel {
            classes: RoadTypeClasses::default(),
            source: RoadTypeSource::SpeedLimit,
            length_m: vec![1.0, 2.0, 4.0],
            chain: rt_chain,
        }),
        speed_signs: fitted(chain(
            vec![q(30.0), q(50.0), q(70.0), q(80.0), q(90.0)],
            vec![vec![0.0, 1.0, 0.0, 0.0, 0.0]; 5]
                .into_iter()
                .enumerate()
                .map(|(i, _)| {
                    let mut r = vec![0.25; 5];
                    r[i] = 0.0;
                    r
                })
                .collect(),
            vec![1000.0; 5],
        )),
        ground_type: fitted(chain(vec![1u32, 4], vec![vec![0.0, 1.0], vec![1.0, 0.0]], vec![8000.0, 2000.0])),
        stop_signs: fitted(poisson(0.2, None, Some((2.0, 10.0)), None)),
        give_way: Fit::not_fitted("truth: absent"),
        traffic_lights: Fit::not_fitted("truth: urban only"),
        speed_bumps: fitted(poisson(0.2, None, None, Some((3.0, 8.0)))),
        unclassified_stops: Fit::not_fitted("truth: map events"),
        topography: fitted(topography_from_hill(600.0, 3.0, 0.0, 10.0)),
        curviness: fitted(curviness_truth()),
        roughness: fitted(Roughness { spacing_m: 10.0, c: 0.4, phi: 0.8, laplace_scale: 0.5, sigma2_e: 0.5, mean: 2.0, variance: 0.5 / 0.36 }),
        per_road_type: vec![
            secondary(0, "urban", fitted(chain(vec![q(30.0), q(50.0)], vec![vec![0.0, 1.0], vec![1.0, 0.0]], vec![500.0, 1500.0])), 300.0, 6.0),
            secondary(1, "rural", fitted(chain(vec![q(70.0), q(80.0)], vec![vec![0.0, 1.0], vec![1.0, 0.0]], vec![2000.0, 3000.0])), 500.0, 3.0),
            secondary(2, "motorway", Fit::not_fitted("truth: one limit"), 1500.0, 1.5),
        ],
    };
    let bounds = fitted(UniformBounds { min: 0.0, max: 0.0, min_unbiased: 0.0, max_unbiased: 0.0 });
    let leg = |a: f64, b: f64, m: f64| CargoLeg { start_m: a, end_m: b, mass_kg: Some(m), payload_kg: None, mad_kg: None, n_samples: 10 };
    let mission = MissionSoc {
        length_m: 200_000.0,
        n_missions: 1,
        stops: MissionStops {
            locations_m: vec![],
            durations_s: vec![],
            intensity: fitted(PoissonIntensity {
                intensity_1pm: 0.05e-3,
                intensity_per_km: 0.05,
                intensity_se_1pm: 0.0,
                exposure_m: 0.0,
                n_events: 0,
                mean_gap_m: None,
            }),
            duration_lognormal: fitted(LogNormalParams { mu: 1200f64.ln(), sigma: 0.5 }),
            duration_bounds: bounds,
        },
        cargo: fitted(CargoProfile {
            legs: vec![leg(0.0, 1.0, 20_000.0), leg(1.0, 2.0, 30_000.0), leg(2.0, 3.0, 30_000.0), leg(3.0, 4.0, 40_000.0)],
            changes: vec![CargoChange { dist_m: 1.0, delta_kg: 10_000.0 }, CargoChange { dist_m: 3.0, delta_kg: 10_000.0 }],
        }),
        pto: Fit::not_fitted("truth: not logged"),
        curb_mass_kg: None,
    };
    (road, mission)
}

/// Settings for drawing `distance_m` of known-truth dOCs (seed `seed`, log name `log`): a fixed start
/// (2024-01-01, 57.7 N 12.0 E, heading north, 100 m), 80 km/h default speed, no weather or traffic.
/// Shared by the synth tests and the bootstrap tests, which sample [`truth`].
pub fn truth_settings(seed: u64, distance_m: f64, log: &str) -> crate::synth::core::SynthSettings {
    crate::synth::core::SynthSettings {
        seed,
        distance_m: Some(distance_m),
        days: None,
        start_s: 1_704_096_000,
        origin: crate::synth::route::RouteOrigin { lat_deg: 57.7, lon_deg: 12.0, heading_deg: 0.0 },
        start_altitude_m: 100.0,
        default_speed_kmh: 80.0,
        weather: crate::synth::weather::WeatherSettings::default(),
        track_every: 10,
        traffic_road_types: Default::default(),
        customer: "c".into(),
        vehicle: "v".into(),
        log: log.into(),
    }
}
