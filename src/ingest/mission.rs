//! From the log timeline to mission OCs: events, summary, time series, grid.
//!
//! Stop rule (documented in `docs/ingest.md`): a standstill is a run of time bins with speed
//! below `standstill_speed_mps` lasting at least `min_standstill_s`. It is a *mission stop*
//! (loading, unloading, a break) when it lasts at least `mission_stop_min_s` or the engine was
//! off (below 100 rpm) during it, and a *road stop* (sign, light, queue) otherwise. Standstills
//! touching the mission's start or end belong to departure and arrival and are not counted.

use super::accumulate::Collected;
use super::config::IngestConfig;
use super::gnss::{CleanTrack, haversine_m};
use super::road::{GridInput, build_grid, cumulative, dist_at};
use super::timeline::Timeline;
use crate::oc::{Event, EventKind, GnssFix, MissionId, MissionOc, MissionSummary, Signal, TimeSeries};

fn position(fixes: &[GnssFix], t_ns: u64, max_gap_ns: u64) -> (f64, f64) {
    let i = fixes.partition_point(|f| f.t_ns <= t_ns);
    let cands = [i.checked_sub(1), Some(i)];
    let best = cands.iter().flatten().filter_map(|&j| fixes.get(j)).min_by_key(|f| f.t_ns.abs_diff(t_ns));
    match best {
        Some(f) if f.t_ns.abs_diff(t_ns) <= max_gap_ns => (f.lat_deg, f.lon_deg),
        _ => (f64::NAN, f64::NAN),
    }
}

/// Length of a GNSS track, m: the sum of chords between fixes at least 30 m apart. Summing every
/// 1 Hz fix-to-fix chord would add the position noise to the length (about 10 % at town speeds
/// with 2 m noise); 30 m chords keep that bias under 0.1 % while cutting curves of 100 m radius by
/// under 0.5 %.
pub fn gnss_track_length_m(fixes: &[GnssFix]) -> f64 {
    let Some(first) = fixes.first() else { return f64::NAN };
    let (mut anchor, mut total) = (first, 0.0);
    for f in &fixes[1..] {
        let d = haversine_m(anchor.lat_deg, anchor.lon_deg, f.lat_deg, f.lon_deg);
        if d >= 30.0 {
            total += d;
            anchor = f;
        }
    }
    if fixes.len() < 2 { f64::NAN } else { total }
}

/// Builds one mission from bins `s..e` of the timeline.
#[allow(clippy::too_many_arguments)]
pub fn build_mission(
    id: MissionId,
    tl: &Timeline,
    c: &Collected,
    track: &CleanTrack,
    s: usize,
    e: usize,
    end_reason: &str,
    cfg: &IngestConfig,
    file_warnings: &[String],
) -> MissionOc {
    let step_s = tl.step_ns as f64 * 1e-9;
    let t_start = tl.bin_start_ns(s);
    let t_end = tl.bin_start_ns(e);
    let cum = cumulative(tl, s, e);
    let fixes: Vec<GnssFix> = track.fixes.iter().filter(|f| f.t_ns >= t_start && f.t_ns < t_end).copied().collect();
    let max_gap_ns = (cfg.gnss_max_interp_s * 1e9) as u64;
    let dist = |t: u64| dist_at(tl, s, &cum, t);
    let mut events = Vec::new();
    let mk = |kind, start_ns: u64, duration_s: f64, events: &mut Vec<Event>| {
        let (lat, lon) = position(&fixes, start_ns, max_gap_ns);
        events.push(Event { kind, start_ns, duration_s, dist_m: dist(start_ns), lat_deg: lat, lon_deg: lon });
    };
    // Standstills.
    let speed = tl.speed();
    let engine = tl.get(Signal::EngineSpeedRpm);
    let min_bins = (cfg.min_standstill_s / step_s).ceil() as usize;
    let (mut road_stops, mut mission_stops) = (0, 0);
    let mut k = s;
    while k < e {
        if speed[k] < cfg.standstill_speed_mps {
            let a = k;
            while k < e && speed[k] < cfg.standstill_speed_mps {
                k += 1;
            }
            if k - a >= min_bins.max(1) && a > s && k < e {
                let dur = (k - a) as f64 * step_s;
                let engine_off = engine.is_some_and(|v| v[a..k].iter().any(|x| *x < 100.0));
                let kind = if dur >= cfg.mission_stop_min_s || engine_off { EventKind::MissionStop } else { EventKind::RoadStop };
                if kind == EventKind::MissionStop {
                    mission_stops += 1
                } else {
                    road_stops += 1
                }
                mk(kind, tl.bin_start_ns(a), dur, &mut events);
            }
        } else {
            k += 1;
        }
    }
    // Data gaps in the wheel speed.
    for &(a, b) in &c.wheel.gaps {
        if a >= t_start && b <= t_end && (b - a) as f64 * 1e-9 >= cfg.data_gap_s {
            mk(EventKind::DataGap, a, (b - a) as f64 * 1e-9, &mut events);
        }
    }
    // GNSS outages (including at the mission's start and end) and jumps.
    if !c.fixes.is_empty() {
        let outage_ns = (cfg.gnss_outage_s * 1e9) as u64;
        let mut prev = t_start;
        for f in fixes.iter().chain(std::iter::once(&GnssFix {
            t_ns: t_end,
            lat_deg: f64::NAN,
            lon_deg: f64::NAN,
            alt_m: f64::NAN,
            valid: true,
            horiz_std_m: f64::NAN,
        })) {
            if f.t_ns.saturating_sub(prev) >= outage_ns {
                mk(EventKind::GnssOutage, prev, (f.t_ns - prev) as f64 * 1e-9, &mut events);
            }
            prev = f.t_ns;
        }
        for j in track.jumps.iter().filter(|f| f.t_ns >= t_start && f.t_ns < t_end) {
            // The event sits where the receiver claimed to be, so the map shows the outlier.
            events.push(Event {
                kind: EventKind::GnssJump,
                start_ns: j.t_ns,
                duration_s: 0.0,
                dist_m: dist(j.t_ns),
                lat_deg: j.lat_deg,
                lon_deg: j.lon_deg,
            });
        }
    }
    for &(t, kind, lat, lon) in c.map_events.iter().filter(|m| m.0 >= t_start && m.0 < t_end) {
        let (plat, plon) = position(&fixes, t, max_gap_ns);
        events.push(Event {
            kind,
            start_ns: t,
            duration_s: 0.0,
            dist_m: dist(t),
            lat_deg: if lat.is_finite() { lat } else { plat },
            lon_deg: if lon.is_finite() { lon } else { plon },
        });
    }
    events.sort_by(|a, b| a.start_ns.cmp(&b.start_ns).then(a.dist_m.total_cmp(&b.dist_m)));

    // Time series.
    let n = e - s;
    let t_ns: Vec<u64> = (s..e).map(|k| tl.bin_start_ns(k) + tl.step_ns / 2).collect();
    let dist_m: Vec<f64> = (0..n).map(|i| cum[i] - 0.5 * tl.dist_inc[s + i]).collect();
    let signals: Vec<(Signal, Vec<f64>)> =
        tl.series.iter().filter(|(_, v)| v[s..e].iter().any(|x| x.is_finite())).map(|(sig, v)| (*sig, v[s..e].to_vec())).collect();
    let time = TimeSeries { step_s, t_ns, dist_m, signals };

    // Distances by source.
    let distance_m = cum.last().copied().unwrap_or(0.0);
    let wheel = if tl.distance_source == "wheel" { distance_m } else { f64::NAN };
    let odo = tl
        .get(Signal::TotalDistanceM)
        .map(|o| {
            let v: Vec<f64> = o[s..e].iter().copied().filter(|x| x.is_finite()).collect();
            match (v.first(), v.last()) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            }
        })
        .unwrap_or(f64::NAN);
    let gnss = gnss_track_length_m(&fixes);
    let mut warnings: Vec<String> = file_warnings.to_vec();
    if wheel.is_finite() && odo.is_finite() && odo > 500.0 && ((wheel - odo) / odo).abs() > cfg.distance_tolerance {
        warnings.push(format!(
            "wheel distance {wheel:.0} m and odometer (VDHR) {odo:.0} m differ by {:.1} %: check the tyre size calibration",
            100.0 * (wheel - odo) / odo
        ));
    }
    let covered: f64 = fixes.windows(2).filter(|w| w[1].t_ns - w[0].t_ns <= 5_000_000_000).map(|w| (w[1].t_ns - w[0].t_ns) as f64 * 1e-9).sum();
    let span = (t_end - t_start) as f64 * 1e-9;
    if gnss.is_finite() && distance_m > 500.0 && covered > 0.9 * span && ((gnss - distance_m) / distance_m).abs() > cfg.distance_tolerance + 0.02 {
        warnings.push(format!(
            "GNSS track {gnss:.0} m and vehicle distance {distance_m:.0} m differ by {:.1} %",
            100.0 * (gnss - distance_m) / distance_m
        ));
    }
    let moving_s = speed[s..e].iter().filter(|v| **v >= cfg.standstill_speed_mps).count() as f64 * step_s;

    let vins = c.vehicle_id.vins();
    if vins.len() > 1 {
        warnings.push(format!("the bus sent {} different VINs ({}): the most frequent one is recorded", vins.len(), vins.join(", ")));
    }
    let (grid, noise) = build_grid(&GridInput { tl, s, cum: &cum, fixes: &fixes, map_attrs: &c.map_attrs }, cfg);
    if grid.get(crate::oc::GridSignal::GradePct).is_none() {
        warnings.push("no GNSS altitude: altitude and grade are absent from the grid".into());
    }
    let summary = MissionSummary {
        id,
        start_ns: t_start,
        end_ns: t_end,
        distance_m,
        distance_wheel_m: wheel,
        distance_odometer_m: odo,
        distance_gnss_m: gnss,
        distance_source: tl.distance_source.to_string(),
        moving_s,
        road_stops,
        mission_stops,
        grade_noise_var_pct2: noise,
        end_reason: end_reason.to_string(),
        warnings,
        vin: c.vehicle_id.vin().map(str::to_string),
    };
    MissionOc { summary, grid, time, events, track: fixes }
}
