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
//! profile decreases from there (ordinary log-normal). Standard errors come from the observed information
//! of (r_turn, mu_C, sigma_C) (numerical, of the truncated likelihood below). **Length** (eq. 2.26): `log L ~ N(mu_L, sigma_L^2)` by MLE.
//!
//! **Truncation** (ours): the detector only sees curves with `R <= max_radius_m` and `L >= min_length_m`
//! (a gentler or shorter bend is straight road to it), so the detected radii and lengths are samples of
//! *truncated* log-normals. Both are fitted as such: `log(R - r_turn)` as a normal truncated above at
//! `log(max_radius_m - r_turn)` and `log L` as a normal truncated below at `log(min_length_m)`, by maximum
//! likelihood (the truncated-normal log-likelihood depends on the data only through n, the mean and the
//! variance; BFGS over (mu, ln sigma) from the untruncated estimate; the profile over `r_turn` includes the
//! truncation). `(mu, sigma)` are therefore the parameters of the parent log-normals, and the simulator
//! draws from the same truncated laws (inverse CDF), so every simulated curve is one the detector keeps and
//! a refit recovers the parameters it was drawn from. Fitting the untruncated log-normal instead (the
//! first version) biased mu and sigma towards the cut and put simulated curves beyond it. Without
//! truncation in effect (a cut far in the tail) the fit equals scipy `lognorm.fit(R - r_turn, floc=0)` and
//! `lognorm.fit(L, floc=0)`. Standard errors: numerical observed information of the truncated likelihood.

use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp};
use serde::{Deserialize, Serialize};

use super::{Fit, RoadEstimateError, UsedUnit};
use crate::models::optim::bfgs;
use crate::models::special::{ln_norm_cdf, norm_cdf, norm_ppf};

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
    /// mu_C: mean of the parent normal of log(R - r_turn), log m (truncated above at
    /// log(`rules.max_radius_m` - r_turn), module doc).
    pub mu_c: f64,
    /// Standard error of mu_C (joint with r_turn; None when r_turn is at 0).
    pub mu_c_se: Option<f64>,
    /// sigma_C: standard deviation of the parent normal of log R'.
    pub sigma_c: f64,
    /// Standard error of sigma_C (joint with r_turn; None when r_turn is at 0).
    #[serde(default)]
    pub sigma_c_se: Option<f64>,
    /// mu_L: mean of the parent normal of log L, log m (eq. 2.26; truncated below at log `rules.min_length_m`).
    pub mu_l: f64,
    /// Standard error of mu_L.
    #[serde(default)]
    pub mu_l_se: Option<f64>,
    /// sigma_L: standard deviation of the parent normal of log L.
    pub sigma_l: f64,
    /// Standard error of sigma_L.
    #[serde(default)]
    pub sigma_l_se: Option<f64>,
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
    /// The detection rule used; its `max_radius_m` and `min_length_m` are the truncation points of the radius
    /// and length laws, in the fit and in the simulator.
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

/// A normal truncated to `[lo, hi]` (either may be infinite) fitted from the sufficient statistics of its
/// sample: n, mean and population variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruncatedNormalFit {
    /// Parent mean.
    pub mu: f64,
    /// Parent standard deviation.
    pub sigma: f64,
    /// Maximised log-likelihood (full, with the 2 pi constant).
    pub loglik: f64,
}

/// ln P(lo <= Y <= hi) for Y ~ N(mu, sigma^2).
fn ln_mass(mu: f64, sigma: f64, lo: f64, hi: f64) -> f64 {
    let (a, b) = ((lo - mu) / sigma, (hi - mu) / sigma);
    match (lo.is_finite(), hi.is_finite()) {
        (false, false) => 0.0,
        (false, true) => ln_norm_cdf(b),
        (true, false) => ln_norm_cdf(-a),
        (true, true) if a > 0.0 => (norm_cdf(-a) - norm_cdf(-b)).ln(),
        (true, true) => (norm_cdf(b) - norm_cdf(a)).ln(),
    }
}

/// Log-likelihood of a sample (n, mean `m`, population variance `v`) under N(mu, sigma^2) truncated to
/// `[lo, hi]`.
fn tn_loglik(n: f64, m: f64, v: f64, mu: f64, sigma: f64, lo: f64, hi: f64) -> f64 {
    if !(sigma > 0.0) {
        return f64::NAN;
    }
    -n * (sigma.ln() + 0.5 * (2.0 * std::f64::consts::PI).ln())
        - n * (v + (m - mu) * (m - mu)) / (2.0 * sigma * sigma)
        - n * ln_mass(mu, sigma, lo, hi)
}

/// MLE of a normal truncated to `[lo, hi]` from the sample's n, mean and population variance (module doc):
/// closed form without truncation, else BFGS over (mu, ln sigma) from the untruncated estimate, with mu kept
/// within 20 sample standard deviations of the mean (beyond, the truncated law is an exponential tail and
/// the parent is not identified). None when the optimum is not finite.
pub fn fit_truncated_normal(n: f64, mean: f64, var: f64, lo: f64, hi: f64) -> Option<TruncatedNormalFit> {
    if !(n >= 2.0 && var > 0.0 && mean.is_finite()) {
        return None;
    }
    let sd = var.sqrt();
    if !lo.is_finite() && !hi.is_finite() {
        return Some(TruncatedNormalFit { mu: mean, sigma: sd, loglik: tn_loglik(n, mean, var, mean, sd, lo, hi) });
    }
    let f = |x: &[f64]| {
        if (x[0] - mean).abs() > 20.0 * sd || (x[1] - sd.ln()).abs() > 5.0 {
            return f64::NAN;
        }
        -tn_loglik(n, mean, var, x[0], x[1].exp(), lo, hi) / n
    };
    let r = bfgs(f, &[mean, sd.ln()], 1e-10, 200);
    let (mu, sigma) = (r.x[0], r.x[1].exp());
    let loglik = tn_loglik(n, mean, var, mu, sigma, lo, hi);
    loglik.is_finite().then_some(TruncatedNormalFit { mu, sigma, loglik })
}

/// Mean and population variance of `ln(x - shift)`.
fn log_moments(x: &[f64], shift: f64) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let y: Vec<f64> = x.iter().map(|v| (v - shift).ln()).collect();
    let s: f64 = y.iter().sum();
    let m = s / n;
    (s, m, y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n)
}

/// Upper truncation point of log(R - gamma): log(max_radius - gamma), never below the largest observed value
/// (a curve's mean curvature includes its merged interruptions, so its radius may exceed the cut a little).
fn radius_cut(r: &[f64], gamma: f64, max_radius_m: f64) -> f64 {
    if !max_radius_m.is_finite() || max_radius_m <= gamma {
        return f64::INFINITY;
    }
    let ymax = r.iter().map(|v| (v - gamma).ln()).fold(f64::NEG_INFINITY, f64::max);
    (max_radius_m - gamma).ln().max(ymax)
}

/// Full log-likelihood of radii under r_turn `gamma` + LogNormal(mu, sigma) truncated at `max_radius_m`.
fn radius_loglik(r: &[f64], gamma: f64, mu: f64, sigma: f64, max_radius_m: f64) -> f64 {
    if r.iter().any(|v| *v <= gamma) {
        return f64::NAN;
    }
    let (s, m, v) = log_moments(r, gamma);
    -s + tn_loglik(r.len() as f64, m, v, mu, sigma, f64::NEG_INFINITY, radius_cut(r, gamma, max_radius_m))
}

/// Profile log-likelihood of r_turn `gamma` (the Jacobian term plus the truncated-normal maximum).
fn profile_loglik(r: &[f64], gamma: f64, max_radius_m: f64) -> f64 {
    let (s, m, v) = log_moments(r, gamma);
    match fit_truncated_normal(r.len() as f64, m, v, f64::NEG_INFINITY, radius_cut(r, gamma, max_radius_m)) {
        Some(t) => -s + t.loglik,
        None => f64::NEG_INFINITY,
    }
}

/// Threshold `r_turn` of the three-parameter log-normal (local profile-likelihood maximiser on `[0, min R)`),
/// without truncation.
pub fn fit_r_turn(radius_m: &[f64]) -> f64 {
    fit_r_turn_truncated(radius_m, f64::INFINITY)
}

/// Threshold `r_turn` of the three-parameter log-normal truncated at `max_radius_m` (local maximiser of the
/// truncated profile log-likelihood on `[0, min R)`).
pub fn fit_r_turn_truncated(radius_m: &[f64], max_radius_m: f64) -> f64 {
    let rmin = radius_m.iter().copied().fold(f64::INFINITY, f64::min);
    // t = rmin - gamma on a log grid from rmin (gamma = 0) down to rmin / 1000.
    let ns = 240usize;
    let smax = 1000f64.ln();
    let gamma_of = |s: f64| rmin - rmin * (-s).exp();
    let ll: Vec<f64> = (0..=ns).map(|j| profile_loglik(radius_m, gamma_of(smax * j as f64 / ns as f64), max_radius_m)).collect();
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
    let f = |s: f64| profile_loglik(radius_m, gamma_of(s), max_radius_m);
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

/// Inverse of a small symmetric positive definite matrix by Gauss-Jordan elimination without pivoting
/// (every pivot of an SPD matrix is positive); None at a pivot that is not.
fn invert_pd(mut a: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let k = a.len();
    let mut inv: Vec<Vec<f64>> = (0..k).map(|i| (0..k).map(|j| f64::from(u8::from(i == j))).collect()).collect();
    for c in 0..k {
        let p = a[c][c];
        if !(p > 0.0 && p.is_finite()) {
            return None;
        }
        for j in 0..k {
            a[c][j] /= p;
            inv[c][j] /= p;
        }
        for r in 0..k {
            if r != c {
                let f = a[r][c];
                for j in 0..k {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    Some(inv)
}

/// Standard errors from the inverse of the numerical observed information (negative Hessian of `ll` at
/// `x`, central differences with steps `h`); None where it is not positive definite.
fn observed_se(ll: impl Fn(&[f64]) -> f64, x: &[f64], h: &[f64]) -> Option<Vec<f64>> {
    let k = x.len();
    let at = |d: &[(usize, f64)]| {
        let mut y = x.to_vec();
        for &(i, s) in d {
            y[i] += s * h[i];
        }
        ll(&y)
    };
    let f0 = ll(x);
    let mut info = vec![vec![0.0; k]; k];
    for i in 0..k {
        info[i][i] = -(at(&[(i, 1.0)]) - 2.0 * f0 + at(&[(i, -1.0)])) / (h[i] * h[i]);
        for j in 0..i {
            let v = -(at(&[(i, 1.0), (j, 1.0)]) - at(&[(i, 1.0), (j, -1.0)]) - at(&[(i, -1.0), (j, 1.0)]) + at(&[(i, -1.0), (j, -1.0)]))
                / (4.0 * h[i] * h[j]);
            info[i][j] = v;
            info[j][i] = v;
        }
    }
    let cov = invert_pd(info)?;
    let se: Vec<f64> = (0..k).map(|i| cov[i][i]).collect();
    se.iter().all(|v| v.is_finite() && *v > 0.0).then(|| se.iter().map(|v| v.sqrt()).collect())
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
    let nf = n as f64;
    // Radius: r_turn by the truncated profile, then (mu_C, sigma_C) of the truncated law.
    let r_turn = fit_r_turn_truncated(&r, rules.max_radius_m);
    let (_, m, v) = log_moments(&r, r_turn);
    let Some(rad) = fit_truncated_normal(nf, m, v, f64::NEG_INFINITY, radius_cut(&r, r_turn, rules.max_radius_m)) else {
        return Fit::not_fitted(format!("radius log-normal not identified from {n} curves (all radii equal?)"));
    };
    let (mu_c, sigma_c) = (rad.mu, rad.sigma);
    // Length: truncated below at min_length_m (none when it is 0).
    let lo = if rules.min_length_m > 0.0 { rules.min_length_m.ln() } else { f64::NEG_INFINITY };
    let (_, ml, vl) = log_moments(&l, 0.0);
    let Some(len) = fit_truncated_normal(nf, ml, vl, lo, f64::INFINITY) else {
        return Fit::not_fitted(format!("length log-normal not identified from {n} curves (all lengths equal?)"));
    };
    let (mu_l, sigma_l) = (len.mu, len.sigma);
    let se = if r_turn > 0.0 {
        let ll = |x: &[f64]| radius_loglik(&r, x[0], x[1], x[2], rules.max_radius_m);
        let rmin = r.iter().copied().fold(f64::INFINITY, f64::min);
        observed_se(ll, &[r_turn, mu_c, sigma_c], &[1e-3 * (rmin - r_turn).min(r_turn).max(1e-9), 1e-3 * sigma_c, 1e-3 * sigma_c])
    } else {
        None
    };
    let se_l = observed_se(|x: &[f64]| tn_loglik(nf, ml, vl, x[0], x[1], lo, f64::INFINITY), &[mu_l, sigma_l], &[1e-3 * sigma_l, 1e-3 * sigma_l]);
    Fit::Fitted {
        params: Curviness {
            intensity_1pm: nf / straight,
            intensity_per_km: nf / straight * 1000.0,
            intensity_se_1pm: nf.sqrt() / straight,
            intensity_per_total_km: nf / known_length_m * 1000.0,
            r_turn_m: r_turn,
            r_turn_se_m: se.as_ref().map(|s| s[0]),
            mu_c,
            mu_c_se: se.as_ref().map(|s| s[1]),
            sigma_c,
            sigma_c_se: se.as_ref().map(|s| s[2]),
            mu_l,
            mu_l_se: se_l.as_ref().map(|s| s[0]),
            sigma_l,
            sigma_l_se: se_l.as_ref().map(|s| s[1]),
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

/// A draw of N(mu, sigma^2) truncated to `[lo, hi]` by the inverse CDF (mirrored when the interval lies in
/// the upper tail, so the CDF differences keep their precision).
pub fn draw_truncated_normal<R: Rng + ?Sized>(mu: f64, sigma: f64, lo: f64, hi: f64, rng: &mut R) -> f64 {
    if !(sigma > 0.0) {
        return mu.clamp(lo, hi);
    }
    let (a, b) = ((lo - mu) / sigma, (hi - mu) / sigma);
    let u = rng.random::<f64>();
    let z = if a > 0.0 {
        let (pa, pb) = (norm_cdf(-b), norm_cdf(-a));
        -norm_ppf(pa + (pb - pa) * u)
    } else {
        let (pa, pb) = (norm_cdf(a), norm_cdf(b));
        norm_ppf(pa + (pb - pa) * u)
    };
    (mu + sigma * z).clamp(lo, hi)
}

/// Simulate curves on `[0, length_m)`: straight ~ Exp(lambda_C), L ~ LogNormal(mu_L, sigma_L) truncated
/// below at `rules.min_length_m`, R = r_turn + LogNormal(mu_C, sigma_C) truncated above at
/// `rules.max_radius_m` (the detector's cut, module doc), left with probability `left_fraction`.
pub fn simulate_curves<R: Rng + ?Sized>(model: &Curviness, length_m: f64, rng: &mut R) -> Result<Vec<Curve>, RoadEstimateError> {
    let bad = |e: String| RoadEstimateError::InvalidArgument { model: "curviness", what: "model", detail: e };
    let straight = Exp::new(model.intensity_1pm).map_err(|e| bad(e.to_string()))?;
    for (what, v) in [("mu_l", model.mu_l), ("sigma_l", model.sigma_l), ("mu_c", model.mu_c), ("sigma_c", model.sigma_c)] {
        if !v.is_finite() || (what.starts_with("sigma") && v < 0.0) {
            return Err(bad(format!("{what} = {v}: need a finite value (non-negative for sigma)")));
        }
    }
    let l_lo = if model.rules.min_length_m > 0.0 { model.rules.min_length_m.ln() } else { f64::NEG_INFINITY };
    let r_hi = if model.rules.max_radius_m.is_finite() && model.rules.max_radius_m > model.r_turn_m {
        (model.rules.max_radius_m - model.r_turn_m).ln()
    } else {
        f64::INFINITY
    };
    let mut out = Vec::new();
    let mut x = 0.0;
    loop {
        x += straight.sample(rng);
        if x >= length_m {
            break;
        }
        let l = draw_truncated_normal(model.mu_l, model.sigma_l, l_lo, f64::INFINITY, rng).exp();
        let radius = model.r_turn_m + draw_truncated_normal(model.mu_c, model.sigma_c, f64::NEG_INFINITY, r_hi, rng).exp();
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
pub(crate) mod tests;
