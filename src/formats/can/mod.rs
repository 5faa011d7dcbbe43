//! The pure CAN layer: J1939-21 identifiers and J1939-71 parameters ([`j1939`]), the DBC parser
//! ([`dbc`]), candump and CSV text exports ([`cantext`]). No file or MCAP access.

pub mod candump_long;
pub mod cantext;
pub mod dbc;
pub mod error;
pub mod j1939;

pub use error::{CanError, CanTextError, DbcError};
