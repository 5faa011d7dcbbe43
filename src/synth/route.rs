//! The planar route of a dOC from its signed curvature: heading `theta(s) = theta_0 + int kappa ds`
//! (positive curvature turns left, i.e. counter-clockwise seen from above), then `x` east and `y` north
//! by integrating `(sin psi, cos psi)` over the compass heading `psi` (clockwise from north), then latitude and
//! longitude on a local tangent plane around the origin (spherical Earth of radius 6 371 008.8 m, the IUGG
//! mean radius; adequate for the few hundred km of a mission: the east-west scale is taken at the
//! running latitude).
//!
//! Integration on the grid: cell k's curvature holds on `[k L_s, (k+1) L_s)`, so over a cell the heading
//! changes by `kappa_k L_s` and the position advances along the chord of that arc (exact for a constant
//! curvature: chord length `2 sin(kappa L_s / 2) / kappa` at the mid-cell heading).

/// Mean Earth radius, m (IUGG).
pub const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// Origin and initial heading of a route.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteOrigin {
    /// Latitude of the start, deg.
    pub lat_deg: f64,
    /// Longitude of the start, deg.
    pub lon_deg: f64,
    /// Initial heading, deg clockwise from north.
    pub heading_deg: f64,
}

/// Route points at the grid points `s_k = k L_s`, k = 0..n (one more than the cells).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Route {
    /// East of the origin, m.
    pub x_m: Vec<f64>,
    /// North of the origin, m.
    pub y_m: Vec<f64>,
    /// Heading at the grid point, deg clockwise from north, in [0, 360).
    pub heading_deg: Vec<f64>,
    /// Latitude, deg.
    pub lat_deg: Vec<f64>,
    /// Longitude, deg.
    pub lon_deg: Vec<f64>,
}

/// Integrate the route over `curvature_1pm` (NaN counts as straight) on spacing `ls`; `n` cells give
/// `n` points (the start of each cell).
pub fn integrate_route(curvature_1pm: Option<&[f64]>, n_cells: usize, ls: f64, o: &RouteOrigin) -> Route {
    let mut r = Route {
        x_m: Vec::with_capacity(n_cells),
        y_m: Vec::with_capacity(n_cells),
        heading_deg: Vec::with_capacity(n_cells),
        lat_deg: Vec::with_capacity(n_cells),
        lon_deg: Vec::with_capacity(n_cells),
    };
    // psi: compass heading, rad clockwise from north; a left turn (kappa > 0) decreases it.
    let (mut x, mut y, mut psi) = (0.0f64, 0.0f64, o.heading_deg.to_radians());
    let (mut lat, mut lon) = (o.lat_deg, o.lon_deg);
    for k in 0..n_cells {
        r.x_m.push(x);
        r.y_m.push(y);
        r.heading_deg.push(psi.to_degrees().rem_euclid(360.0));
        r.lat_deg.push(lat);
        r.lon_deg.push(lon);
        let kap = curvature_1pm.and_then(|c| c.get(k)).copied().filter(|v| v.is_finite()).unwrap_or(0.0);
        let dpsi = -kap * ls;
        let chord = if kap.abs() * ls > 1e-12 { 2.0 * (0.5 * kap * ls).sin() / kap } else { ls };
        let mid = psi + 0.5 * dpsi;
        let (dx, dy) = (chord * mid.sin(), chord * mid.cos());
        x += dx;
        y += dy;
        lat += (dy / EARTH_RADIUS_M).to_degrees();
        lon += (dx / (EARTH_RADIUS_M * lat.to_radians().cos().max(1e-6))).to_degrees();
        psi += dpsi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A full circle of radius 100 m (curvature 0.01 1/m over 2 pi 100 m) ends where it started, heading
    /// unchanged; a left circle from heading north first goes west.
    #[test]
    fn circle_closes() {
        let ls = 1.0;
        let n = (2.0 * std::f64::consts::PI * 100.0 / ls).round() as usize;
        let c = vec![2.0 * std::f64::consts::PI / (n as f64 * ls); n + 1];
        let o = RouteOrigin { lat_deg: 57.7, lon_deg: 12.0, heading_deg: 0.0 };
        let r = integrate_route(Some(&c), n + 1, ls, &o);
        assert!(r.x_m[n].abs() < 1e-6 && r.y_m[n].abs() < 1e-6, "{} {}", r.x_m[n], r.y_m[n]);
        assert!(r.x_m[n / 4] < -99.0 && (r.y_m[n / 4] - 100.0).abs() < 1.0);
        assert!((r.lat_deg[n] - 57.7).abs() < 1e-9 && (r.lon_deg[n] - 12.0).abs() < 1e-6);
        let s = integrate_route(None, 1001, 1.0, &RouteOrigin { heading_deg: 90.0, ..o });
        assert!((s.x_m[1000] - 1000.0).abs() < 1e-9 && s.y_m[1000].abs() < 1e-9);
        assert!((s.lon_deg[1000] - 12.0 - (1000.0 / (EARTH_RADIUS_M * 57.7f64.to_radians().cos())).to_degrees()).abs() < 1e-9);
    }
}
