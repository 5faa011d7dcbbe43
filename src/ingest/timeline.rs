//! The whole log on one dense time base, after the streaming pass, and its split into missions.
//!
//! Mission rule (documented in `docs/ingest.md`): the log is split wherever
//! - the vehicle bus is silent, or the engine speed reads below 100 rpm, for at least
//!   `key_off_gap_s` (a key-off), or
//! - the truck stands still (speed below `standstill_speed_mps`) for at least `long_standstill_s`
//!   with the engine running (a long standstill);
//!
//! each stretch between splits is a mission; missions shorter than `min_mission_m` are dropped
//! with a warning.

use std::collections::BTreeMap;

use super::accumulate::Collected;
use super::config::IngestConfig;
use crate::oc::Signal;

/// First and last sample time of everything collected, ns.
pub fn span_ns(c: &Collected) -> Option<(u64, u64)> {
    let mut lo = u64::MAX;
    let mut hi = 0u64;
    let bins = c.signals.values().chain(std::iter::once(&c.activity));
    for b in bins {
        if let (Some(f), Some(l)) = (b.bins.first(), b.bins.last()) {
            lo = lo.min(f.0 as u64 * c.step_ns);
            hi = hi.max(l.0 as u64 * c.step_ns);
        }
    }
    for f in &c.fixes {
        lo = lo.min(f.t_ns);
        hi = hi.max(f.t_ns);
    }
    (lo <= hi).then_some((lo, hi))
}

/// Dense per-bin view of one log.
#[derive(Clone, Debug)]
pub struct Timeline {
    /// Absolute index of bin 0 (bin k covers `[(b0 + k) step, (b0 + k + 1) step)`).
    pub b0: i64,
    /// Bin width, ns.
    pub step_ns: u64,
    /// Dense bin means per signal.
    pub series: BTreeMap<Signal, Vec<f64>>,
    /// Vehicle-bus messages per bin.
    pub activity: Vec<f64>,
    /// Distance driven per bin, m.
    pub dist_inc: Vec<f64>,
    /// Which source `dist_inc` comes from: `wheel`, `odometer` or `gnss`.
    pub distance_source: &'static str,
    /// Warnings raised while building the timeline.
    pub warnings: Vec<String>,
}

impl Timeline {
    /// Number of bins.
    pub fn len(&self) -> usize {
        self.activity.len()
    }

    /// True when there are no bins.
    pub fn is_empty(&self) -> bool {
        self.activity.is_empty()
    }

    /// Start time of bin `k`, ns.
    pub fn bin_start_ns(&self, k: usize) -> u64 {
        (self.b0 + k as i64) as u64 * self.step_ns
    }

    /// Bin containing time `t_ns` (clamped).
    pub fn bin_of(&self, t_ns: u64) -> usize {
        let b = (t_ns / self.step_ns) as i64 - self.b0;
        b.clamp(0, self.len() as i64 - 1) as usize
    }

    /// A signal's dense values, if present.
    pub fn get(&self, s: Signal) -> Option<&[f64]> {
        self.series.get(&s).map(|v| v.as_slice())
    }

    /// Builds the timeline from the pass; `gnss_inc` gives per-bin GNSS distance when no vehicle
    /// distance exists. Returns None when the log holds no usable samples at all.
    pub fn build(c: &Collected, cfg: &IngestConfig) -> Option<Timeline> {
        let mut lo = i64::MAX;
        let mut hi = i64::MIN;
        for b in c.signals.values() {
            if let (Some(f), Some(l)) = (b.bins.first(), b.bins.last()) {
                lo = lo.min(f.0);
                hi = hi.max(l.0);
            }
        }
        if let (Some(f), Some(l)) = (c.activity.bins.first(), c.activity.bins.last()) {
            lo = lo.min(f.0);
            hi = hi.max(l.0);
        }
        let step_ns = c.step_ns;
        let fix_bins = c.fixes.iter().map(|f| (f.t_ns / step_ns) as i64);
        let vehicle_data = lo <= hi;
        for b in fix_bins.clone() {
            lo = lo.min(b);
            hi = hi.max(b);
        }
        if lo > hi {
            return None;
        }
        let n = (hi - lo + 1) as usize;
        let series: BTreeMap<Signal, Vec<f64>> = c.signals.iter().map(|(s, b)| (*s, b.dense(lo, n))).collect();
        let mut activity: Vec<f64> = c.activity.dense(lo, n).iter().map(|&x| if x.is_nan() { 0.0 } else { 1.0 }).collect();
        if !vehicle_data {
            for b in fix_bins {
                activity[(b - lo) as usize] = 1.0;
            }
        }
        let mut tl = Timeline { b0: lo, step_ns, series, activity, dist_inc: vec![0.0; n], distance_source: "wheel", warnings: Vec::new() };
        tl.distance(c, cfg);
        Some(tl)
    }

    fn distance(&mut self, c: &Collected, cfg: &IngestConfig) {
        let n = self.len();
        let odo = self.series.get(&Signal::TotalDistanceM).cloned();
        let odo_at = |odo: &Vec<f64>, k: usize| -> Option<f64> {
            // nearest finite odometer value within two bins
            (0..=2).flat_map(|d| [k.checked_sub(d), Some(k + d)]).flatten().filter(|&i| i < n).map(|i| odo[i]).find(|v| v.is_finite())
        };
        if self.series.contains_key(&Signal::WheelSpeedMps) {
            self.distance_source = "wheel";
            for &(b, d) in &c.wheel.inc {
                let k = b - self.b0;
                if k >= 0 && (k as usize) < n {
                    self.dist_inc[k as usize] += d;
                }
            }
            let speed = self.series.get(&Signal::WheelSpeedMps).cloned().unwrap_or_default();
            for &(t0, t1) in &c.wheel.gaps {
                let (k0, k1) = (self.bin_of(t0), self.bin_of(t1));
                if k1 <= k0 {
                    continue;
                }
                let dt = (t1 - t0) as f64 * 1e-9;
                let by_odo = odo.as_ref().and_then(|o| Some(odo_at(o, k1)? - odo_at(o, k0)?)).filter(|d| *d >= 0.0 && *d <= 70.0 * dt + 10.0);
                let (d, how) = match by_odo {
                    Some(d) => (d, "odometer"),
                    None => {
                        let v0 = speed[k0];
                        let v1 = speed[k1];
                        let v = 0.5 * (if v0.is_finite() { v0 } else { 0.0 } + if v1.is_finite() { v1 } else { 0.0 });
                        (v * dt, "end speeds")
                    }
                };
                if d > 1.0 {
                    self.warnings
                        .push(format!("wheel speed missing for {dt:.1} s from log time {:.3} s: {d:.0} m filled from the {how}", t0 as f64 * 1e-9));
                }
                let share = d / (k1 - k0) as f64;
                for k in k0..k1 {
                    self.dist_inc[k + 1] += share;
                }
            }
        } else if let Some(o) = odo {
            self.distance_source = "odometer";
            self.warnings.push("no wheel-based speed (CCVS1): distance from the odometer (VDHR, 5 m resolution)".into());
            let mut last: Option<f64> = None;
            for (k, v) in o.iter().enumerate() {
                if v.is_finite() {
                    if let Some(l) = last {
                        let d = v - l;
                        if (0.0..=70.0 * 10.0).contains(&d) {
                            self.dist_inc[k] = d;
                        }
                    }
                    last = Some(*v);
                }
            }
        } else {
            self.distance_source = "gnss";
            self.warnings.push("no wheel speed and no odometer: distance from the GNSS track".into());
            let track = super::gnss::clean_track(&c.fixes, cfg.gnss_jump_margin_m, |a, b| 45.0 * (b - a) as f64 * 1e-9);
            for w in track.fixes.windows(2) {
                let d = super::gnss::haversine_m(w[0].lat_deg, w[0].lon_deg, w[1].lat_deg, w[1].lon_deg);
                let k = self.bin_of(w[1].t_ns);
                self.dist_inc[k] += d;
            }
        }
    }

    /// Splits into missions: `(first bin, end bin exclusive, end reason)`.
    pub fn missions(&self, cfg: &IngestConfig) -> Vec<(usize, usize, &'static str)> {
        let n = self.len();
        let step_s = self.step_ns as f64 * 1e-9;
        let engine = self.get(Signal::EngineSpeedRpm);
        let speed = self.speed();
        let alive: Vec<bool> = (0..n).map(|k| self.activity[k] > 0.0 && !engine.is_some_and(|e| e[k] < 100.0)).collect();
        let key_off_bins = (cfg.key_off_gap_s / step_s).ceil() as usize;
        let long_bins = (cfg.long_standstill_s / step_s).ceil() as usize;
        // mark split bins
        let mut split: Vec<Option<&'static str>> = vec![None; n];
        let mut k = 0;
        while k < n {
            if !alive[k] {
                let s = k;
                while k < n && !alive[k] {
                    k += 1;
                }
                // Short dead runs inside a mission are data gaps, not key-offs; the log's ends are trimmed.
                if k - s >= key_off_bins || s == 0 || k == n {
                    split[s..k].iter_mut().for_each(|x| *x = Some("key_off"));
                }
            } else {
                k += 1;
            }
        }
        let still = |k: usize| alive[k] && speed.get(k).is_some_and(|v| *v < cfg.standstill_speed_mps);
        let mut k = 0;
        while k < n {
            if still(k) {
                let s = k;
                while k < n && still(k) {
                    k += 1;
                }
                if k - s >= long_bins {
                    split[s..k].iter_mut().for_each(|x| {
                        if x.is_none() {
                            *x = Some("long_standstill")
                        }
                    });
                }
            } else {
                k += 1;
            }
        }
        let mut out = Vec::new();
        let mut k = 0;
        while k < n {
            if split[k].is_some() {
                k += 1;
                continue;
            }
            let s = k;
            while k < n && split[k].is_none() {
                k += 1;
            }
            let reason = if k == n { "end_of_log" } else { split[k].unwrap_or("end_of_log") };
            let reason = if reason == "key_off" && (k..n).all(|j| split[j] == Some("key_off")) { "end_of_log" } else { reason };
            out.push((s, k, reason));
        }
        out
    }

    /// Speed per bin, m/s: wheel speed, else from the distance increments.
    pub fn speed(&self) -> Vec<f64> {
        if let Some(v) = self.get(Signal::WheelSpeedMps) {
            return v.to_vec();
        }
        let step_s = self.step_ns as f64 * 1e-9;
        self.dist_inc.iter().map(|d| d / step_s).collect()
    }
}
