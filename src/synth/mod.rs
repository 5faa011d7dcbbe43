//! Synthetic dOCs sampled from an sOC (thesis Sect. 2.4-2.5, Fig. 3.2, Table 2.2): the method turns a few
//! reference missions into many statistically equivalent ones.
//!
//! The pure core ([`core::synthesize`]) samples the road ([`road`]), the mission ([`mission`]), the route
//! ([`route`]), weather and traffic ([`weather`], road types placed by [`traffic`]) of dOC `i` from streams seeded by `(seed, i)` only
//! ([`rng`]) and assembles the same [`crate::oc::MissionOc`] ingest produces. [`validate`] refuses sOC
//! documents no simulator should run on (NaN, |phi| >= 1, negative variances, probabilities not summing to
//! 1), naming the field. `config` is the `[synth]` table, `run` the stage runner.
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0.0)` is deliberate: it is also true for NaN.

pub mod config;
pub mod core;
pub mod mission;
pub mod rng;
pub mod road;
pub mod route;
pub mod run;
pub mod traffic;
pub mod truth;
pub mod validate;
pub mod weather;

#[cfg(test)]
mod tests;

/// Errors of the synthesis core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthError {
    /// An sOC model cannot be sampled (its simulator refused the parameters).
    #[error("{model}: cannot sample: {detail}")]
    Model {
        /// The model path, e.g. `road.curviness`.
        model: String,
        /// The simulator's message.
        detail: String,
    },
    /// An sOC field is out of range.
    #[error("{field}: {detail}")]
    Invalid {
        /// The field path, e.g. `road.topography.phi`.
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// A setting is unusable.
    #[error("{0}")]
    Usage(String),
}
