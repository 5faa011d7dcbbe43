//! Parameter uncertainty of the whole weather sOC by a block bootstrap over time (issue 13: "a block
//! bootstrap of the whole road and weather sOC for the rest"; `estimate weather --bootstrap N`). Pure:
//! the hourly columns in, replicate columns and a per-parameter summary out; the runner fits the
//! replicates in parallel. The shape follows the road bootstrap ([`crate::estimate::road::bootstrap`],
//! whose [`ParameterUncertainty`] entries it shares).
//!
//! Method (documented in `docs/estimate-weather-traffic.md`):
//! * The record's hourly grid is cut into **positions**: inside each run of one season (the season
//!   runs of the estimators, local months), consecutive blocks of `block_h` hours (a whole number of
//!   days, default 168 h = 7 days, longer than the synoptic time scale of 3-5 days that sets the
//!   temperature and humidity residuals' memory, 1 / (1 - phi) = 20-50 h), the first block ending at the
//!   first local midnight so that every later block starts at 00:00 local time.
//! * A replicate keeps the record's time axis and fills every position with the hours of a **donor**
//!   window drawn uniformly from the windows of the same length that start at the same hour of day,
//!   lie inside one run of the same season (in any year) and start within +-`window_days` (default 45) of the
//!   position's day of the year: the local (matched) block bootstrap of Paparoditis and Politis (2002)
//!   for a series whose distribution drifts slowly (here with the annual cycle). The diurnal cycle, the
//!   season and the annual phase of every hour are therefore kept.
//! * Temperature and relative humidity move the donor's **anomaly**, not its values: a replicate hour
//!   h filled from donor hour d gets x(d) - a(d) + a(h), where a is the point estimate's deterministic
//!   part (mean + daily + annual sinusoids, eq. 2.27). Donor and position share the hour of day, so only
//!   the annual term differs: 45 days away on a 9 degC annual cycle that is up to 7 degC, and copied
//!   values would put a level step at every seam (the AR(1) of the replicates' residuals then reads
//!   them as persistence: phi biased up by about one SE, and the annual amplitude flattened by the
//!   averaging over the window; measured in `tests/it/weather_bootstrap.rs`). The other variables
//!   (precipitation, wind) have no deterministic part and are copied.
//! * The first hour of every position is set missing: the estimators skip missing hours, so no AR(1)
//!   pair, VAR row or Markov transition spans a seam between two donors (1 / block_h of the hours lost).
//! * The pressure ARIMA is **not** refitted in the replicates: the Kalman filter predicts across a
//!   missing hour, and pressure's memory (days to weeks) is longer than any block that still leaves
//!   blocks to draw from, so every seam would be a jump of the size of the whole pressure spread and
//!   inflate sigma^2 several-fold. Its uncertainty is the observed-information SE in the sOC file's
//!   `standard_errors`.
//! * Block `k` of replicate `r` draws from the stream `StdRng(splitmix64(splitmix64(seed) ^ r))`, so
//!   replicates do not depend on the order of work or the thread count.
//! * Every numeric leaf under a fitted model's `params` (outside `pressure`) is a parameter: its
//!   standard error is the standard deviation over the replicates in which the model was fitted, its
//!   95 % interval the 2.5 % and 97.5 % quantiles (percentile interval).

use std::ops::Range;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

pub use crate::estimate::road::bootstrap::ParameterUncertainty;
use crate::estimate::road::bootstrap::{fitted_leaves, summarize_leaves};
use crate::models::season::{Season, season_runs};
use crate::models::weather::WeatherSoc;
use crate::oc::hash::splitmix64;

/// Format tag of the weather bootstrap document.
pub const FORMAT: &str = "opcycle.soc.weather.bootstrap/1";

/// Models not refitted in the replicates (see the module docs).
pub const NOT_RESAMPLED: &str = "pressure: not refitted in the replicates (its memory outlasts the blocks, so every seam would be a jump); its uncertainty is the observed-information SE in standard_errors";

/// `[estimate.weather.bootstrap]`: the block bootstrap of the whole weather sOC.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WeatherBootstrapConfig {
    /// Replicates (0: no bootstrap).
    pub replicates: usize,
    /// Block length, h: a whole number of days (24..=2160).
    pub block_h: usize,
    /// Half-width of the day-of-year window the donors are drawn from, days (1..=183; 183: anywhere in
    /// the season).
    pub window_days: f64,
    /// Seed of the replicate streams.
    pub seed: u64,
}

impl Default for WeatherBootstrapConfig {
    fn default() -> Self {
        WeatherBootstrapConfig { replicates: 0, block_h: 168, window_days: 45.0, seed: 1 }
    }
}

impl WeatherBootstrapConfig {
    /// True when no bootstrap is asked for.
    pub fn is_off(&self) -> bool {
        self.replicates == 0
    }

    /// The problem with these settings, if any (field, message).
    pub fn problem(&self) -> Option<(&'static str, String)> {
        if self.replicates > 10_000 {
            return Some(("bootstrap.replicates", format!("at most 10000, got {}", self.replicates)));
        }
        if !self.block_h.is_multiple_of(24) || !(24..=2160).contains(&self.block_h) {
            return Some(("bootstrap.block_h", format!("must be a whole number of days, 24..=2160 h, got {}", self.block_h)));
        }
        if !(1.0..=183.0).contains(&self.window_days) {
            return Some(("bootstrap.window_days", format!("must be 1..=183 days, got {}", self.window_days)));
        }
        None
    }
}

/// One position of the plan: its hours and the starts of its donor windows.
#[derive(Clone, Debug, PartialEq)]
pub struct Position {
    /// Hours of the grid it covers.
    pub hours: Range<usize>,
    /// Start hours of the donor windows (each `hours.len()` long), the position's own among them.
    pub donors: Vec<usize>,
}

fn local_day(t_s: i64, utc_offset_s: i64) -> i64 {
    (t_s + utc_offset_s).div_euclid(86_400)
}

fn hour_of_day(t_s: i64, utc_offset_s: i64) -> i64 {
    (t_s + utc_offset_s).rem_euclid(86_400) / 3600
}

/// Circular distance of two days in the year, days.
fn year_distance(d1: i64, d2: i64) -> f64 {
    const YEAR: f64 = 365.2425;
    let d = (d1 - d2) as f64;
    let r = d.rem_euclid(YEAR);
    r.min(YEAR - r)
}

/// The positions and their donors (see the module docs) of an hourly grid `t_s` (3600 s apart).
pub fn plan(t_s: &[i64], utc_offset_s: i64, block_h: usize, window_days: f64) -> Vec<Position> {
    let seasons: Vec<Season> = t_s.iter().map(|&t| Season::from_unix_s(t, utc_offset_s)).collect();
    let runs = season_runs(&seasons);
    let mut out = Vec::new();
    for (s, run) in &runs {
        let mut a = run.start;
        while a < run.end {
            let h0 = hour_of_day(t_s[a], utc_offset_s) as usize;
            let len = if h0 == 0 { block_h } else { 24 - h0 };
            let b = (a + len).min(run.end);
            let (day, hod) = (local_day(t_s[a], utc_offset_s), hour_of_day(t_s[a], utc_offset_s));
            let mut donors = Vec::new();
            for (s2, r2) in &runs {
                if s2 != s || r2.len() < b - a {
                    continue;
                }
                // Starts at the same hour of day, inside the run.
                let first = r2.start + ((hod - hour_of_day(t_s[r2.start], utc_offset_s)).rem_euclid(24) as usize);
                let mut c = first;
                while c + (b - a) <= r2.end {
                    if year_distance(local_day(t_s[c], utc_offset_s), day) <= window_days {
                        donors.push(c);
                    }
                    c += 24;
                }
            }
            if donors.is_empty() {
                donors.push(a);
            }
            out.push(Position { hours: a..b, donors });
            a = b;
        }
    }
    out
}

/// The random stream of replicate `r`.
pub fn replicate_rng(seed: u64, r: u64) -> StdRng {
    StdRng::seed_from_u64(splitmix64(splitmix64(seed) ^ r))
}

/// Replicate `r` of the columns: every position filled from a donor drawn from its stream, its first
/// hour set missing. A column with an `anchor` (the point estimate's deterministic part at every hour
/// of the grid, eq. 2.27) gets the donor's anomaly from it moved onto the position's hours,
/// x*(h) = x(d) - a(d) + a(h) (see the module docs); the others are copied.
pub fn resample(plan: &[Position], cols: &[Vec<f64>], anchors: &[Option<Vec<f64>>], seed: u64, r: u64) -> Vec<Vec<f64>> {
    let mut rng = replicate_rng(seed, r);
    let mut out: Vec<Vec<f64>> = cols.iter().map(|c| vec![f64::NAN; c.len()]).collect();
    for p in plan {
        let d = p.donors[rng.random_range(0..p.donors.len())];
        let len = p.hours.len();
        for (k, (o, c)) in out.iter_mut().zip(cols).enumerate() {
            let dst = &mut o[p.hours.start + 1..p.hours.end];
            dst.copy_from_slice(&c[d + 1..d + len]);
            if let Some(Some(a)) = anchors.get(k) {
                for (j, x) in dst.iter_mut().enumerate() {
                    *x += a[p.hours.start + 1 + j] - a[d + 1 + j];
                }
            }
        }
    }
    out
}

/// One bootstrap replicate's fitted models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeatherReplicate {
    /// Replicate index (its stream).
    pub index: u64,
    /// The weather sOC fitted to the replicate (pressure not fitted, see [`NOT_RESAMPLED`]).
    pub soc: WeatherSoc,
}

/// The bootstrap document written beside the sOC (`<stem>.weather.soc.bootstrap.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeatherBootstrap {
    /// Always [`FORMAT`].
    pub format: String,
    /// The input file name.
    pub input: String,
    /// Block length, h.
    pub block_h: usize,
    /// Half-width of the day-of-year window of the donors, days.
    pub window_days: f64,
    /// Positions the grid was cut into.
    pub n_blocks: usize,
    /// Replicates asked for.
    pub replicates: usize,
    /// Seed of the replicate streams.
    pub seed: u64,
    /// Models not refitted in the replicates, and why.
    pub not_resampled: Vec<String>,
    /// Replicates whose fit failed, with the reason.
    pub failed: Vec<String>,
    /// Every parameter of a fitted model (paths `soc.<model>...`, as in the sOC file), in document order.
    pub parameters: Vec<ParameterUncertainty>,
    /// The replicates' models (synth `--parameter-uncertainty` draws one per dOC).
    pub replicate_socs: Vec<WeatherReplicate>,
}

/// Numeric leaves under fitted models' `params` of `soc` (paths `soc.<model>...`, arrays by index or
/// item name), without the pressure model.
pub fn parameter_leaves(soc: &WeatherSoc) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    if let Ok(v) = serde_json::to_value(soc) {
        fitted_leaves("soc", &v, false, &mut out);
    }
    out.retain(|(p, _)| !p.starts_with("soc.pressure."));
    out
}

/// Per-parameter SE and percentile interval of the point estimate's parameters over the replicates.
pub fn summarize(point: &WeatherSoc, reps: &[WeatherReplicate]) -> Vec<ParameterUncertainty> {
    let reps: Vec<Vec<(String, f64)>> = reps.iter().map(|r| parameter_leaves(&r.soc)).collect();
    summarize_leaves(parameter_leaves(point), &reps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two years hourly from 2021-01-01 10:00 UTC at UTC+2: positions cover the grid without overlap,
    /// start at local midnight after the first, never cross a season run, and every donor starts at the
    /// position's hour of day, in its season, within the day-of-year window.
    #[test]
    fn plan_keeps_hour_of_day_season_and_year_phase() {
        let off = 7200;
        let t_s: Vec<i64> = (0..2 * 8760).map(|k| 1_609_495_200 + 3600 * k).collect();
        let p = plan(&t_s, off, 168, 15.0);
        assert_eq!(p[0].hours, 0..12, "the first block ends at local midnight");
        let mut next = 0;
        for pos in &p {
            assert_eq!(pos.hours.start, next);
            next = pos.hours.end;
            let s = Season::from_unix_s(t_s[pos.hours.start], off);
            assert_eq!(Season::from_unix_s(t_s[pos.hours.end - 1], off), s);
            for &d in &pos.donors {
                let end = d + pos.hours.len() - 1;
                assert_eq!(hour_of_day(t_s[d], off), hour_of_day(t_s[pos.hours.start], off));
                assert!((d..=end).all(|h| Season::from_unix_s(t_s[h], off) == s));
                assert!(year_distance(local_day(t_s[d], off), local_day(t_s[pos.hours.start], off)) <= 15.0);
            }
            assert!(pos.donors.contains(&pos.hours.start));
        }
        assert_eq!(next, t_s.len());
        // A week in mid-season has donors from both years.
        let mid = p.iter().find(|q| q.hours.len() == 168 && q.donors.len() > 20).expect("a position with many donors");
        assert!(mid.donors.iter().any(|&d| d + 8000 < mid.hours.start || d > mid.hours.start + 8000));
        // Replicates: seams missing, the rest copied from donors, the same for the same (seed, r).
        let x: Vec<f64> = (0..t_s.len()).map(|i| i as f64).collect();
        let a = resample(&p, std::slice::from_ref(&x), &[None], 3, 5);
        // Compared bit for bit (the seams are NaN, and NaN != NaN).
        let bits = |v: &[Vec<f64>]| v[0].iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(&a), bits(&resample(&p, std::slice::from_ref(&x), &[None], 3, 5)));
        assert_ne!(bits(&a), bits(&resample(&p, std::slice::from_ref(&x), &[None], 3, 6)));
        for pos in &p {
            assert!(a[0][pos.hours.start].is_nan());
            let d = a[0][pos.hours.start + 1..pos.hours.end].windows(2).all(|w| w[1] - w[0] == 1.0);
            assert!(d, "a donor's hours are consecutive");
        }
        // Anomalies: a column that is its anchor plus a constant is reproduced (up to rounding) at
        // every hour but the seams, whatever donor filled it; without the anchor it is not.
        let anchor: Vec<f64> = t_s.iter().map(|&t| 10.0 * ((t as f64 / 3600.0) * 2.0 * std::f64::consts::PI / 8766.0).sin()).collect();
        let y: Vec<f64> = anchor.iter().map(|a| a + 3.0).collect();
        let moved = resample(&p, std::slice::from_ref(&y), &[Some(anchor.clone())], 3, 5);
        let copied = resample(&p, std::slice::from_ref(&y), &[None], 3, 5);
        let worst = |v: &[f64]| v.iter().zip(&y).filter(|(a, _)| a.is_finite()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst(&moved[0]) < 1e-12, "{}", worst(&moved[0]));
        assert!(worst(&copied[0]) > 1.0, "{}", worst(&copied[0]));
        assert_eq!(moved[0].iter().filter(|x| x.is_nan()).count(), p.len());
    }
}
