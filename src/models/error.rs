//! Errors of the estimation layer (`crate::models`).

/// Everything that can go wrong while estimating an sOC model from data.
///
/// Each variant names the model (`model`, e.g. `"ar1"`, `"arima"`) and carries enough data to locate
/// the problem and says what to do about it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    /// The record is too short for the estimator.
    #[error("{model}: too few samples: need at least {needed}, got {got}; supply a longer record")]
    TooFewSamples {
        /// Model being estimated.
        model: &'static str,
        /// Minimum number of usable samples.
        needed: usize,
        /// Number of usable samples supplied.
        got: usize,
    },
    /// A NaN or infinity where the estimator needs a finite value.
    #[error("{model}: non-finite value at index {index}; drop it, or split the record into finite segments")]
    NonFinite {
        /// Model being estimated.
        model: &'static str,
        /// Index of the offending sample in the input slice (or in the segment, see docs).
        index: usize,
    },
    /// The estimate (or the data) is not stationary, e.g. |phi| >= 1 for an AR(1).
    #[error("{model}: not stationary: {detail}; difference the series or choose another model")]
    NotStationary {
        /// Model being estimated.
        model: &'static str,
        /// What was found (e.g. the coefficient value).
        detail: String,
    },
    /// A linear system is singular: constant or collinear data.
    #[error("{model}: singular system: {detail}; the data are probably constant or collinear")]
    Singular {
        /// Model being estimated.
        model: &'static str,
        /// Which system was singular.
        detail: String,
    },
    /// An iterative optimiser did not converge.
    #[error("{model}: no convergence after {iterations} iterations: {detail}; try another order or check the data")]
    NoConvergence {
        /// Model being estimated.
        model: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Last state of the optimiser.
        detail: String,
    },
    /// Input that is structurally invalid (mismatched lengths, negative amounts, bad option).
    #[error("{model}: invalid input `{what}`: {detail}")]
    InvalidInput {
        /// Model being estimated.
        model: &'static str,
        /// Name of the argument.
        what: &'static str,
        /// What is wrong with it.
        detail: String,
    },
}
