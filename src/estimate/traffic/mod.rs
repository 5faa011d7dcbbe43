//! The traffic part of the sOC from external records (see [`run`]).

pub mod run;
