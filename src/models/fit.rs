//! The one "fitted or not" wrapper of every sOC sub-model (road, mission, weather, traffic: one JSON
//! shape, `{"status": "fitted", "params": ..., "n_used": ..., "unit": ...}` or
//! `{"status": "not_fitted", "reason": ...}`), and per-season values.

use serde::{Deserialize, Serialize};

use crate::models::season::Season;

/// What `n_used` counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UsedUnit {
    /// Grid cells / samples.
    Samples,
    /// Events (signs, curves, stops) or marks.
    Events,
    /// State changes of a Markov chain.
    Transitions,
    /// Metres of road.
    Metres,
}

/// A sub-model of the sOC: either fitted from data, or not fitted with the reason. Never filled with defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Fit<T> {
    /// Estimated from data.
    Fitted {
        /// The estimated parameters.
        params: T,
        /// How much data the estimate rests on, in `unit`.
        n_used: u64,
        /// What `n_used` counts.
        unit: UsedUnit,
    },
    /// Not estimated.
    NotFitted {
        /// Why (missing signal, too few events, ...), with the numbers.
        reason: String,
    },
}

impl<T> Fit<T> {
    /// The parameters, if fitted.
    pub fn params(&self) -> Option<&T> {
        match self {
            Fit::Fitted { params, .. } => Some(params),
            Fit::NotFitted { .. } => None,
        }
    }

    /// True when fitted.
    pub fn is_fitted(&self) -> bool {
        matches!(self, Fit::Fitted { .. })
    }

    /// Shorthand for `Fit::NotFitted`.
    pub fn not_fitted(reason: impl Into<String>) -> Self {
        Fit::NotFitted { reason: reason.into() }
    }

    /// Fitted from `Ok` (with `n_used` counted in `unit`), not fitted with the error's message.
    pub fn from_result<E: std::fmt::Display>(r: Result<T, E>, unit: UsedUnit, n_used: impl FnOnce(&T) -> usize) -> Self {
        match r {
            Ok(params) => {
                let n = n_used(&params) as u64;
                Fit::Fitted { params, n_used: n, unit }
            }
            Err(e) => Fit::NotFitted { reason: e.to_string() },
        }
    }

    /// How much data the fit rests on (0 when not fitted).
    pub fn n_used(&self) -> u64 {
        match self {
            Fit::Fitted { n_used, .. } => *n_used,
            Fit::NotFitted { .. } => 0,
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
        PerSeason { djf: f(Season::Djf), mam: f(Season::Mam), jja: f(Season::Jja), son: f(Season::Son) }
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
