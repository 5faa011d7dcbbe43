//! Special functions needed by the estimators: log-gamma, digamma, trigamma; the regularized incomplete
//! gamma functions P(a, x) and Q(a, x) (left-truncated Gamma amounts); the standard normal CDF (and its
//! logarithm, accurate far into the lower tail) and quantile function (truncated log-normals of the
//! curviness model, unit-root test p-values, bootstrap intervals).
//!
//! Digamma and trigamma use the recurrence psi(x) = psi(x + 1) - 1/x to shift the argument to x >= 10
//! and then the asymptotic (Bernoulli) series; the truncation error there is below 1e-16 relative.
//! Only positive arguments are needed (Gamma shape), so reflection is not implemented.

/// Quantile of sorted data, type 7 (numpy's and R's default): `x[(n-1) q]` linearly interpolated; NaN
/// for no data. Shared by the bootstrap intervals, the topography intervals and the fuel distributions.
pub fn quantile_sorted(x: &[f64], q: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let h = (x.len() - 1) as f64 * q;
    let i = h.floor() as usize;
    let j = (i + 1).min(x.len() - 1);
    x[i] + (x[j] - x[i]) * (h - i as f64)
}

/// Quantile of sorted data, type 6 (Weibull plotting position `h = (n + 1) q`, clamped to the data): the
/// order statistic whose exceedance probability by one more draw of the same law is exactly `q` when
/// `(n + 1) q` is an integer, so a simulated test with n = 399 draws has exactly 2.5 % in each tail (type 7
/// puts about 3 % there for n = 200: 94 % coverage instead of 95).
pub fn quantile_sorted_type6(x: &[f64], q: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let h = ((x.len() + 1) as f64 * q).clamp(1.0, x.len() as f64) - 1.0;
    let i = h.floor() as usize;
    let j = (i + 1).min(x.len() - 1);
    x[i] + (x[j] - x[i]) * (h - i as f64)
}

/// ln Gamma(x) for x > 0 (Lanczos approximation, g = 7, n = 9; relative error about 1e-15).
/// Returns NaN for x <= 0 or non-finite x.
pub fn ln_gamma(x: f64) -> f64 {
    if !(x > 0.0) || !x.is_finite() {
        return f64::NAN;
    }
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1-x) = pi / sin(pi x).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let z = x - 1.0;
    let mut a = C[0];
    let t = z + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (z + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + a.ln()
}

/// Digamma psi(x) = d/dx ln Gamma(x) for x > 0. Returns NaN for x <= 0 or non-finite x.
pub fn digamma(x: f64) -> f64 {
    if !(x > 0.0) || !x.is_finite() {
        return f64::NAN;
    }
    let mut x = x;
    let mut acc = 0.0;
    while x < 10.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    // psi(x) ~ ln x - 1/(2x) - sum B_2k / (2k x^2k)
    let series = x2 * (1.0 / 12.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 252.0 - x2 * (1.0 / 240.0 - x2 * (1.0 / 132.0 - x2 * (691.0 / 32_760.0))))));
    acc + x.ln() - 0.5 / x - series
}

/// Trigamma psi'(x) for x > 0. Returns NaN for x <= 0 or non-finite x.
pub fn trigamma(x: f64) -> f64 {
    if !(x > 0.0) || !x.is_finite() {
        return f64::NAN;
    }
    let mut x = x;
    let mut acc = 0.0;
    while x < 10.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    // psi'(x) ~ 1/x + 1/(2x^2) + sum B_2k / x^(2k+1)
    let series = x2 * (1.0 / 6.0 - x2 * (1.0 / 30.0 - x2 * (1.0 / 42.0 - x2 * (1.0 / 30.0 - x2 * (5.0 / 66.0 - x2 * (691.0 / 2730.0))))));
    acc + 1.0 / x + 0.5 * x2 + series / x
}

/// erfc(x) for x >= 0: the Maclaurin series of erf below 2 (its largest term is about 2, so the absolute
/// error is about 1e-15, relative 2e-13 at 2), the Laplace continued fraction (modified Lentz) from 2 on
/// (relative error about 1e-15); as `(ln prefactor, remaining factor)` so the tail can be taken in logs
/// without underflow.
fn erfc_parts(x: f64) -> (f64, f64) {
    if x == f64::INFINITY {
        return (f64::NEG_INFINITY, 0.0);
    }
    if x < 2.0 {
        // erf x = 2/sqrt(pi) sum_n (-1)^n x^(2n+1) / (n! (2n+1))
        let (mut term, mut sum, x2) = (x, x, x * x);
        for n in 1..200 {
            term *= -x2 / n as f64;
            let t = term / (2 * n + 1) as f64;
            sum += t;
            if t.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        (0.0, 1.0 - 2.0 / std::f64::consts::PI.sqrt() * sum)
    } else {
        // erfc x = exp(-x^2) / sqrt(pi) * 1 / (x + (1/2) / (x + 1 / (x + (3/2) / (x + 2 / (x + ...)))))
        let tiny = 1e-300;
        let (mut f, mut c, mut d) = (x, x, 0.0);
        for k in 1..5000 {
            let a = k as f64 / 2.0;
            d = x + a * d;
            d = if d.abs() < tiny { 1.0 / tiny } else { 1.0 / d };
            c = x + a / c;
            if c.abs() < tiny {
                c = tiny;
            }
            let delta = c * d;
            f *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (-x * x, 1.0 / (std::f64::consts::PI.sqrt() * f))
    }
}

/// Standard normal CDF Phi(x).
pub fn norm_cdf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x.is_infinite() {
        return if x > 0.0 { 1.0 } else { 0.0 };
    }
    let t = x / std::f64::consts::SQRT_2;
    if t >= 0.0 {
        let (l, c) = erfc_parts(t);
        1.0 - 0.5 * l.exp() * c
    } else {
        let (l, c) = erfc_parts(-t);
        0.5 * l.exp() * c
    }
}

/// ln Phi(x), accurate for very negative x (no underflow to ln 0 before x of about -1e150).
pub fn ln_norm_cdf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    if x > -1.0 {
        return norm_cdf(x).ln();
    }
    let (l, c) = erfc_parts(-x / std::f64::consts::SQRT_2);
    l + (0.5 * c).ln()
}

/// Standard normal quantile Phi^-1(p) for p in (0, 1): Acklam's rational approximation (relative error
/// 1.2e-9) refined by one Halley step on [`norm_cdf`]; -inf / +inf at 0 / 1, NaN outside.
pub fn norm_ppf(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] =
        [-3.969683028665376e1, 2.209460984245205e2, -2.759285104469687e2, 1.38357751867269e2, -3.066479806614716e1, 2.506628277459239];
    const B: [f64; 5] = [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [-7.784894002430293e-3, -3.223964580411365e-1, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let pl = 0.02425;
    let x = if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // Halley step: e = Phi(x) - p, u = e sqrt(2 pi) exp(x^2 / 2); in the lower tail on the log scale.
    let e = if x < -5.0 { (ln_norm_cdf(x) - p.ln()) * p } else { norm_cdf(x) - p };
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// Regularized incomplete gamma functions (P(a, x), Q(a, x)) = (gamma(a, x), Gamma(a, x)) / Gamma(a) for
/// a > 0, x >= 0: the series of gamma(a, x) for x < a + 1, else the continued fraction of Gamma(a, x)
/// by the modified Lentz method (Press et al., Numerical Recipes, 3rd ed., Sect. 6.2, eq. 6.2.5 and
/// 6.2.7), each iterated to machine precision; the smaller of P and Q is accurate to about 1e-14
/// relative, the other is 1 minus it. NaN for a <= 0, x < 0 or NaN input.
pub fn gamma_pq(a: f64, x: f64) -> (f64, f64) {
    if !(a > 0.0) || !(x >= 0.0) || !a.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    if x == 0.0 {
        return (0.0, 1.0);
    }
    if x.is_infinite() {
        return (1.0, 0.0);
    }
    let ln_pre = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // gamma(a, x) = e^-x x^a sum_n x^n / (a (a+1) ... (a+n)).
        let (mut ap, mut del) = (a, 1.0 / a);
        let mut sum = del;
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        let p = (ln_pre.exp() * sum).min(1.0);
        if p > 0.5 {
            // Q = 1 - P would lose digits (small shapes: P -> 1); the continued fraction converges for
            // every x > 0 (slowly for small x) and gives Q to full relative precision.
            if let Some(h) = upper_fraction(a, x) {
                let q = (ln_pre.exp() * h).min(1.0);
                return (1.0 - q, q);
            }
        }
        (p, 1.0 - p)
    } else {
        let q = (ln_pre.exp() * upper_fraction(a, x).unwrap_or(f64::NAN)).min(1.0);
        (1.0 - q, q)
    }
}

/// Continued fraction of Gamma(a, x) e^x x^-a (modified Lentz); `None` when it has not converged in
/// 100,000 terms.
fn upper_fraction(a: f64, x: f64) -> Option<f64> {
    let tiny = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / if b.abs() < tiny { tiny } else { b };
    let mut h = d;
    for i in 1..100_000 {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < tiny {
            d = tiny;
        }
        c = b + an / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            return Some(h);
        }
    }
    None
}

/// Two-sample Kolmogorov-Smirnov statistic and its asymptotic p-value (Q_KS of sqrt(n1 n2 / (n1 + n2)) D;
/// nominal for autocorrelated samples, whose effective sizes are smaller; Numerical Recipes' small-sample
/// correction). Used by the tests that compare a simulator with its record.
pub fn ks_two_sample(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut x, mut y) = (a.to_vec(), b.to_vec());
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < x.len() && j < y.len() {
        let v = x[i].min(y[j]);
        while i < x.len() && x[i] <= v {
            i += 1;
        }
        while j < y.len() && y[j] <= v {
            j += 1;
        }
        d = d.max((i as f64 / x.len() as f64 - j as f64 / y.len() as f64).abs());
    }
    let ne = (x.len() * y.len()) as f64 / (x.len() + y.len()) as f64;
    let lam = (ne.sqrt() + 0.12 + 0.11 / ne.sqrt()) * d;
    let p = (1..=100).map(|k| 2.0 * (-1f64).powi(k - 1) * (-2.0 * (k as f64 * lam).powi(2)).exp()).sum::<f64>();
    (d, p.clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incomplete_gamma_and_norm_cdf() {
        // a = 1: Q(1, x) = e^-x; a = 1/2: P = erf(sqrt x); a = 3: Q = e^-x (1 + x + x^2/2).
        for x in [1e-3, 0.1, 0.9, 1.5, 2.0, 7.0, 30.0, 200.0] {
            let (p, q) = gamma_pq(1.0, x);
            assert!((q / (-x).exp() - 1.0).abs() < 1e-13, "{x} {q}");
            assert!((p + q - 1.0).abs() < 1e-15);
            let q3 = gamma_pq(3.0, x).1;
            let want = (-x).exp() * (1.0 + x + x * x / 2.0);
            assert!((q3 / want - 1.0).abs() < 1e-12, "{x} {q3} {want}");
        }
        // Reference values (scipy.special.gammaincc, ndtr); a tiny shape, where Q = 1 - P loses digits.
        assert!((gamma_pq(5e-8, 0.09).1 / 9.593_723_574_300_497e-8 - 1.0).abs() < 1e-8, "{}", gamma_pq(5e-8, 0.09).1);
        assert!((gamma_pq(0.7, 0.3).1 - 0.579_582_631_124_706_1).abs() < 1e-14, "{}", gamma_pq(0.7, 0.3).1);
        assert!((norm_cdf(1.96) - 0.975_002_104_851_779_5).abs() < 1e-14);
        assert!((norm_cdf(-8.0) / 6.220_960_574_271_74e-16 - 1.0).abs() < 1e-12, "{}", norm_cdf(-8.0));
        assert_eq!(norm_cdf(0.0), 0.5);
        assert!(gamma_pq(0.0, 1.0).0.is_nan() && gamma_pq(1.0, -1.0).1.is_nan());
    }

    #[test]
    fn known_values() {
        // psi(1) = -Euler gamma; psi(0.5) = -gamma - 2 ln 2; psi'(1) = pi^2/6; psi'(0.5) = pi^2/2.
        let eg = 0.577_215_664_901_532_9;
        assert!((digamma(1.0) + eg).abs() < 1e-14);
        assert!((digamma(0.5) + eg + 2.0 * 2f64.ln()).abs() < 1e-14);
        let pi2 = std::f64::consts::PI.powi(2);
        assert!((trigamma(1.0) - pi2 / 6.0).abs() < 1e-13);
        assert!((trigamma(0.5) - pi2 / 2.0).abs() < 1e-13);
        // ln Gamma(10) = ln 362880; ln Gamma(0.5) = ln sqrt(pi)
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
        // psi(x+1) = psi(x) + 1/x across the shift boundary
        for x in [0.01, 0.3, 3.7, 9.99, 25.0, 1e4] {
            assert!((digamma(x + 1.0) - digamma(x) - 1.0 / x).abs() < 1e-12 * (1.0 + 1.0 / x));
            let d = trigamma(x) - trigamma(x + 1.0) - 1.0 / (x * x);
            assert!(d.abs() < 1e-12 * (1.0 + 1.0 / (x * x)), "{x} {d}");
        }
        assert!(digamma(0.0).is_nan() && trigamma(-1.0).is_nan() && ln_gamma(f64::NAN).is_nan());
    }

    /// scipy.stats.norm.cdf / logcdf / ppf values (scipy 1.x, printed with repr).
    #[test]
    fn normal_distribution() {
        let cases = [
            (0.0, 0.5),
            (1.0, 0.841_344_746_068_542_9),
            (-1.96, 0.024_997_895_148_220_435),
            (2.5, 0.993_790_334_674_223_8),
            (-4.0, 3.167_124_183_311_986e-5),
            (-6.5, 4.016_000_583_859_088e-11),
        ];
        for (x, p) in cases {
            // 1e-12 relative: the series' rounding (module doc of `erfc_parts`) and scipy's own.
            assert!((norm_cdf(x) - p).abs() < 1e-12 * p, "cdf {x}: {} vs {p}", norm_cdf(x));
            assert!((ln_norm_cdf(x) - p.ln()).abs() < 1e-11, "logcdf {x}");
            assert!((norm_ppf(p) - x).abs() < 1e-9 * (1.0 + x.abs()), "ppf {p}: {} vs {x}", norm_ppf(p));
        }
        // logcdf(-40) = -804.6084420137539 (scipy); the CDF itself underflows there.
        assert!((ln_norm_cdf(-40.0) + 804.608_442_013_753_9).abs() < 1e-9);
        assert_eq!((norm_ppf(0.0), norm_ppf(1.0)), (f64::NEG_INFINITY, f64::INFINITY));
        assert!(norm_ppf(1.5).is_nan());
    }
}
