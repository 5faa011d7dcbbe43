//! Streaming accumulation of decoded samples into compact time bins.
//!
//! Ingest never holds the raw messages: each sample goes into its signal's bin (mean per bin of
//! `time_step_s`), wheel speed is integrated to distance at full rate, and bus activity is
//! counted per bin. Memory grows with the log's duration divided by the bin width, not with its
//! message count (a one-hour log at 1 s bins is about 3,600 bins per signal).

use std::collections::BTreeMap;

use crate::oc::{GnssFix, Signal};

/// Bin-mean accumulator of one signal.
#[derive(Clone, Debug, Default)]
pub struct Binned {
    /// (bin index, sum, count), bins increasing.
    pub bins: Vec<(i64, f64, u32)>,
    /// Log time of the latest sample, ns.
    pub last_t_ns: u64,
}

impl Binned {
    /// Adds a sample to bin `bin`; returns false when the bin lies before the last bin by more
    /// than `back_bins` (time went backwards: the caller drops and reports it).
    pub fn push(&mut self, bin: i64, t_ns: u64, v: f64, back_bins: i64) -> bool {
        match self.bins.last_mut() {
            Some(last) if last.0 == bin => {
                last.1 += v;
                last.2 += 1;
            }
            Some(last) if last.0 > bin => {
                if last.0 - bin > back_bins {
                    return false;
                }
                // Small reordering: find the bin (searching from the back) or insert it.
                match self.bins.binary_search_by_key(&bin, |b| b.0) {
                    Ok(i) => {
                        self.bins[i].1 += v;
                        self.bins[i].2 += 1;
                    }
                    Err(i) => self.bins.insert(i, (bin, v, 1)),
                }
                return true;
            }
            _ => self.bins.push((bin, v, 1)),
        }
        self.last_t_ns = self.last_t_ns.max(t_ns);
        true
    }

    /// Dense bin means over bins `b0 .. b0 + n` (NaN where empty).
    pub fn dense(&self, b0: i64, n: usize) -> Vec<f64> {
        let mut out = vec![f64::NAN; n];
        for &(b, s, c) in &self.bins {
            let i = b - b0;
            if i >= 0 && (i as usize) < n && c > 0 {
                out[i as usize] = s / c as f64;
            }
        }
        out
    }
}

/// Integrates wheel-based speed to distance at the full sample rate (trapezoid rule).
#[derive(Clone, Debug, Default)]
pub struct WheelIntegrator {
    last: Option<(u64, f64)>,
    /// Distance increments per bin, m: (bin, metres).
    pub inc: Vec<(i64, f64)>,
    /// Sample gaps longer than the integration limit: (from ns, to ns).
    pub gaps: Vec<(u64, u64)>,
}

impl WheelIntegrator {
    /// Adds a speed sample (m/s) at `t_ns` falling into `bin`.
    pub fn push(&mut self, t_ns: u64, bin: i64, speed_mps: f64, max_gap_ns: u64) {
        if let Some((t0, v0)) = self.last {
            if t_ns <= t0 {
                return;
            }
            let dt = t_ns - t0;
            if dt <= max_gap_ns {
                let d = 0.5 * (v0 + speed_mps) * dt as f64 * 1e-9;
                match self.inc.last_mut() {
                    Some(last) if last.0 == bin => last.1 += d,
                    _ => self.inc.push((bin, d)),
                }
            } else {
                self.gaps.push((t0, t_ns));
            }
        }
        self.last = Some((t_ns, speed_mps));
    }
}

/// A map attribute change: speed limit and road type from an external map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapAttr {
    /// Log time, ns.
    pub t_ns: u64,
    /// Speed limit, m/s (NaN when not given).
    pub speed_limit_mps: f64,
    /// Road type code (NaN when not given): 0 urban, 1 rural, 2 motorway (see `road_type_code`).
    pub road_type: f64,
}

/// Maps a road-type name to its code: `urban` 0, `rural` 1, `motorway` 2; other names None.
pub fn road_type_code(name: &str) -> Option<f64> {
    match name.to_ascii_lowercase().as_str() {
        "urban" => Some(0.0),
        "rural" => Some(1.0),
        "motorway" | "highway" => Some(2.0),
        _ => None,
    }
}

/// Everything collected from one log in one pass.
#[derive(Debug, Default)]
pub struct Collected {
    /// Bin width, ns.
    pub step_ns: u64,
    /// Per-signal bins.
    pub signals: BTreeMap<Signal, Binned>,
    /// Wheel distance.
    pub wheel: WheelIntegrator,
    /// Messages per bin on the vehicle bus (CAN frames and decoded vehicle signals).
    pub activity: Binned,
    /// GNSS fixes in log-time order (time = log time).
    pub fixes: Vec<GnssFix>,
    /// Map attribute changes.
    pub map_attrs: Vec<MapAttr>,
    /// Map point events: (log time ns, kind, lat, lon).
    pub map_events: Vec<(u64, crate::oc::EventKind, f64, f64)>,
    /// Identity from the log's metadata, if any: (customer, vehicle, log_id).
    pub identity: Option<(Option<String>, Option<String>, Option<String>)>,
    /// Per-topic counters for the report.
    pub topics: BTreeMap<String, TopicStats>,
    /// VIN and component identification sent on the bus (J1939 PGN 65260 / 65259, via TP).
    pub vehicle_id: crate::formats::can::j1939::VehicleIdentification,
}

/// What happened on one topic.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct TopicStats {
    /// Schema name.
    pub schema: String,
    /// Messages seen.
    pub messages: u64,
    /// Messages that could not be decoded (skipped).
    pub undecodable: u64,
    /// Values marked "not available" or "error" by the sender (J1939), skipped.
    pub not_available: u64,
    /// Values outside the signal's plausible range or not finite, skipped.
    pub out_of_range: u64,
    /// Samples whose log time went backwards by more than the tolerance, skipped.
    pub backwards: u64,
    /// Log time of the first problem, ns.
    pub first_problem_ns: Option<u64>,
    /// True when the topic was ignored (unknown schema, not mapped).
    pub ignored: bool,
}

impl TopicStats {
    /// Remembers the time of the first problem.
    pub fn problem(&mut self, t_ns: u64) {
        if self.first_problem_ns.is_none() {
            self.first_problem_ns = Some(t_ns);
        }
    }
}

/// Plausible physical range of each canonical signal; values outside are dropped.
pub fn plausible(signal: Signal, v: f64) -> bool {
    use Signal::*;
    let (lo, hi) = match signal {
        WheelSpeedMps | SpeedLimitMps => (0.0, 70.0),
        EngineSpeedRpm => (0.0, 5000.0),
        EngineTorquePct | DriverDemandTorquePct => (-125.0, 125.0),
        FuelRateLph => (0.0, 400.0),
        BarometricPressureKpa => (40.0, 115.0),
        AmbientTempC => (-60.0, 70.0),
        LatitudeDeg => (-90.0, 90.0),
        LongitudeDeg => (-180.0, 180.0),
        AltitudeM => (-500.0, 9000.0),
        TotalDistanceM => (0.0, 2.2e10),
        CombinationWeightKg => (0.0, 250_000.0),
        CurrentGear => (-20.0, 40.0),
        YawRateRadps => (-3.0, 3.0),
        RoadTypeCode => (0.0, 10.0),
    };
    v.is_finite() && v >= lo && v <= hi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binned_means_and_backwards() {
        let mut b = Binned::default();
        assert!(b.push(0, 0, 1.0, 2));
        assert!(b.push(0, 1, 3.0, 2));
        assert!(b.push(2, 2, 5.0, 2));
        assert!(b.push(1, 3, 7.0, 2)); // small reorder: inserted
        assert!(!b.push(-5, 4, 9.0, 2)); // far backwards: refused
        assert_eq!(b.dense(0, 3), vec![2.0, 7.0, 5.0]);
    }

    #[test]
    fn wheel_integration_is_trapezoid_and_records_gaps() {
        let mut w = WheelIntegrator::default();
        w.push(0, 0, 10.0, 1_000_000_000);
        w.push(500_000_000, 0, 20.0, 1_000_000_000);
        w.push(5_000_000_000, 5, 20.0, 1_000_000_000);
        assert_eq!(w.inc.len(), 1);
        assert!((w.inc[0].1 - 7.5).abs() < 1e-12);
        assert_eq!(w.gaps, vec![(500_000_000, 5_000_000_000)]);
    }
}
