//! Augmented Dickey-Fuller unit-root test (Dickey and Fuller 1979; Said and Dickey 1984), used to choose
//! the differencing order d of the pressure ARIMA (thesis eq. 2.30, issue 13): d = 1 only when the test
//! cannot reject a unit root.
//!
//! The regression, with a constant (statsmodels `adfuller(x, regression="c", autolag="AIC")`):
//! Delta y_t = alpha + gamma y_{t-1} + sum_{i=1..L} beta_i Delta y_{t-i} + e_t; the statistic is the OLS
//! t-value of gamma, H0: gamma = 0 (unit root), H1: gamma < 0 (stationary). The number of lagged
//! differences L minimises the AIC (-2 llf + 2 k of the Gaussian OLS) over 0..=maxlag, all fitted on the
//! same rows (those with maxlag lags available); the chosen L is then refitted on every row with L lags.
//! maxlag = ceil(12 (n / 100)^(1/4)) (Schwert 1989), at most n / 2 - 2. P-value: MacKinnon's (1994)
//! response surface, p = Phi(sum c_k tau^k); critical values: MacKinnon (2010), tau_c(N = 1). All exactly
//! as statsmodels 0.15, so on a gap-free series the numbers agree with `adfuller`
//! (`tests/it/estimate_reference.rs`).
//!
//! Gaps: the record is split into its gap-free runs; every regression row lies inside one run (its lags
//! included), and the rows of all runs are pooled (as the AR(1) and VAR fits do). n counts the finite
//! samples of the runs used (runs shorter than maxlag + 2 give no row and are left out).

use crate::models::EstimateError;
use crate::models::special::norm_cdf;

const MODEL: &str = "adf";

/// Result of [`adf_test`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdfTest {
    /// ADF statistic (t-value of gamma), statsmodels `adfstat`.
    pub statistic: f64,
    /// MacKinnon (1994) approximate p-value of the unit-root null.
    pub p_value: f64,
    /// Lagged differences L used (chosen by AIC), statsmodels `usedlag`.
    pub lags: usize,
    /// Largest L tried.
    pub max_lags: usize,
    /// Regression rows of the final fit, statsmodels `nobs`.
    pub nobs: usize,
    /// MacKinnon (2010) critical values at 1 %, 5 %, 10 % for `nobs`.
    pub critical_values: [f64; 3],
    /// Gap-free runs pooled.
    pub runs: usize,
}

/// MacKinnon (1994) p-value of an ADF statistic with constant, N = 1 (statsmodels `mackinnonp(t, "c", 1)`):
/// 1 above tau_max = 2.74, 0 below tau_min = -18.83, else Phi of the small-p polynomial (tau <= tau* =
/// -1.61) or the large-p polynomial.
pub fn mackinnon_p(stat: f64) -> f64 {
    const SMALL: [f64; 3] = [2.1659, 1.4412, 3.8269e-2];
    const LARGE: [f64; 4] = [1.7339, 9.3202e-1, -1.2745e-1, -1.0368e-2];
    if stat > 2.74 {
        return 1.0;
    }
    if stat < -18.83 {
        return 0.0;
    }
    let c: &[f64] = if stat <= -1.61 { &SMALL } else { &LARGE };
    norm_cdf(c.iter().rev().fold(0.0, |acc, k| acc * stat + k))
}

/// MacKinnon (2010) critical values (1 %, 5 %, 10 %) of the ADF test with constant, N = 1, for `nobs`
/// observations: b0 + b1 / T + b2 / T^2 + b3 / T^3 (statsmodels `mackinnoncrit(1, "c", nobs)`).
pub fn mackinnon_crit(nobs: usize) -> [f64; 3] {
    const TAU: [[f64; 4]; 3] = [[-3.43035, -6.5393, -16.786, -79.433], [-2.86154, -2.8903, -4.234, -40.040], [-2.56677, -1.5384, -2.809, 0.0]];
    let x = 1.0 / nobs as f64;
    TAU.map(|b| b.iter().rev().fold(0.0, |acc, k| acc * x + k))
}

/// Cross products of the ADF regressors [1, y_{t-1} - ybar, Dy_{t-1}, ..., Dy_{t-m}] and the target Dy_t
/// over the rows with `first` or more lags inside their run (`first` >= m): (Z'Z, Z'y, y'y, rows). The
/// level is centred (the constant absorbs it; only conditioning changes).
fn cross(y: &[f64], runs: &[std::ops::Range<usize>], m: usize, first: usize, ybar: f64) -> (Vec<f64>, Vec<f64>, f64, usize) {
    let k = m + 2;
    let (mut zz, mut zy, mut yy, mut rows) = (vec![0.0; k * k], vec![0.0; k], 0.0, 0usize);
    let mut z = vec![0.0; k];
    for r in runs {
        // Row at time t needs y[t - 1 - first] inside the run.
        for t in (r.start + 1 + first)..r.end {
            z[0] = 1.0;
            z[1] = y[t - 1] - ybar;
            for i in 1..=m {
                z[1 + i] = y[t - i] - y[t - i - 1];
            }
            let dy = y[t] - y[t - 1];
            for a in 0..k {
                zy[a] += z[a] * dy;
                for b in 0..=a {
                    zz[a * k + b] += z[a] * z[b];
                }
            }
            yy += dy * dy;
            rows += 1;
        }
    }
    for a in 0..k {
        for b in 0..a {
            zz[b * k + a] = zz[a * k + b];
        }
    }
    (zz, zy, yy, rows)
}

/// OLS on the first `p` regressors of the cross products (stride `k`): (ssr, gamma, [(X'X)^-1]_{11}).
/// `None` when X'X is singular.
fn ols(zz: &[f64], zy: &[f64], yy: f64, k: usize, p: usize) -> Option<(f64, f64, f64)> {
    // Cholesky X'X = L L' (row-major p x p).
    let mut l = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..=i {
            let mut s = zz[i * k + j];
            for q in 0..j {
                s -= l[i * p + q] * l[j * p + q];
            }
            if i == j {
                if !(s > 1e-12 * zz[i * k + i].abs().max(f64::MIN_POSITIVE)) {
                    return None;
                }
                l[i * p + i] = s.sqrt();
            } else {
                l[i * p + j] = s / l[j * p + j];
            }
        }
    }
    let solve = |rhs: &[f64]| {
        let mut w = rhs.to_vec();
        for i in 0..p {
            for q in 0..i {
                w[i] -= l[i * p + q] * w[q];
            }
            w[i] /= l[i * p + i];
        }
        for i in (0..p).rev() {
            for q in i + 1..p {
                w[i] -= l[q * p + i] * w[q];
            }
            w[i] /= l[i * p + i];
        }
        w
    };
    let b = solve(&zy[..p]);
    let ssr = yy - b.iter().zip(&zy[..p]).map(|(x, y)| x * y).sum::<f64>();
    let mut e1 = vec![0.0; p];
    e1[1] = 1.0;
    let inv11 = solve(&e1)[1];
    Some((ssr.max(0.0), b[1], inv11))
}

/// The ADF test with constant and AIC lag choice on `y` (NaN = missing), as described in the module
/// documentation. `max_lags` = `None` uses Schwert's rule.
///
/// Errors: an infinite value (`NonFinite`), fewer than 10 usable samples or rows (`TooFewSamples`), a
/// constant series or collinear regressors (`Singular`).
pub fn adf_test(y: &[f64], max_lags: Option<usize>) -> Result<AdfTest, EstimateError> {
    if let Some(index) = y.iter().position(|v| v.is_infinite()) {
        return Err(EstimateError::NonFinite { model: MODEL, index });
    }
    let all = crate::models::season::finite_runs(y, 0..y.len(), 2);
    let n_all: usize = all.iter().map(|r| r.len()).sum();
    if n_all < 10 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 10, got: n_all });
    }
    let schwert = (12.0 * (n_all as f64 / 100.0).powf(0.25)).ceil() as usize;
    let maxlag = max_lags.unwrap_or(schwert).min(n_all / 2 - 2);
    let runs: Vec<_> = all.into_iter().filter(|r| r.len() >= maxlag + 2).collect();
    let n: usize = runs.iter().map(|r| r.len()).sum();
    let ybar = runs.iter().flat_map(|r| y[r.clone()].iter()).sum::<f64>() / n.max(1) as f64;
    let k = maxlag + 2;
    let (zz, zy, yy, rows) = cross(y, &runs, maxlag, maxlag, ybar);
    if rows <= k + 1 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: k + 2, got: rows });
    }
    let singular = || EstimateError::Singular { model: MODEL, detail: "ADF regressors are collinear (constant series?)".into() };
    let m = rows as f64;
    let mut best: Option<(f64, usize)> = None;
    for lag in 0..=maxlag {
        let (ssr, _, _) = ols(&zz, &zy, yy, k, lag + 2).ok_or_else(singular)?;
        let llf = -0.5 * m * ((2.0 * std::f64::consts::PI).ln() + (ssr / m).ln() + 1.0);
        let aic = -2.0 * llf + 2.0 * (lag + 2) as f64;
        if best.is_none_or(|(b, _)| aic < b) {
            best = Some((aic, lag));
        }
    }
    let lags = best.map_or(0, |b| b.1);
    let (zz, zy, yy, rows) = cross(y, &runs, lags, lags, ybar);
    let p = lags + 2;
    let (ssr, gamma, inv11) = ols(&zz, &zy, yy, p, p).ok_or_else(singular)?;
    let s2 = ssr / (rows as f64 - p as f64);
    let statistic = gamma / (s2 * inv11).sqrt();
    if !statistic.is_finite() {
        return Err(singular());
    }
    Ok(AdfTest {
        statistic,
        p_value: mackinnon_p(statistic),
        lags,
        max_lags: maxlag,
        nobs: rows,
        critical_values: mackinnon_crit(rows),
        runs: runs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn random_walk_and_stationary_ar() {
        // Size and power on known truth: of 40 random walks (n = 2000) the 5 % test rejects few (binomial
        // 40 x 0.05 = 2, at most 7 = mean + 3.5 s.d.); of 40 AR(1) with phi 0.9 it rejects all (at n = 2000
        // the power of the 5 % test against phi = 0.9 is ~1: tau ~ -(1 - 0.9) sqrt(n / (1 - 0.81)) = -10).
        let mut rng = StdRng::seed_from_u64(8);
        let (mut rw_rej, mut ar_rej) = (0, 0);
        for _ in 0..40 {
            let e: Vec<f64> = (0..2000).map(|_| StandardNormal.sample(&mut rng)).collect();
            let rw: Vec<f64> = e
                .iter()
                .scan(0.0, |s, v| {
                    *s += v;
                    Some(*s)
                })
                .collect();
            let ar: Vec<f64> = e
                .iter()
                .scan(0.0, |s, v| {
                    *s = 0.9 * *s + v;
                    Some(*s)
                })
                .collect();
            rw_rej += usize::from(adf_test(&rw, None).unwrap().p_value < 0.05);
            ar_rej += usize::from(adf_test(&ar, None).unwrap().p_value < 0.05);
        }
        assert!(rw_rej <= 7, "random walks rejected {rw_rej} / 40");
        assert_eq!(ar_rej, 40);
        // Gaps: a NaN splits the record; no row spans it (fewer rows than without the gap).
        let e: Vec<f64> = (0..600).map(|_| StandardNormal.sample(&mut rng)).collect();
        let mut y: Vec<f64> = e
            .iter()
            .scan(0.0, |s, v| {
                *s = 0.5 * *s + v;
                Some(*s)
            })
            .collect();
        let full = adf_test(&y, Some(4)).unwrap();
        y[300] = f64::NAN;
        let gap = adf_test(&y, Some(4)).unwrap();
        assert_eq!(gap.runs, 2);
        assert_eq!(full.nobs, 599 - full.lags);
        assert_eq!(gap.nobs, (300 - 1 - gap.lags) + (299 - 1 - gap.lags));
        assert!(matches!(adf_test(&[1.0; 50], None), Err(EstimateError::Singular { .. })));
        assert!(matches!(adf_test(&[1.0, 2.0], None), Err(EstimateError::TooFewSamples { .. })));
    }

    #[test]
    fn mackinnon_tables() {
        // statsmodels 0.15: mackinnonp(-2.0, "c") = 0.28657309916843154, mackinnonp(-4.0, "c") =
        // 0.0014105112530392603; mackinnoncrit(1, "c", 1000) = [-3.43690617, -2.86443457, -2.56831121].
        assert!((mackinnon_p(-2.0) / 0.286_573_099_168_431_54 - 1.0).abs() < 1e-12, "{}", mackinnon_p(-2.0));
        assert!((mackinnon_p(-4.0) / 0.001_410_511_253_039_260_3 - 1.0).abs() < 1e-12, "{}", mackinnon_p(-4.0));
        let c = mackinnon_crit(1000);
        assert!((c[0] + 3.436_906_17).abs() < 1e-8 && (c[1] + 2.864_434_57).abs() < 1e-8 && (c[2] + 2.568_311_21).abs() < 1e-8, "{c:?}");
        assert_eq!(mackinnon_p(3.0), 1.0);
        assert_eq!(mackinnon_p(-20.0), 0.0);
    }
}
