//! Deterministic daily and annual components, thesis eq. (2.27)-(2.28) (temperature, humidity) and
//! eq. (2.37) (traffic density, daily only):
//!
//! x(t) = mu + A_d sin(w_d d_d[t] + phi_d) + A_y sin(w_y d_y[t] + phi_y) + residual,
//! w_d = 2 pi / 24 (rad/h), w_y = 2 pi / 365 (rad/day), d_d[t] = t mod 24, d_y[t] = floor(t / 24).
//!
//! Time convention: `t_h` is hours since an epoch chosen by the caller (recommended: the Unix epoch
//! 1970-01-01T00:00 in local standard time, i.e. (unix_s + utc_offset_s) / 3600); d_d is then the local
//! hour of day and d_y the day number since the epoch. Phases are relative to that epoch: a simulator
//! must use the same convention. Amplitudes are >= 0 and phases in (-pi, pi].
//!
//! Fit: linear least squares (faer QR) of x on [1, sin(w_d d_d), cos(w_d d_d), sin(w_y d_y), cos(w_y
//! d_y)] over all finite samples of the whole record; with a = coefficient of sin and b of cos,
//! A = hypot(a, b) and phi = atan2(b, a), since A sin(u + phi) = A cos(phi) sin u + A sin(phi) cos u.

use crate::models::EstimateError;
use crate::models::linalg::lstsq;
use faer::Mat;
use std::f64::consts::PI;

const MODEL: &str = "sinusoid";

/// Daily angular frequency w_d = 2 pi / 24, rad per hour.
pub const OMEGA_D_RAD_PER_H: f64 = 2.0 * PI / 24.0;
/// Annual angular frequency w_y = 2 pi / 365, rad per day (thesis eq. 2.27).
pub const OMEGA_Y_RAD_PER_DAY: f64 = 2.0 * PI / 365.0;

/// One harmonic A sin(w d[t] + phi).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Harmonic {
    /// Amplitude A >= 0, unit of the series.
    pub amplitude: f64,
    /// Phase phi in (-pi, pi], rad.
    pub phase_rad: f64,
}

/// Mean plus daily (and optionally annual) harmonics (eq. 2.27 / 2.37).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sinusoids {
    /// Mean mu (unit of the series).
    pub mean: f64,
    /// Daily harmonic (T_d, phi_Td in eq. 2.27; rho_d, phi_rho_d in eq. 2.37).
    pub daily: Harmonic,
    /// Annual harmonic (T_y, phi_Ty), `None` when not fitted (traffic, eq. 2.37).
    pub annual: Option<Harmonic>,
    /// Number of finite samples used.
    pub n: usize,
}

/// d_d[t] = t mod 24 (eq. 2.28a), hours.
pub fn hour_of_day(t_h: f64) -> f64 {
    t_h.rem_euclid(24.0)
}

/// d_y[t] = floor(t / 24) (eq. 2.28b), days.
pub fn day_number(t_h: f64) -> f64 {
    (t_h / 24.0).floor()
}

impl Sinusoids {
    /// Deterministic value at time `t_h` (hours since the epoch, see module docs).
    pub fn eval(&self, t_h: f64) -> f64 {
        let mut v = self.mean + self.daily.amplitude * (OMEGA_D_RAD_PER_H * hour_of_day(t_h) + self.daily.phase_rad).sin();
        if let Some(a) = self.annual {
            v += a.amplitude * (OMEGA_Y_RAD_PER_DAY * day_number(t_h) + a.phase_rad).sin();
        }
        v
    }

    /// Residuals x_k - eval(t_k); NaN stays NaN.
    pub fn residuals(&self, t_h: &[f64], x: &[f64]) -> Vec<f64> {
        t_h.iter().zip(x).map(|(&t, &v)| v - self.eval(t)).collect()
    }
}

/// Fit mean, daily and (if `annual`) annual harmonics by least squares over the finite samples of `x`
/// (NaN = missing, skipped). `t_h` must be finite and as long as `x`.
///
/// Errors: length mismatch or non-finite time (`InvalidInput` / `NonFinite`), infinite `x`, fewer
/// finite samples than 2 x the number of coefficients, or a design that cannot separate the
/// harmonics (e.g. all samples at the same hour of day: `Singular`).
pub fn fit_sinusoids(t_h: &[f64], x: &[f64], annual: bool) -> Result<Sinusoids, EstimateError> {
    if t_h.len() != x.len() {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "t_h", detail: format!("{} times for {} values", t_h.len(), x.len()) });
    }
    if let Some(index) = t_h.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::NonFinite { model: MODEL, index });
    }
    if let Some(index) = x.iter().position(|v| v.is_infinite()) {
        return Err(EstimateError::NonFinite { model: MODEL, index });
    }
    let idx: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
    let k = if annual { 5 } else { 3 };
    if idx.len() < 2 * k {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 2 * k, got: idx.len() });
    }
    let a = Mat::from_fn(idx.len(), k, |r, c| {
        let t = t_h[idx[r]];
        let ud = OMEGA_D_RAD_PER_H * hour_of_day(t);
        let uy = OMEGA_Y_RAD_PER_DAY * day_number(t);
        match c {
            0 => 1.0,
            1 => ud.sin(),
            2 => ud.cos(),
            3 => uy.sin(),
            _ => uy.cos(),
        }
    });
    let b = Mat::from_fn(idx.len(), 1, |r, _| x[idx[r]]);
    let beta = lstsq(a.as_ref(), b.as_ref()).ok_or_else(|| EstimateError::Singular {
        model: MODEL,
        detail: "harmonic design matrix is rank deficient (too little spread in time of day / year)".into(),
    })?;
    let harm = |s: f64, c: f64| Harmonic { amplitude: s.hypot(c), phase_rad: c.atan2(s) };
    Ok(Sinusoids {
        mean: beta[(0, 0)],
        daily: harm(beta[(1, 0)], beta[(2, 0)]),
        annual: annual.then(|| harm(beta[(3, 0)], beta[(4, 0)])),
        n: idx.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn recovers_known_parameters() {
        // 3 years hourly, white noise sd 2: se of each LS coefficient ~ sd sqrt(2/n) = 0.017; 4 se.
        let truth = Sinusoids {
            mean: 5.0,
            daily: Harmonic { amplitude: 3.0, phase_rad: -2.0 },
            annual: Some(Harmonic { amplitude: 10.0, phase_rad: 1.0 }),
            n: 0,
        };
        let t0 = 376_944.0; // 2013-01-01 in hours since 1970
        for seed in [1u64, 2, 3] {
            let mut rng = StdRng::seed_from_u64(seed);
            let noise = Normal::new(0.0, 2.0).unwrap();
            let t: Vec<f64> = (0..3 * 8760).map(|k| t0 + k as f64).collect();
            let mut x: Vec<f64> = t.iter().map(|&tk| truth.eval(tk) + noise.sample(&mut rng)).collect();
            x[100] = f64::NAN;
            let fit = fit_sinusoids(&t, &x, true).unwrap();
            assert_eq!(fit.n, x.len() - 1);
            let tol = 4.0 * 2.0 * (2.0 / x.len() as f64).sqrt();
            assert!((fit.mean - 5.0).abs() < tol, "{fit:?}");
            assert!((fit.daily.amplitude - 3.0).abs() < tol);
            assert!((fit.daily.phase_rad + 2.0).abs() < tol / 3.0);
            let an = fit.annual.unwrap();
            assert!((an.amplitude - 10.0).abs() < tol);
            assert!((an.phase_rad - 1.0).abs() < tol / 10.0);
        }
    }

    #[test]
    fn errors() {
        assert!(fit_sinusoids(&[0.0], &[1.0, 2.0], false).is_err());
        let t: Vec<f64> = (0..20).map(|k| 24.0 * k as f64).collect(); // always midnight
        let x: Vec<f64> = (0..20).map(|k| k as f64).collect();
        assert!(matches!(fit_sinusoids(&t, &x, false), Err(EstimateError::Singular { .. })));
    }
}
