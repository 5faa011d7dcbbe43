//! Generator of realistic raw heavy-truck logs as plain data (the caller writes them to MCAP).
//!
//! A simulated truck ([`crate::sim`]) drives segments of the real VECTO cycles (their road-grade
//! profiles and target speeds) along a synthetic planar route starting near Göteborg; the generator
//! turns the simulation into time-ordered [`LogItem`]s: J1939 CAN frames at real rates, noisy 1 Hz GNSS
//! fixes with outages and multipath jumps, map attributes and map events, plus the [`LogTruth`] to check
//! ingest against. Same [`LogSpec`] (seed included) gives identical items.

mod can_schedule;
mod fleet;
mod generate;
mod gnss;
pub mod j1939_encode;
mod library;
mod mapdata;
mod route;
pub mod run;
mod timeline;
mod types;

pub use can_schedule::{CanProfile, MessageDef, frames_per_s, message_table};
pub use fleet::{bench_log, sample_fleet};
pub use generate::generate;
pub use library::{CycleLibrary, TruckChoice};
pub use mapdata::{road_type_for_limit, speed_limit_for_target};
pub use route::{CurvatureSegment, Pose, Route};
pub use types::*;
