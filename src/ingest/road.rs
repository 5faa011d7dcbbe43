//! Road signals on the distance grid (thesis Table 2.2): passing times, speed, altitude and
//! grade from GNSS, curvature from yaw rate or GNSS heading, map attributes.
//!
//! Grade rule: GNSS altitude is mapped to distance (by the vehicle distance at each fix's time)
//! and a tricube-weighted local linear regression over a window of `grade_window_m` gives the
//! altitude (intercept) and grade (slope x 100) at each grid point. Because the slope of a local
//! fit averages over the window, white altitude noise of variance s^2 adds only
//! `s^2 sum(c_j^2)` to the grade variance (c_j the fit's slope weights); that added variance is
//! estimated from the fit residuals and reported as `grade_noise_var_pct2`, so the bird's-eye view
//! can judge it. Where the window holds fewer than four fixes or does not reach a quarter window
//! on both sides (a GNSS outage), altitude and grade are NaN: never interpolated across outages.

use super::accumulate::MapAttr;
use super::config::IngestConfig;
use super::gnss::local_en;
use super::timeline::Timeline;
use crate::oc::{DistanceGrid, GnssFix, GridSignal, Signal};

/// Cumulative distance at bin ends for bins `s..e` (mission-relative, starting at 0).
pub fn cumulative(tl: &Timeline, s: usize, e: usize) -> Vec<f64> {
    let mut acc = 0.0;
    tl.dist_inc[s..e]
        .iter()
        .map(|d| {
            acc += d;
            acc
        })
        .collect()
}

/// Distance (m, mission-relative) at time `t_ns`, linear within bins.
pub fn dist_at(tl: &Timeline, s: usize, cum: &[f64], t_ns: u64) -> f64 {
    let start = tl.bin_start_ns(s);
    if t_ns <= start {
        return 0.0;
    }
    let k = ((t_ns - start) / tl.step_ns) as usize;
    if k >= cum.len() {
        return cum.last().copied().unwrap_or(0.0);
    }
    let before = if k == 0 { 0.0 } else { cum[k - 1] };
    let frac = ((t_ns - start) % tl.step_ns) as f64 / tl.step_ns as f64;
    before + frac * (cum[k] - before)
}

/// Linear interpolation of a dense bin series at time `t_ns` (bin centres), NaN-tolerant.
pub fn series_at(tl: &Timeline, v: &[f64], t_ns: u64) -> f64 {
    let half = tl.step_ns / 2;
    let base = tl.bin_start_ns(0) + half;
    if t_ns <= base {
        return v.first().copied().unwrap_or(f64::NAN);
    }
    let x = (t_ns - base) as f64 / tl.step_ns as f64;
    let k = x.floor() as usize;
    if k + 1 >= v.len() {
        return v.last().copied().unwrap_or(f64::NAN);
    }
    let (a, b) = (v[k], v[k + 1]);
    match (a.is_finite(), b.is_finite()) {
        (true, true) => a + (x - k as f64) * (b - a),
        (true, false) => a,
        (false, true) => b,
        _ => f64::NAN,
    }
}

/// Everything needed to build one mission's grid.
pub struct GridInput<'a> {
    /// The log's timeline.
    pub tl: &'a Timeline,
    /// First bin of the mission.
    pub s: usize,
    /// Cumulative distance at the mission's bin ends.
    pub cum: &'a [f64],
    /// Cleaned GNSS fixes of the mission.
    pub fixes: &'a [GnssFix],
    /// Map attribute changes (whole log, time order).
    pub map_attrs: &'a [MapAttr],
}

/// Builds the distance grid; returns it with the estimated grade noise variance (%^2).
pub fn build_grid(inp: &GridInput<'_>, cfg: &IngestConfig) -> (DistanceGrid, f64) {
    let tl = inp.tl;
    let total = inp.cum.last().copied().unwrap_or(0.0);
    let ds = cfg.grid_spacing_m;
    let npts = (total / ds).floor() as usize + 1;
    // Passing time of each grid point.
    let mut t_ns = Vec::with_capacity(npts);
    let mut k = 0usize;
    for i in 0..npts {
        let s_m = i as f64 * ds;
        while k < inp.cum.len() && inp.cum[k] < s_m {
            k += 1;
        }
        let kk = k.min(inp.cum.len().saturating_sub(1));
        let before = if kk == 0 { 0.0 } else { inp.cum[kk - 1] };
        let inc = inp.cum[kk] - before;
        let frac = if inc > 0.0 { ((s_m - before) / inc).clamp(0.0, 1.0) } else { 0.0 };
        // A grid point is passed at the end of the standstill before it, so times never repeat.
        t_ns.push(tl.bin_start_ns(inp.s + kk) + (frac * tl.step_ns as f64) as u64);
    }
    let mut signals: Vec<(GridSignal, Vec<f64>)> = Vec::new();
    let sample = |sig: Signal| tl.get(sig).map(|v| t_ns.iter().map(|&t| series_at(tl, v, t)).collect::<Vec<f64>>());
    let speed = tl.speed();
    signals.push((GridSignal::SpeedMps, t_ns.iter().map(|&t| series_at(tl, &speed, t)).collect()));

    // Fix distances.
    let fd: Vec<f64> = inp.fixes.iter().map(|f| dist_at(tl, inp.s, inp.cum, f.t_ns)).collect();
    let (alt, grade, noise) = altitude_grade(&fd, inp.fixes, npts, ds, cfg.grade_window_m);
    if alt.iter().any(|v| v.is_finite()) {
        signals.push((GridSignal::AltitudeM, alt));
        signals.push((GridSignal::GradePct, grade));
    }
    let curv = curvature(inp, &t_ns, &fd, npts, cfg);
    if let Some(c) = curv {
        signals.push((GridSignal::CurvatureInvM, c));
    }
    // Map attributes: piecewise constant, right-continuous (Table 2.2 "Constant").
    if !inp.map_attrs.is_empty() {
        let hold = |get: fn(&MapAttr) -> f64| {
            let mut j = 0usize;
            let mut cur = f64::NAN;
            t_ns.iter()
                .map(|&t| {
                    while j < inp.map_attrs.len() && inp.map_attrs[j].t_ns <= t {
                        let v = get(&inp.map_attrs[j]);
                        if v.is_finite() {
                            cur = v;
                        }
                        j += 1;
                    }
                    cur
                })
                .collect::<Vec<f64>>()
        };
        let lim = hold(|a| a.speed_limit_mps);
        if lim.iter().any(|v| v.is_finite()) {
            signals.push((GridSignal::SpeedLimitMps, lim));
        }
        let rt = hold(|a| a.road_type);
        if rt.iter().any(|v| v.is_finite()) {
            signals.push((GridSignal::RoadTypeCode, rt));
        }
    }
    for (sig, g) in [
        (Signal::FuelRateLph, GridSignal::FuelRateLph),
        (Signal::CombinationWeightKg, GridSignal::MassKg),
        (Signal::AmbientTempC, GridSignal::AmbientTempC),
        (Signal::BarometricPressureKpa, GridSignal::PressureKpa),
    ] {
        if let Some(v) = sample(sig) {
            signals.push((g, v));
        }
    }
    if !inp.fixes.is_empty() {
        let (lat, lon) = position_at(inp.fixes, &t_ns, cfg.gnss_max_interp_s);
        signals.push((GridSignal::LatitudeDeg, lat));
        signals.push((GridSignal::LongitudeDeg, lon));
    }
    (DistanceGrid { spacing_m: ds, t_ns, signals }, noise)
}

/// Local linear regression of altitude on distance (tricube weights, full width `window_m`).
/// Returns (altitude, grade %, mean added grade noise variance %^2).
pub fn altitude_grade(fd: &[f64], fixes: &[GnssFix], npts: usize, ds: f64, window_m: f64) -> (Vec<f64>, Vec<f64>, f64) {
    let pts: Vec<(f64, f64)> = fd.iter().zip(fixes).filter(|(_, f)| f.alt_m.is_finite()).map(|(&d, f)| (d, f.alt_m)).collect();
    let h = window_m / 2.0;
    let mut alt = vec![f64::NAN; npts];
    let mut grade = vec![f64::NAN; npts];
    let mut css = Vec::with_capacity(npts); // sum c_j^2 per point
    let mut lo = 0usize;
    for i in 0..npts {
        let x0 = i as f64 * ds;
        while lo < pts.len() && pts[lo].0 < x0 - h {
            lo += 1;
        }
        let mut hi = lo;
        while hi < pts.len() && pts[hi].0 <= x0 + h {
            hi += 1;
        }
        let win = &pts[lo..hi];
        if win.len() < 4 {
            continue;
        }
        let (xmin, xmax) = (win[0].0, win[win.len() - 1].0);
        if xmin > x0 - h / 2.0 || xmax < x0 + h / 2.0 {
            continue;
        }
        let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
        let w: Vec<f64> = win.iter().map(|p| tricube((p.0 - x0) / h)).collect();
        for (p, &wi) in win.iter().zip(&w) {
            sw += wi;
            sx += wi * (p.0 - x0);
            sy += wi * p.1;
        }
        if sw <= 0.0 {
            continue;
        }
        let (mx, my) = (sx / sw, sy / sw);
        let (mut sxx, mut sxy) = (0.0, 0.0);
        for (p, &wi) in win.iter().zip(&w) {
            let dx = p.0 - x0 - mx;
            sxx += wi * dx * dx;
            sxy += wi * dx * (p.1 - my);
        }
        if sxx <= 1e-9 * sw * h * h {
            continue;
        }
        let b = sxy / sxx;
        let a = my - b * mx;
        alt[i] = a;
        grade[i] = 100.0 * b;
        let c2: f64 = win.iter().zip(&w).map(|(p, &wi)| (wi * (p.0 - x0 - mx) / sxx).powi(2)).sum();
        css.push(c2);
    }
    let sigma2 = noise_variance(&pts);
    let noise = if css.is_empty() { f64::NAN } else { sigma2 * 1e4 * css.iter().sum::<f64>() / css.len() as f64 };
    (alt, grade, noise)
}

/// White-noise variance of altitude fixes from second differences of consecutive fixes
/// (a difference-based estimator in the manner of Rice 1984, for unequal spacing): for three
/// consecutive fixes the residual of linear interpolation `r = y1 - y0 - (y2 - y0) b` with
/// `b = (x1 - x0)/(x2 - x0)` has variance `s^2 (1 + a^2 + b^2)`, `a = 1 - b`, whatever the
/// smooth trend. Triples spanning less than 1 m (standstills) or more than 200 m are skipped.
pub fn noise_variance(pts: &[(f64, f64)]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for w in pts.windows(3) {
        let span = w[2].0 - w[0].0;
        if !(1.0..=200.0).contains(&span) {
            continue;
        }
        let b = (w[1].0 - w[0].0) / span;
        let a = 1.0 - b;
        let r = w[1].1 - w[0].1 - (w[2].1 - w[0].1) * b;
        sum += r * r / (1.0 + a * a + b * b);
        n += 1;
    }
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

fn tricube(u: f64) -> f64 {
    let a = u.abs();
    if a >= 1.0 { 0.0 } else { (1.0 - a * a * a).powi(3) }
}

/// Curvature on the grid, 1/m: yaw rate / speed where both exist and the speed is at least
/// `curvature_min_speed_mps`, else the derivative of the GNSS heading over distance (window at
/// least 100 m because GNSS noise dominates short windows); smoothed by a moving average over
/// `curvature_window_m`.
fn curvature(inp: &GridInput<'_>, t_ns: &[u64], fd: &[f64], npts: usize, cfg: &IngestConfig) -> Option<Vec<f64>> {
    let tl = inp.tl;
    let mut raw = vec![f64::NAN; npts];
    let speed = tl.speed();
    if let Some(yaw) = tl.get(Signal::YawRateRadps) {
        for (i, &t) in t_ns.iter().enumerate() {
            let v = series_at(tl, &speed, t);
            let r = series_at(tl, yaw, t);
            if v.is_finite() && r.is_finite() && v >= cfg.curvature_min_speed_mps {
                raw[i] = r / v;
            }
        }
    }
    // GNSS heading fallback where the yaw rate gave nothing.
    if raw.iter().all(|v| v.is_nan()) && inp.fixes.len() >= 3 {
        let (lat0, lon0) = (inp.fixes[0].lat_deg, inp.fixes[0].lon_deg);
        let en: Vec<(f64, f64)> = inp.fixes.iter().map(|f| local_en(lat0, lon0, f.lat_deg, f.lon_deg)).collect();
        // headings between fixes at least 10 m apart, at the midpoint distance
        let mut hd: Vec<(f64, f64)> = Vec::new();
        let mut j = 0usize;
        for k in 1..en.len() {
            let (de, dn) = (en[k].0 - en[j].0, en[k].1 - en[j].1);
            if (de * de + dn * dn).sqrt() >= 10.0 {
                hd.push((0.5 * (fd[k] + fd[j]), de.atan2(dn)));
                j = k;
            }
        }
        // unwrap
        for k in 1..hd.len() {
            let mut d = hd[k].1 - hd[k - 1].1;
            while d > std::f64::consts::PI {
                d -= 2.0 * std::f64::consts::PI;
            }
            while d < -std::f64::consts::PI {
                d += 2.0 * std::f64::consts::PI;
            }
            hd[k].1 = hd[k - 1].1 + d;
        }
        let h = cfg.curvature_window_m.max(100.0) / 2.0;
        let mut lo = 0usize;
        for (i, r) in raw.iter_mut().enumerate() {
            let x0 = i as f64 * cfg.grid_spacing_m;
            while lo < hd.len() && hd[lo].0 < x0 - h {
                lo += 1;
            }
            let mut hi = lo;
            while hi < hd.len() && hd[hi].0 <= x0 + h {
                hi += 1;
            }
            let w = &hd[lo..hi];
            if w.len() < 3 {
                continue;
            }
            let n = w.len() as f64;
            let mx = w.iter().map(|p| p.0).sum::<f64>() / n;
            let my = w.iter().map(|p| p.1).sum::<f64>() / n;
            let sxx: f64 = w.iter().map(|p| (p.0 - mx).powi(2)).sum();
            let sxy: f64 = w.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            if sxx > 1.0 {
                // heading is clockwise from north: a left turn decreases it; curvature + = left
                *r = -sxy / sxx;
            }
        }
    }
    if raw.iter().all(|v| v.is_nan()) {
        return None;
    }
    let half = ((cfg.curvature_window_m / cfg.grid_spacing_m) / 2.0).floor() as usize;
    Some(moving_mean(&raw, half))
}

/// Centred moving mean over `2 half + 1` points, ignoring NaN (NaN stays NaN).
pub fn moving_mean(v: &[f64], half: usize) -> Vec<f64> {
    if half == 0 {
        return v.to_vec();
    }
    let n = v.len();
    let mut pre = vec![(0.0, 0usize); n + 1];
    for i in 0..n {
        let (s, c) = pre[i];
        pre[i + 1] = if v[i].is_finite() { (s + v[i], c + 1) } else { (s, c) };
    }
    (0..n)
        .map(|i| {
            if !v[i].is_finite() {
                return f64::NAN;
            }
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            let (s, c) = (pre[b].0 - pre[a].0, pre[b].1 - pre[a].1);
            s / c as f64
        })
        .collect()
}

/// Latitude and longitude at the given times, linear between fixes, NaN across gaps longer
/// than `max_gap_s` or outside the track.
fn position_at(fixes: &[GnssFix], t_ns: &[u64], max_gap_s: f64) -> (Vec<f64>, Vec<f64>) {
    let max_gap = (max_gap_s * 1e9) as u64;
    let mut lat = Vec::with_capacity(t_ns.len());
    let mut lon = Vec::with_capacity(t_ns.len());
    let mut j = 0usize;
    for &t in t_ns {
        while j + 1 < fixes.len() && fixes[j + 1].t_ns <= t {
            j += 1;
        }
        let a = &fixes[j];
        if j + 1 < fixes.len() && a.t_ns <= t {
            let b = &fixes[j + 1];
            if b.t_ns - a.t_ns <= max_gap {
                let f = (t - a.t_ns) as f64 / (b.t_ns - a.t_ns).max(1) as f64;
                lat.push(a.lat_deg + f * (b.lat_deg - a.lat_deg));
                lon.push(a.lon_deg + f * (b.lon_deg - a.lon_deg));
                continue;
            }
        }
        if a.t_ns.abs_diff(t) <= max_gap / 2 {
            lat.push(a.lat_deg);
            lon.push(a.lon_deg);
        } else {
            lat.push(f64::NAN);
            lon.push(f64::NAN);
        }
    }
    (lat, lon)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_linear_recovers_a_constant_grade_exactly() {
        // 3 % grade, fixes every 15 m, no noise.
        let fixes: Vec<GnssFix> = (0..200)
            .map(|i| GnssFix { t_ns: i, lat_deg: 0.0, lon_deg: 0.0, alt_m: 100.0 + 0.03 * 15.0 * i as f64, valid: true, horiz_std_m: 1.0 })
            .collect();
        let fd: Vec<f64> = (0..200).map(|i| 15.0 * i as f64).collect();
        let (alt, g, noise) = altitude_grade(&fd, &fixes, 200, 10.0, 300.0);
        for i in 20..180 {
            assert!((g[i] - 3.0).abs() < 1e-9, "{i} {}", g[i]);
            assert!((alt[i] - (100.0 + 0.3 * i as f64)).abs() < 1e-9);
        }
        assert!(g[0].is_nan(), "no window on the left at the start");
        assert!(noise.abs() < 1e-12);
    }

    #[test]
    fn noise_estimate_matches_the_added_variance() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let nd = Normal::new(0.0, 3.0).unwrap();
        let n = 4000;
        let fixes: Vec<GnssFix> =
            (0..n).map(|i| GnssFix { t_ns: i, lat_deg: 0.0, lon_deg: 0.0, alt_m: nd.sample(&mut rng), valid: true, horiz_std_m: 1.0 }).collect();
        let fd: Vec<f64> = (0..n).map(|i| 20.0 * i as f64).collect();
        let npts = 8000;
        let (_, g, noise) = altitude_grade(&fd, &fixes, npts, 10.0, 400.0);
        let gv: Vec<f64> = g.iter().copied().filter(|v| v.is_finite()).collect();
        let mean = gv.iter().sum::<f64>() / gv.len() as f64;
        let var = gv.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / gv.len() as f64;
        assert!((noise / var - 1.0).abs() < 0.15, "estimated {noise} observed {var}");
    }

    #[test]
    fn moving_mean_skips_nan() {
        let v = [1.0, f64::NAN, 3.0, 5.0];
        let m = moving_mean(&v, 1);
        assert_eq!(m[0], 1.0);
        assert!(m[1].is_nan());
        assert_eq!(m[2], 4.0);
    }
}
