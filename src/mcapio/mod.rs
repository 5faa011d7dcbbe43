//! The MCAP adapter layer: every stage reads and writes MCAP through here and nowhere else.
//!
//! - [`read`]: a validating streaming reader (CRC checks on, bounded memory).
//! - [`write`]: an atomic writer (temporary file + rename).
//! - [`ros2`], [`cdr`], [`protobuf`]: the message schemas and codecs opcycle uses.
//! - [`road_soc`]: the layout of a road/mission sOC file (`opcycle estimate road`).
//! - [`contract`]: the stage contract: the topics and metadata of a mission's OC file, written
//!   by ingest and read back by the later stages.
//! - [`soc`]: the sOC files of the estimate stages, and numeric topic fields as input series.
//! - [`dump`]: everything a file holds in one pass (for `opcycle view`).
//! - [`synth`]: a synthetic dOC: the mission contract plus weather, traffic and provenance.

pub mod cdr;
pub mod contract;
pub mod dump;
mod error;
pub mod protobuf;
pub mod rawlog;
pub mod read;
pub mod road_soc;
pub mod ros2;
pub mod soc;
pub mod synth;
pub mod write;

pub use error::McapIoError;

/// Metadata record name carrying a log's identity (keys `customer`, `vehicle`, `log_id`).
pub const IDENTITY_METADATA: &str = "opcycle.identity";
