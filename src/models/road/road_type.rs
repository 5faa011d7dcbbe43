//! Road type, the primary road model (thesis Sect. 2.3.1, eq. 2.21, Fig. 2.2).
//!
//! The road type is a piecewise-constant function of the speed limit through `n_r - 1` ascending
//! characteristic speeds (eq. 2.21): `r_1` if `v <= v_1`, `r_i` if `v_{i-1} < v <= v_i`, `r_{n_r}` if
//! `v > v_{n_r-1}`. Its chain (hollow count matrix `F_r`, mean lengths `L_mi`) is fitted exactly like the speed
//! signs (see `markov`). Secondary models are conditioned on road type (Fig. 2.2) by splitting the grid into
//! road-type runs ([`road_type_runs`], [`segments_of_class`]).

use serde::{Deserialize, Serialize};

use super::markov::{MarkovChain, cell_runs, fit_chain};
use super::{Fit, RoadEstimateError, RoadGrid};

/// Road-type classes and their characteristic speeds (eq. 2.21).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadTypeClasses {
    /// Class names `r_1..r_{n_r}`, in order of increasing speed.
    pub names: Vec<String>,
    /// Characteristic speeds `v_1 < .. < v_{n_r-1}`, m/s.
    pub characteristic_speeds_mps: Vec<f64>,
}

impl Default for RoadTypeClasses {
    /// Three classes as in Fig. 2.2: urban (limit <= 50 km/h), rural (50 < limit <= 80 km/h), motorway
    /// (> 80 km/h). The thresholds follow the usual European limits (urban 50, rural roads 70-80 for trucks);
    /// they are a configurable choice, not a thesis value.
    fn default() -> Self {
        RoadTypeClasses { names: vec!["urban".into(), "rural".into(), "motorway".into()], characteristic_speeds_mps: vec![50.0 / 3.6, 80.0 / 3.6] }
    }
}

/// Tolerance when comparing a speed limit with a characteristic speed, m/s (float noise of km/h -> m/s).
const SPEED_EPS_MPS: f64 = 1e-6;

impl RoadTypeClasses {
    /// Check names/speeds consistency: `names.len() == speeds.len() + 1`, speeds finite, > 0, ascending.
    pub fn validate(&self) -> Result<(), RoadEstimateError> {
        let v = &self.characteristic_speeds_mps;
        let ok = self.names.len() == v.len() + 1 && v.iter().all(|x| x.is_finite() && *x > 0.0) && v.windows(2).all(|w| w[0] < w[1]);
        if ok {
            Ok(())
        } else {
            Err(RoadEstimateError::InvalidArgument {
                model: "road_type",
                what: "classes",
                detail: format!("need n names and n-1 ascending positive speeds, got {} names and speeds {:?}", self.names.len(), v),
            })
        }
    }

    /// Number of classes `n_r`.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True when there are no classes.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Class index of speed limit `v_mps` (eq. 2.21).
    pub fn classify(&self, v_mps: f64) -> usize {
        self.characteristic_speeds_mps.iter().position(|&c| v_mps <= c + SPEED_EPS_MPS).unwrap_or(self.characteristic_speeds_mps.len())
    }
}

/// Where the road type was taken from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoadTypeSource {
    /// Derived from the speed-limit signal through eq. 2.21 (the thesis' primary definition).
    SpeedLimit,
    /// Taken from the map's road-type codes (code = class index), used only without a speed limit.
    RoadTypeCode,
}

/// The fitted primary road model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadTypeModel {
    /// The classes used.
    pub classes: RoadTypeClasses,
    /// Where the road type came from.
    pub source: RoadTypeSource,
    /// Known length in each class (index = class), m.
    pub length_m: Vec<f64>,
    /// Chain over class indices: `counts` is `F_r`, `mean_length_m` the `L_mi` (states = observed classes).
    pub chain: MarkovChain<usize>,
}

/// Road-type class per grid cell (None = unknown) and where it came from.
pub type RoadTypeCells = (Vec<Option<usize>>, RoadTypeSource);

/// Road-type class of every grid cell (None = unknown), and the source used: the speed limit when present
/// (eq. 2.21), else the map road-type code. None when neither signal exists.
pub fn road_type_cells(grid: &RoadGrid<'_>, classes: &RoadTypeClasses) -> Result<Option<RoadTypeCells>, RoadEstimateError> {
    classes.validate()?;
    if let Some(v) = grid.speed_limit_mps {
        let cells = v.iter().map(|&x| x.is_finite().then(|| classes.classify(x))).collect();
        return Ok(Some((cells, RoadTypeSource::SpeedLimit)));
    }
    if let Some(c) = grid.road_type_code {
        let mut cells = Vec::with_capacity(c.len());
        for (i, &x) in c.iter().enumerate() {
            if x.is_finite() && x as usize >= classes.len() {
                return Err(RoadEstimateError::InvalidValue {
                    model: "road_type",
                    signal: "road_type_code",
                    index: i,
                    dist_m: grid.dist_m(i),
                    value: x,
                });
            }
            cells.push(x.is_finite().then_some(x as usize));
        }
        return Ok(Some((cells, RoadTypeSource::RoadTypeCode)));
    }
    Ok(None)
}

/// Fit the road-type model (eq. 2.21 then eq. 2.19-2.20 on the class signal).
pub fn fit_road_type(grid: &RoadGrid<'_>, classes: &RoadTypeClasses, min_transitions: u64) -> Result<Fit<RoadTypeModel>, RoadEstimateError> {
    let Some((cells, source)) = road_type_cells(grid, classes)? else {
        return Ok(Fit::not_fitted("neither speed_limit_mps nor road_type_code on the grid"));
    };
    let mut length_m = vec![0.0; classes.len()];
    for c in cells.iter().flatten() {
        length_m[*c] += grid.spacing_m;
    }
    Ok(match fit_chain(&cells, grid.spacing_m, min_transitions) {
        Fit::Fitted { params, n_used, unit } => {
            Fit::Fitted { params: RoadTypeModel { classes: classes.clone(), source, length_m, chain: params }, n_used, unit }
        }
        Fit::NotFitted { reason } => Fit::NotFitted { reason: format!("road type chain: {reason}") },
    })
}

/// One run of constant road type on the grid: cells `start_cell..end_cell`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RoadTypeRun {
    /// Class index.
    pub class: usize,
    /// First cell.
    pub start_cell: usize,
    /// One past the last cell.
    pub end_cell: usize,
}

/// Split the grid into maximal runs of constant known road type (unknown cells separate runs).
pub fn road_type_runs(cells: &[Option<usize>]) -> Vec<RoadTypeRun> {
    cell_runs(cells).into_iter().map(|(a, b, class, _)| RoadTypeRun { class, start_cell: a, end_cell: b }).collect()
}

/// The pieces of `values` lying in runs of `class` (to fit a secondary model per road type, Fig. 2.2). Each
/// piece is one run; callers split further at NaN (e.g. `grid::finite_segments`).
pub fn segments_of_class<'v>(values: &'v [f64], runs: &[RoadTypeRun], class: usize) -> Vec<&'v [f64]> {
    runs.iter().filter(|r| r.class == class).filter_map(|r| values.get(r.start_cell..r.end_cell)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classify_eq_2_21() {
        let c = RoadTypeClasses::default();
        assert_eq!(c.classify(30.0 / 3.6), 0);
        assert_eq!(c.classify(50.0 / 3.6), 0);
        assert_eq!(c.classify(super::super::markov::quantise_speed_limit_mps(50.0 / 3.6)), 0);
        assert_eq!(c.classify(70.0 / 3.6), 1);
        assert_eq!(c.classify(80.0 / 3.6), 1);
        assert_eq!(c.classify(90.0 / 3.6), 2);
        assert!(RoadTypeClasses { names: vec!["a".into()], characteristic_speeds_mps: vec![1.0] }.validate().is_err());
    }

    #[test]
    fn road_type_from_speed_limits_merges_same_class() {
        // 30, 50 (both urban), 70 (rural), 90 (motorway), 110 (motorway), 70 (rural): F_r has u->r, r->m, m->r.
        let kmh = [30.0, 30.0, 50.0, 50.0, 70.0, 70.0, 90.0, 110.0, 70.0, 70.0];
        let v: Vec<f64> = kmh.iter().map(|k| k / 3.6).collect();
        let grid = RoadGrid { spacing_m: 100.0, n_cells: v.len(), speed_limit_mps: Some(&v), ..Default::default() };
        let Fit::Fitted { params, .. } = fit_road_type(&grid, &RoadTypeClasses::default(), 1).unwrap() else { panic!("not fitted") };
        assert_eq!(params.source, RoadTypeSource::SpeedLimit);
        assert_eq!(params.chain.states, vec![0, 1, 2]);
        assert_eq!(params.chain.counts, vec![vec![0, 1, 0], vec![0, 0, 1], vec![0, 1, 0]]);
        assert_eq!(params.length_m, vec![400.0, 400.0, 200.0]);
        let (cells, _) = road_type_cells(&grid, &RoadTypeClasses::default()).unwrap().unwrap();
        let runs = road_type_runs(&cells);
        assert_eq!(runs.len(), 4);
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let segs = segments_of_class(&x, &runs, 1);
        assert_eq!(segs, vec![&x[4..6], &x[8..10]]);
    }
}
