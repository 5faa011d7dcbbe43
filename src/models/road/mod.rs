//! Estimation of the road part of the stochastic operating cycle (thesis Sect. 2.3.1-2.3.2, Table 2.1,
//! Appendix A): road type (primary), speed signs and ground type (Markov chains), stop signs / give way /
//! traffic lights / speed bumps (marked Poisson), topography (AR(1)), curviness (marked Poisson with
//! log-normal marks), roughness (Laplace AR(1)).
//!
//! Inputs are plain views ([`RoadGrid`], [`PointEvent`], [`Standstill`]); outputs are serde structs wrapped in
//! [`Fit`] (fitted with the amount of data used, or not fitted with the reason). Each model has a simulator
//! (taking any `rand::Rng`) for known-truth tests and dOC synthesis.

pub mod curviness;
mod error;
pub mod events;
pub mod fused_grade;
pub mod grade_fusion;

pub mod grid;
mod input;
pub mod markov;
pub mod road_type;
pub mod roughness;
pub mod soc;
pub mod topography;
pub mod topography_interval;
pub mod topography_kalman;

pub use crate::models::fit::{Fit, UsedUnit};
pub use error::RoadEstimateError;
pub use input::{PointEvent, PointEventKind, RoadGrid, Standstill};
pub use soc::{RoadFit, RoadFitConfig, RoadSoc, RoadTypeSecondary, fit_road, fit_road_soc};
