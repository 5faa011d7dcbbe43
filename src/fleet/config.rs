//! The `[run]` table of a pipeline TOML: what `opcycle run` reads, compares and where it writes.
//! Paths are relative to the pipeline file. `validate()` checks shapes and ranges without I/O and
//! names the key; the stages' own tables (`[ingest]`, `[classify]`, `[estimate.*]`, `[synth]`,
//! `[sim]`) configure each stage as they do for the single commands.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Which reference missions of the matrix get synthetic sets (thesis Sect. 3.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceRule {
    /// Every reference: one per topography class present, and the overall mode cell's.
    #[default]
    All,
    /// Only the per-class references.
    Class,
    /// Only the overall mode cell's reference.
    ModeCell,
}

/// A weather or traffic source: station/detector records fitted by `estimate`, or an sOC JSON.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SourceConfig {
    /// Weather: station record files (CSV or MCAP), fitted with `[estimate.weather]`; the first is
    /// used. Traffic: `road=file` pairs (`mainline=detector.csv`), fitted with `[estimate.traffic]`.
    pub records: Vec<String>,
    /// An sOC JSON written by `opcycle estimate weather|traffic`, used as it is.
    pub soc: Option<PathBuf>,
}

impl SourceConfig {
    /// True when neither records nor an sOC is given (the model stays absent in every dOC).
    pub fn is_empty(&self) -> bool {
        self.records.is_empty() && self.soc.is_none()
    }
}

/// `[run]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Output folder (`--out` overrides it).
    pub out: Option<PathBuf>,
    /// The customers' logs: folders searched recursively for `*.mcap`
    /// (layout `<customer>/<vehicle>/<log>.mcap` unless the logs carry identity metadata), or files.
    pub logs: Vec<PathBuf>,
    /// Which reference missions get a synthetic set.
    pub references: ReferenceRule,
    /// Where a reference mission's own sOC lacks a model, take it from the pool of the customer's
    /// missions of the same topography class, then from all the customer's missions (see
    /// docs/run.md); false leaves such models absent.
    pub pool_missing_models: bool,
    /// Vehicle TOML files compared by simulation (at least one; two for a winner).
    pub vehicles: Vec<PathBuf>,
    /// Weather source.
    pub weather: SourceConfig,
    /// Traffic source.
    pub traffic: SourceConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            out: None,
            logs: Vec::new(),
            references: ReferenceRule::All,
            pool_missing_models: true,
            vehicles: Vec::new(),
            weather: SourceConfig::default(),
            traffic: SourceConfig::default(),
        }
    }
}

impl RunConfig {
    /// Checks the table (no I/O). `used` is false when the pipeline is not given to `opcycle run`
    /// (then an empty table is fine).
    pub fn validate(&self, used: bool) -> Result<(), String> {
        for (what, s) in [("weather", &self.weather), ("traffic", &self.traffic)] {
            if !s.records.is_empty() && s.soc.is_some() {
                return Err(format!("[run.{what}]: give either records or soc, not both"));
            }
        }
        if self.traffic.records.iter().any(|r| r.trim().is_empty()) {
            return Err("[run.traffic] records: an entry is empty; use road=file or file".into());
        }
        if !used {
            return Ok(());
        }
        if self.logs.is_empty() {
            return Err("[run] logs: name at least one log folder or file".into());
        }
        if self.vehicles.is_empty() {
            return Err("[run] vehicles: name at least one vehicle TOML (two to compare)".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_checked_and_names_the_key() {
        let mut c = RunConfig::default();
        assert!(c.validate(false).is_ok());
        assert!(c.validate(true).unwrap_err().contains("logs"));
        c.logs.push("x".into());
        assert!(c.validate(true).unwrap_err().contains("vehicles"));
        c.vehicles.push("v.toml".into());
        assert!(c.validate(true).is_ok());
        c.weather = SourceConfig { records: vec!["a.csv".into()], soc: Some("w.json".into()) };
        assert!(c.validate(false).unwrap_err().contains("[run.weather]"));
        let e = toml::from_str::<RunConfig>("logz = []").unwrap_err().to_string();
        assert!(e.contains("unknown field"), "{e}");
    }
}
