//! The "fitted or not" wrapper every sOC sub-model is reported in.

use serde::{Deserialize, Serialize};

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
}
