//! Containers shared by the sOC assemblers: a sub-model is either fitted or not (never defaulted), and
//! per-season values.

use crate::models::EstimateError;
use crate::models::season::Season;

/// Outcome of estimating one sub-model.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Fit<T> {
    /// Estimated parameters and the number of samples used.
    Fitted {
        /// Parameters.
        params: T,
        /// Samples used.
        n_used: usize,
    },
    /// Not estimated, with the reason (an error message, or "absent: ..." for data the record lacks).
    NotFitted {
        /// Why.
        reason: String,
    },
}

impl<T> Fit<T> {
    /// From a result and a sample count function.
    pub fn from_result(r: Result<T, EstimateError>, n_used: impl FnOnce(&T) -> usize) -> Self {
        match r {
            Ok(params) => {
                let n_used = n_used(&params);
                Fit::Fitted { params, n_used }
            }
            Err(e) => Fit::NotFitted {
                reason: e.to_string(),
            },
        }
    }

    /// Parameters if fitted.
    pub fn params(&self) -> Option<&T> {
        match self {
            Fit::Fitted { params, .. } => Some(params),
            Fit::NotFitted { .. } => None,
        }
    }
}

/// One value per meteorological season (thesis Fig. 2.3: secondary models inherit per season).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PerSeason<T> {
    /// December-February.
    pub djf: T,
    /// March-May.
    pub mam: T,
    /// June-August.
    pub jja: T,
    /// September-November.
    pub son: T,
}

impl<T> PerSeason<T> {
    /// Build by calling `f` for each season.
    pub fn from_fn(mut f: impl FnMut(Season) -> T) -> Self {
        PerSeason {
            djf: f(Season::Djf),
            mam: f(Season::Mam),
            jja: f(Season::Jja),
            son: f(Season::Son),
        }
    }

    /// Value of one season.
    pub fn get(&self, s: Season) -> &T {
        match s {
            Season::Djf => &self.djf,
            Season::Mam => &self.mam,
            Season::Jja => &self.jja,
            Season::Son => &self.son,
        }
    }

    /// Mutable value of one season.
    pub fn get_mut(&mut self, s: Season) -> &mut T {
        match s {
            Season::Djf => &mut self.djf,
            Season::Mam => &mut self.mam,
            Season::Jja => &mut self.jja,
            Season::Son => &mut self.son,
        }
    }
}
