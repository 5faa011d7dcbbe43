//! Map attributes and events derived from the cycle (documented rules).
//!
//! - Speed limit: the VECTO target speed rounded up to the next multiple of 10 km/h, within 20-110 km/h
//!   (LongHaul's 83-85 km/h become 90 km/h); limit segments shorter than 200 m merge into the previous
//!   one (short dips of the target speed are not signs).
//! - Road type: "motorway" for limits >= 90 km/h, "rural" for 60-80 km/h, "urban" below 60 km/h.
//! - Map events at the cycle's stops, by standstill time: >= 20 s a traffic light, 8-20 s a stop sign,
//!   below 8 s a give-way sign; speed bumps where an urban target speed dips to <= 30 km/h for less than
//!   60 m with >= 10 km/h higher targets on both sides and no stop in it.

use super::types::MapEventKind;
use crate::sim::DrivingCycle;

/// Speed limit for a target speed, km/h (see the module doc).
pub fn speed_limit_for_target(v_kmh: f64) -> f64 {
    ((v_kmh / 10.0 - 1e-9).ceil() * 10.0).clamp(20.0, 110.0)
}

/// Road type for a speed limit (see the module doc).
pub fn road_type_for_limit(limit_kmh: f64) -> &'static str {
    if limit_kmh >= 90.0 {
        "motorway"
    } else if limit_kmh >= 60.0 {
        "rural"
    } else {
        "urban"
    }
}

/// Speed-limit segments of a cycle: (start m from the segment start, limit km/h).
pub(crate) fn speed_limits(c: &DrivingCycle) -> Vec<(f64, f64)> {
    let mut raw: Vec<(f64, f64)> = Vec::new();
    for (k, &s) in c.s_m.iter().enumerate() {
        let lim = speed_limit_for_target(c.v_mps[k] * 3.6);
        if raw.last().is_none_or(|l| l.1 != lim) {
            raw.push((s, lim));
        }
    }
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (i, &(s, lim)) in raw.iter().enumerate() {
        let end = raw.get(i + 1).map(|r| r.0).unwrap_or(c.length_m);
        if out.is_empty() || (end - s >= 200.0 && out.last().is_some_and(|l| l.1 != lim)) {
            out.push((s, lim));
        }
    }
    out
}

/// Kind of map event for a cycle stop of `duration_s`.
pub(crate) fn stop_kind(duration_s: f64) -> MapEventKind {
    if duration_s >= 20.0 {
        MapEventKind::TrafficLight
    } else if duration_s >= 8.0 {
        MapEventKind::StopSign
    } else {
        MapEventKind::GiveWay
    }
}

/// Speed bumps of a cycle: positions, m from the segment start.
pub(crate) fn speed_bumps(c: &DrivingCycle) -> Vec<f64> {
    let n = c.s_m.len();
    let mut out = Vec::new();
    for k in 1..n.saturating_sub(1) {
        let (s0, s1) = (c.s_m[k], c.s_m[k + 1]);
        let v = c.v_mps[k] * 3.6;
        if v <= 30.0
            && s1 - s0 < 60.0
            && c.v_mps[k - 1] * 3.6 >= v + 10.0
            && c.v_mps[k + 1] * 3.6 >= v + 10.0
            && speed_limit_for_target(c.v_mps[k - 1] * 3.6) < 60.0
            && !c.stops.iter().any(|st| st.s_m >= s0 - 1.0 && st.s_m <= s1 + 1.0)
        {
            out.push(0.5 * (s0 + s1));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_and_types() {
        assert_eq!(speed_limit_for_target(83.0), 90.0);
        assert_eq!(speed_limit_for_target(80.0), 80.0);
        assert_eq!(speed_limit_for_target(14.3), 20.0);
        assert_eq!(road_type_for_limit(90.0), "motorway");
        assert_eq!(road_type_for_limit(70.0), "rural");
        assert_eq!(road_type_for_limit(50.0), "urban");
        assert_eq!(stop_kind(45.0), MapEventKind::TrafficLight);
        assert_eq!(stop_kind(10.0), MapEventKind::StopSign);
        assert_eq!(stop_kind(1.0), MapEventKind::GiveWay);
        let c = DrivingCycle {
            s_m: vec![0.0, 1000.0, 1100.0, 1150.0],
            v_mps: vec![50.0 / 3.6, 80.0 / 3.6, 50.0 / 3.6, 25.0 / 3.6],
            grade_pct: vec![0.0; 4],
            length_m: 2000.0,
            stops: vec![],
        };
        // The 100 m at 80 and the 50 m at 50 are too short: merged into the previous limit.
        assert_eq!(speed_limits(&c), vec![(0.0, 50.0), (1150.0, 30.0)]);
    }
}
