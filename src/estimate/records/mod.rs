//! Station and detector records as the weather and traffic estimators read them: CSV parsing
//! ([`csv`]), units ([`units`]), the TOML mapping of columns and topics ([`mapping`]), the plain types of a read record ([`var`]), reading a
//! record into typed series with plausibility drops ([`series`]) and the hourly grid with its gap
//! report ([`grid`]).

pub mod csv;
pub mod grid;
pub mod mapping;
pub mod series;
pub mod units;
pub mod var;
