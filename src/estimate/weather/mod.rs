//! The weather part of the sOC from external records (see [`run`]).

pub mod run;
