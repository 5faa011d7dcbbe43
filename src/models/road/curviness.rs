//! Curviness: curves as a marked Poisson process `{X_k, C_k, L_k}` (thesis Sect. 2.3.2, eq. 2.25-2.26).
//!
//! **Detection rule** (from the signed curvature grid signal, 1/m): a cell is *curved* when
//! `|C| >= 1 / max_radius_m`. Maximal runs of curved cells of one sign are curves; two runs of the same sign
//! separated by at most `max_interruption_m` of finite, uncurved cells are merged (noise dips); a sign change or
//! a NaN cell ends a curve. Curves shorter than `min_length_m` are dropped (they count as straight road).
//! Per curve: location = start, length L = cells x L_s, curvature C = mean of `sign x C` over the curve's cells
//! (heading change / length: the constant-radius arc that turns the same angle), radius = 1 / C.
//!
//! **Location model**: straight stretches between curves are Exp(lambda_C) (the renewal reading of eq. 2.15
//! that keeps simulated curves from overlapping), so `lambda_C = n_curves / straight length` (MLE with the
//! first and last straight censored). `n / total length` is reported too (`intensity_per_total_km`).
//!
//! **Radius** (eq. 2.25): `R' = R - r_turn`, `log R' ~ N(mu_C, sigma_C^2)`, a three-parameter log-normal.
//! Its likelihood is unbounded as `r_turn -> min R` (a known degeneracy), so `r_turn` is the *local* maximiser
//! of the profile log-likelihood (Hill 1963) on `[0, min R)`: the profile is scanned on a log grid of
//! `min R - r_turn` down to `min R / 1000` and refined by golden section; the point `r_turn = 0` is taken when the
//! profile decreases from there (ordinary log-normal). Standard errors come from the analytic observed
//! information of (r_turn, mu_C, sigma_C). Given `r_turn`, `(mu_C, sigma_C)` equal scipy
//! `lognorm.fit(R - r_turn, floc=0)`. **Length** (eq. 2.26): `log L ~ N(mu_L, sigma_L^2)` by MLE
//! (= `lognorm.fit(L, floc=0)`).

use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp, LogNormal};
use serde::{Deserialize, Serialize};

use super::{Fit, RoadEstimateError, UsedUnit};

/// Curve detection rule (see module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveRules {
    /// Largest radius still called a curve, m. Default 1000 (lateral acceleration 0.6 m/s^2 at 90 km/h).
    pub max_radius_m: f64,
    /// Shortest curve kept, m. Default 20.
    pub min_length_m: f64,
    /// Longest same-sign interruption merged into one curve, m. Default 20.
    pub max_interruption_m: f64,
    /// Fewer curves than this gives `NotFitted`. Default 10.
    pub min_curves: u64,
}

impl Default for CurveRules {
    fn default() -> Self {
        CurveRules { max_radius_m: 1000.0, min_length_m: 20.0, max_interruption_m: 20.0, min_curves: 10 }
    }
}

/// One detected (or simulated) curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Start distance X_k, m.
    pub start_m: f64,
    /// Length L_k, m.
    pub length_m: f64,
    /// Radius 1 / C_k, m.
    pub radius_m: f64,
    /// +1 left, -1 right.
    pub direction: i8,
}

/// Fitted curviness model (eq. 2.25-2.26).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curviness {
    /// lambda_C, curves per metre of straight road.
    pub intensity_1pm: f64,
    /// lambda_C per km of straight road.
    pub intensity_per_km: f64,
    /// Standard error of `intensity_1pm`, `sqrt(n) / straight length`.
    pub intensity_se_1pm: f64,
    /// Curves per km of (known) road, curves included.
    pub intensity_per_total_km: f64,
    /// r_turn, m (eq. 2.25).
    pub r_turn_m: f64,
    /// Standard error of r_turn, m (None when at the boundary 0 or the information is singular).
    pub r_turn_se_m: Option<f64>,
    /// mu_C = mean of log(R - r_turn), log m.
    pub mu_c: f64,
    /// Standard error of mu_C (joint with r_turn).
    pub mu_c_se: Option<f64>,
    /// sigma_C (standard deviation of log R').
    pub sigma_c: f64,
    /// mu_L = mean of log L, log m (eq. 2.26).
    pub mu_l: f64,
    /// sigma_L (standard deviation of log L).
    pub sigma_l: f64,
    /// Fraction of left curves.
    pub left_fraction: f64,
    /// Known straight length, m.
    pub straight_length_m: f64,
    /// Total curve length, m.
    pub curve_length_m: f64,
    /// Number of curves.
    pub n_curves: u64,
    /// Smallest observed radius, m.
    pub min_radius_m: f64,
    /// The detection rule used.
    pub rules: CurveRules,
}

/// Detect curves in a signed curvature signal (1/m, NaN = missing) by the rule in the module docs.
pub fn detect_curves(curvature_1pm: &[f64], spacing_m: f64, rules: &CurveRules) -> Result<Vec<Curve>, RoadEstimateError> {
    if let Some(i) = curvature_1pm.iter().position(|c| c.is_infinite()) {
        return Err(RoadEstimateError::InvalidValue {
            model: "curviness",
            signal: "curvature_1pm",
            index: i,
            dist_m: i as f64 * spacing_m,
            value: curvature_1pm[i],
        });
    }
    if !(rules.max_radius_m > 0.0 && rules.min_length_m >= 0.0 && rules.max_interruption_m >= 0.0 && spacing_m > 0.0) {
        return Err(RoadEstimateError::InvalidArgument {
            model: "curviness",
            what: "rules",
            detail: format!("need max_radius_m > 0, non-negative lengths, spacing > 0: {rules:?}, spacing {spacing_m}"),
        });
    }
    let thr = 1.0 / rules.max_radius_m;
    // Raw runs (start, end, sign).
    let mut raw: Vec<(usize, usize, i8)> = Vec::new();
    let mut cur: Option<(usize, i8)> = None;
    for (k, &c) in curvature_1pm.iter().enumerate() {
        let s = if c.is_finite() && c.abs() >= thr { if c > 0.0 { 1 } else { -1 } } else { 0 };
        match cur {
            Some((a, s0)) if s != s0 => {
                raw.push((a, k, s0));
                cur = (s != 0).then_some((k, s));
            }
            None if s != 0 => cur = Some((k, s)),
            _ => {}
        }
    }
    if let Some((a, s0)) = cur {
        raw.push((a, curvature_1pm.len(), s0));
    }
    // Merge same-sign runs separated by short, finite, uncurved gaps.
    let max_gap_cells = (rules.max_interruption_m / spacing_m).floor() as usize;
    let mut merged: Vec<(usize, usize, i8)> = Vec::new();
    for r in raw {
        if let Some(last) = merged.last_mut()
            && last.2 == r.2
            && r.0 - last.1 <= max_gap_cells
            && curvature_1pm[last.1..r.0].iter().all(|c| c.is_finite())
        {
            last.1 = r.1;
            continue;
        }
        merged.push(r);
    }
    Ok(merged
        .into_iter()
        .filter(|r| (r.1 - r.0) as f64 * spacing_m >= rules.min_length_m)
        .map(|(a, b, s)| {
            let mean_c = curvature_1pm[a..b].iter().map(|c| c * f64::from(s)).sum::<f64>() / (b - a) as f64;
            Curve { start_m: a as f64 * spacing_m, length_m: (b - a) as f64 * spacing_m, radius_m: 1.0 / mean_c, direction: s }
        })
        .collect())
}

/// MLE of a log-normal with location 0: (mu, sigma) = mean and population s.d. of log x.
pub fn fit_lognormal(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mu = x.iter().map(|v| v.ln()).sum::<f64>() / n;
    let var = x.iter().map(|v| (v.ln() - mu).powi(2)).sum::<f64>() / n;
    (mu, var.sqrt())
}

fn profile_loglik(r: &[f64], gamma: f64) -> f64 {
    let y: Vec<f64> = r.iter().map(|v| (v - gamma).ln()).collect();
    let n = y.len() as f64;
    let m = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
    -y.iter().sum::<f64>() - 0.5 * n * var.ln()
}

/// Threshold `r_turn` of the three-parameter log-normal (local profile-likelihood maximiser on `[0, min R)`).
pub fn fit_r_turn(radius_m: &[f64]) -> f64 {
    let rmin = radius_m.iter().copied().fold(f64::INFINITY, f64::min);
    // t = rmin - gamma on a log grid from rmin (gamma = 0) down to rmin / 1000.
    let ns = 240usize;
    let smax = 1000f64.ln();
    let gamma_of = |s: f64| rmin - rmin * (-s).exp();
    let ll: Vec<f64> = (0..=ns).map(|j| profile_loglik(radius_m, gamma_of(smax * j as f64 / ns as f64))).collect();
    let mut best: Option<usize> = None;
    for j in 0..ns {
        let left_ok = j == 0 || ll[j] >= ll[j - 1];
        if left_ok && ll[j] >= ll[j + 1] && best.is_none_or(|b| ll[j] > ll[b]) {
            best = Some(j);
        }
    }
    let Some(j) = best else { return 0.0 };
    if j == 0 {
        return 0.0;
    }
    // Golden section on s in [s_{j-1}, s_{j+1}].
    let (mut a, mut b) = (smax * (j - 1) as f64 / ns as f64, smax * (j + 1) as f64 / ns as f64);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let f = |s: f64| profile_loglik(radius_m, gamma_of(s));
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    gamma_of(0.5 * (a + b)).max(0.0)
}

/// Standard errors of (r_turn, mu, sigma) from the analytic observed information of the 3-parameter
/// log-normal; None where the matrix is not positive definite.
fn lognormal3_se(r: &[f64], gamma: f64, mu: f64, sigma: f64) -> Option<[f64; 3]> {
    let n = r.len() as f64;
    let s2 = sigma * sigma;
    let (mut hgg, mut hgm, mut hgs, mut hms, mut hss) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &v in r {
        let z = v - gamma;
        let d = z.ln() - mu;
        hgg += 1.0 / (z * z) - 1.0 / (s2 * z * z) + d / (s2 * z * z);
        hgm += -1.0 / (s2 * z);
        hgs += -2.0 * d / (s2 * sigma * z);
        hms += -2.0 * d / (s2 * sigma);
        hss += 1.0 / s2 - 3.0 * d * d / (s2 * s2);
    }
    let hmm = -n / s2;
    // Information I = -H; invert 3x3.
    let i = [[-hgg, -hgm, -hgs], [-hgm, -hmm, -hms], [-hgs, -hms, -hss]];
    let det = i[0][0] * (i[1][1] * i[2][2] - i[1][2] * i[2][1]) - i[0][1] * (i[1][0] * i[2][2] - i[1][2] * i[2][0])
        + i[0][2] * (i[1][0] * i[2][1] - i[1][1] * i[2][0]);
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    let c00 = (i[1][1] * i[2][2] - i[1][2] * i[2][1]) / det;
    let c11 = (i[0][0] * i[2][2] - i[0][2] * i[2][0]) / det;
    let c22 = (i[0][0] * i[1][1] - i[0][1] * i[1][0]) / det;
    (c00 > 0.0 && c11 > 0.0 && c22 > 0.0).then(|| [c00.sqrt(), c11.sqrt(), c22.sqrt()])
}

/// Fit the curviness model from the curvature grid signal (1/m, NaN = missing).
pub fn fit_curviness(curvature_1pm: &[f64], spacing_m: f64, rules: &CurveRules) -> Result<Fit<Curviness>, RoadEstimateError> {
    let curves = detect_curves(curvature_1pm, spacing_m, rules)?;
    let known_m = curvature_1pm.iter().filter(|c| c.is_finite()).count() as f64 * spacing_m;
    Ok(fit_curves(&curves, known_m, rules))
}

/// Fit the curviness model from detected curves and the known road length (curves included), m.
pub fn fit_curves(curves: &[Curve], known_length_m: f64, rules: &CurveRules) -> Fit<Curviness> {
    let n = curves.len() as u64;
    if n < rules.min_curves.max(3) {
        return Fit::not_fitted(format!("{n} curves in {:.1} km, need at least {}", known_length_m / 1000.0, rules.min_curves.max(3)));
    }
    let curve_len: f64 = curves.iter().map(|c| c.length_m).sum();
    let straight = known_length_m - curve_len;
    if straight.is_nan() || straight <= 0.0 {
        return Fit::not_fitted("no straight road between curves");
    }
    let r: Vec<f64> = curves.iter().map(|c| c.radius_m).collect();
    let l: Vec<f64> = curves.iter().map(|c| c.length_m).collect();
    let r_turn = fit_r_turn(&r);
    let rp: Vec<f64> = r.iter().map(|v| v - r_turn).collect();
    let (mu_c, sigma_c) = fit_lognormal(&rp);
    let (mu_l, sigma_l) = fit_lognormal(&l);
    let se = if r_turn > 0.0 { lognormal3_se(&r, r_turn, mu_c, sigma_c) } else { None };
    let nf = n as f64;
    Fit::Fitted {
        params: Curviness {
            intensity_1pm: nf / straight,
            intensity_per_km: nf / straight * 1000.0,
            intensity_se_1pm: nf.sqrt() / straight,
            intensity_per_total_km: nf / known_length_m * 1000.0,
            r_turn_m: r_turn,
            r_turn_se_m: se.map(|s| s[0]),
            mu_c,
            mu_c_se: se.map(|s| s[1]),
            sigma_c,
            mu_l,
            sigma_l,
            left_fraction: curves.iter().filter(|c| c.direction > 0).count() as f64 / nf,
            straight_length_m: straight,
            curve_length_m: curve_len,
            n_curves: n,
            min_radius_m: r.iter().copied().fold(f64::INFINITY, f64::min),
            rules: *rules,
        },
        n_used: n,
        unit: UsedUnit::Events,
    }
}

/// Simulate curves on `[0, length_m)`: straight ~ Exp(lambda_C), L ~ LogNormal(mu_L, sigma_L),
/// R = r_turn + LogNormal(mu_C, sigma_C), left with probability `left_fraction`.
pub fn simulate_curves<R: Rng + ?Sized>(model: &Curviness, length_m: f64, rng: &mut R) -> Result<Vec<Curve>, RoadEstimateError> {
    let bad = |e: String| RoadEstimateError::InvalidArgument { model: "curviness", what: "model", detail: e };
    let straight = Exp::new(model.intensity_1pm).map_err(|e| bad(e.to_string()))?;
    let len = LogNormal::new(model.mu_l, model.sigma_l).map_err(|e| bad(e.to_string()))?;
    let rad = LogNormal::new(model.mu_c, model.sigma_c).map_err(|e| bad(e.to_string()))?;
    let mut out = Vec::new();
    let mut x = 0.0;
    loop {
        x += straight.sample(rng);
        if x >= length_m {
            break;
        }
        let l = len.sample(rng);
        let radius = model.r_turn_m + rad.sample(rng);
        let direction = if rng.random::<f64>() < model.left_fraction { 1 } else { -1 };
        out.push(Curve { start_m: x, length_m: l, radius_m: radius, direction });
        x += l;
    }
    Ok(out)
}

/// Curvature signal (1/m) of `curves` on a grid (cell k takes the value at `k L_s`; straight = 0).
pub fn curves_to_grid(curves: &[Curve], spacing_m: f64, n_cells: usize) -> Vec<f64> {
    let mut out = vec![0.0; n_cells];
    for c in curves {
        let a = (c.start_m / spacing_m).ceil().max(0.0) as usize;
        let mut k = a;
        while k < n_cells && (k as f64 * spacing_m) < c.start_m + c.length_m {
            out[k] = f64::from(c.direction) / c.radius_m;
            k += 1;
        }
    }
    out
}

#[cfg(test)]
#[path = "curviness_tests.rs"]
mod tests;
