//! Fuel map over scattered points `(rpm, torque, g/h)`, resampled once onto a regular grid and read by
//! bilinear interpolation in the time loop.
//!
//! Method (documented as the issue asks): speed and torque are scaled to [0, 1] by the map's ranges.
//! At each grid node the two nearest measured points in each of the four quadrants around the node
//! (up to eight) are fitted by a weighted least-squares plane `f = a + b x + c y` with weights
//! `1 / d^4` (a moving-least-squares interpolant: it reproduces any plane exactly, and a node on a
//! measured point takes that point's value). Picking neighbours per quadrant keeps the fit well
//! posed on maps measured along speed lines (VECTO), where the nearest points all share one speed.
//! Where the fit is singular (fewer than three non-collinear neighbours) the node takes the
//! inverse-distance-weighted mean. The result is clamped at 0 g/h. Queries outside the grid are
//! clamped to its edge.

/// Grid fuel map.
#[derive(Clone, Debug, PartialEq)]
pub struct GridFuelMap {
    rpm0: f64,
    drpm: f64,
    nr: usize,
    t0: f64,
    dt: f64,
    nt: usize,
    /// Row-major by rpm: `g[i * nt + j]` at `rpm0 + i drpm`, `t0 + j dt`, g/h.
    g: Vec<f64>,
}

impl GridFuelMap {
    /// Resamples `points` onto an `nr` x `nt` grid spanning their speed and torque ranges.
    /// Needs at least three points with distinct speeds and torques (checked by `VehicleSpec::validate`).
    pub fn from_points(points: &[[f64; 3]], nr: usize, nt: usize) -> GridFuelMap {
        let nr = nr.max(2);
        let nt = nt.max(2);
        let (mut rlo, mut rhi, mut tlo, mut thi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for p in points {
            rlo = rlo.min(p[0]);
            rhi = rhi.max(p[0]);
            tlo = tlo.min(p[1]);
            thi = thi.max(p[1]);
        }
        if rhi <= rlo {
            rhi = rlo + 1.0;
        }
        if thi <= tlo {
            thi = tlo + 1.0;
        }
        let sx = rhi - rlo;
        let sy = thi - tlo;
        let scaled: Vec<(f64, f64, f64)> = points.iter().map(|p| ((p[0] - rlo) / sx, (p[1] - tlo) / sy, p[2])).collect();
        let drpm = sx / (nr - 1) as f64;
        let dt = sy / (nt - 1) as f64;
        let mut g = vec![0.0; nr * nt];
        for i in 0..nr {
            for j in 0..nt {
                let x = i as f64 / (nr - 1) as f64;
                let y = j as f64 / (nt - 1) as f64;
                g[i * nt + j] = mls_at(&scaled, x, y).max(0.0);
            }
        }
        GridFuelMap { rpm0: rlo, drpm, nr, t0: tlo, dt, nt, g }
    }

    /// Fuel mass flow, g/h, at `rpm` and `torque_nm` (bilinear; clamped to the grid).
    #[inline]
    pub fn fuel_gph(&self, rpm: f64, torque_nm: f64) -> f64 {
        let fx = ((rpm - self.rpm0) / self.drpm).clamp(0.0, (self.nr - 1) as f64);
        let fy = ((torque_nm - self.t0) / self.dt).clamp(0.0, (self.nt - 1) as f64);
        let i = (fx as usize).min(self.nr - 2);
        let j = (fy as usize).min(self.nt - 2);
        let (u, w) = (fx - i as f64, fy - j as f64);
        let k = i * self.nt + j;
        let (a, b, c, d) = (self.g[k], self.g[k + 1], self.g[k + self.nt], self.g[k + self.nt + 1]);
        (a * (1.0 - w) + b * w) * (1.0 - u) + (c * (1.0 - w) + d * w) * u
    }
}

/// Moving-least-squares plane at (x, y) from up to two nearest points per quadrant (see module doc).
fn mls_at(pts: &[(f64, f64, f64)], x: f64, y: f64) -> f64 {
    // best[q] = two nearest (d2, index) in quadrant q.
    let mut best = [[(f64::INFINITY, usize::MAX); 2]; 4];
    for (k, p) in pts.iter().enumerate() {
        let (dx, dy) = (p.0 - x, p.1 - y);
        let d2 = dx * dx + dy * dy;
        if d2 < 1e-18 {
            return p.2;
        }
        let q = usize::from(dx >= 0.0) * 2 + usize::from(dy >= 0.0);
        let b = &mut best[q];
        if d2 < b[0].0 {
            b[1] = b[0];
            b[0] = (d2, k);
        } else if d2 < b[1].0 {
            b[1] = (d2, k);
        }
    }
    // Weighted normal equations for (a, b, c) in f = a + b dx + c dy.
    let mut s = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    let (mut wsum, mut wf) = (0.0, 0.0);
    for q in best.iter() {
        for &(d2, k) in q {
            if k == usize::MAX {
                continue;
            }
            let p = pts[k];
            let w = 1.0 / (d2 * d2);
            let phi = [1.0, p.0 - x, p.1 - y];
            for a in 0..3 {
                for b in 0..3 {
                    s[a][b] += w * phi[a] * phi[b];
                }
                r[a] += w * phi[a] * p.2;
            }
            wsum += w;
            wf += w * p.2;
        }
    }
    let idw = if wsum > 0.0 { wf / wsum } else { 0.0 };
    match solve3(s, r) {
        Some(sol) if sol[0].is_finite() => sol[0],
        _ => idw,
    }
}

/// Solves a 3x3 system by Cramer's rule; `None` when it is (relatively) singular.
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let scale = m[0][0] * m[1][1] * m[2][2];
    if d.is_nan() || d.abs() <= 1e-10 * scale.abs() || scale == 0.0 {
        return None;
    }
    let mut out = [0.0; 3];
    for c in 0..3 {
        let mut mc = m;
        for row in 0..3 {
            mc[row][c] = r[row];
        }
        out[c] = det(mc) / d;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_plane_from_speed_lines_and_from_scattered_points() {
        let f = |n: f64, t: f64| 5000.0 + 2.0 * n + 19.0 * (t + 400.0);
        // Speed lines (VECTO layout).
        let mut pts = Vec::new();
        for n in [600.0, 800.0, 1000.0, 1300.0, 1600.0, 2000.0] {
            for t in [-200.0, 0.0, 400.0, 900.0, 1500.0, 2000.0] {
                pts.push([n, t, f(n, t)]);
            }
        }
        let m = GridFuelMap::from_points(&pts, 57, 71);
        for (n, t) in [(600.0, -200.0), (700.0, 123.0), (1555.0, 1777.0), (1999.0, 3.0), (2000.0, 2000.0)] {
            let got = m.fuel_gph(n, t);
            assert!((got - f(n, t)).abs() < 1e-6 * f(n, t), "{n} {t}: {got} vs {}", f(n, t));
        }
        // Scattered (deterministic pseudo-random positions).
        let mut sc = Vec::new();
        let mut z = 12345u64;
        for _ in 0..80 {
            z = z.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let n = 600.0 + (z >> 11) as f64 / (1u64 << 53) as f64 * 1400.0;
            z = z.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let t = (z >> 11) as f64 / (1u64 << 53) as f64 * 2000.0;
            sc.push([n, t, f(n, t)]);
        }
        let m = GridFuelMap::from_points(&sc, 41, 41);
        for (n, t) in [(900.0, 500.0), (1400.0, 1500.0), (1100.0, 1000.0)] {
            let got = m.fuel_gph(n, t);
            assert!((got - f(n, t)).abs() < 1e-6 * f(n, t), "{n} {t}: {got}");
        }
    }

    #[test]
    fn exact_on_nodes_that_are_measured_points() {
        // A curved map: a grid node on a measured point takes its value.
        let pts = vec![[1000.0, 0.0, 3000.0], [1000.0, 1000.0, 21000.0], [2000.0, 0.0, 9000.0], [2000.0, 1000.0, 30000.0], [1500.0, 500.0, 11111.0]];
        let m = GridFuelMap::from_points(&pts, 3, 3);
        assert_eq!(m.fuel_gph(1500.0, 500.0), 11111.0);
        assert_eq!(m.fuel_gph(2000.0, 1000.0), 30000.0);
        assert_eq!(m.fuel_gph(1000.0, 0.0), 3000.0);
    }
}
