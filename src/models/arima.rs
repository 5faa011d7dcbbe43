//! ARIMA(p, d, q) model of atmospheric pressure, thesis eq. (2.30) and (A.17)-(A.18):
//! phi(L) (1 - L)^d P_k = c + theta(L) e_k, e_k ~ N(0, sigma^2).
//!
//! Exact maximum likelihood by the Kalman filter of [`crate::models::kalman`] (missing values = NaN
//! are skipped exactly), as statsmodels `ARIMA(y, order=(p,d,q), trend='c' if d == 0 else 'n').fit()`:
//! with d = 0 the constant is reported as the mean mu (statsmodels `const`), the thesis intercept is
//! c = mu (1 - sum phi) ([`Arima::intercept`]); with d = 1 there is no constant.
//! Stationarity and invertibility are enforced by optimising over partial autocorrelations
//! (Jones 1980 / Monahan 1984 transform). sigma^2 is concentrated out of the likelihood. Optimiser:
//! BFGS with the exact gradient of the concentrated likelihood ([`crate::models::kalman::filter_grad`]:
//! the filter's derivative recursion, summed backwards over the gap-free steady tail), started from
//! Hannan-Rissanen estimates. The filter exploits the sparse companion form of the transition and
//! switches to the steady-state gain on long gap-free stretches (see [`crate::models::kalman`]).

use crate::models::EstimateError;
use crate::models::kalman::{constrain_stationary, constrain_stationary_jacobian, filter, filter_grad, loglike_statsmodels, unconstrain_stationary};
use crate::models::linalg::lstsq;
use crate::models::optim::bfgs_grad;
use faer::Mat;

const MODEL: &str = "arima";

/// A fitted ARIMA(p, d, q) (thesis eq. 2.30). Units: `mean` in the unit of the series (hPa for
/// pressure), `sigma2_e` in that unit squared, coefficients dimensionless (per sampling step).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Arima {
    /// AR order p.
    pub p: usize,
    /// Differencing order d (0 or 1).
    pub d: usize,
    /// MA order q.
    pub q: usize,
    /// Mean mu of the series for d = 0 (statsmodels `const` with trend 'c'); `None` for d = 1.
    pub mean: Option<f64>,
    /// AR coefficients phi_1..phi_p of phi(L) = 1 - sum phi_j L^j (statsmodels `ar.L*`).
    pub ar: Vec<f64>,
    /// MA coefficients theta_1..theta_q of theta(L) = 1 + sum theta_i L^i (statsmodels `ma.L*`).
    pub ma: Vec<f64>,
    /// Innovation variance sigma_e^2 (statsmodels `sigma2`).
    pub sigma2_e: f64,
    /// Maximised exact log-likelihood.
    pub loglike: f64,
    /// AIC = -2 loglike + 2 k, k = p + q + 1 + (1 if d = 0).
    pub aic: f64,
    /// BIC = -2 loglike + k ln(n_obs).
    pub bic: f64,
    /// Observations entering the likelihood (non-missing, excluding the first d observed values).
    pub n_obs: usize,
    /// Missing (NaN) samples in the input.
    pub n_missing: usize,
}

impl Arima {
    /// Thesis constant c_P = mu (1 - sum phi_j) for d = 0, 0 for d = 1 (eq. 2.30).
    pub fn intercept(&self) -> f64 {
        self.mean.map_or(0.0, |m| m * (1.0 - self.ar.iter().sum::<f64>()))
    }

    /// Parameters in statsmodels order: [const (d = 0 only), ar.L1.., ma.L1.., sigma2].
    pub fn statsmodels_params(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.mean.into_iter().collect();
        v.extend(&self.ar);
        v.extend(&self.ma);
        v.push(self.sigma2_e);
        v
    }

    /// Conditional one-step residuals e_k of eq. (2.30) on `y` (NaN = missing), for display:
    /// w = (1 - L)^d y - mu, e_k = w_k - sum phi_j w_{k-j} - sum theta_i e_{k-i}, with
    /// innovations before the start or across a gap taken as 0. NaN where w_k or a needed lag
    /// w_{k-j} is missing. (The exact likelihood uses the Kalman filter instead.)
    pub fn residuals(&self, y: &[f64]) -> Vec<f64> {
        let mu = self.mean.unwrap_or(0.0);
        let w: Vec<f64> = if self.d == 0 {
            y.iter().map(|v| v - mu).collect()
        } else {
            std::iter::once(f64::NAN).chain(y.windows(2).map(|p| p[1] - p[0])).collect()
        };
        let mut e = vec![f64::NAN; w.len()];
        for k in 0..w.len() {
            if !w[k].is_finite() || k < self.ar.len() {
                continue;
            }
            let mut v = w[k];
            let mut ok = true;
            for (j, phi) in self.ar.iter().enumerate() {
                let lag = w[k - j - 1];
                ok &= lag.is_finite();
                v -= phi * lag;
            }
            for (i, th) in self.ma.iter().enumerate() {
                if let Some(&ek) = k.checked_sub(i + 1).and_then(|l| e.get(l))
                    && ek.is_finite()
                {
                    v -= th * ek;
                }
            }
            if ok {
                e[k] = v;
            }
        }
        e
    }
}

/// Exact log-likelihood of `y` (NaN = missing) at the given parameters (as statsmodels
/// `ARIMA(...).loglike(params)`); `None` if the parameters are not stationary/invertible.
pub fn loglike(y: &[f64], d: usize, mean: f64, ar: &[f64], ma: &[f64], sigma2: f64) -> Option<f64> {
    loglike_statsmodels(y, ar, ma, d, mean, sigma2)
}

fn diff(y: &[f64], d: usize) -> Vec<f64> {
    if d == 0 { y.to_vec() } else { y.windows(2).map(|w| w[1] - w[0]).collect() }
}

/// Hannan-Rissanen starting values on the (differenced, demeaned) series w with NaN gaps: long AR by
/// OLS, then regression of w_t on its lags and lagged long-AR residuals. Rows with any NaN are
/// dropped. Falls back to zeros when a regression is singular.
fn hannan_rissanen(w: &[f64], p: usize, q: usize) -> (Vec<f64>, Vec<f64>) {
    let zeros = (vec![0.0; p], vec![0.0; q]);
    let ols = |rows: &[usize], cols: &dyn Fn(usize, usize) -> f64, k: usize, target: &dyn Fn(usize) -> f64| {
        if rows.len() <= 2 * k + 2 {
            return None;
        }
        let a = Mat::from_fn(rows.len(), k, |r, c| cols(rows[r], c));
        let b = Mat::from_fn(rows.len(), 1, |r, _| target(rows[r]));
        lstsq(a.as_ref(), b.as_ref()).map(|x| (0..k).map(|i| x[(i, 0)]).collect::<Vec<f64>>())
    };
    let mut resid = vec![f64::NAN; w.len()];
    if q > 0 {
        let m = (p + q + 5).max(10);
        let rows: Vec<usize> = (m..w.len()).filter(|&t| (t - m..=t).all(|i| w[i].is_finite())).collect();
        let Some(beta) = ols(&rows, &|t, c| w[t - c - 1], m, &|t| w[t]) else {
            return zeros;
        };
        for &t in &rows {
            resid[t] = w[t] - (0..m).map(|c| beta[c] * w[t - c - 1]).sum::<f64>();
        }
    }
    if p + q == 0 {
        return zeros;
    }
    let lag = p.max(q);
    let rows: Vec<usize> =
        (lag..w.len()).filter(|&t| w[t].is_finite() && (1..=p).all(|j| w[t - j].is_finite()) && (1..=q).all(|j| resid[t - j].is_finite())).collect();
    let cols = |t: usize, c: usize| {
        if c < p { w[t - c - 1] } else { resid[t - (c - p) - 1] }
    };
    match ols(&rows, &cols, p + q, &|t| w[t]) {
        Some(b) => (b[..p].to_vec(), b[p..].to_vec()),
        None => zeros,
    }
}

/// Shrink coefficients towards 0 until they are strictly stationary (AR) / invertible (MA, sign
/// flipped), then map to the unconstrained space.
fn start_unconstrained(coef: &[f64], ma: bool) -> Vec<f64> {
    let sign = if ma { -1.0 } else { 1.0 };
    let mut c: Vec<f64> = coef.iter().map(|v| sign * v).collect();
    for _ in 0..100 {
        if let Some(u) = unconstrain_stationary(&c)
            && u.iter().all(|v| v.abs() < 30.0)
        {
            return u;
        }
        c.iter_mut().for_each(|v| *v *= 0.9);
    }
    vec![0.0; coef.len()]
}

/// The minimised objective: minus the concentrated log-likelihood per observation, as a function of
/// the unconstrained parameters x = [(mu - mean_w) / sd (d = 0 only), AR partial autocorrelations
/// u (p), MA ones (q)] (the transform of [`constrain_stationary`]).
struct Objective<'a> {
    y: &'a [f64],
    d: usize,
    p: usize,
    nm: usize,
    mean_w: f64,
    sd: f64,
    scale: f64,
}

impl Objective<'_> {
    /// The objective and its exact gradient (NaN when the filter fails): the score of
    /// [`filter_grad`] in the natural parameters (mu, phi, theta), times the Jacobian of the
    /// transform (d mu / d x_0 = sd; [`constrain_stationary_jacobian`] for AR and MA, the MA sign
    /// flipped).
    fn eval_grad(&self, x: &[f64]) -> (f64, Vec<f64>) {
        let (d, nm, p) = (self.d, self.nm, self.p);
        let fail = (f64::NAN, vec![f64::NAN; x.len()]);
        let mu = if d == 0 { x[0] * self.sd + self.mean_w } else { 0.0 };
        let (ar, jar) = constrain_stationary_jacobian(&x[nm..nm + p]);
        let (ma, jma) = constrain_stationary_jacobian(&x[nm + p..]);
        let ma: Vec<f64> = ma.iter().map(|&v| -v).collect();
        let Some(fg) = filter_grad(self.y, &ar, &ma, d, mu).filter(|s| s.sums.n > 0) else {
            return fail;
        };
        let f = -fg.sums.concentrated().0 / self.scale;
        let g = fg.concentrated_grad();
        let q = x.len() - nm - p;
        let mut gx = vec![0.0; x.len()];
        if nm == 1 {
            gx[0] = -g[0] * self.sd / self.scale;
        }
        for k in 0..p {
            gx[nm + k] = -(0..p).map(|j| g[nm + j] * jar[j][k]).sum::<f64>() / self.scale;
        }
        for k in 0..q {
            gx[nm + p + k] = (0..q).map(|j| g[nm + p + j] * jma[j][k]).sum::<f64>() / self.scale;
        }
        (f, gx)
    }
}

/// Fit ARIMA(p, d, q) (d in {0, 1}, p + max(q+1-p,0) + d <= 5, i.e. p, q <= 3 supported) by exact ML.
///
/// Errors: d > 1 or orders too large (`InvalidInput`), infinite values (`NonFinite`), fewer than
/// 10 + 2 (p + q) observed samples, a constant series (`Singular`), or no convergence.
pub fn fit_arima(y: &[f64], p: usize, d: usize, q: usize) -> Result<Arima, EstimateError> {
    if d > 1 || p.max(q + 1) + d > 5 {
        return Err(EstimateError::InvalidInput {
            model: MODEL,
            what: "order",
            detail: format!("({p},{d},{q}) unsupported: d <= 1 and max(p, q + 1) + d <= 5"),
        });
    }
    if let Some(index) = y.iter().position(|v| v.is_infinite()) {
        return Err(EstimateError::NonFinite { model: MODEL, index });
    }
    let n_missing = y.iter().filter(|v| v.is_nan()).count();
    let w = diff(y, d);
    let fin: Vec<f64> = w.iter().copied().filter(|v| v.is_finite()).collect();
    let needed = 10 + 2 * (p + q);
    if fin.len() < needed {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed, got: fin.len() });
    }
    let mean_w = fin.iter().sum::<f64>() / fin.len() as f64;
    let var_w = fin.iter().map(|v| (v - mean_w).powi(2)).sum::<f64>() / fin.len() as f64;
    if !(var_w > 0.0) {
        return Err(EstimateError::Singular { model: MODEL, detail: "series (or its difference) is constant".into() });
    }
    let sd = var_w.sqrt();
    let wc: Vec<f64> = w.iter().map(|v| v - if d == 0 { mean_w } else { 0.0 }).collect();
    let (ar0, ma0) = hannan_rissanen(&wc, p, q);
    let nm = usize::from(d == 0);
    let mut x0 = vec![0.0; nm];
    x0.extend(start_unconstrained(&ar0, false));
    x0.extend(start_unconstrained(&ma0, true));
    let decode = |x: &[f64]| {
        let mu = if d == 0 { mean_w + sd * x[0] } else { 0.0 };
        let ar = constrain_stationary(&x[nm..nm + p]);
        let ma: Vec<f64> = constrain_stationary(&x[nm + p..]).iter().map(|v| -v).collect();
        (mu, ar, ma)
    };
    let obj = Objective { y, d, p, nm, mean_w, sd, scale: fin.len() as f64 };
    let max_iter = 500;
    // Exact gradients (the filter's derivative recursion) instead of central differences: one
    // value-and-gradient pass costs a few value passes, central differences cost 2 k.
    let res = bfgs_grad(|x| obj.eval_grad(x), &x0, 1e-9, max_iter);
    if !res.converged || !res.f.is_finite() {
        return Err(EstimateError::NoConvergence {
            model: MODEL,
            iterations: res.iterations,
            detail: format!("ARIMA({p},{d},{q}) objective {}", res.f),
        });
    }
    let (mu, ar, ma) = decode(&res.x);
    let sums = filter(y, &ar, &ma, d, mu).ok_or_else(|| EstimateError::NoConvergence {
        model: MODEL,
        iterations: res.iterations,
        detail: "filter failed at the optimum".into(),
    })?;
    let sigma2 = sums.concentrated().1;
    // The reported log-likelihood (and AIC/BIC) is statsmodels' at these parameters (issue 13); the
    // concentrated objective above differs from it only by the diffuse-level terms of `loglike_statsmodels`.
    let ll = loglike_statsmodels(y, &ar, &ma, d, mu, sigma2).ok_or_else(|| EstimateError::NoConvergence {
        model: MODEL,
        iterations: res.iterations,
        detail: "statsmodels-form likelihood not finite at the optimum".into(),
    })?;
    let k = (p + q + 1 + nm) as f64;
    Ok(Arima {
        p,
        d,
        q,
        mean: (d == 0).then_some(mu),
        ar,
        ma,
        sigma2_e: sigma2,
        loglike: ll,
        aic: -2.0 * ll + 2.0 * k,
        bic: -2.0 * ll + k * (sums.n as f64).ln(),
        n_obs: sums.n,
        n_missing,
    })
}

/// Information criterion used for order selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Criterion {
    /// Akaike: -2 ll + 2 k.
    Aic,
    /// Bayesian (Schwarz): -2 ll + k ln n. Default: hourly records are long (n ~ 4e4), where AIC keeps
    /// adding terms for negligible gains.
    Bic,
}

/// Level of the unit-root test of [`choose_d`]: d = 0 when the ADF test rejects a unit root at 5 %.
pub const UNIT_ROOT_LEVEL: f64 = 0.05;

/// Choose d in {0, 1} by the augmented Dickey-Fuller test ([`crate::models::unitroot::adf_test`], with
/// constant, AIC lag choice, gap-free runs pooled): d = 0 when its p-value is below [`UNIT_ROOT_LEVEL`],
/// else d = 1 (issue 13: the earlier rule "lag-1 coefficient above 0.98" always chose d = 1 for hourly
/// pressure, whose simulation then wandered off: 30-day changes with s.d. 41 hPa against the record's 10).
/// Hourly sea-level pressure rejects a unit root (Newark 2013: statistic -4.31, p 4.2e-4; Jokioinen
/// 2013-2017: -14.2, p 1.7e-26): d = 0.
///
/// When the test cannot be computed (fewer than 10 observed samples, or collinear regressors, e.g. a
/// series that is a deterministic function of time), d = 1 (the conservative choice: no claim of
/// stationarity) and the test is `None`; infinite values are an error.
pub fn choose_d(y: &[f64]) -> Result<(usize, Option<crate::models::unitroot::AdfTest>), EstimateError> {
    match crate::models::unitroot::adf_test(y, None) {
        Ok(t) => Ok((usize::from(!(t.p_value < UNIT_ROOT_LEVEL)), Some(t))),
        Err(e @ EstimateError::NonFinite { .. }) => Err(e),
        Err(_) => Ok((1, None)),
    }
}

/// One candidate of the order-selection grid.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// AR order.
    pub p: usize,
    /// MA order.
    pub q: usize,
    /// Criterion value, or `None` when the fit failed (reason in `error`).
    pub value: Option<f64>,
    /// Why the candidate could not be fitted.
    pub error: Option<String>,
}

/// Result of [`select_arima`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArimaSelection {
    /// Best model.
    pub best: Arima,
    /// Criterion used.
    pub criterion: Criterion,
    /// The unit-root test that chose d ([`choose_d`]; `None` when d was given, or when the test could
    /// not be computed and d = 1 was taken).
    pub unit_root: Option<crate::models::unitroot::AdfTest>,
    /// All candidates tried.
    pub candidates: Vec<Candidate>,
}

/// Grid search over p <= max_p, q <= max_q (each <= 3) at the d given or chosen by [`choose_d`]
/// (the ADF test at [`UNIT_ROOT_LEVEL`]); the best candidate minimises `criterion` (first on ties, grid
/// order p-major). Fails only if no candidate could be fitted.
pub fn select_arima(y: &[f64], max_p: usize, max_q: usize, d: Option<usize>, criterion: Criterion) -> Result<ArimaSelection, EstimateError> {
    let (d, unit_root) = match d {
        Some(d) => (d, None),
        None => choose_d(y)?,
    };
    let mut best: Option<Arima> = None;
    let mut candidates = Vec::new();
    let mut last_err = None;
    for p in 0..=max_p.min(3) {
        for q in 0..=max_q.min(3) {
            match fit_arima(y, p, d, q) {
                Ok(m) => {
                    let v = match criterion {
                        Criterion::Aic => m.aic,
                        Criterion::Bic => m.bic,
                    };
                    candidates.push(Candidate { p, q, value: Some(v), error: None });
                    let better = best.as_ref().is_none_or(|b| {
                        v < match criterion {
                            Criterion::Aic => b.aic,
                            Criterion::Bic => b.bic,
                        }
                    });
                    if better {
                        best = Some(m);
                    }
                }
                Err(e) => {
                    candidates.push(Candidate { p, q, value: None, error: Some(e.to_string()) });
                    last_err = Some(e);
                }
            }
        }
    }
    match best {
        Some(best) => Ok(ArimaSelection { best, criterion, unit_root, candidates }),
        None => Err(last_err.unwrap_or(EstimateError::TooFewSamples { model: MODEL, needed: 1, got: 0 })),
    }
}

/// Simulate `n` samples of the ARIMA. d = 0: starts at the mean after a discarded burn-in of 1000
/// steps; d = 1: the differences are simulated the same way and cumulated from `y0`.
pub fn simulate_arima<R: rand::Rng + ?Sized>(model: &Arima, n: usize, y0: f64, rng: &mut R) -> Vec<f64> {
    use rand_distr::{Distribution, StandardNormal};
    let burn = 1000;
    let sd = model.sigma2_e.max(0.0).sqrt();
    let c = model.intercept();
    let (p, q) = (model.ar.len(), model.ma.len());
    let mu = model.mean.unwrap_or(0.0);
    let mut w: Vec<f64> = Vec::with_capacity(n + burn);
    let mut e: Vec<f64> = Vec::with_capacity(n + burn);
    for t in 0..n + burn {
        let et = sd * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, rng);
        let mut v = c + et;
        for j in 1..=p {
            v += model.ar[j - 1] * if t >= j { w[t - j] } else { mu };
        }
        for i in 1..=q {
            if t >= i {
                v += model.ma[i - 1] * e[t - i];
            }
        }
        w.push(v);
        e.push(et);
    }
    let w = w.split_off(burn);
    if model.d == 0 {
        return w;
    }
    let mut y = Vec::with_capacity(n);
    let mut level = y0;
    for (k, dw) in w.into_iter().enumerate() {
        if k > 0 {
            level += dw;
        }
        y.push(level);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    fn model(mean: Option<f64>, d: usize, ar: Vec<f64>, ma: Vec<f64>, s2: f64) -> Arima {
        Arima { p: ar.len(), d, q: ma.len(), mean, ar, ma, sigma2_e: s2, loglike: 0.0, aic: 0.0, bic: 0.0, n_obs: 0, n_missing: 0 }
    }

    #[test]
    fn transform_round_trip() {
        for u in [vec![0.3], vec![-1.0, 2.0], vec![0.5, -0.2, 3.0]] {
            let phi = constrain_stationary(&u);
            let back = unconstrain_stationary(&phi).unwrap();
            for (a, b) in u.iter().zip(&back) {
                assert!((a - b).abs() < 1e-10);
            }
        }
        assert!(unconstrain_stationary(&[1.2]).is_none());
        assert!(unconstrain_stationary(&[0.5, 0.6]).is_none()); // phi1 + phi2 > 1
    }

    #[test]
    fn ar1_exact_likelihood_closed_form() {
        let y = [0.3, -0.2, 0.5, 1.1, f64::NAN, 0.7, 0.1];
        let (mu, phi, s2) = (0.2, 0.6, 0.8);
        let ll = loglike(&y, 0, mu, &[phi], &[], s2).unwrap();
        // Closed form with the gap: y[5] | y[3] has mean mu + phi^2 (y3 - mu), var s2 (1 + phi^2).
        let n = |x: f64, m: f64, v: f64| -0.5 * (2.0 * std::f64::consts::PI * v).ln() - 0.5 * (x - m).powi(2) / v;
        let mut want = n(y[0], mu, s2 / (1.0 - phi * phi));
        for t in [1, 2, 3, 6] {
            want += n(y[t], mu + phi * (y[t - 1] - mu), s2);
        }
        want += n(y[5], mu + phi * phi * (y[3] - mu), s2 * (1.0 + phi * phi));
        assert!((ll - want).abs() < 1e-12, "{ll} {want}");
    }

    #[test]
    fn recovers_known_parameters() {
        // Tolerance 4 standard errors; at n = 5000, se(phi), se(theta) < 0.03 for these models.
        let cases = [
            model(Some(1013.0), 0, vec![0.7], vec![0.3], 0.5),
            model(None, 1, vec![0.5, -0.2], vec![], 1.0),
            model(None, 1, vec![0.6], vec![-0.3], 0.2),
        ];
        for truth in &cases {
            for seed in [1u64, 2] {
                let mut rng = StdRng::seed_from_u64(seed);
                let mut y = simulate_arima(truth, 5000, 1000.0, &mut rng);
                for v in y.iter_mut().skip(700).take(30) {
                    *v = f64::NAN;
                }
                let fit = fit_arima(&y, truth.p, truth.d, truth.q).unwrap();
                for (a, b) in fit.ar.iter().zip(&truth.ar).chain(fit.ma.iter().zip(&truth.ma)) {
                    assert!((a - b).abs() < 0.12, "{fit:?}");
                }
                assert!((fit.sigma2_e / truth.sigma2_e - 1.0).abs() < 4.0 * (2.0f64 / 5000.0).sqrt());
                assert_eq!(fit.n_missing, 30);
                if let (Some(m), Some(t)) = (fit.mean, truth.mean) {
                    assert!((m - t).abs() < 0.2, "{fit:?}");
                }
            }
        }
    }

    #[test]
    fn selection_and_d_rule() {
        let truth = model(None, 1, vec![0.6], vec![], 0.2);
        let mut rng = StdRng::seed_from_u64(7);
        let y = simulate_arima(&truth, 3000, 1000.0, &mut rng);
        let sel = select_arima(&y, 2, 2, None, Criterion::Bic).unwrap();
        assert_eq!(sel.best.d, 1);
        assert_eq!((sel.best.p, sel.best.q), (1, 0), "{:?}", sel.candidates);
        assert_eq!(sel.candidates.len(), 9);
        assert!(fit_arima(&y, 1, 2, 0).is_err());
        assert!(matches!(fit_arima(&[1.0; 50], 1, 0, 0), Err(EstimateError::Singular { .. })));
    }
}
