//! The `[sim]` table of a pipeline TOML (settings of `opcycle sim`).

use serde::{Deserialize, Serialize};

/// Settings of `opcycle sim`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Time step, s (`1 / dt_s` an integer). 0.5 s converges to 0.3 % of fuel against 0.125 s on the
    /// VECTO cycles (see the tests); smaller steps cost time linearly.
    pub dt_s: f64,
    /// Resolution of the desired-speed profile, m.
    pub profile_step_m: f64,
    /// Number of histogram bins of the fuel distribution (shared by every vehicle).
    pub histogram_bins: usize,
    /// Quantiles reported for each vehicle's fuel distribution.
    pub quantiles: Vec<f64>,
    /// Write one MCAP per run (turn off for large fleets when only the distributions matter).
    pub write_run_mcap: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { dt_s: 0.5, profile_step_m: 2.0, histogram_bins: 20, quantiles: vec![0.05, 0.25, 0.5, 0.75, 0.95], write_run_mcap: true }
    }
}

impl SimConfig {
    /// Checks the ranges; no I/O.
    pub fn validate(&self) -> Result<(), String> {
        let per = 1.0 / self.dt_s;
        if !(self.dt_s > 0.0 && self.dt_s <= 1.0 && (per - per.round()).abs() < 1e-9) {
            return Err(format!("[sim] dt_s = {}: need 0 < dt_s <= 1 with 1/dt_s an integer", self.dt_s));
        }
        if !(self.profile_step_m.is_finite() && self.profile_step_m >= 0.1) {
            return Err(format!("[sim] profile_step_m = {}: need >= 0.1", self.profile_step_m));
        }
        if self.histogram_bins == 0 || self.histogram_bins > 10_000 {
            return Err(format!("[sim] histogram_bins = {}: need 1..=10000", self.histogram_bins));
        }
        if let Some(q) = self.quantiles.iter().find(|q| !(0.0..=1.0).contains(*q)) {
            return Err(format!("[sim] quantiles: {q} is not in 0..=1"));
        }
        Ok(())
    }
}
