//! Special functions needed by the estimators: log-gamma, digamma, trigamma, the regularized incomplete
//! gamma functions P(a, x) and Q(a, x) (left-truncated Gamma amounts), the standard normal CDF (unit-root
//! test p-values).
//!
//! Digamma and trigamma use the recurrence psi(x) = psi(x + 1) - 1/x to shift the argument to x >= 10
//! and then the asymptotic (Bernoulli) series; the truncation error there is below 1e-16 relative.
//! Only positive arguments are needed (Gamma shape), so reflection is not implemented.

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

/// Standard normal CDF Phi(z) = erfc(-z / sqrt 2) / 2, with erfc(t) = Q(1/2, t^2) for t >= 0 (accurate in
/// both tails: Phi(-8) = 6.2e-16 to 1e-13 relative).
pub fn normal_cdf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    let t = z / std::f64::consts::SQRT_2;
    let erfc_abs = gamma_pq(0.5, t * t).1; // erfc(|t|)
    if z < 0.0 { 0.5 * erfc_abs } else { 1.0 - 0.5 * erfc_abs }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incomplete_gamma_and_normal_cdf() {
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
        assert!((normal_cdf(1.96) - 0.975_002_104_851_779_5).abs() < 1e-14);
        assert!((normal_cdf(-8.0) / 6.220_960_574_271_74e-16 - 1.0).abs() < 1e-12, "{}", normal_cdf(-8.0));
        assert_eq!(normal_cdf(0.0), 0.5);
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
}
