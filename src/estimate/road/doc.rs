//! The sOC document written as JSON (read and edited by people) and summarised in the MCAP: which models
//! were fitted from how much data, which were not and why, the grid spacing, the sources and the config.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::config::EstimateRoadConfig;
use super::inputs::{RoadInputs, SourceMission};
use crate::models::mission::{MissionInput, MissionSoc, fit_mission_soc};
use crate::models::road::{RoadEstimateError, RoadSoc, UsedUnit, fit_road_soc};

/// Format tag of the document.
pub const FORMAT: &str = "opcycle.soc.road/1";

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
    /// Grid spacing L_s, m: phi of the topography and roughness AR(1) refers to it (phi^(L'/L_s) on L').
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
    let road = fit_road_soc(&inp.grid(), &inp.events, &inp.standstills, &cfg.road_fit())?;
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
    Ok(doc)
}

/// Every `Fit` in the road and mission parts, in document order.
pub fn model_statuses(doc: &RoadSocDocument) -> Vec<ModelStatus> {
    let mut out = Vec::new();
    for (root, v) in [("road", serde_json::to_value(&doc.road)), ("mission", serde_json::to_value(&doc.mission))] {
        if let Ok(v) = v {
            walk(root, &v, &mut out);
        }
    }
    out
}

fn walk(path: &str, v: &Value, out: &mut Vec<ModelStatus>) {
    match v {
        Value::Object(m) => {
            if let Some(Value::String(status)) = m.get("status") {
                let unit = m.get("unit").and_then(|u| serde_json::from_value(u.clone()).ok());
                out.push(ModelStatus {
                    model: path.to_string(),
                    fitted: status == "fitted",
                    n_used: m.get("n_used").and_then(Value::as_u64),
                    unit,
                    reason: m.get("reason").and_then(Value::as_str).map(str::to_string),
                });
                if let Some(p) = m.get("params") {
                    walk(path, p, out);
                }
                return;
            }
            for (k, x) in m {
                walk(&format!("{path}.{k}"), x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let key = x.get("name").and_then(Value::as_str).map_or_else(|| i.to_string(), str::to_string);
                walk(&format!("{path}.{key}"), x, out);
            }
        }
        _ => {}
    }
}
