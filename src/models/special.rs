//! Special functions needed by the estimators: log-gamma, digamma, trigamma.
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

#[cfg(test)]
mod tests {
    use super::*;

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
