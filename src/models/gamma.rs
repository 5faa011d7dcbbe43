//! Gamma distribution of the wet-hour precipitation amount, thesis eq. (2.34) and (B.5):
//! f(x; alpha, beta) = beta^alpha / Gamma(alpha) x^(alpha-1) exp(-beta x), shape alpha, rate beta.

use crate::models::EstimateError;
use crate::models::special::{digamma, ln_gamma, trigamma};
use rand_distr::Distribution;

const MODEL: &str = "gamma";

/// Fitted Gamma distribution Ga(alpha, beta) (thesis eq. B.5). For precipitation amounts in mm/h the
/// rate is in h/mm (1 / the amount unit); the mean is shape / rate.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GammaFit {
    /// Shape alpha (dimensionless), `scipy.stats.gamma.fit(x, floc=0)[0]`.
    pub shape: f64,
    /// Rate beta, 1 / unit of x (`1 / scale` of scipy).
    pub rate: f64,
    /// Number of samples used.
    pub n: usize,
}

impl GammaFit {
    /// Mean alpha / beta.
    pub fn mean(&self) -> f64 {
        self.shape / self.rate
    }
    /// Variance alpha / beta^2.
    pub fn variance(&self) -> f64 {
        self.shape / (self.rate * self.rate)
    }
    /// Log-likelihood of `x` under this distribution (sum of ln f(x_i), eq. B.5).
    pub fn loglike(&self, x: &[f64]) -> f64 {
        let (a, b) = (self.shape, self.rate);
        x.iter().map(|&v| a * b.ln() - ln_gamma(a) + (a - 1.0) * v.ln() - b * v).sum()
    }
}

/// Maximum-likelihood Gamma fit with location fixed at 0, as `scipy.stats.gamma.fit(x, floc=0)`.
///
/// Solves ln(alpha) - psi(alpha) = s, s = ln(mean x) - mean(ln x) > 0, by safeguarded Newton
/// iterations (bracketed; Newton in alpha with bisection fallback) to machine precision, started from
/// Thom's approximation (3 - s + sqrt((s-3)^2 + 24 s)) / (12 s); then rate = alpha / mean(x).
///
/// Errors: fewer than 2 samples, a non-finite or non-positive sample (`InvalidInput`), all samples
/// equal (s = 0: the shape is unbounded, `Singular`).
pub fn fit_gamma(x: &[f64]) -> Result<GammaFit, EstimateError> {
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::NonFinite { model: MODEL, index });
    }
    if let Some(i) = x.iter().position(|&v| v <= 0.0) {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "x", detail: format!("sample {i} is {} but Gamma amounts must be > 0", x[i]) });
    }
    let n = x.len();
    if n < 2 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 2, got: n });
    }
    let nf = n as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let mean_ln = x.iter().map(|v| v.ln()).sum::<f64>() / nf;
    let s = mean.ln() - mean_ln;
    if !(s > 0.0) {
        return Err(EstimateError::Singular { model: MODEL, detail: "all samples equal: the shape is unbounded".into() });
    }
    let shape = solve_shape(s)?;
    Ok(GammaFit { shape, rate: shape / mean, n })
}

/// Solve ln(a) - psi(a) = s for a > 0 (the function is strictly decreasing from +inf to 0).
fn solve_shape(s: f64) -> Result<f64, EstimateError> {
    let f = |a: f64| a.ln() - digamma(a) - s;
    let mut a = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    // Bracket [lo, hi] with f(lo) > 0 > f(hi).
    let (mut lo, mut hi) = (a, a);
    while f(lo) <= 0.0 {
        lo *= 0.5;
        if lo < 1e-300 {
            break;
        }
    }
    while f(hi) >= 0.0 {
        hi *= 2.0;
        if hi > 1e300 {
            break;
        }
    }
    for it in 0..200 {
        let fa = f(a);
        if fa == 0.0 {
            return Ok(a);
        }
        if fa > 0.0 {
            lo = a;
        } else {
            hi = a;
        }
        let d = 1.0 / a - trigamma(a);
        let mut next = a - fa / d;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - a).abs() <= 4.0 * f64::EPSILON * a || (hi - lo) <= 4.0 * f64::EPSILON * a {
            return Ok(next);
        }
        a = next;
        if it == 199 {
            break;
        }
    }
    Err(EstimateError::NoConvergence { model: MODEL, iterations: 200, detail: format!("shape equation ln a - psi(a) = {s}, last a = {a}") })
}

/// Draw `n` samples from Ga(shape, rate). Returns an error for non-positive or non-finite parameters.
pub fn simulate_gamma<R: rand::Rng + ?Sized>(model: &GammaFit, n: usize, rng: &mut R) -> Result<Vec<f64>, EstimateError> {
    let dist = rand_distr::Gamma::new(model.shape, 1.0 / model.rate).map_err(|e| EstimateError::InvalidInput {
        model: MODEL,
        what: "model",
        detail: format!("shape {} rate {}: {e}", model.shape, model.rate),
    })?;
    Ok((0..n).map(|_| dist.sample(rng)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn recovers_known_parameters() {
        // Tolerance 4 standard errors: for n samples, var(alpha_hat) ~ alpha / (n (alpha psi'(alpha) - 1)).
        for (shape, rate) in [(0.6, 2.0), (2.5, 0.7), (30.0, 10.0)] {
            for seed in [11u64, 12, 13] {
                let truth = GammaFit { shape, rate, n: 0 };
                let mut rng = StdRng::seed_from_u64(seed);
                let x = simulate_gamma(&truth, 20_000, &mut rng).unwrap();
                let fit = fit_gamma(&x).unwrap();
                let nf = x.len() as f64;
                let se = (shape / (nf * (shape * trigamma(shape) - 1.0))).sqrt();
                assert!((fit.shape - shape).abs() < 4.0 * se, "{fit:?} se {se}");
                // The mean is estimated by the sample mean: se = sqrt(alpha)/beta/sqrt(n).
                let se_mean = shape.sqrt() / rate / nf.sqrt();
                assert!((fit.mean() - shape / rate).abs() < 4.0 * se_mean);
            }
        }
    }

    #[test]
    fn mle_is_stationary_point() {
        let x = [0.1, 0.2, 0.2, 0.5, 1.3, 0.1, 2.7, 0.4];
        let fit = fit_gamma(&x).unwrap();
        let l0 = fit.loglike(&x);
        for da in [-1e-4, 1e-4] {
            let other = GammaFit { shape: fit.shape + da, rate: (fit.shape + da) / fit.mean(), ..fit };
            assert!(other.loglike(&x) < l0);
        }
    }

    #[test]
    fn input_errors() {
        assert!(matches!(fit_gamma(&[1.0]), Err(EstimateError::TooFewSamples { .. })));
        assert!(matches!(fit_gamma(&[1.0, 0.0]), Err(EstimateError::InvalidInput { .. })));
        assert!(matches!(fit_gamma(&[1.0, f64::NAN]), Err(EstimateError::NonFinite { index: 1, .. })));
        assert!(matches!(fit_gamma(&[0.3, 0.3, 0.3]), Err(EstimateError::Singular { .. })));
    }
}
