//! File and wire formats other than MCAP, as pure parsers and encoders (text or bytes in, plain data
//! out; no file access): the CAN layer (J1939-21/71, DBC, candump and CSV exports) and VECTO
//! distance-based driving cycles.

pub mod can;
pub mod time;
pub mod vecto;
