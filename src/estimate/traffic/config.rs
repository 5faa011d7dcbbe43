//! The `[estimate.traffic]` table of a pipeline TOML: the detector record's mapping (CSV columns or MCAP
//! topic fields); `deny_unknown_fields`, checked by `validate` without I/O, once, when the pipeline is
//! loaded.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::models::traffic::DiagramRule;

use crate::estimate::records::mapping::{ConfigError, CsvColumn, CsvSource, Mapping, TopicField, validate_csv_untimed, validate_mapping};
use crate::estimate::records::units::Quantity;
use crate::estimate::records::var::VarSpec;

/// The traffic variables (per lane) and where each comes from. Density may be left out when
/// flow and speed are given (density = flow / speed), speed when flow and density are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficColumns<C> {
    /// Density (`veh/km`, `veh/mi`), per lane.
    pub density: Option<C>,
    /// Space-mean speed (`km/h`, `mph`, `m/s`).
    pub speed: Option<C>,
    /// Flow (`veh/h`, `veh/min`), per lane.
    pub flow: Option<C>,
    /// Posted speed limit at the detector (`km/h`, `mph`, `m/s`), optional (Sect. 2.3.4: density per
    /// road type, speed sign and season). Every row must carry a valid limit.
    pub speed_limit: Option<C>,
}

impl<C> TrafficColumns<C> {
    pub(crate) fn specs(&self) -> Vec<VarSpec<'_, C>> {
        [("density", Quantity::Density, &self.density), ("speed", Quantity::TrafficSpeed, &self.speed), ("flow", Quantity::Flow, &self.flow)]
            .into_iter()
            .filter_map(|(name, quantity, m)| m.as_ref().map(|map| VarSpec { name, quantity, map }))
            .chain(self.speed_limit.as_ref().map(|map| VarSpec { name: "speed_limit", quantity: Quantity::TrafficSpeed, map }))
            .collect()
    }
}

/// The `[estimate.traffic]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficStageConfig {
    /// Local standard time of the detectors, h from UTC (hour of day of eq. 2.37, season). Default 0.
    #[serde(default)]
    pub local_utc_offset_h: f64,
    /// Mapping for `.csv` (and any non-`.mcap`) inputs.
    pub csv: Option<CsvSource<TrafficColumns<CsvColumn>>>,
    /// Mapping for `.mcap` inputs.
    pub mcap: Option<TrafficColumns<TopicField>>,
    /// Fundamental diagram: `greenshields` (eq. 2.39, the default), `greenberg`, `underwood`,
    /// `triangular`, or `auto` (lowest AIC on the same speed residuals). Every candidate is fitted and
    /// reported whatever the choice.
    #[serde(default)]
    pub diagram: DiagramRule,
    /// Posted speed limit per road type (the `ROAD_TYPE` of `ROAD_TYPE=FILE`), km/h, for records
    /// without a `speed_limit` column (a mapped column wins).
    #[serde(default)]
    pub speed_limits_kmph: BTreeMap<String, f64>,
}

fn check_columns<C: Mapping>(c: &TrafficColumns<C>, table: &str) -> Result<(), ConfigError> {
    for s in c.specs() {
        validate_mapping(s.map, s.quantity, table, s.name)?;
    }
    let n = [c.density.is_some(), c.speed.is_some(), c.flow.is_some()].iter().filter(|b| **b).count();
    if n < 2 {
        return Err(ConfigError {
            table: table.into(),
            field: "density".into(),
            problem: "map two of density, speed and flow (the third is derived: flow = density x speed)".into(),
        });
    }
    Ok(())
}

impl TrafficStageConfig {
    /// Checks everything before any file is read.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.local_utc_offset_h.abs() <= 14.0) {
            return Err(ConfigError {
                table: "estimate.traffic".into(),
                field: "local_utc_offset_h".into(),
                problem: format!("{} h is not a UTC offset (-14..14)", self.local_utc_offset_h),
            });
        }
        if self.csv.is_none() && self.mcap.is_none() {
            return Err(ConfigError {
                table: "estimate.traffic".into(),
                field: "csv".into(),
                problem: "give a [estimate.traffic.csv] or [estimate.traffic.mcap] mapping".into(),
            });
        }
        for (road, v) in &self.speed_limits_kmph {
            if !(v.is_finite() && *v > 0.0 && *v <= 250.0) {
                return Err(ConfigError {
                    table: "estimate.traffic.speed_limits_kmph".into(),
                    field: road.clone(),
                    problem: format!("{v} km/h is not a posted speed limit (0 < limit <= 250)"),
                });
            }
        }
        if let Some(c) = &self.csv {
            // `time` left out: an untimed speed-density scatter (the diagram alone).
            validate_csv_untimed(c, "estimate.traffic.csv")?;
            check_columns(&c.columns, "estimate.traffic.csv.columns")?;
        }
        if let Some(c) = &self.mcap {
            check_columns(c, "estimate.traffic.mcap")?;
        }
        Ok(())
    }
}
