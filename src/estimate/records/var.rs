//! The plain types of a record read from a file (pure: no I/O): what to read ([`VarSpec`]), the samples
//! ([`Sample`], [`RawVar`]) and the report of what was read ([`VarReport`], serialised into the sOC JSON).

use serde::{Deserialize, Serialize};

use super::mapping::{Mapping, resolved_range};
use super::units::Quantity;

/// A variable to read: its name, quantity and mapping.
pub struct VarSpec<'a, M> {
    /// Variable name (`temperature`, `density`, ...).
    pub name: &'static str,
    /// Quantity (units, plausible range).
    pub quantity: Quantity,
    /// Where it comes from.
    pub map: &'a M,
}

/// One sample: time (Unix s, UTC), value in the canonical unit (NaN = missing), and where it was
/// read (CSV line or MCAP message number, 1-based).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Unix seconds, UTC.
    pub t_s: f64,
    /// Value, canonical unit; NaN when missing or dropped.
    pub v: f64,
    /// Line (CSV) or message number on the topic (MCAP).
    pub at: u32,
}

/// What was read of one variable (serialised into the sOC JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VarReport {
    /// Variable.
    pub variable: String,
    /// Source description.
    pub source: String,
    /// Canonical unit of the values used.
    pub unit: String,
    /// Samples (rows or messages) read.
    pub samples: usize,
    /// Missing values (markers, empty fields, JSON null).
    pub missing: usize,
    /// Values that were not numbers (dropped).
    pub unparseable: usize,
    /// Values outside `valid_range` (dropped).
    pub implausible: usize,
    /// Plausible range used, canonical unit.
    pub valid_range: [f64; 2],
    /// Gaps on the estimation grid (weather: hourly), filled in by the stage.
    pub gaps: Option<super::grid::GapReport>,
}

/// A variable read from a file.
pub struct RawVar {
    /// Name.
    pub name: &'static str,
    /// Quantity.
    pub quantity: Quantity,
    /// Samples in file order (times strictly increasing).
    pub samples: Vec<Sample>,
    /// What was read.
    pub report: VarReport,
}

impl VarReport {
    pub(crate) fn new(name: &str, m: &dyn Mapping, q: Quantity) -> VarReport {
        let (lo, hi) = resolved_range(m, q);
        VarReport {
            variable: name.to_string(),
            source: m.describe(),
            unit: q.canonical().to_string(),
            samples: 0,
            missing: 0,
            unparseable: 0,
            implausible: 0,
            valid_range: [lo, hi],
            gaps: None,
        }
    }

    pub(crate) fn source_unit(&self) -> &str {
        self.source.rsplit_once('[').map(|(_, u)| u.trim_end_matches(']')).unwrap_or("")
    }
}
