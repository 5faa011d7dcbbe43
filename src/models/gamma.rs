//! Gamma distribution of the wet-hour precipitation amount, thesis eq. (2.34) and (B.5):
//! f(x; alpha, beta) = beta^alpha / Gamma(alpha) x^(alpha-1) exp(-beta x), shape alpha, rate beta.
//!
//! Left truncation (issue 13): a wet hour is one with at least the wet threshold tau (0.1 mm), so the
//! amounts the Gamma describes are those >= tau. The fit and the simulator use the same truncated law,
//! f(x) / Q(alpha, beta tau) on x >= tau (Q the regularized upper incomplete gamma function), so that a
//! simulated wet hour is never below the threshold and a refit of simulated data returns the same
//! parameters. `lower` = 0 is the plain Gamma (scipy `gamma.fit(x, floc=0)`).
//!
//! Rounded records: amounts recorded in steps of the threshold itself (Jokioinen: 0.1 mm) pile up at the
//! threshold, and the truncated maximum likelihood then lies at the boundary shape -> 0 (reported as a
//! shape of ~1e-8): the limit law, density proportional to x^-1 e^(-beta x) on x >= tau, is what is
//! sampled, and it reproduces the record's wet-amount quantiles within one recording step
//! (`tests/it/weather_simulation.rs`). A likelihood that knows the rounding (interval-censored counts)
//! would identify the shape; it is not implemented.

use crate::models::optim::bfgs;
use crate::models::special::gamma_pq;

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
    /// Left-truncation point tau of the amounts, unit of x (0: untruncated). The distribution is
    /// Ga(shape, rate) conditioned on x >= tau; for precipitation tau is the wet threshold.
    #[serde(default)]
    pub lower: f64,
}

impl GammaFit {
    /// Mean alpha / beta of the untruncated Ga(alpha, beta).
    pub fn mean(&self) -> f64 {
        self.shape / self.rate
    }
    /// Variance alpha / beta^2 of the untruncated Ga(alpha, beta).
    pub fn variance(&self) -> f64 {
        self.shape / (self.rate * self.rate)
    }
    /// Mean of the (truncated) distribution: alpha / beta Q(alpha + 1, beta tau) / Q(alpha, beta tau).
    pub fn truncated_mean(&self) -> f64 {
        if self.lower <= 0.0 {
            return self.mean();
        }
        let y = self.rate * self.lower;
        self.mean() * gamma_pq(self.shape + 1.0, y).1 / gamma_pq(self.shape, y).1
    }
    /// Log-likelihood of `x` (all >= `lower`) under this distribution: sum of ln f(x_i) (eq. B.5) minus
    /// n ln Q(alpha, beta tau) for the truncation.
    pub fn loglike(&self, x: &[f64]) -> f64 {
        let (a, b) = (self.shape, self.rate);
        let norm = if self.lower > 0.0 { gamma_pq(a, b * self.lower).1.ln() } else { 0.0 };
        x.iter().map(|&v| a * b.ln() - ln_gamma(a) + (a - 1.0) * v.ln() - b * v - norm).sum()
    }

    /// Asymptotic standard errors (shape, rate) from the observed information of `x` at these parameters:
    /// the inverse of minus the Hessian of [`GammaFit::loglike`] (central second differences, relative step
    /// 1e-4). `None` when the Hessian is not negative definite.
    pub fn observed_se(&self, x: &[f64]) -> Option<(f64, f64)> {
        let (a, b) = (self.shape, self.rate);
        let (ha, hb) = (1e-4 * a, 1e-4 * b);
        let ll = |da: f64, db: f64| GammaFit { shape: a + da, rate: b + db, ..*self }.loglike(x);
        let l0 = ll(0.0, 0.0);
        let haa = (ll(ha, 0.0) - 2.0 * l0 + ll(-ha, 0.0)) / (ha * ha);
        let hbb = (ll(0.0, hb) - 2.0 * l0 + ll(0.0, -hb)) / (hb * hb);
        let hab = (ll(ha, hb) - ll(ha, -hb) - ll(-ha, hb) + ll(-ha, -hb)) / (4.0 * ha * hb);
        let det = haa * hbb - hab * hab;
        (haa < 0.0 && det > 0.0).then(|| ((-hbb / det).sqrt(), (-haa / det).sqrt()))
    }

    /// A sampler of this distribution (checks the parameters once).
    pub fn sampler(&self) -> Result<GammaSampler, EstimateError> {
        let bad = |e: String| EstimateError::InvalidInput {
            model: MODEL,
            what: "model",
            detail: format!("shape {} rate {} lower {}: {e}", self.shape, self.rate, self.lower),
        };
        if !(self.lower >= 0.0 && self.lower.is_finite()) {
            return Err(bad("lower must be finite and >= 0".into()));
        }
        let dist = rand_distr::Gamma::new(self.shape, 1.0 / self.rate).map_err(|e| bad(e.to_string()))?;
        let y0 = self.rate * self.lower;
        let q0 = if self.lower > 0.0 { gamma_pq(self.shape, y0).1 } else { 1.0 };
        if !(q0 > 0.0) {
            return Err(bad(format!("Q(shape, rate lower) = {q0}: no mass above the truncation point")));
        }
        Ok(GammaSampler { dist, shape: self.shape, rate: self.rate, y0, q0, truncated: self.lower > 0.0 })
    }
}

/// Draws from a [`GammaFit`]: untruncated by `rand_distr::Gamma`; truncated at tau by inversion of the
/// survival function, x = Q^-1(alpha, v) / beta with v uniform on (0, Q(alpha, beta tau)] (one uniform per
/// draw, exact, whatever the truncated mass).
#[derive(Clone, Debug)]
pub struct GammaSampler {
    dist: rand_distr::Gamma<f64>,
    shape: f64,
    rate: f64,
    y0: f64,
    q0: f64,
    truncated: bool,
}

impl GammaSampler {
    /// One draw.
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if !self.truncated {
            return self.dist.sample(rng);
        }
        // u in (0, 1]: v = q0 u is never 0.
        let u = 1.0 - rand::RngExt::random::<f64>(rng);
        inverse_upper(self.shape, self.q0 * u, self.y0) / self.rate
    }
}

/// The y >= y0 with Q(a, y) = v, for 0 < v <= Q(a, y0): safeguarded Newton on ln Q (strictly decreasing),
/// d ln Q / dy = -y^(a-1) e^-y / (Gamma(a) Q), inside a bracket kept by bisection.
fn inverse_upper(a: f64, v: f64, y0: f64) -> f64 {
    let lv = v.ln();
    let g = |y: f64| gamma_pq(a, y).1.ln() - lv;
    let (mut lo, mut hi) = (y0, y0 + a.max(1.0));
    if g(lo) <= 0.0 {
        return lo;
    }
    while g(hi) > 0.0 {
        lo = hi;
        hi = y0 + 2.0 * (hi - y0);
        if hi > 1e300 {
            return hi;
        }
    }
    let mut y = 0.5 * (lo + hi);
    for _ in 0..200 {
        let q = gamma_pq(a, y).1;
        let gy = q.ln() - lv;
        if gy > 0.0 {
            lo = y;
        } else {
            hi = y;
        }
        let dg = -((a - 1.0) * y.ln() - y - ln_gamma(a)).exp() / q;
        let mut next = y - gy / dg;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - y).abs() <= 1e-14 * y.max(1e-300) || hi - lo <= 1e-14 * hi {
            return next;
        }
        y = next;
    }
    y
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
    Ok(GammaFit { shape, rate: shape / mean, n, lower: 0.0 })
}

/// Maximum-likelihood fit of the Gamma left-truncated at `lower` (every sample must be >= `lower`):
/// maximises sum ln f(x_i) - n ln Q(alpha, beta tau) by BFGS over (ln alpha, ln beta), started at the
/// untruncated MLE, to a gradient below 1e-10 (per sample). `lower` = 0 is [`fit_gamma`].
///
/// Errors: those of [`fit_gamma`], a sample below `lower` (`InvalidInput`), no convergence.
pub fn fit_gamma_truncated(x: &[f64], lower: f64) -> Result<GammaFit, EstimateError> {
    if !(lower >= 0.0 && lower.is_finite()) {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "lower", detail: format!("{lower} must be finite and >= 0") });
    }
    let start = fit_gamma(x)?;
    if lower == 0.0 {
        return Ok(start);
    }
    if let Some(i) = x.iter().position(|&v| v < lower) {
        return Err(EstimateError::InvalidInput {
            model: MODEL,
            what: "x",
            detail: format!("sample {i} is {} below the truncation point {lower}", x[i]),
        });
    }
    let nf = x.len() as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let mean_ln = x.iter().map(|v| v.ln()).sum::<f64>() / nf;
    let nll = |p: &[f64]| {
        let (a, b) = (p[0].exp(), p[1].exp());
        let q = gamma_pq(a, b * lower).1;
        if !(q > 0.0) {
            return f64::NAN;
        }
        -(a * b.ln() - ln_gamma(a) + (a - 1.0) * mean_ln - b * mean - q.ln())
    };
    let res = bfgs(nll, &[start.shape.ln(), start.rate.ln()], 1e-10, 500);
    if !res.converged || !res.f.is_finite() {
        return Err(EstimateError::NoConvergence {
            model: MODEL,
            iterations: res.iterations,
            detail: format!("truncated Gamma likelihood (lower {lower}), last -ll/n {}", res.f),
        });
    }
    Ok(GammaFit { shape: res.x[0].exp(), rate: res.x[1].exp(), n: x.len(), lower })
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

/// Draw `n` samples from Ga(shape, rate), truncated at `lower` when it is > 0 ([`GammaSampler`]).
/// Returns an error for non-positive or non-finite parameters.
pub fn simulate_gamma<R: rand::Rng + ?Sized>(model: &GammaFit, n: usize, rng: &mut R) -> Result<Vec<f64>, EstimateError> {
    let s = model.sampler()?;
    Ok((0..n).map(|_| s.sample(rng)).collect())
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
                let truth = GammaFit { shape, rate, n: 0, lower: 0.0 };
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
    fn truncated_round_trip() {
        // Simulated amounts are all >= tau and a truncated refit recovers the truth within 4 standard errors
        // of the truncated MLE (from the observed information at the truth, `observed_se`).
        for (shape, rate, tau) in [(0.6, 2.0, 0.1), (1.5, 1.2, 0.254), (0.8, 5.0, 0.1)] {
            for seed in [21u64, 22] {
                let truth = GammaFit { shape, rate, n: 0, lower: tau };
                let mut rng = StdRng::seed_from_u64(seed);
                let x = simulate_gamma(&truth, 20_000, &mut rng).unwrap();
                assert!(x.iter().all(|&v| v >= tau), "below tau");
                let fit = fit_gamma_truncated(&x, tau).unwrap();
                let (se_a, se_b) = truth.observed_se(&x).unwrap();
                assert!((fit.shape - shape).abs() < 4.0 * se_a, "{fit:?} se {se_a}");
                assert!((fit.rate - rate).abs() < 4.0 * se_b, "{fit:?} se {se_b}");
                // The truncated s.e. exceeds the untruncated one (information is lost below tau).
                let nf = x.len() as f64;
                assert!(se_a > (shape / (nf * (shape * trigamma(shape) - 1.0))).sqrt());
                // The sample mean estimates the truncated mean within 4 s.e. (sample s.d. / sqrt(n)).
                let m = x.iter().sum::<f64>() / nf;
                let sd = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
                assert!((m - truth.truncated_mean()).abs() < 4.0 * sd / nf.sqrt(), "{m} {}", truth.truncated_mean());
                // The MLE beats the truth in its own likelihood.
                assert!(fit.loglike(&x) >= truth.loglike(&x));
            }
        }
        assert!(matches!(fit_gamma_truncated(&[0.2, 0.05, 0.3], 0.1), Err(EstimateError::InvalidInput { .. })));
        assert!(GammaFit { shape: 1.0, rate: 1.0, n: 0, lower: f64::NAN }.sampler().is_err());
        // Deep truncation (Q = e^-50): inversion still returns draws >= tau, near tau + 1/beta on average.
        let deep = GammaFit { shape: 1.0, rate: 1.0, n: 0, lower: 50.0 };
        let mut rng = StdRng::seed_from_u64(1);
        let x = simulate_gamma(&deep, 2000, &mut rng).unwrap();
        let m = x.iter().sum::<f64>() / 2000.0;
        assert!(x.iter().all(|&v| v >= 50.0) && (m - 51.0).abs() < 0.1, "{m}");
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
