//! Gaussian AR(1) model, thesis eq. (A.2) with p = 1, eq. (A.7) / (2.24) for its variance.
//!
//! Used by the topography model (eq. 2.22), the residuals of temperature and humidity (eq. 2.29) and of
//! traffic density (eq. 2.38).
//!
//! Two estimators are provided, each matching a statsmodels reference exactly (to rounding):
//! - [`fit_ols`]: `statsmodels.tsa.ar_model.AutoReg(x, lags=1, trend='c').fit()`;
//! - [`fit_yule_walker`]: `statsmodels.regression.linear_model.yule_walker(x, order=1, method='mle')`.

use crate::models::EstimateError;
use rand_distr::{Distribution, StandardNormal};

const MODEL: &str = "ar1";

/// AR(1) fit: x_k = c + phi x_{k-1} + e_k, e_k ~ N(0, sigma2_e) (thesis eq. A.2, p = 1).
///
/// Units: `c` and the mean are in the unit of the series, `sigma2_e` in that unit squared; `phi` is
/// dimensionless and tied to the sampling step of the series (resampling to a step m times longer
/// gives phi^m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ar1 {
    /// Intercept c (not the mean: mean = c / (1 - phi)).
    pub c: f64,
    /// Autoregressive coefficient phi (|phi| < 1 for a stationary process).
    pub phi: f64,
    /// Innovation variance sigma_e^2.
    pub sigma2_e: f64,
    /// Number of observations x_k used by the fit (all samples of all segments, including the first
    /// sample of each segment that only serves as a lag).
    pub n: usize,
}

impl Ar1 {
    /// Unconditional mean c / (1 - phi) (thesis eq. A.6).
    pub fn mean(&self) -> f64 {
        self.c / (1.0 - self.phi)
    }

    /// Stationary variance sigma_e^2 / (1 - phi^2) (thesis eq. 2.24 / A.7).
    /// Infinite or negative for |phi| >= 1, which the estimators here never return.
    pub fn variance(&self) -> f64 {
        self.sigma2_e / (1.0 - self.phi * self.phi)
    }
}

fn check_finite(x: &[f64]) -> Result<(), EstimateError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(EstimateError::NonFinite { model: MODEL, index }),
        None => Ok(()),
    }
}

fn check_stationary(phi: f64) -> Result<(), EstimateError> {
    if phi.abs() < 1.0 { Ok(()) } else { Err(EstimateError::NotStationary { model: MODEL, detail: format!("phi = {phi} (|phi| >= 1)") }) }
}

/// OLS with intercept, exactly as statsmodels `AutoReg(x, lags=1, trend='c').fit()`.
///
/// Regresses x_k on (1, x_{k-1}) for k = 1..len-1, i.e. m = len - 1 equations (statsmodels `nobs`).
/// `c` is statsmodels `params[0]` (`const`), `phi` is `params[1]` (`y.L1`), and
/// `sigma2_e = ssr / m` = statsmodels `sigma2` (the ML-style scale, no degrees-of-freedom correction;
/// with `m = len - 1` this is the "ssr/(n-1)" of the design notes, n = len). `n` is set to `len`.
///
/// Errors: fewer than 3 samples, a non-finite sample, a constant series (singular), |phi| >= 1.
pub fn fit_ols(x: &[f64]) -> Result<Ar1, EstimateError> {
    fit_ols_segments(&[x])
}

/// OLS fit on several segments pooled: each segment contributes the pairs (x_{k-1}, x_k) inside it and
/// no pair spans two segments, so a gap in the record is never treated as a one-step difference.
/// Equivalent to OLS on the stacked design matrix; `sigma2_e = ssr / m` with m the total number of
/// pairs, `n` the total number of samples. One segment gives exactly [`fit_ols`].
///
/// Segments shorter than 2 samples contribute nothing (they are allowed and ignored). A non-finite
/// value is an error whose `index` counts samples over the concatenated segments.
pub fn fit_ols_segments(segments: &[&[f64]]) -> Result<Ar1, EstimateError> {
    let mut offset = 0;
    for s in segments {
        check_finite(s).map_err(|e| match e {
            EstimateError::NonFinite { model, index } => EstimateError::NonFinite { model, index: index + offset },
            other => other,
        })?;
        offset += s.len();
    }
    let n: usize = segments.iter().map(|s| s.len()).sum();
    let m: usize = segments.iter().map(|s| s.len().saturating_sub(1)).sum();
    if m < 2 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 3, got: n });
    }
    let mf = m as f64;
    // Two-pass centred sums for accuracy.
    let (mut sx, mut sy) = (0.0, 0.0);
    for s in segments.iter().filter(|s| s.len() >= 2) {
        for w in s.windows(2) {
            sx += w[0];
            sy += w[1];
        }
    }
    let (xbar, ybar) = (sx / mf, sy / mf);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for s in segments.iter().filter(|s| s.len() >= 2) {
        for w in s.windows(2) {
            let dx = w[0] - xbar;
            sxx += dx * dx;
            sxy += dx * (w[1] - ybar);
        }
    }
    if !(sxx > 0.0) || sxx <= 1e-300 * mf {
        return Err(EstimateError::Singular { model: MODEL, detail: "lagged values have zero variance".into() });
    }
    let phi = sxy / sxx;
    let c = ybar - phi * xbar;
    let mut ssr = 0.0;
    for s in segments.iter().filter(|s| s.len() >= 2) {
        for w in s.windows(2) {
            let r = w[1] - c - phi * w[0];
            ssr += r * r;
        }
    }
    check_stationary(phi)?;
    Ok(Ar1 { c, phi, sigma2_e: ssr / mf, n })
}

/// Yule-Walker fit, as statsmodels `yule_walker(x, order=1, method='mle')` (demeaned, autocovariances
/// with denominator len): phi = r1 / r0, sigma2_e = r0 - phi r1 (statsmodels returns sigma =
/// sqrt(sigma2_e)), and c = mean(x) (1 - phi) so that [`Ar1::mean`] is the sample mean. `n` = len.
///
/// Errors: fewer than 3 samples, a non-finite sample, a constant series, |phi| >= 1 (cannot happen
/// for the biased autocovariance estimate except for degenerate data).
pub fn fit_yule_walker(x: &[f64]) -> Result<Ar1, EstimateError> {
    check_finite(x)?;
    let n = x.len();
    if n < 3 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 3, got: n });
    }
    let nf = n as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let r0 = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / nf;
    let r1 = x.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum::<f64>() / nf;
    if !(r0 > 0.0) {
        return Err(EstimateError::Singular { model: MODEL, detail: "series has zero variance".into() });
    }
    let phi = r1 / r0;
    check_stationary(phi)?;
    Ok(Ar1 { c: mean * (1.0 - phi), phi, sigma2_e: r0 - phi * r1, n })
}

/// Simulate `n` values x_0..x_{n-1} of the AR(1) with x_0 = `x0` (pass [`Ar1::mean`] for a start at the
/// mean; the transient then decays like phi^k). Innovations are drawn from N(0, sigma2_e).
/// Returns an empty vector for n = 0.
pub fn simulate<R: rand::Rng + ?Sized>(model: &Ar1, n: usize, x0: f64, rng: &mut R) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    if n == 0 {
        return out;
    }
    let sd = model.sigma2_e.max(0.0).sqrt();
    let mut x = x0;
    out.push(x);
    for _ in 1..n {
        let e: f64 = StandardNormal.sample(rng);
        x = model.c + model.phi * x + sd * e;
        out.push(x);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn recovers_known_parameters() {
        // Tolerance: 4 standard errors. se(phi) ~ sqrt((1-phi^2)/m), se(sigma2) ~ sigma2 sqrt(2/m),
        // se(mean) ~ sqrt(sigma2/(1-phi)^2 / m).
        let truth = Ar1 { c: 1.5, phi: 0.8, sigma2_e: 0.25, n: 0 };
        for seed in [1u64, 2, 3, 4, 5] {
            let mut rng = StdRng::seed_from_u64(seed);
            let x = simulate(&truth, 20_000, truth.mean(), &mut rng);
            let m = (x.len() - 1) as f64;
            for fit in [fit_ols(&x).unwrap(), fit_yule_walker(&x).unwrap()] {
                assert!((fit.phi - truth.phi).abs() < 4.0 * ((1.0 - 0.64) / m).sqrt(), "{fit:?}");
                assert!((fit.sigma2_e - 0.25).abs() < 4.0 * 0.25 * (2.0 / m).sqrt(), "{fit:?}");
                let se_mean = (0.25 / 0.04 / m).sqrt();
                assert!((fit.mean() - truth.mean()).abs() < 4.0 * se_mean, "{fit:?}");
                assert_eq!(fit.n, x.len());
            }
        }
    }

    #[test]
    fn segments_equal_single_when_one_segment_and_ignore_gaps() {
        let truth = Ar1 { c: 0.0, phi: 0.5, sigma2_e: 1.0, n: 0 };
        let mut rng = StdRng::seed_from_u64(9);
        let x = simulate(&truth, 500, 0.0, &mut rng);
        assert_eq!(fit_ols(&x).unwrap(), fit_ols_segments(&[&x]).unwrap());
        // A huge jump between two segments must not change the fit compared with separate sums.
        let shifted: Vec<f64> = x.iter().map(|v| v + 1000.0).collect();
        let a = fit_ols_segments(&[&x, &x]).unwrap();
        let b = fit_ols_segments(&[&x[..], &[], &[3.0], &x[..]]).unwrap();
        assert!((a.phi - b.phi).abs() < 1e-14);
        let pooled = fit_ols_segments(&[&x, &shifted]).unwrap();
        assert!(pooled.phi > 0.99); // different means: pooled with one intercept, as documented
        let joined: Vec<f64> = x.iter().chain(x.iter()).copied().collect();
        assert_ne!(fit_ols(&joined).unwrap().phi, a.phi);
    }

    #[test]
    fn input_errors() {
        assert!(matches!(fit_ols(&[1.0, 2.0]), Err(EstimateError::TooFewSamples { .. })));
        assert!(matches!(fit_ols(&[1.0, f64::NAN, 2.0, 3.0]), Err(EstimateError::NonFinite { index: 1, .. })));
        assert!(matches!(fit_ols_segments(&[&[1.0, 2.0, 1.5], &[1.0, f64::INFINITY]]), Err(EstimateError::NonFinite { index: 4, .. })));
        assert!(matches!(fit_ols(&[2.0; 10]), Err(EstimateError::Singular { .. })));
        assert!(matches!(fit_yule_walker(&[2.0; 10]), Err(EstimateError::Singular { .. })));
        let explosive: Vec<f64> = (0..20).map(|k| 1.5f64.powi(k)).collect();
        assert!(matches!(fit_ols(&explosive), Err(EstimateError::NotStationary { .. })));
    }

    #[test]
    fn mean_and_variance() {
        let m = Ar1 { c: 2.0, phi: 0.5, sigma2_e: 3.0, n: 1 };
        assert_eq!(m.mean(), 4.0);
        assert_eq!(m.variance(), 4.0);
    }
}
