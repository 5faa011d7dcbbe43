//! Errors of the road and mission estimators (`crate::models::road`, `crate::models::mission`).

use crate::models::EstimateError;

/// Everything that can go wrong while estimating road or mission sOC models.
///
/// Too little data is *not* an error: it gives [`super::Fit::NotFitted`]. Errors are for structurally bad
/// input (wrong lengths, infinities, negative spacing) and wrap [`EstimateError`] from the shared estimators.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoadEstimateError {
    /// An error of a shared estimator (e.g. AR(1)).
    #[error(transparent)]
    Estimate(#[from] EstimateError),
    /// A grid signal does not have the grid's length.
    #[error("{model}: grid signal `{signal}` has {got} cells, expected {expected}; resample all signals onto one grid")]
    LengthMismatch {
        /// Model being estimated.
        model: &'static str,
        /// Name of the signal.
        signal: &'static str,
        /// Expected number of cells.
        expected: usize,
        /// Number of cells supplied.
        got: usize,
    },
    /// An infinite (or otherwise invalid, e.g. negative or non-integer code) value where NaN would mean "missing".
    #[error("{model}: invalid value {value} in `{signal}` at index {index} (distance {dist_m} m); use NaN for a missing cell")]
    InvalidValue {
        /// Model being estimated.
        model: &'static str,
        /// Name of the signal or list.
        signal: &'static str,
        /// Index into the signal or list.
        index: usize,
        /// Distance of the offending cell or event, m.
        dist_m: f64,
        /// The offending value.
        value: f64,
    },
    /// A configuration or scalar argument is out of range.
    #[error("{model}: invalid argument `{what}`: {detail}")]
    InvalidArgument {
        /// Model being estimated.
        model: &'static str,
        /// Name of the argument.
        what: &'static str,
        /// What is wrong and what is allowed.
        detail: String,
    },
}
