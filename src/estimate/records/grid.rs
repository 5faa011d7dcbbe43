//! Regular time grids for the estimators: the hourly grid of the weather sOC (samples binned, never
//! interpolated; hours without data stay NaN), the common time base of several variables (traffic),
//! and the gap report.

use serde::{Deserialize, Serialize};

use super::csv::iso_utc;
use super::units::Quantity;
use super::var::{RawVar, Sample};

/// Longest record accepted, hours (200 years): guards against absurd timestamps.
pub const MAX_HOURS: usize = 200 * 8784;

/// One gap: consecutive grid steps without a value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// First missing step, ISO 8601 UTC.
    pub start_utc: String,
    /// Missing steps (hours on the weather grid).
    pub steps: usize,
}

/// Missing values of one variable on its grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GapReport {
    /// Grid steps from the first to the last step of the record.
    pub steps: usize,
    /// Steps with a value.
    pub valid: usize,
    /// Runs of missing steps.
    pub gaps: usize,
    /// Longest run, steps.
    pub longest_gap_steps: usize,
    /// Runs of at least one day.
    pub gaps_over_one_day: usize,
    /// The longest runs (at most 10), longest first.
    pub longest: Vec<Gap>,
}

/// Gap report of `x` on a grid starting at `t0_s` with step `step_s`.
pub fn gap_report(x: &[f64], t0_s: f64, step_s: f64) -> GapReport {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut start = None;
    for (i, v) in x.iter().enumerate() {
        match (v.is_finite(), start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                runs.push((s, i - s));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push((s, x.len() - s));
    }
    let day = (86_400.0 / step_s).round().max(1.0) as usize;
    let mut sorted = runs.clone();
    sorted.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    GapReport {
        steps: x.len(),
        valid: x.iter().filter(|v| v.is_finite()).count(),
        gaps: runs.len(),
        longest_gap_steps: sorted.first().map_or(0, |r| r.1),
        gaps_over_one_day: runs.iter().filter(|r| r.1 >= day).count(),
        longest: sorted.iter().take(10).map(|&(s, n)| Gap { start_utc: iso_utc(t0_s + s as f64 * step_s), steps: n }).collect(),
    }
}

/// Most common positive spacing between consecutive sample times, s (rounded to 1 ms); `None`
/// with fewer than two samples.
pub fn modal_step_s(samples: &[Sample]) -> Option<f64> {
    let mut d: Vec<i64> = samples.windows(2).map(|w| ((w[1].t_s - w[0].t_s) * 1000.0).round() as i64).filter(|&d| d > 0).collect();
    if d.is_empty() {
        return None;
    }
    d.sort_unstable();
    let (mut best, mut best_n, mut i) = (d[0], 0usize, 0usize);
    while i < d.len() {
        let j = d[i..].iter().position(|&x| x != d[i]).map_or(d.len(), |k| i + k);
        if j - i > best_n {
            best = d[i];
            best_n = j - i;
        }
        i = j;
    }
    Some(best as f64 / 1000.0)
}

#[derive(Debug)]
/// The hourly grid of a weather record: hour h covers [t0 + 3600 h, t0 + 3600 (h + 1)).
pub struct HourlyGrid {
    /// Start of the first hour, Unix s (UTC).
    pub t0_s: i64,
    /// Number of hours.
    pub hours: usize,
    /// Per variable (in the order given), the hourly values (NaN = no data).
    pub values: Vec<Vec<f64>>,
    /// Per variable, the modal sampling step of the input, s.
    pub step_s: Vec<Option<f64>>,
}

/// Bins every variable onto one hourly grid spanning all of them. Per hour: state variables
/// (temperature, humidity, pressure, speed) take the mean of the valid samples, the direction the
/// direction of the mean unit vector (a single sample is kept as is), precipitation the sum,
/// which is valid only when the hour holds as many valid samples as the input's modal step
/// implies (a partly missing hour is missing, not under-counted). Errors (as text): a variable
/// sampled more coarsely than hourly, or a span over [`MAX_HOURS`].
pub fn hourly(vars: &[RawVar]) -> Result<HourlyGrid, String> {
    let all = vars.iter().flat_map(|v| v.samples.iter());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(s.t_s), b.max(s.t_s)));
    if !(lo <= hi) {
        return Err("no samples".into());
    }
    let t0 = (lo / 3600.0).floor() as i64 * 3600;
    let span = ((hi - t0 as f64) / 3600.0).floor() + 1.0;
    if !(span <= MAX_HOURS as f64) {
        return Err(format!("the record spans {span:.0} hours ({} to {}): more than 200 years; check the time columns", iso_utc(lo), iso_utc(hi)));
    }
    let hours = span as usize;
    let mut values = Vec::new();
    let mut steps = Vec::new();
    for v in vars {
        let step = modal_step_s(&v.samples);
        if let Some(s) = step
            && s > 3600.0 + 1e-6
        {
            return Err(format!("{} is sampled every {s} s: the weather sOC needs hourly or finer data", v.name));
        }
        let expected = step.map_or(1.0, |s| (3600.0 / s).round().max(1.0));
        let mut sum = vec![0.0; hours];
        let mut sin = vec![0.0; hours];
        let mut cos = vec![0.0; hours];
        let mut n = vec![0u32; hours];
        let mut first = vec![f64::NAN; hours];
        for s in &v.samples {
            if !s.v.is_finite() {
                continue;
            }
            let h = ((s.t_s - t0 as f64) / 3600.0).floor() as usize;
            if n[h] == 0 {
                first[h] = s.v;
            }
            n[h] += 1;
            sum[h] += s.v;
            if v.quantity == Quantity::Direction {
                sin[h] += s.v.to_radians().sin();
                cos[h] += s.v.to_radians().cos();
            }
        }
        let col: Vec<f64> = (0..hours)
            .map(|h| match (n[h], v.quantity) {
                (0, _) => f64::NAN,
                (1, Quantity::Precipitation) if expected <= 1.0 => first[h],
                (_, Quantity::Precipitation) => {
                    if f64::from(n[h]) >= expected {
                        sum[h]
                    } else {
                        f64::NAN
                    }
                }
                (1, _) => first[h],
                (_, Quantity::Direction) => {
                    if sin[h].hypot(cos[h]) < 1e-9 * f64::from(n[h]) {
                        f64::NAN
                    } else {
                        sin[h].atan2(cos[h]).to_degrees().rem_euclid(360.0)
                    }
                }
                (k, _) => sum[h] / f64::from(k),
            })
            .collect();
        values.push(col);
        steps.push(step);
    }
    Ok(HourlyGrid { t0_s: t0, hours, values, step_s: steps })
}

/// The union of the variables' sample times (sorted), and per variable its values on it (NaN
/// where the variable has no sample at that time). CSV columns share their row times already.
pub fn common_times(vars: &[RawVar]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut t: Vec<f64> = vars.iter().flat_map(|v| v.samples.iter().map(|s| s.t_s)).collect();
    t.sort_by(f64::total_cmp);
    t.dedup();
    let cols = vars
        .iter()
        .map(|v| {
            let mut col = vec![f64::NAN; t.len()];
            let mut j = 0;
            for s in &v.samples {
                while t[j] < s.t_s {
                    j += 1;
                }
                col[j] = s.v;
            }
            col
        })
        .collect();
    (t, cols)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::records::var::VarReport;

    fn var(name: &'static str, q: Quantity, s: &[(f64, f64)]) -> RawVar {
        RawVar {
            name,
            quantity: q,
            samples: s.iter().enumerate().map(|(i, &(t_s, v))| Sample { t_s, v, at: i as u32 }).collect(),
            report: VarReport {
                variable: name.into(),
                source: String::new(),
                unit: String::new(),
                samples: 0,
                missing: 0,
                unparseable: 0,
                implausible: 0,
                valid_range: [0.0, 1.0],
                gaps: None,
            },
        }
    }

    #[test]
    fn binning_rules() {
        let t0 = 1_356_998_400.0;
        // 30-min temperature with a missing half hour; 30-min precipitation; direction around north.
        let temp = var(
            "temperature",
            Quantity::Temperature,
            &[(t0, 1.0), (t0 + 1800.0, 3.0), (t0 + 3600.0, 5.0), (t0 + 5400.0, f64::NAN), (t0 + 3.0 * 3600.0, 7.0)],
        );
        let rain = var("precipitation", Quantity::Precipitation, &[(t0, 0.5), (t0 + 1800.0, 0.25), (t0 + 3600.0, 1.0), (t0 + 5400.0, f64::NAN)]);
        let dir = var("wind_direction", Quantity::Direction, &[(t0, 350.0), (t0 + 1800.0, 10.0), (t0 + 3600.0, 360.0)]);
        let g = hourly(&[temp, rain, dir]).unwrap();
        assert_eq!((g.t0_s, g.hours), (t0 as i64, 4));
        assert_eq!(g.values[0][..2], [2.0, 5.0]);
        assert!(g.values[0][2].is_nan() && g.values[0][3] == 7.0);
        assert_eq!(g.values[1][0], 0.75);
        assert!(g.values[1][1].is_nan(), "partly missing hour of precipitation is missing");
        assert!(g.values[2][0] < 1e-9 || (g.values[2][0] - 360.0).abs() < 1e-9);
        assert_eq!(g.values[2][1], 360.0);
        let r = gap_report(&g.values[0], t0, 3600.0);
        assert_eq!((r.steps, r.valid, r.gaps, r.longest_gap_steps), (4, 3, 1, 1));
        assert_eq!(r.longest[0].start_utc, "2013-01-01T02:00:00Z");
        let coarse = var("pressure", Quantity::Pressure, &[(t0, 1.0), (t0 + 10800.0, 2.0), (t0 + 21600.0, 3.0)]);
        assert!(hourly(&[coarse]).unwrap_err().contains("hourly or finer"));
    }

    #[test]
    fn union_of_times() {
        let a = var("density", Quantity::Density, &[(0.0, 1.0), (300.0, 2.0)]);
        let b = var("speed", Quantity::TrafficSpeed, &[(300.0, 5.0), (600.0, 6.0)]);
        let (t, c) = common_times(&[a, b]);
        assert_eq!(t, vec![0.0, 300.0, 600.0]);
        assert!(c[0][2].is_nan() && c[1][0].is_nan() && c[1][1] == 5.0);
        assert_eq!(modal_step_s(&var("x", Quantity::Flow, &[(0.0, 0.0), (300.0, 0.0), (600.0, 0.0), (4000.0, 0.0)]).samples), Some(300.0));
    }
}
