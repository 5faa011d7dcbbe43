//! Wind speed and direction, thesis eq. (2.35)-(2.36): a VAR(p) on Y = [V_w, Theta_w]^T, where the
//! circular direction is first expressed relative to the mean direction mu_Theta (the "intermediate
//! step" of the thesis, after Erdem and Shi 2011 and Fisher 1993).
//!
//! Choice (default [`WindRepresentation::SpeedRelativeDirection`]): the thesis parameter set is
//! mu_Theta, c_w, Sigma_w and Phi_wj (6 + 4p parameters, Table 2.1), which is this form. mu_Theta is the
//! mean resultant angle of the unit direction vectors (Fisher 1993, eq. 2.9); the modelled direction
//! is Theta - mu_Theta wrapped to (-180, 180] deg, so that the linear VAR never sees the 0/360 jump
//! (as long as the directions are concentrated enough; the mean resultant length R is reported to judge
//! that: R near 0 means no preferred direction). Calm hours (speed 0, direction undefined) get the
//! relative direction 0. The alternative [`WindRepresentation::Components`] models the wind vector
//! (u, v) = V (sin Theta, cos Theta) (east and north components of the from-direction), which has no
//! wrap-around at all (Erdem and Shi's component approach) but no mu_Theta; it is offered as an option.
//!
//! Units: speed m/s, directions deg clockwise from north, the direction the wind blows from.

use crate::models::EstimateError;
use crate::models::var::{Var, fit_var_segments, select_order_aic, simulate_var};
use std::ops::Range;

/// How the wind is put into the VAR.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WindRepresentation {
    /// [speed m/s, direction relative to the mean direction, deg in (-180, 180]] (thesis eq. 2.35).
    SpeedRelativeDirection,
    /// [u, v] = speed (sin dir, cos dir), m/s.
    Components,
}

/// Fitted wind model.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindModel {
    /// Representation of the VAR variables.
    pub representation: WindRepresentation,
    /// Mean direction mu_Theta, deg in [0, 360) (mean resultant angle of unit vectors, calm excluded).
    pub mean_direction_deg: f64,
    /// Mean resultant length R in [0, 1] of the direction unit vectors.
    pub mean_resultant_length: f64,
    /// VAR(p) on the two variables (order chosen by AIC).
    pub var: Var,
    /// AIC per order 0..=maxlags from the selection.
    pub aic_by_order: Vec<f64>,
    /// Samples (hours) used.
    pub n_used: usize,
}

/// Wrap an angle to (-180, 180] deg.
pub fn wrap_deg(a: f64) -> f64 {
    let r = (a + 180.0).rem_euclid(360.0) - 180.0;
    if r == -180.0 { 180.0 } else { r }
}

/// Mean resultant angle (deg in [0, 360)) and length of the directions with finite direction and
/// positive (or unknown) speed. `None` if there is no such sample.
pub fn mean_direction_deg(dir_deg: &[f64], speed: &[f64]) -> Option<(f64, f64)> {
    let (mut s, mut c, mut n) = (0.0, 0.0, 0usize);
    for (i, &d) in dir_deg.iter().enumerate() {
        let v = speed.get(i).copied().unwrap_or(1.0);
        if d.is_finite() && !(v <= 0.0) {
            s += d.to_radians().sin();
            c += d.to_radians().cos();
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let ang = s.atan2(c).to_degrees().rem_euclid(360.0);
    Some((ang, (s * s + c * c).sqrt() / n as f64))
}

/// The two VAR variables per sample (NaN where speed, or direction of a non-calm hour, is missing).
pub fn var_variables(speed: &[f64], dir_deg: &[f64], repr: WindRepresentation, mean_dir_deg: f64) -> (Vec<f64>, Vec<f64>) {
    speed
        .iter()
        .zip(dir_deg)
        .map(|(&v, &d)| {
            let calm = v == 0.0;
            match repr {
                WindRepresentation::SpeedRelativeDirection => {
                    let rel = if calm { 0.0 } else { wrap_deg(d - mean_dir_deg) };
                    (v, if v.is_finite() { rel } else { f64::NAN })
                }
                WindRepresentation::Components => {
                    if calm {
                        (0.0, 0.0)
                    } else {
                        let r = d.to_radians();
                        (v * r.sin(), v * r.cos())
                    }
                }
            }
        })
        .unzip()
}

/// Fit the wind model on the samples in `ranges` (e.g. the runs of one season), pooling their finite
/// runs of at least `maxlags + 2` samples; order by AIC over 0..=maxlags (statsmodels select_order),
/// then OLS VAR at that order. `dir_deg` = `None` (record without direction, e.g. Jokioinen) is an
/// `InvalidInput` error: the assembler reports it as "absent".
pub fn fit_wind(
    speed_mps: &[f64],
    dir_deg: Option<&[f64]>,
    ranges: &[Range<usize>],
    repr: WindRepresentation,
    maxlags: usize,
) -> Result<WindModel, EstimateError> {
    let Some(dir) = dir_deg else {
        return Err(EstimateError::InvalidInput { model: "wind", what: "dir_deg", detail: "the record has no wind direction".into() });
    };
    if dir.len() != speed_mps.len() {
        return Err(EstimateError::InvalidInput {
            model: "wind",
            what: "dir_deg",
            detail: format!("{} directions for {} speeds", dir.len(), speed_mps.len()),
        });
    }
    let idx: Vec<usize> = ranges.iter().flat_map(|r| r.clone()).filter(|&i| i < dir.len()).collect();
    let sp: Vec<f64> = idx.iter().map(|&i| speed_mps[i]).collect();
    let di: Vec<f64> = idx.iter().map(|&i| dir[i]).collect();
    let (mean_dir, r_len) = mean_direction_deg(&di, &sp).ok_or(EstimateError::TooFewSamples { model: "wind", needed: 1, got: 0 })?;
    let (a, b) = var_variables(speed_mps, dir, repr, mean_dir);
    let both: Vec<f64> = a.iter().zip(&b).map(|(x, y)| if y.is_finite() { *x } else { f64::NAN }).collect();
    let mut runs = Vec::new();
    for r in ranges {
        runs.extend(crate::models::season::finite_runs(&both, r.clone(), maxlags + 2));
    }
    let n_used = runs.iter().map(|r| r.len()).sum();
    let segs: Vec<Vec<&[f64]>> = runs.iter().map(|r| vec![&a[r.clone()], &b[r.clone()]]).collect();
    let (p, aics) = select_order_aic(&segs, maxlags)?;
    let var = fit_var_segments(&segs, p)?;
    Ok(WindModel { representation: repr, mean_direction_deg: mean_dir, mean_resultant_length: r_len, var, aic_by_order: aics, n_used })
}

/// Simulate `n` hours of (speed m/s, direction deg in [0, 360)) from the model, starting at the VAR
/// mean. Negative simulated speeds are clipped to 0 (the Gaussian VAR does not know speed >= 0).
pub fn simulate_wind<R: rand::Rng + ?Sized>(model: &WindModel, n: usize, rng: &mut R) -> Result<(Vec<f64>, Vec<f64>), EstimateError> {
    let start = model.var.mean().unwrap_or_else(|| model.var.c.clone());
    let y = simulate_var(&model.var, n, &start, rng)?;
    let (a, b) = (&y[0], &y[1]);
    Ok(match model.representation {
        WindRepresentation::SpeedRelativeDirection => {
            a.iter().zip(b).map(|(&v, &r)| (v.max(0.0), (r + model.mean_direction_deg).rem_euclid(360.0))).unzip()
        }
        WindRepresentation::Components => a.iter().zip(b).map(|(&u, &v)| (u.hypot(v), u.atan2(v).to_degrees().rem_euclid(360.0))).unzip(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn circular_helpers() {
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
        let (m, r) = mean_direction_deg(&[350.0, 10.0, f64::NAN], &[1.0, 1.0, 1.0]).unwrap();
        assert!(m.abs() < 1e-9 || (m - 360.0).abs() < 1e-9);
        assert!((r - 10f64.to_radians().cos()).abs() < 1e-12);
        assert!(mean_direction_deg(&[10.0], &[0.0]).is_none());
    }

    #[test]
    fn known_truth_round_trip() {
        // Simulate from a known wind model, refit: the mean direction and the VAR come back within
        // 4 standard errors (coefficient se < 0.01 at n = 30000 -> 0.05 tolerance).
        let truth_var = Var {
            p: 1,
            c: vec![1.0, 0.0],
            phi: vec![vec![vec![0.8, 0.0], vec![0.0, 0.6]]],
            sigma_u: vec![vec![0.5, 0.0], vec![0.0, 100.0]],
            sigma_u_mle: vec![vec![0.5, 0.0], vec![0.0, 100.0]],
            m: 0,
            spectral_radius: 0.8,
            aic: 0.0,
        };
        let truth = WindModel {
            representation: WindRepresentation::SpeedRelativeDirection,
            mean_direction_deg: 350.0,
            mean_resultant_length: 0.0,
            var: truth_var,
            aic_by_order: vec![],
            n_used: 0,
        };
        for seed in [3u64, 4] {
            let mut rng = StdRng::seed_from_u64(seed);
            let (s, d) = simulate_wind(&truth, 30_000, &mut rng).unwrap();
            let fit = fit_wind(&s, Some(&d), std::slice::from_ref(&(0..s.len())), WindRepresentation::SpeedRelativeDirection, 4).unwrap();
            assert!(wrap_deg(fit.mean_direction_deg - 350.0).abs() < 1.0, "{fit:?}");
            assert!((fit.var.phi[0][0][0] - 0.8).abs() < 0.05, "{fit:?}");
            assert!((fit.var.phi[0][1][1] - 0.6).abs() < 0.05, "{fit:?}");
        }
        let e = fit_wind(&[1.0; 10], None, std::slice::from_ref(&(0..10)), WindRepresentation::Components, 2).unwrap_err();
        assert!(matches!(e, EstimateError::InvalidInput { what: "dir_deg", .. }));
    }
}
