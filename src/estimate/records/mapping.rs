//! The pipeline TOML's mapping of CSV columns and MCAP topic fields to variables, and its checks.

use serde::{Deserialize, Serialize};

use super::units::Quantity;

/// A configuration value out of range: `[table] field: problem` (the estimate stages turn it into
/// `StageError::Config`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("[{table}] {field}: {problem}")]
pub struct ConfigError {
    /// The TOML table, e.g. `estimate.weather.csv`.
    pub table: String,
    /// The key.
    pub field: String,
    /// What is wrong and what is allowed.
    pub problem: String,
}

/// One CSV column mapped to a variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvColumn {
    /// Header name of the column.
    pub column: String,
    /// Unit of the values (see docs for the accepted names per variable, e.g. `degF`, `mph`, `in`).
    pub unit: String,
    /// Extra missing-value markers for this column (besides the table's `missing`).
    #[serde(default)]
    pub missing: Vec<String>,
    /// Lowest plausible value in the canonical unit (default: per variable, see docs).
    pub valid_min: Option<f64>,
    /// Highest plausible value in the canonical unit.
    pub valid_max: Option<f64>,
}

/// One numeric field of an MCAP topic mapped to a variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicField {
    /// Topic name.
    pub topic: String,
    /// Element index (`"0"`, `"1"`, ..) for `std_msgs/msg/Float64MultiArray`, or a JSON field
    /// (dotted path for nested objects) for `json` topics. Default `"0"`.
    #[serde(default = "zero")]
    pub field: String,
    /// Unit of the values.
    pub unit: String,
    /// Lowest plausible value in the canonical unit (default: per variable).
    pub valid_min: Option<f64>,
    /// Highest plausible value in the canonical unit.
    pub valid_max: Option<f64>,
}

fn zero() -> String {
    "0".into()
}

/// Where the time of a CSV row comes from. Left out of a table (the default: no columns), the rows
/// have no time: only a stage that accepts an untimed record (`estimate traffic`: a speed-density
/// scatter) takes it, through [`validate_csv_untimed`]; [`validate_csv`] refuses it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvTime {
    /// Columns joined with single spaces before parsing, e.g. `["date", "time"]`.
    pub columns: Vec<String>,
    /// Pattern of the joined text: `%Y %m %d %H %M %S` (numbers of any width), `%s` Unix seconds;
    /// other characters literal. E.g. `"%m/%d/%Y %H:%M"`, `"%Y-%m-%dT%H:%M:%SZ"`.
    pub format: String,
    /// Offset of the file's clock from UTC, h (0 for UTC, -7 for Arizona's MST).
    #[serde(default)]
    pub utc_offset_h: f64,
}

/// Keep only rows whose `column` equals `equals` (e.g. one station of a multi-station file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RowFilter {
    /// Header name.
    pub column: String,
    /// Required value.
    pub equals: String,
}

/// A CSV source: time, missing markers, optional row filter and the columns (`V`, one table per stage).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvSource<V> {
    /// Field delimiter (default `,`).
    #[serde(default = "comma")]
    pub delimiter: char,
    /// Time of each row (left out: none; see [`CsvTime`]).
    #[serde(default)]
    pub time: CsvTime,
    /// Missing-value markers of every column (default `["NA", "NaN", "nan", "-999"]`; an empty field is always missing).
    #[serde(default = "default_missing")]
    pub missing: Vec<String>,
    /// Optional row filter.
    pub filter: Option<RowFilter>,
    /// Column per variable.
    pub columns: V,
}

fn comma() -> char {
    ','
}

fn default_missing() -> Vec<String> {
    ["NA", "NaN", "nan", "-999"].iter().map(|s| s.to_string()).collect()
}

/// A mapping the readers can use (CSV column or topic field).
pub trait Mapping {
    /// Unit name.
    fn unit(&self) -> &str;
    /// Configured plausible range overrides.
    fn range(&self) -> (Option<f64>, Option<f64>);
    /// Human description of the source.
    fn describe(&self) -> String;
}

impl Mapping for CsvColumn {
    fn unit(&self) -> &str {
        &self.unit
    }
    fn range(&self) -> (Option<f64>, Option<f64>) {
        (self.valid_min, self.valid_max)
    }
    fn describe(&self) -> String {
        format!("column {} [{}]", self.column, self.unit)
    }
}

impl Mapping for TopicField {
    fn unit(&self) -> &str {
        &self.unit
    }
    fn range(&self) -> (Option<f64>, Option<f64>) {
        (self.valid_min, self.valid_max)
    }
    fn describe(&self) -> String {
        format!("topic {} field {} [{}]", self.topic, self.field, self.unit)
    }
}

/// Checks one mapping's unit and range (`table` and `var` name it in the message).
pub fn validate_mapping(m: &dyn Mapping, q: Quantity, table: &str, var: &str) -> Result<(), ConfigError> {
    let cfg = |problem: String| ConfigError { table: table.to_string(), field: var.to_string(), problem };
    if q.conversion(m.unit()).is_none() {
        return Err(cfg(format!("unit `{}` is not accepted for {var}; use one of: {}", m.unit(), q.unit_list())));
    }
    let (lo, hi) = resolved_range(m, q);
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(cfg(format!("valid_min {lo} must be finite and below valid_max {hi}")));
    }
    Ok(())
}

/// Checks a CSV source's time pattern, delimiter and offset.
pub fn validate_csv<V>(c: &CsvSource<V>, table: &str) -> Result<(), ConfigError> {
    let cfg = |field: &str, problem: String| ConfigError { table: table.to_string(), field: field.to_string(), problem };
    super::csv::check_time_format(&c.time.format).map_err(|p| cfg("time.format", p))?;
    if c.time.columns.is_empty() {
        return Err(cfg("time.columns", "name at least one column".into()));
    }
    if !(c.time.utc_offset_h.abs() <= 14.0) {
        return Err(cfg("time.utc_offset_h", format!("{} h is not a UTC offset (-14..14)", c.time.utc_offset_h)));
    }
    if c.delimiter == '"' || c.delimiter == '\n' {
        return Err(cfg("delimiter", "cannot be a quote or a line break".into()));
    }
    Ok(())
}

/// Checks a CSV source whose rows have no time (`time` left out): the delimiter, and no half-given time.
pub fn validate_csv_untimed<V>(c: &CsvSource<V>, table: &str) -> Result<(), ConfigError> {
    let cfg = |field: &str, problem: String| ConfigError { table: table.to_string(), field: field.to_string(), problem };
    if !c.time.columns.is_empty() {
        return validate_csv(c, table);
    }
    if !c.time.format.is_empty() {
        return Err(cfg("time.columns", "a time format without columns: name the columns, or leave `time` out for a record without time".into()));
    }
    if c.delimiter == '"' || c.delimiter == '\n' {
        return Err(cfg("delimiter", "cannot be a quote or a line break".into()));
    }
    Ok(())
}

pub(crate) fn resolved_range(m: &dyn Mapping, q: Quantity) -> (f64, f64) {
    let (dlo, dhi) = q.plausible();
    let (lo, hi) = m.range();
    (lo.unwrap_or(dlo), hi.unwrap_or(dhi))
}
