//! Parameter uncertainty of the whole road and mission sOC by a moving-block bootstrap over distance
//! (issue 13: "a block bootstrap of the whole road and weather sOC for the rest"). Pure: the fitted
//! inputs in, replicate sOCs and a per-parameter summary out; the runner fits the replicates in
//! parallel.
//!
//! Method (documented in `docs/estimate-road.md`):
//! * Each source mission's grid is cut into consecutive blocks of `block_m` (the last, shorter block
//!   is kept when it is at least half a block). A block carries its grid cells, the point events and
//!   standstills inside it, and the mass samples of its stretch.
//! * A replicate draws blocks uniformly with replacement until it holds at least as many cells as the
//!   original, and pools them like missions (`inputs::pool`): a NaN cell between blocks, so no AR(1)
//!   difference, Markov transition or curve spans a seam (Künsch 1989's moving-block bootstrap with
//!   non-overlapping blocks, Carlstein 1986). Block `k` of replicate `r` comes from the stream
//!   `StdRng(splitmix64(splitmix64(seed) ^ r))`, so replicates do not depend on the order of work.
//! * Every numeric leaf under a fitted model's `params` is a parameter: its standard error is the
//!   standard deviation over the replicates in which that model was fitted, its 95 % interval the
//!   2.5 % and 97.5 % quantiles (percentile interval).
//! * The block length should exceed the correlation length of the slowest road model (hill length
//!   L_h, road-type runs): the default 5 km is about twice the longest hills of Table 2.3's classes.
//!   Shorter blocks cut dependence and make the SEs of persistent models too small.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::config::EstimateRoadConfig;
use super::doc::{RoadSocDocument, fit_document};
use super::inputs::{MissionPart, RoadInputs, pool};
use crate::models::mission::MissionSoc;
use crate::models::road::topography_interval::IntervalRules;
use crate::models::road::{PointEvent, RoadEstimateError, RoadSoc, Standstill};
use crate::oc::hash::splitmix64;

/// Format tag of the bootstrap document.
pub const FORMAT: &str = "opcycle.soc.road.bootstrap/1";

/// The blocks of `inp` (see the module docs), each a `RoadInputs` of its own.
pub fn blocks(inp: &RoadInputs, block_m: f64) -> Vec<RoadInputs> {
    let ls = inp.spacing_m;
    let per = ((block_m / ls).round() as usize).max(1);
    let mut out = Vec::new();
    for (si, src) in inp.sources.iter().enumerate() {
        let part = inp.parts.get(si);
        let own0 = src.first_cell as f64 * ls;
        let mut a = 0usize;
        while a < src.n_cells {
            let b = (a + per).min(src.n_cells);
            if b - a < per.div_ceil(2) && a > 0 {
                break;
            }
            out.push(slice(inp, si, src.first_cell + a, src.first_cell + b, part, own0));
            a = b;
        }
    }
    out
}

fn cut(v: &Option<Vec<f64>>, a: usize, b: usize) -> Option<Vec<f64>> {
    v.as_ref().map(|v| v[a..b].to_vec())
}

/// Cells `[a, b)` of the grid (inside source `si`, whose mission-own distance starts at grid distance `own0`).
fn slice(inp: &RoadInputs, si: usize, a: usize, b: usize, part: Option<&MissionPart>, own0: f64) -> RoadInputs {
    let ls = inp.spacing_m;
    let (d0, d1) = (a as f64 * ls, b as f64 * ls);
    let inside = |d: f64| d >= d0 && d < d1;
    let events: Vec<PointEvent> = inp.events.iter().filter(|e| inside(e.dist_m)).map(|e| PointEvent { dist_m: e.dist_m - d0, ..*e }).collect();
    let standstills: Vec<Standstill> =
        inp.standstills.iter().filter(|s| inside(s.dist_m)).map(|s| Standstill { dist_m: s.dist_m - d0, ..*s }).collect();
    // The mission part's distances are the mission's own: grid distance minus the source's start.
    let (o0, o1) = (d0 - own0, d1 - own0);
    let mass = part
        .map(|p| {
            p.mass
                .iter()
                .filter(|m| m.dist_m >= o0 && m.dist_m < o1)
                .map(|m| crate::models::mission::MassSample { dist_m: m.dist_m - o0, ..*m })
                .collect()
        })
        .unwrap_or_default();
    let mut src = inp.sources[si].clone();
    src.path = format!("{}#cells{a}-{b}", src.path);
    src.start_ns = inp.t_ns[a];
    src.n_cells = b - a;
    src.first_cell = 0;
    src.mission_offset_m = 0.0;
    RoadInputs {
        name: inp.name.clone(),
        spacing_m: ls,
        t_ns: inp.t_ns[a..b].to_vec(),
        speed_mps: cut(&inp.speed_mps, a, b),
        speed_limit_mps: cut(&inp.speed_limit_mps, a, b),
        grade_pct: cut(&inp.grade_pct, a, b),
        altitude_m: cut(&inp.altitude_m, a, b),
        curvature_1pm: cut(&inp.curvature_1pm, a, b),
        road_type_code: cut(&inp.road_type_code, a, b),
        mass_kg: cut(&inp.mass_kg, a, b),
        events,
        standstills: standstills.clone(),
        parts: vec![MissionPart { length_m: (b - a) as f64 * ls, standstills, mass }],
        sources: vec![src],
        notes: Vec::new(),
    }
}

/// The random stream of replicate `r`.
pub fn replicate_rng(seed: u64, r: u64) -> StdRng {
    StdRng::seed_from_u64(splitmix64(splitmix64(seed) ^ r))
}

/// Replicate `r`: blocks drawn with replacement until they hold at least `n_cells` cells, pooled.
pub fn resample(name: &str, blocks: &[RoadInputs], n_cells: usize, seed: u64, r: u64) -> RoadInputs {
    let mut rng = replicate_rng(seed, r);
    let mut drawn = Vec::new();
    let mut cells = 0usize;
    while cells < n_cells && !blocks.is_empty() {
        let k = rng.random_range(0..blocks.len());
        cells += blocks[k].n_cells();
        let mut b = blocks[k].clone();
        // Distinct, ordered keys: `pool` sorts by (start, path), and a block drawn twice must keep its draw order.
        b.sources[0].path = format!("{:06}:{}", drawn.len(), b.sources[0].path);
        b.sources[0].start_ns = drawn.len() as u64;
        drawn.push(b);
    }
    pool(name, drawn)
}

/// Fits replicate `r` (the runner calls this in parallel).
pub fn fit_replicate(
    name: &str,
    blocks: &[RoadInputs],
    n_cells: usize,
    cfg: &EstimateRoadConfig,
    seed: u64,
    r: u64,
) -> Result<Replicate, RoadEstimateError> {
    let inp = resample(name, blocks, n_cells, seed, r);
    // The replicates' own topography intervals would be thousands of simulations each and unused.
    let cfg = &EstimateRoadConfig { topography_intervals: IntervalRules { simulations: 0, ..cfg.topography_intervals }, ..cfg.clone() };
    let doc = fit_document(&inp, true, cfg)?;
    Ok(Replicate { index: r, blocks: inp.sources.len(), road: doc.road, mission: doc.mission })
}

/// One bootstrap replicate's fitted models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Replicate {
    /// Replicate index (its stream).
    pub index: u64,
    /// Blocks drawn.
    pub blocks: usize,
    /// The road sOC fitted to the replicate.
    pub road: RoadSoc,
    /// The mission sOC fitted to the replicate.
    pub mission: MissionSoc,
}

/// Uncertainty of one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParameterUncertainty {
    /// Path in the sOC document, e.g. `road.topography.params.phi`.
    pub path: String,
    /// The point estimate (the sOC's value).
    pub estimate: f64,
    /// Bootstrap standard error: the standard deviation over the replicates.
    pub se: f64,
    /// 95 % percentile interval [2.5 %, 97.5 %] over the replicates.
    pub ci95: [f64; 2],
    /// Replicates in which the parameter was fitted (and finite).
    pub n: usize,
}

/// The bootstrap document written beside the sOC (`<stem>.road.soc.bootstrap.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadBootstrap {
    /// Always [`FORMAT`].
    pub format: String,
    /// The sOC's name.
    pub name: String,
    /// Block length, m.
    pub block_m: f64,
    /// Blocks the grid was cut into.
    pub n_blocks: usize,
    /// Replicates asked for.
    pub replicates: usize,
    /// Seed of the replicate streams.
    pub seed: u64,
    /// Replicates whose fit failed (a structural error), with the reason.
    pub failed: Vec<String>,
    /// Every parameter of a fitted model, in document order.
    pub parameters: Vec<ParameterUncertainty>,
    /// The replicates' models (synth `--parameter-uncertainty` draws one per dOC).
    pub replicate_socs: Vec<Replicate>,
}

/// Numeric leaves under fitted models' `params`, with their paths (arrays of named items keyed by name).
pub fn parameter_leaves(road: &RoadSoc, mission: &MissionSoc) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (root, v) in [("road", serde_json::to_value(road)), ("mission", serde_json::to_value(mission))] {
        if let Ok(v) = v {
            leaves(root, &v, false, &mut out);
        }
    }
    out
}

/// The numeric leaves under every fitted model's `params` (`{"status": "fitted", "params": ..}`) of `v`,
/// with their paths from `path`; array items keyed by their `name` or `road_type` when `by_name`, else
/// by index. Shared by the road and weather bootstraps.
pub fn fitted_leaves(path: &str, v: &Value, by_name: bool, out: &mut Vec<(String, f64)>) {
    leaves_in(path, v, false, by_name, out)
}

fn leaves(path: &str, v: &Value, in_params: bool, out: &mut Vec<(String, f64)>) {
    leaves_in(path, v, in_params, true, out)
}

fn leaves_in(path: &str, v: &Value, in_params: bool, by_name: bool, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Object(m) => {
            if let Some(Value::String(status)) = m.get("status") {
                if status == "fitted"
                    && let Some(p) = m.get("params")
                {
                    leaves_in(&format!("{path}.params"), p, true, by_name, out);
                }
                return;
            }
            for (k, x) in m {
                // A fit's own intervals (the topography's simulated ones) are not parameters.
                if in_params && k == "intervals" {
                    continue;
                }
                leaves_in(&format!("{path}.{k}"), x, in_params, by_name, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let key = x.get("name").and_then(Value::as_str).or_else(|| x.get("road_type").and_then(Value::as_str));
                let key = key.filter(|_| by_name).map_or_else(|| i.to_string(), str::to_string);
                leaves_in(&format!("{path}.{key}"), x, in_params, by_name, out);
            }
        }
        Value::Number(n) if in_params => {
            if let Some(x) = n.as_f64() {
                out.push((path.to_string(), x));
            }
        }
        _ => {}
    }
}

/// Linear-interpolation quantile (type 7, numpy's default) of sorted values.
pub use crate::models::special::quantile_sorted as quantile;

/// Per-parameter SE and percentile interval of the point estimate's parameters over the replicates.
pub fn summarize(doc: &RoadSocDocument, reps: &[Replicate]) -> Vec<ParameterUncertainty> {
    let point = parameter_leaves(&doc.road, &doc.mission);
    let reps: Vec<Vec<(String, f64)>> = reps.iter().map(|r| parameter_leaves(&r.road, &r.mission)).collect();
    summarize_leaves(point, &reps)
}

/// [`summarize`] over parameter leaves: the point estimate's and each replicate's. Shared by the road
/// and weather bootstraps.
pub fn summarize_leaves(point: Vec<(String, f64)>, reps: &[Vec<(String, f64)>]) -> Vec<ParameterUncertainty> {
    use std::collections::HashMap;
    let rep_maps: Vec<HashMap<&str, f64>> = reps.iter().map(|j| j.iter().map(|(k, v)| (k.as_str(), *v)).collect()).collect();
    point
        .into_iter()
        .map(|(path, estimate)| {
            let mut xs: Vec<f64> = rep_maps.iter().filter_map(|m| m.get(path.as_str()).copied()).filter(|x| x.is_finite()).collect();
            xs.sort_by(f64::total_cmp);
            let n = xs.len();
            let se = if n >= 2 {
                let mean = xs.iter().sum::<f64>() / n as f64;
                (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            ParameterUncertainty { path, estimate, se, ci95: [quantile(&xs, 0.025), quantile(&xs, 0.975)], n }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_matches_numpy_type7() {
        // numpy.quantile([1, 2, 3, 4], [0.025, 0.5, 0.975]) = [1.075, 2.5, 3.925]
        let s = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile(&s, 0.025) - 1.075).abs() < 1e-12);
        assert!((quantile(&s, 0.5) - 2.5).abs() < 1e-12);
        assert!((quantile(&s, 0.975) - 3.925).abs() < 1e-12);
    }
}
