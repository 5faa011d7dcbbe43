//! The sOC document written as JSON (read and edited by people) and summarised in the MCAP: which models
//! were fitted from how much data, which were not and why, the grid spacing, the sources and the config.

use serde::{Deserialize, Serialize};

use super::config::EstimateRoadConfig;
use super::inputs::{RoadInputs, SourceMission};
use crate::models::mission::{MissionInput, MissionSoc, MissionStops, fit_mission_soc};
use crate::models::road::curviness::Curve;
use crate::models::road::events::PointEventModel;
use crate::models::road::{Fit, RoadEstimateError, RoadSoc, RoadTypeSecondary, UsedUnit, fit_road};

/// Format tag of the document.
/// `/2`: zero-inflated waits at give way signs and traffic lights (`pass`), truncated curve laws (their
/// standard errors), topography per road type pooled below `min_topography_length_m`.
pub const FORMAT: &str = "opcycle.soc.road/2";

/// Coverage of one grid signal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignalCoverage {
    /// Signal name (with unit).
    pub signal: String,
    /// Cells with a value.
    pub known_cells: usize,
    /// NaN (missing) cells, including pool separators.
    pub missing_cells: usize,
}

/// The distance grid the road models were fitted on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridInfo {
    /// Grid spacing L_s, m: phi of the topography and roughness AR(1) refers to it (the topography keeps L_h
    /// and sigma_Y^2 on another spacing, `models::road::topography::phi_at_spacing`).
    pub spacing_m: f64,
    /// Number of cells (pooled: the missions' cells plus one NaN separator between missions).
    pub n_cells: usize,
    /// Grid length, m.
    pub length_m: f64,
    /// Signals present and their coverage; signals not listed are absent from every source.
    pub signals: Vec<SignalCoverage>,
}

/// One line of the fitted / not-fitted overview.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelStatus {
    /// Path of the model in the document, e.g. `road.topography`, `road.per_road_type.urban.curviness`.
    pub model: String,
    /// True when fitted.
    pub fitted: bool,
    /// Data the fit rests on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_used: Option<u64>,
    /// What `n_used` counts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<UsedUnit>,
    /// Why not fitted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// The road and mission sOC of one mission or of a pool of missions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadSocDocument {
    /// Always [`FORMAT`].
    pub format: String,
    /// Mission stem, or the pool name.
    pub name: String,
    /// True for a pooled fit.
    pub pooled: bool,
    /// The missions fitted.
    pub sources: Vec<SourceMission>,
    /// The grid.
    pub grid: GridInfo,
    /// What the input conversion changed or dropped.
    pub notes: Vec<String>,
    /// Overview of every sub-model, derived from `road` and `mission` when written (informative: editing it
    /// changes nothing).
    pub models: Vec<ModelStatus>,
    /// The road sOC `R_s` (thesis Table 2.1).
    pub road: RoadSoc,
    /// The mission sOC `M_s`.
    pub mission: MissionSoc,
    /// The `[estimate.road]` settings used.
    pub config: EstimateRoadConfig,
}

/// Fits road and mission models for `inp` and assembles the document.
pub fn fit_document(inp: &RoadInputs, pooled: bool, cfg: &EstimateRoadConfig) -> Result<RoadSocDocument, RoadEstimateError> {
    fit_document_and_curves(inp, pooled, cfg).map(|(doc, _)| doc)
}

/// [`fit_document`], also returning the curves the fit detected (for the MCAP view: detected once).
pub fn fit_document_and_curves(inp: &RoadInputs, pooled: bool, cfg: &EstimateRoadConfig) -> Result<(RoadSocDocument, Vec<Curve>), RoadEstimateError> {
    let fit = fit_road(&inp.grid(), &inp.events, &inp.standstills, &cfg.road_fit())?;
    let road = fit.soc;
    let parts: Vec<MissionInput<'_>> =
        inp.parts.iter().map(|p| MissionInput { length_m: p.length_m, standstills: &p.standstills, mass: &p.mass, pto: None }).collect();
    let mission = fit_mission_soc(&parts, cfg.mission.curb_mass_kg, &cfg.mission_rules())?;
    let signals = inp
        .signals()
        .into_iter()
        .map(|(name, v)| {
            let known = v.iter().filter(|x| x.is_finite()).count();
            SignalCoverage { signal: name.to_string(), known_cells: known, missing_cells: v.len() - known }
        })
        .collect();
    let mut doc = RoadSocDocument {
        format: FORMAT.to_string(),
        name: inp.name.clone(),
        pooled,
        sources: inp.sources.clone(),
        grid: GridInfo { spacing_m: inp.spacing_m, n_cells: inp.n_cells(), length_m: inp.n_cells() as f64 * inp.spacing_m, signals },
        notes: inp.notes.clone(),
        models: Vec::new(),
        road,
        mission,
        config: cfg.clone(),
    };
    doc.models = model_statuses(&doc);
    Ok((doc, fit.curves))
}

/// Every `Fit` in the road and mission parts, in document order (the struct fields' order, as the JSON
/// shows them), nested fits (a point-event model's marks) after their parent. A typed walk: a new sub-model
/// is listed by adding it here, and the compiler names every field of the structs matched exhaustively.
pub fn model_statuses(doc: &RoadSocDocument) -> Vec<ModelStatus> {
    let mut w = Walk(Vec::new());
    let RoadSoc {
        spacing_m: _,
        length_m: _,
        road_type,
        speed_signs,
        ground_type,
        stop_signs,
        give_way,
        traffic_lights,
        speed_bumps,
        unclassified_stops,
        topography,
        curviness,
        roughness,
        per_road_type,
    } = &doc.road;
    w.fit("road.road_type", road_type);
    w.fit("road.speed_signs", speed_signs);
    w.fit("road.ground_type", ground_type);
    w.events("road.stop_signs", stop_signs);
    w.events("road.give_way", give_way);
    w.events("road.traffic_lights", traffic_lights);
    w.events("road.speed_bumps", speed_bumps);
    w.events("road.unclassified_stops", unclassified_stops);
    w.fit("road.topography", topography);
    w.fit("road.curviness", curviness);
    w.fit("road.roughness", roughness);
    for rt in per_road_type {
        let RoadTypeSecondary { class: _, name, length_m: _, speed_signs, stop_signs, give_way, traffic_lights, speed_bumps, topography, curviness } =
            rt;
        let p = format!("road.per_road_type.{name}");
        w.fit(&format!("{p}.speed_signs"), speed_signs);
        w.events(&format!("{p}.stop_signs"), stop_signs);
        w.events(&format!("{p}.give_way"), give_way);
        w.events(&format!("{p}.traffic_lights"), traffic_lights);
        w.events(&format!("{p}.speed_bumps"), speed_bumps);
        w.fit(&format!("{p}.topography"), topography);
        w.fit(&format!("{p}.curviness"), curviness);
    }
    let MissionSoc { length_m: _, n_missions: _, stops, cargo, pto, curb_mass_kg: _ } = &doc.mission;
    let MissionStops { locations_m: _, durations_s: _, intensity, duration_lognormal, duration_bounds } = stops;
    w.fit("mission.stops.intensity", intensity);
    w.fit("mission.stops.duration_lognormal", duration_lognormal);
    w.fit("mission.stops.duration_bounds", duration_bounds);
    w.fit("mission.cargo", cargo);
    w.fit("mission.pto", pto);
    w.0
}

struct Walk(Vec<ModelStatus>);

impl Walk {
    fn fit<'a, T>(&mut self, path: &str, f: &'a Fit<T>) -> Option<&'a T> {
        self.0.push(match f {
            Fit::Fitted { n_used, unit, .. } => {
                ModelStatus { model: path.to_string(), fitted: true, n_used: Some(*n_used), unit: Some(*unit), reason: None }
            }
            Fit::NotFitted { reason } => {
                ModelStatus { model: path.to_string(), fitted: false, n_used: None, unit: None, reason: Some(reason.clone()) }
            }
        });
        f.params()
    }

    fn events(&mut self, path: &str, f: &Fit<PointEventModel>) {
        if let Some(m) = self.fit(path, f) {
            let PointEventModel { intensity: _, pass, standstill_s, recommended_speed_mps } = m;
            self.fit(&format!("{path}.pass"), pass);
            self.fit(&format!("{path}.standstill_s"), standstill_s);
            self.fit(&format!("{path}.recommended_speed_mps"), recommended_speed_mps);
        }
    }
}
