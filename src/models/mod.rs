//! Estimation of the stochastic operating cycle (sOC) models from plain data (thesis Sect. 2.3, Table 2.1,
//! Appendix A). Pure functions on slices returning serde-serialisable parameter structs.
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas.
pub mod ar1;
pub mod error;

pub use error::EstimateError;
pub mod arima;
pub mod fit;
pub mod gamma;
pub mod kalman;
pub mod linalg;
pub mod markov2;
pub mod mission;
pub mod optim;
pub mod road;
pub mod season;
pub mod sinusoid;
pub mod special;
pub mod traffic;
pub mod uncertainty;
pub mod unitroot;
pub mod var;
pub mod weather;
pub mod wind;
