//! The road part `R_s` of the sOC (thesis eq. 2.14, Table 2.1): every road model fitted from one grid and its
//! event lists, globally and per road type (Fig. 2.2).

use serde::{Deserialize, Serialize};

use super::curviness::{Curve, CurveRules, Curviness, detect_curves, fit_curves};
use super::events::{EventRules, PointEventModel, attach_standstills, fit_point_events, fit_unclassified_stops};
use super::markov::{MarkovChain, fit_chain, fit_code_chain, quantise_speed_limit_mps};
use super::road_type::{RoadTypeClasses, RoadTypeModel, fit_road_type, road_type_cells, road_type_runs, segments_of_class};
use super::roughness::{Roughness, fit_roughness};
use super::topography::{Topography, fit_topography_altitude, fit_topography_segments_with};
use super::topography_interval::IntervalRules;
use super::{Fit, PointEvent, PointEventKind, RoadEstimateError, RoadGrid, Standstill};

/// Configuration and minimum-data rules of the road fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadFitConfig {
    /// Road-type classes (eq. 2.21).
    pub classes: RoadTypeClasses,
    /// Minimum counted state changes for a Markov chain (speed signs, ground type, road type). Default 1.
    pub min_transitions: u64,
    /// Minimum regression pairs for an AR(1) (topography, roughness). Default 50.
    pub min_ar1_samples: usize,
    /// Least graded length of one road type for its own topography, m: below it the per-road-type
    /// topography is `NotFitted` (and synth draws that road type from the global topography). Default
    /// [`DEFAULT_MIN_TOPOGRAPHY_LENGTH_M`].
    #[serde(default = "default_min_topography_length_m")]
    pub min_topography_length_m: f64,
    /// Point-event rules.
    pub events: EventRules,
    /// Curve detection and minimum count.
    pub curves: CurveRules,
    /// Distance between the altitude points the topography's state-space fit uses, m (at least ingest's
    /// `grade_window_m`, so their noise is independent; `topography_kalman`). Default 300.
    #[serde(default = "default_altitude_obs_spacing_m")]
    pub altitude_obs_spacing_m: f64,
    /// Full width of the tricube smoother that made the grid altitude, m: ingest's `grade_window_m`
    /// (default 300); modelled in the observation equation (`topography_kalman`). 0 = raw altitude.
    #[serde(default = "default_altitude_obs_spacing_m")]
    pub altitude_smoothing_window_m: f64,
    /// Simulated 95 % intervals of the grade topographies (`topography_interval`); default on.
    #[serde(default)]
    pub topography_intervals: IntervalRules,
}

/// Default of [`RoadFitConfig::min_topography_length_m`], m (see `docs/estimate-road.md`: a per-road-type
/// topography from less road than this is mostly noise in phi and L_h).
pub const DEFAULT_MIN_TOPOGRAPHY_LENGTH_M: f64 = 5_000.0;

fn default_min_topography_length_m() -> f64 {
    DEFAULT_MIN_TOPOGRAPHY_LENGTH_M
}

fn default_altitude_obs_spacing_m() -> f64 {
    300.0
}

impl Default for RoadFitConfig {
    fn default() -> Self {
        RoadFitConfig {
            classes: RoadTypeClasses::default(),
            min_transitions: 1,
            min_ar1_samples: 50,
            min_topography_length_m: DEFAULT_MIN_TOPOGRAPHY_LENGTH_M,
            events: EventRules::default(),
            curves: CurveRules::default(),
            altitude_obs_spacing_m: default_altitude_obs_spacing_m(),
            altitude_smoothing_window_m: default_altitude_obs_spacing_m(),
            topography_intervals: IntervalRules::default(),
        }
    }
}

/// Secondary road models of one road type (Fig. 2.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadTypeSecondary {
    /// Class index.
    pub class: usize,
    /// Class name.
    pub name: String,
    /// Known length of this road type, m.
    pub length_m: f64,
    /// Speed signs within this road type (transitions between limits of the same type).
    pub speed_signs: Fit<MarkovChain<f64>>,
    /// Stop signs.
    pub stop_signs: Fit<PointEventModel>,
    /// Give way signs.
    pub give_way: Fit<PointEventModel>,
    /// Traffic lights.
    pub traffic_lights: Fit<PointEventModel>,
    /// Speed bumps.
    pub speed_bumps: Fit<PointEventModel>,
    /// Topography.
    pub topography: Fit<Topography>,
    /// Curviness (curves cut at road-type changes).
    pub curviness: Fit<Curviness>,
}

/// The road sOC `R_s`: each model fitted or not (with reason), never defaulted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadSoc {
    /// Grid spacing L_s, m.
    pub spacing_m: f64,
    /// Grid length, m.
    pub length_m: f64,
    /// Primary model: road type (Sect. 2.3.1).
    pub road_type: Fit<RoadTypeModel>,
    /// Speed signs (eq. 2.18-2.20), states in m/s.
    pub speed_signs: Fit<MarkovChain<f64>>,
    /// Ground type (same model as speed signs), states = codes.
    pub ground_type: Fit<MarkovChain<u32>>,
    /// Stop signs (eq. 2.15-2.16).
    pub stop_signs: Fit<PointEventModel>,
    /// Give way signs (eq. 2.15-2.17).
    pub give_way: Fit<PointEventModel>,
    /// Traffic lights (eq. 2.15-2.17).
    pub traffic_lights: Fit<PointEventModel>,
    /// Speed bumps (eq. 2.15, 2.17).
    pub speed_bumps: Fit<PointEventModel>,
    /// Road stops from logged standstills, used only when there are no map events.
    pub unclassified_stops: Fit<PointEventModel>,
    /// Topography (eq. 2.22-2.24).
    pub topography: Fit<Topography>,
    /// Curviness (eq. 2.25-2.26).
    pub curviness: Fit<Curviness>,
    /// Road roughness (Laplace AR(1)).
    pub roughness: Fit<Roughness>,
    /// Secondary models per road type (empty when the road type is unknown).
    pub per_road_type: Vec<RoadTypeSecondary>,
}

fn absent<T>(what: &str) -> Fit<T> {
    Fit::not_fitted(format!("no {what} signal on the grid"))
}

fn events_model(
    events: &[PointEvent],
    kind: PointEventKind,
    exposure_m: f64,
    rules: &EventRules,
    have_map: bool,
) -> Result<Fit<PointEventModel>, RoadEstimateError> {
    if !have_map {
        return Ok(Fit::not_fitted("no map events in the data (see unclassified_stops)"));
    }
    fit_point_events(events, kind, exposure_m, rules)
}

/// Fit every road model. `events` are map point events, `standstills` the logged standstills (mission stops
/// are skipped). Events off the grid (`dist_m` outside `[0, length)`) are ignored; the exposure of the point
/// processes is the grid length (map coverage assumed along the whole mission).
pub fn fit_road_soc(
    grid: &RoadGrid<'_>,
    events: &[PointEvent],
    standstills: &[Standstill],
    cfg: &RoadFitConfig,
) -> Result<RoadSoc, RoadEstimateError> {
    fit_road(grid, events, standstills, cfg).map(|f| f.soc)
}

/// The road sOC and what the fit found on the way, for the views that show it (detected once).
#[derive(Clone, Debug, PartialEq)]
pub struct RoadFit {
    /// The fitted models.
    pub soc: RoadSoc,
    /// The curves detected on the whole curvature signal (the global curviness fit's data; empty without
    /// curvature).
    pub curves: Vec<Curve>,
}

/// [`fit_road_soc`], also returning the detected curves.
pub fn fit_road(grid: &RoadGrid<'_>, events: &[PointEvent], standstills: &[Standstill], cfg: &RoadFitConfig) -> Result<RoadFit, RoadEstimateError> {
    grid.validate()?;
    let ls = grid.spacing_m;
    let length_m = grid.length_m();
    let on_grid: Vec<PointEvent> = events.iter().copied().filter(|e| grid.cell_of(e.dist_m).is_some()).collect();
    let have_map = !on_grid.is_empty();
    let ev = attach_standstills(&on_grid, standstills, cfg.events.match_radius_m);
    let r = &cfg.events;
    let unclassified_stops = if have_map {
        Fit::not_fitted("map events present: standstills are attached to them")
    } else {
        fit_unclassified_stops(standstills, length_m, r)?
    };
    // Topography from the altitude where the grid has one (GNSS: noisy), else from the grade (noise-free).
    let topography = match (grid.altitude_m, grid.grade_pct) {
        (Some(h), g) => {
            fit_topography_altitude(&[h], g.as_slice(), ls, cfg.altitude_obs_spacing_m, cfg.altitude_smoothing_window_m, cfg.min_ar1_samples)?
        }
        (None, Some(g)) => fit_topography_segments_with(&[g], ls, cfg.min_ar1_samples, &cfg.topography_intervals)?,
        (None, None) => absent("grade_pct"),
    };
    let mut curves = Vec::new();
    let curviness = match grid.curvature_1pm {
        Some(c) => {
            curves = detect_curves(c, ls, &cfg.curves)?;
            let known = c.iter().filter(|v| v.is_finite()).count() as f64 * ls;
            fit_curves(&curves, known, &cfg.curves)
        }
        None => absent("curvature_1pm"),
    };
    let mut soc = RoadSoc {
        spacing_m: ls,
        length_m,
        road_type: fit_road_type(grid, &cfg.classes, cfg.min_transitions)?,
        speed_signs: match grid.speed_limit_mps {
            Some(v) => super::markov::fit_speed_signs(v, ls, cfg.min_transitions),
            None => absent("speed_limit_mps"),
        },
        ground_type: match grid.ground_type_code {
            Some(v) => fit_code_chain(v, ls, cfg.min_transitions),
            None => absent("ground_type_code"),
        },
        stop_signs: events_model(&ev, PointEventKind::StopSign, length_m, r, have_map)?,
        give_way: events_model(&ev, PointEventKind::GiveWay, length_m, r, have_map)?,
        traffic_lights: events_model(&ev, PointEventKind::TrafficLight, length_m, r, have_map)?,
        speed_bumps: events_model(&ev, PointEventKind::SpeedBump, length_m, r, have_map)?,
        unclassified_stops,
        topography,
        curviness,
        roughness: match grid.roughness {
            Some(x) => fit_roughness(x, ls, cfg.min_ar1_samples)?,
            None => absent("roughness"),
        },
        per_road_type: Vec::new(),
    };
    if let Some((cells, _)) = road_type_cells(grid, &cfg.classes)? {
        soc.per_road_type = per_road_type(grid, &cells, &ev, have_map, cfg)?;
    }
    Ok(RoadFit { soc, curves })
}

fn per_road_type(
    grid: &RoadGrid<'_>,
    cells: &[Option<usize>],
    ev: &[PointEvent],
    have_map: bool,
    cfg: &RoadFitConfig,
) -> Result<Vec<RoadTypeSecondary>, RoadEstimateError> {
    let ls = grid.spacing_m;
    let runs = road_type_runs(cells);
    let mut out = Vec::new();
    for (class, name) in cfg.classes.names.iter().enumerate() {
        let n_cells = cells.iter().filter(|c| **c == Some(class)).count();
        if n_cells == 0 {
            continue;
        }
        let length_m = n_cells as f64 * ls;
        let in_class: Vec<PointEvent> = ev.iter().copied().filter(|e| grid.cell_of(e.dist_m).and_then(|k| cells[k]) == Some(class)).collect();
        let r = &cfg.events;
        let speed_signs = match grid.speed_limit_mps {
            Some(v) => {
                let masked: Vec<Option<f64>> =
                    v.iter().zip(cells).map(|(&x, c)| (x.is_finite() && *c == Some(class)).then(|| quantise_speed_limit_mps(x))).collect();
                fit_chain(&masked, ls, cfg.min_transitions)
            }
            None => absent("speed_limit_mps"),
        };
        let graded_m =
            grid.grade_pct.map_or(length_m, |g| g.iter().zip(cells).filter(|(x, c)| x.is_finite() && **c == Some(class)).count() as f64 * ls);
        let topography = match (grid.altitude_m, grid.grade_pct) {
            _ if graded_m < cfg.min_topography_length_m => Fit::not_fitted(format!(
                "{:.1} km of graded {name} road, below min_topography_length_m ({:.1} km): the global topography applies",
                graded_m / 1000.0,
                cfg.min_topography_length_m / 1000.0
            )),
            (Some(h), g) => fit_topography_altitude(
                &segments_of_class(h, &runs, class),
                &g.map(|g| segments_of_class(g, &runs, class)).unwrap_or_default(),
                ls,
                cfg.altitude_obs_spacing_m,
                cfg.altitude_smoothing_window_m,
                cfg.min_ar1_samples,
            )?,
            (None, Some(g)) => fit_topography_segments_with(&segments_of_class(g, &runs, class), ls, cfg.min_ar1_samples, &cfg.topography_intervals)?,
            (None, None) => absent("grade_pct"),
        };
        let curviness = match grid.curvature_1pm {
            Some(c) => {
                let mut curves = Vec::new();
                let mut known = 0.0;
                for seg in segments_of_class(c, &runs, class) {
                    curves.extend(detect_curves(seg, ls, &cfg.curves)?);
                    known += seg.iter().filter(|v| v.is_finite()).count() as f64 * ls;
                }
                fit_curves(&curves, known, &cfg.curves)
            }
            None => absent("curvature_1pm"),
        };
        out.push(RoadTypeSecondary {
            class,
            name: name.clone(),
            length_m,
            speed_signs,
            stop_signs: events_model(&in_class, PointEventKind::StopSign, length_m, r, have_map)?,
            give_way: events_model(&in_class, PointEventKind::GiveWay, length_m, r, have_map)?,
            traffic_lights: events_model(&in_class, PointEventKind::TrafficLight, length_m, r, have_map)?,
            speed_bumps: events_model(&in_class, PointEventKind::SpeedBump, length_m, r, have_map)?,
            topography,
            curviness,
        });
    }
    Ok(out)
}
