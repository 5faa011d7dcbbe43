//! Gamma distribution of the wet-hour precipitation amount, thesis eq. (2.34) and (B.5):
//! f(x; alpha, beta) = beta^alpha / Gamma(alpha) x^(alpha-1) exp(-beta x), shape alpha, rate beta.
//!
//! Left truncation (issue 13): a wet hour is one with at least the wet threshold tau (0.1 mm), so the
//! amounts the Gamma describes are those >= tau. The fit and the simulator use the same truncated law,
//! f(x) / Q(alpha, beta tau) on x >= tau (Q the regularized upper incomplete gamma function), so that a
//! simulated wet hour is never below the threshold and a refit of simulated data returns the same
//! parameters. `lower` = 0 is the plain Gamma (scipy `gamma.fit(x, floc=0)`).
//!
//! Rounded records (issue 13): station amounts are recorded in steps r (Jokioinen 0.1 mm, Newark 0.01 in =
//! 0.254 mm), so a recorded x stands for a true amount in [x - r/2, x + r/2). Treated as exact, they pile
//! up at the threshold and the truncated maximum likelihood goes to the boundary shape -> 0 (Jokioinen).
//! [`fit_gamma_rounded`] maximises the interval-censored likelihood instead: the latent amount is
//! Ga(alpha, beta) left-truncated at `lower`, each recorded x contributes
//! ln [F(min(x + r/2)) - F(max(x - r/2, lower))] - ln Q(alpha, beta lower) (F the Gamma CDF). The
//! truncation point is the wet threshold tau unless the first recorded step at or above tau starts above
//! it: `lower` = max(tau, g0 - r/2), g0 the smallest multiple of r at or above tau (Jokioinen: tau = 0.1,
//! g0 = 0.1, lower = 0.1; Newark: tau = 0.1 mm, g0 = 0.254, lower = 0.127 mm, since a true amount in
//! [0.1, 0.127) mm would have been recorded as 0 and never appears as wet). The simulator draws the latent
//! amount (truncated at `lower` >= tau, so never below the threshold), unrounded; the fit records r in
//! `resolution` (0: exact amounts, the likelihood of the densities). r is given or detected
//! ([`detect_resolution`]).
//!
//! What the censoring does and does not fix: on Newark (0.254 mm steps, lower 0.127 mm) the censored
//! maximum is interior in every season (shape 0.19-0.48). On Jokioinen it is still at the boundary
//! shape -> 0 in every season: 24-45 % of the wet hours are recorded as exactly 0.1 mm, more than any
//! Gamma truncated at 0.1 mm puts in [0.1, 0.15) (the limit law x^-1 e^(-beta x) puts 26 % there at the
//! DJF rate 2.0/mm against the record's 45 %). The excess at the threshold is beyond the Gamma family,
//! not a rounding artefact (measured: with the latent truncation at the first step's lower edge, 0.05 mm,
//! only MAM and JJA become interior, shape 0.25 and 0.18; with amounts floored rather than rounded, MAM
//! 0.03 and JJA 0.007, DJF and SON at the boundary). The boundary law is then sampled (it reproduces the record's quantiles within one step,
//! `tests/it/weather_simulation.rs`), and no standard errors are reported for it ([`BOUNDARY_SHAPE`]).

use crate::models::optim::bfgs;
use crate::models::special::gamma_pq;

use crate::models::EstimateError;
use crate::models::special::{digamma, ln_gamma, trigamma};
use rand_distr::Distribution;

const MODEL: &str = "gamma";

/// A fitted shape below this is the boundary maximum shape -> 0 (module doc): no standard errors.
pub const BOUNDARY_SHAPE: f64 = 1e-6;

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
    /// Recording step r of the amounts the fit saw, unit of x (0: exact amounts). With r > 0 the
    /// likelihood is the interval-censored one (module doc); the distribution is that of the true amount.
    #[serde(default)]
    pub resolution: f64,
    /// Asymptotic standard error of the shape from the observed information ([`GammaFit::observed_se`]),
    /// `null` when not computed or when the information is not positive definite.
    #[serde(default)]
    pub se_shape: Option<f64>,
    /// Asymptotic standard error of the rate, 1 / unit of x, as `se_shape`.
    #[serde(default)]
    pub se_rate: Option<f64>,
}

impl GammaFit {
    /// Ga(`shape`, `rate`) truncated at `lower` (0: untruncated), exact amounts, no sample count or s.e.
    pub fn new(shape: f64, rate: f64, lower: f64) -> Self {
        GammaFit { shape, rate, n: 0, lower, resolution: 0.0, se_shape: None, se_rate: None }
    }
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
    /// n ln Q(alpha, beta tau) for the truncation; with `resolution` r > 0 the interval-censored one
    /// (module doc; an x off the grid counts in its nearest step).
    pub fn loglike(&self, x: &[f64]) -> f64 {
        if self.resolution > 0.0 {
            return -censored_nll(self.shape, self.rate, &Bins::of(x, self.resolution), self.lower) * x.len() as f64;
        }
        let (a, b) = (self.shape, self.rate);
        let norm = if self.lower > 0.0 { gamma_pq(a, b * self.lower).1.ln() } else { 0.0 };
        x.iter().map(|&v| a * b.ln() - ln_gamma(a) + (a - 1.0) * v.ln() - b * v - norm).sum()
    }

    /// Asymptotic standard errors (shape, rate) from the observed information of `x` at these parameters:
    /// the inverse of minus the Hessian of [`GammaFit::loglike`] (central second differences, relative step
    /// 1e-4; for a censored fit the step lies far above the ~1e-14 accuracy of the incomplete gamma
    /// differences). `None` when the Hessian is not negative definite.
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

    /// This fit with `se_shape` and `se_rate` set from [`GammaFit::observed_se`] on the data `x` it was
    /// fitted to (`None` each when the observed information is not positive definite, or when the
    /// maximum lies at the boundary shape -> 0, below [`BOUNDARY_SHAPE`], where the observed information
    /// is not the asymptotic covariance).
    pub fn with_se(self, x: &[f64]) -> Self {
        let se = if self.shape < BOUNDARY_SHAPE { None } else { self.observed_se(x) };
        GammaFit { se_shape: se.map(|s| s.0), se_rate: se.map(|s| s.1), ..self }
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
    Ok(GammaFit { shape, rate: shape / mean, n, lower: 0.0, resolution: 0.0, se_shape: None, se_rate: None })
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
    Ok(GammaFit { shape: res.x[0].exp(), rate: res.x[1].exp(), n: x.len(), lower, ..start })
}

/// Relative tolerance of "x is a multiple of r": |x / r - round(x / r)| <= this (amounts converted
/// between units, e.g. inches * 25.4, are multiples of the converted step to ~1e-15).
const GRID_TOL: f64 = 1e-6;

/// Largest candidate steps tried by [`detect_resolution`]: min(x) / k for k = 1..=this.
const MAX_STEP_DIVISOR: usize = 20;

/// The recording step of the positive amounts `x`, or 0 when they do not look rounded. The step is the
/// largest r = min(x) / k (k = 1..=20) of which every amount is an integer multiple (within 1e-6 of a
/// step), provided the amounts take fewer distinct values than half their count (each value recorded
/// twice on average: exact amounts are all distinct). Jokioinen: 0.1 mm; Newark (0.01 in): 0.254 mm.
/// Non-finite and non-positive values are ignored.
pub fn detect_resolution(x: &[f64]) -> f64 {
    let v: Vec<f64> = x.iter().copied().filter(|v| v.is_finite() && *v > 0.0).collect();
    let Some(min) = v.iter().copied().reduce(f64::min) else { return 0.0 };
    for k in 1..=MAX_STEP_DIVISOR {
        let r = min / k as f64;
        if v.iter().all(|&x| ((x / r) - (x / r).round()).abs() <= GRID_TOL) {
            let mut steps: Vec<i64> = v.iter().map(|&x| (x / r).round() as i64).collect();
            steps.sort_unstable();
            steps.dedup();
            return if 2 * steps.len() < v.len() { r } else { 0.0 };
        }
    }
    0.0
}

/// The truncation point of the true amount for a record rounded to `r` and a wet threshold `tau`:
/// max(tau, g0 - r/2), g0 the smallest positive multiple of r at or above tau (module doc).
pub fn rounded_lower(tau: f64, r: f64) -> f64 {
    let k0 = ((tau / r) - GRID_TOL).ceil().max(1.0);
    tau.max((k0 - 0.5) * r)
}

/// Recorded amounts grouped by step: (k, count) with x = k r, sorted by k.
struct Bins {
    r: f64,
    counts: Vec<(i64, f64)>,
    n: f64,
}

impl Bins {
    fn of(x: &[f64], r: f64) -> Bins {
        let mut k: Vec<i64> = x.iter().map(|&v| (v / r).round() as i64).collect();
        k.sort_unstable();
        let mut counts: Vec<(i64, f64)> = Vec::new();
        for s in k {
            match counts.last_mut() {
                Some((last, c)) if *last == s => *c += 1.0,
                _ => counts.push((s, 1.0)),
            }
        }
        Bins { r, counts, n: x.len() as f64 }
    }
}

/// ln [F(hi) - F(lo)] of Ga(a, rate b), from whichever of P and Q is the smaller (accurate) one.
fn ln_interval(a: f64, b: f64, lo: f64, hi: f64) -> f64 {
    let (plo, qlo) = gamma_pq(a, b * lo);
    let (phi, qhi) = gamma_pq(a, b * hi);
    let d = if qlo < 0.5 {
        qlo - qhi
    } else if phi < 0.5 {
        phi - plo
    } else {
        1.0 - plo - qhi
    };
    d.ln()
}

/// Minus the interval-censored truncated log-likelihood per sample (module doc); NaN outside the domain.
fn censored_nll(a: f64, b: f64, bins: &Bins, lower: f64) -> f64 {
    let q = gamma_pq(a, b * lower).1;
    if !(q > 0.0) {
        return f64::NAN;
    }
    let r = bins.r;
    let ll: f64 = bins
        .counts
        .iter()
        .map(|&(k, c)| {
            let x = k as f64 * r;
            c * ln_interval(a, b, (x - 0.5 * r).max(lower), x + 0.5 * r)
        })
        .sum();
    -(ll / bins.n - q.ln())
}

/// Maximum-likelihood fit of the Gamma to amounts recorded in steps of `resolution` r, left-truncated
/// at the wet threshold `tau`: the interval-censored likelihood of the module doc, maximised by BFGS over
/// (ln alpha, ln beta) from the untruncated MLE of the recorded values, to a gradient below 1e-9 per sample
/// (or stalled progress); the truncation point is [`rounded_lower`]`(tau, r)`. `resolution` = 0 is
/// [`fit_gamma_truncated`] on exact amounts. The standard errors are left to [`GammaFit::with_se`].
///
/// Errors: those of [`fit_gamma`], a sample below `tau` or not a multiple of r (`InvalidInput`), a
/// non-finite or negative r, no convergence.
pub fn fit_gamma_rounded(x: &[f64], tau: f64, resolution: f64) -> Result<GammaFit, EstimateError> {
    if resolution == 0.0 {
        return fit_gamma_truncated(x, tau);
    }
    let r = resolution;
    if !(r > 0.0 && r.is_finite()) {
        return Err(EstimateError::InvalidInput {
            model: MODEL,
            what: "resolution",
            detail: format!("{r} must be finite and > 0 (0: exact amounts)"),
        });
    }
    if !(tau >= 0.0 && tau.is_finite()) {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "lower", detail: format!("{tau} must be finite and >= 0") });
    }
    let start = fit_gamma(x)?;
    if let Some(i) = x.iter().position(|&v| v < tau) {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "x", detail: format!("sample {i} is {} below the wet threshold {tau}", x[i]) });
    }
    if let Some(i) = x.iter().position(|&v| ((v / r) - (v / r).round()).abs() > GRID_TOL) {
        return Err(EstimateError::InvalidInput {
            model: MODEL,
            what: "x",
            detail: format!(
                "sample {i} is {}, not a multiple of the recording step {r}: give the record's resolution (or 0 for exact amounts)",
                x[i]
            ),
        });
    }
    let lower = rounded_lower(tau, r);
    let bins = Bins::of(x, r);
    let nll = |p: &[f64]| censored_nll(p[0].exp(), p[1].exp(), &bins, lower);
    let res = bfgs(nll, &[start.shape.ln(), start.rate.ln()], 1e-9, 500);
    if !res.converged || !res.f.is_finite() {
        return Err(EstimateError::NoConvergence {
            model: MODEL,
            iterations: res.iterations,
            detail: format!("censored truncated Gamma likelihood (lower {lower}, step {r}), last -ll/n {}", res.f),
        });
    }
    Ok(GammaFit { shape: res.x[0].exp(), rate: res.x[1].exp(), n: x.len(), lower, resolution: r, se_shape: None, se_rate: None })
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
                let truth = GammaFit::new(shape, rate, 0.0);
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
                let truth = GammaFit::new(shape, rate, tau);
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
        assert!(GammaFit::new(1.0, 1.0, f64::NAN).sampler().is_err());
        // Deep truncation (Q = e^-50): inversion still returns draws >= tau, near tau + 1/beta on average.
        let deep = GammaFit::new(1.0, 1.0, 50.0);
        let mut rng = StdRng::seed_from_u64(1);
        let x = simulate_gamma(&deep, 2000, &mut rng).unwrap();
        let m = x.iter().sum::<f64>() / 2000.0;
        assert!(x.iter().all(|&v| v >= 50.0) && (m - 51.0).abs() < 0.1, "{m}");
    }

    /// Known truth through the rounding: the true amount drawn from Ga(alpha, beta) truncated at
    /// `rounded_lower(tau, r)`, rounded to the step r as a station records it, refitted by the censored
    /// likelihood: shape and rate within 4 standard errors (observed information of the censored
    /// likelihood at the truth). The same rounded data treated as exact (`fit_gamma_truncated`) is biased
    /// outside that band (Jokioinen, worse: the shape goes to the boundary).
    #[test]
    fn rounded_round_trip() {
        for (shape, rate, tau, r) in [(0.6, 2.0, 0.1, 0.1), (0.45, 1.3, 0.1, 0.1), (0.8, 1.0, 0.1, 0.254), (1.5, 1.2, 0.1, 0.5)] {
            for seed in [31u64, 32] {
                let lower = rounded_lower(tau, r);
                let truth = GammaFit { resolution: r, ..GammaFit::new(shape, rate, lower) };
                let mut rng = StdRng::seed_from_u64(seed);
                let y = simulate_gamma(&truth, 20_000, &mut rng).unwrap();
                assert!(y.iter().all(|&v| v >= tau));
                let x: Vec<f64> = y.iter().map(|v| (v / r).round() * r).collect();
                assert_eq!(detect_resolution(&x), r, "step of {shape} {rate} {r}");
                let fit = fit_gamma_rounded(&x, tau, r).unwrap().with_se(&x);
                assert_eq!((fit.lower, fit.resolution, fit.n), (lower, r, x.len()));
                let (se_a, se_b) = truth.observed_se(&x).unwrap();
                assert!((fit.shape - shape).abs() < 4.0 * se_a, "{fit:?} se {se_a}");
                assert!((fit.rate - rate).abs() < 4.0 * se_b, "{fit:?} se {se_b}");
                // The s.e. at the estimate is the s.e. at the truth within 10 % (smooth information).
                assert!((fit.se_shape.unwrap() / se_a - 1.0).abs() < 0.1 && (fit.se_rate.unwrap() / se_b - 1.0).abs() < 0.1, "{fit:?}");
                assert!(fit.loglike(&x) >= truth.loglike(&x));
                if r == 0.1 && tau == 0.1 {
                    let naive = fit_gamma_truncated(&x, tau).unwrap();
                    assert!((naive.shape - shape).abs() > 4.0 * se_a, "exact-amount fit of rounded data {naive:?} (se {se_a})");
                }
            }
        }
        // Exact amounts are not rounded; a few repeated steps are.
        let mut rng = StdRng::seed_from_u64(3);
        let y = simulate_gamma(&GammaFit::new(0.7, 1.5, 0.1), 500, &mut rng).unwrap();
        assert_eq!(detect_resolution(&y), 0.0);
        assert_eq!(detect_resolution(&[0.2, 0.3, 0.2, 0.5, 0.2, 0.3, 0.2, 0.3]), 0.1);
        assert_eq!(detect_resolution(&[0.254, 0.508, 0.254, 0.762, 0.254, 0.508, 0.254, f64::NAN, 0.0]), 0.254);
        // Too few repeats (3 distinct values in 6) is not evidence of rounding.
        assert_eq!(detect_resolution(&[0.254, 0.508, 0.254, 0.762, 0.254, 0.508]), 0.0);
        assert_eq!(detect_resolution(&[]), 0.0);
        assert_eq!((rounded_lower(0.1, 0.1), rounded_lower(0.1, 0.254), rounded_lower(0.0, 0.1)), (0.1, 0.127, 0.05));
        // A threshold between steps: the first wet step 0.3 starts at 0.25, above tau = 0.22.
        assert!((rounded_lower(0.22, 0.1) - 0.25).abs() < 1e-15);
        // Resolution 0 is the exact-amount fit; off-grid samples and bad steps are refused.
        let x = [0.1, 0.2, 0.1, 0.4, 0.3, 1.2];
        assert_eq!(fit_gamma_rounded(&y, 0.1, 0.0).unwrap(), fit_gamma_truncated(&y, 0.1).unwrap());
        assert!(matches!(fit_gamma_rounded(&[0.1, 0.25, 0.3], 0.1, 0.1), Err(EstimateError::InvalidInput { what: "x", .. })));
        assert!(matches!(fit_gamma_rounded(&x, 0.2, 0.1), Err(EstimateError::InvalidInput { what: "x", .. })));
        assert!(matches!(fit_gamma_rounded(&x, 0.1, -0.1), Err(EstimateError::InvalidInput { what: "resolution", .. })));
        assert!(matches!(fit_gamma_rounded(&x, 0.1, f64::NAN), Err(EstimateError::InvalidInput { what: "resolution", .. })));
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
