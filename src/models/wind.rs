//! Wind speed and direction, thesis eq. (2.35)-(2.36): a VAR(p) on Y = [V_w, Theta_w]^T, where the
//! circular direction is first expressed relative to the mean direction mu_Theta (the "intermediate
//! step" of the thesis, after Erdem and Shi 2011 and Fisher 1993).
//!
//! Choice (default [`WindRepresentation::Components`], issue 13): the VAR runs on the wind vector
//! (u, v) = V (sin Theta, cos Theta), the east and north components of the from-direction (Erdem and
//! Shi's component approach). A vector has no seam: a wind veering from 170 to 190 deg is a small change
//! of (u, v), and a calm hour is the zero vector, not a direction. The thesis form,
//! [`WindRepresentation::SpeedRelativeDirection`] ([speed, Theta - mu_Theta wrapped to (-180, 180]],
//! parameters mu_Theta, c_w, Sigma_w, Phi_wj, Table 2.1), treats a circular variable as linear: at low
//! mean resultant length R the wrapped direction jumps by ~360 deg whenever it crosses the seam opposite
//! mu_Theta, and calm hours (direction undefined) must be given some direction. For Newark 2013 (R = 0.30)
//! 1.9 % of hourly pairs cross the seam; those jumps and the calm hours put ~2,500 of the ~3,000 deg^2
//! variance of hourly direction changes, where the real changes have ~560: a VAR fitted to that, and
//! simulated, invents the jumps. The thesis form is kept as an option for concentrated records and is
//! refused below [`MIN_RESULTANT_LENGTH`] (the error says to use `Components`). mu_Theta (Fisher 1993,
//! eq. 2.9: the mean resultant angle of the unit direction vectors, calm hours excluded) and R are
//! reported for both. Simulation: (u, v) from the VAR, speed = |(u, v)|, direction = atan2(u, v).
//!
//! A limit of the Gaussian VAR on (u, v), measured (issue 13, `tests/it/weather_simulation.rs`): simulated
//! hourly direction changes (pairs with both speeds >= 1.5 m/s) have a mean square 20-29 % above the
//! record's at Newark 2013 (DJF 670 vs 521 deg^2, MAM 826 vs 688, JJA 994 vs 806, SON 716 vs 562), while
//! the speed distribution matches. Why: the innovations are homoscedastic and isotropic-ish in (u, v), so
//! a direction change is about sigma / V: per speed class (the smaller speed of the pair; DJF, the test's
//! figures) the model's changes are too large at 1.5-3 m/s (1,581 vs 1,093 deg^2) and 3-5 m/s (457 vs
//! 385), too small at 5-8 m/s (194 vs 234) and above 8 m/s (92 vs 273), with the same shares of pairs in
//! each class (28 / 37 / 30 / 6 % against 27 / 37 / 30 / 6 %); the low-speed excess wins. The record's
//! vector innovations are heteroscedastic (DJF longest gap-free run, VAR(3): residual variance 1.8
//! m^2/s^2 at 1.5-3 m/s, 2.4 at 3-5, 4.0 at 5-8), and its direction changes fall off with the speed more
//! slowly than 1 / V. Not the cause (measured on that run, refitted in statsmodels): the VAR order (AIC's
//! 3-5; the same excess at p = 3, +26 %), the record's 10 deg direction and whole-knot speed steps
//! (observing the simulation the same way, calm below 3 kn, raises the model's figure to +53 %), and the
//! 255 variable-direction (VRB, no direction) hours, mostly at 3-6 kn, which the record's statistic drops
//! (the run has none and shows the same excess). Tried and rejected: a VAR on V^k (sin, cos) (k = 0.75:
//! direction changes -11 % but the speed quartiles 0.3-0.5 m/s off; k = 0.5: -32 %), and an innovation
//! variance linear in the lagged speed (741 against 761 deg^2: no change). A fix needs innovations whose
//! along- and cross-wind variances depend on the speed (a polar or heteroscedastic model); the test
//! bounds the excess where it is (model / record < 1.35).
//!
//! Units: speed m/s, directions deg clockwise from north, the direction the wind blows from.

use crate::models::EstimateError;
use crate::models::var::{Var, fit_var_segments, select_order_aic, simulate_var};
use std::ops::Range;

/// How the wind is put into the VAR.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WindRepresentation {
    /// [speed m/s, direction relative to the mean direction, deg in (-180, 180]] (thesis eq. 2.35);
    /// refused when R < [`MIN_RESULTANT_LENGTH`].
    SpeedRelativeDirection,
    /// [u, v] = speed (sin dir, cos dir), m/s (the default: no seam, calm = the zero vector).
    #[default]
    Components,
}

/// Smallest mean resultant length R at which [`WindRepresentation::SpeedRelativeDirection`] is fitted.
/// R = 0.5 is a circular standard deviation sqrt(-2 ln R) of 68 deg; for a wrapped normal of that spread
/// about 1 % of the directions lie beyond the seam at mu_Theta +- 180 deg (2.6 s.d.), and the share of
/// hourly pairs crossing it grows quickly below (Newark 2013, R = 0.30: 1.9 % of pairs). Below, the
/// linear VAR on the wrapped direction is mostly artefact.
pub const MIN_RESULTANT_LENGTH: f64 = 0.5;

/// Hours simulated and discarded before the first returned hour of [`simulate_wind`], so the series
/// starts from the VAR's stationary distribution (the largest companion eigenvalue of an hourly wind VAR
/// is ~0.9-0.97: 0.97^500 < 1e-6).
pub const WIND_BURN_IN: usize = 500;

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
    if repr == WindRepresentation::SpeedRelativeDirection && !(r_len >= MIN_RESULTANT_LENGTH) {
        return Err(EstimateError::InvalidInput {
            model: "wind",
            what: "wind_representation",
            detail: format!(
                "mean resultant length R = {r_len:.3} < {MIN_RESULTANT_LENGTH}: the directions have no clear mean, and a linear VAR on \
                 the direction relative to {mean_dir:.1} deg would model jumps across the +-180 deg seam; use wind_representation = \"Components\""
            ),
        });
    }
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

/// Simulate `n` hours of (speed m/s, direction deg in [0, 360)) from the model, from its stationary
/// distribution (the VAR is started at its mean and run [`WIND_BURN_IN`] hours first). Components: speed
/// |(u, v)|, direction atan2(u, v). Speed and relative direction: negative simulated speeds are clipped
/// to 0 (the Gaussian VAR does not know speed >= 0).
pub fn simulate_wind<R: rand::Rng + ?Sized>(model: &WindModel, n: usize, rng: &mut R) -> Result<(Vec<f64>, Vec<f64>), EstimateError> {
    let start = model.var.mean().unwrap_or_else(|| model.var.c.clone());
    let y = simulate_var(&model.var, n + WIND_BURN_IN, &start, rng)?;
    let (a, b) = (&y[0][WIND_BURN_IN..], &y[1][WIND_BURN_IN..]);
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

    fn truth() -> WindModel {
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
        WindModel {
            representation: WindRepresentation::SpeedRelativeDirection,
            mean_direction_deg: 350.0,
            mean_resultant_length: 0.0,
            var: truth_var,
            aic_by_order: vec![],
            n_used: 0,
        }
    }

    /// Standard error of the mean direction, deg: the relative direction is an AR(1) (phi 0.6, innovation
    /// variance 100 deg^2: sd 12.5 deg, far from the wrap), so the mean resultant angle is to first order
    /// its sample mean, of se sd sqrt((1 + phi) / ((1 - phi) n)). Checked against the spread in
    /// `mean_direction_se_matches_the_spread`.
    fn mean_direction_se(n: usize) -> f64 {
        let (phi, s2) = (0.6f64, 100.0);
        (s2 / (1.0 - phi * phi) * (1.0 + phi) / ((1.0 - phi) * n as f64)).sqrt()
    }

    #[test]
    fn known_truth_round_trip() {
        // Simulate from a known wind model, refit: the mean direction and every VAR coefficient come back
        // within their standard errors (`var::tests::ZScores`, 1 % family-wise: 3.6 se on each of 5 seeds,
        // 1.4 se on the mean over them; the VAR's statsmodels-bse formula `var::tests::coef_se`, checked
        // against the spread over replications there; the mean direction's in the test below), n = 30000:
        // phi se 0.0035 / 0.0046, so per seed 0.013 / 0.017 and on the mean 0.005 / 0.006, where the old
        // fixed 0.05 was 11-14 se on every seed; the mean direction per seed 0.5 deg, on the mean 0.2 deg,
        // where the old 1 deg was 7 se.
        let truth = truth();
        let mut zs = crate::models::var::tests::ZScores::default();
        for seed in [3u64, 4, 5, 6, 7] {
            let mut rng = StdRng::seed_from_u64(seed);
            let (s, d) = simulate_wind(&truth, 30_000, &mut rng).unwrap();
            let range = 0..s.len();
            let fit = fit_wind(&s, Some(&d), std::slice::from_ref(&range), WindRepresentation::SpeedRelativeDirection, 4).unwrap();
            zs.push("mean direction".into(), wrap_deg(fit.mean_direction_deg - 350.0), 0.0, mean_direction_se(s.len()));
            // The VAR is fitted to the direction relative to the fitted mean direction, i.e. shifted by
            // d = (0, delta) from the truth's frame: Phi is unchanged and the constant in the truth's frame is
            // c + (I - sum Phi) d. Its se, and Phi's, from the regressors of the truth's frame.
            let delta = wrap_deg(fit.mean_direction_deg - 350.0);
            let (a, b) = var_variables(&s, &d, fit.representation, 350.0);
            let cols = vec![&a[..], &b[..]];
            let (sc, sp) = crate::models::var::tests::coef_se(std::slice::from_ref(&cols), &fit.var);
            let phis = |r: usize, c: usize| fit.var.phi.iter().map(|m| m[r][c]).sum::<f64>();
            for r in 0..2 {
                let c_truth_frame = fit.var.c[r] + (f64::from(u8::from(r == 1)) - phis(r, 1)) * delta;
                zs.push(format!("c[{r}] in the truth's frame"), c_truth_frame, truth.var.c[r], sc[r]);
                for c in 0..2 {
                    zs.push(format!("phi[0][{r}][{c}]"), fit.var.phi[0][r][c], truth.var.phi[0][r][c], sp[0][r][c]);
                }
            }
            // Orders above the truth's 1 (when AIC overfits) have coefficients 0 within 3.8 se.
            for j in 1..fit.var.p {
                for r in 0..2 {
                    for c in 0..2 {
                        let z = fit.var.phi[j][r][c] / sp[j][r][c];
                        assert!(z.abs() < 3.8, "seed {seed}: phi[{j}][{r}][{c}] {} ({z:.2} se)", fit.var.phi[j][r][c]);
                    }
                }
            }
        }
        zs.check();
        let e = fit_wind(&[1.0; 10], None, std::slice::from_ref(&(0..10)), WindRepresentation::Components, 2).unwrap_err();
        assert!(matches!(e, EstimateError::InvalidInput { what: "dir_deg", .. }));
    }

    /// The mean direction's se formula is its sampling error: over 300 replications of n = 3000 the spread
    /// of the fitted mean direction agrees with the formula within 3 se of a sample sd (3 / sqrt(2 (R - 1))
    /// = 12 %; an se off by 2x fails) and its mean is the truth within 3 sd / sqrt(R).
    #[test]
    fn mean_direction_se_matches_the_spread() {
        let truth = truth();
        let (reps, n) = (300, 3000);
        let mut rng = StdRng::seed_from_u64(9);
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..reps {
            let (s, d) = simulate_wind(&truth, n, &mut rng).unwrap();
            let (m, _) = mean_direction_deg(&d, &s).unwrap();
            let e = wrap_deg(m - 350.0);
            s1 += e;
            s2 += e * e;
        }
        let r = reps as f64;
        let mean = s1 / r;
        let sd = ((s2 - r * mean * mean) / (r - 1.0)).sqrt();
        let se = mean_direction_se(n);
        assert!((sd / se - 1.0).abs() < 3.0 / (2.0 * (r - 1.0)).sqrt(), "spread {sd} deg vs se {se} deg");
        assert!(mean.abs() < 3.0 * sd / r.sqrt(), "mean error {mean} deg (sd {sd})");
    }

    #[test]
    fn components_round_trip_and_low_r_refused() {
        // A vector VAR(1) whose mean (1, 0.5) m/s is small against its spread (s.d. ~2.3 m/s): directions
        // of every sector, R ~ 0.2, calm-like weak hours. Components recovers Phi within 4 s.e.
        // sqrt((1 - phi^2) / n) (n = 30000: 0.012 for phi 0.9); the thesis form is refused.
        let truth = WindModel {
            representation: WindRepresentation::Components,
            mean_direction_deg: 0.0,
            mean_resultant_length: 0.0,
            var: Var {
                p: 1,
                c: vec![0.1, 0.05],
                phi: vec![vec![vec![0.9, 0.0], vec![0.0, 0.9]]],
                sigma_u: vec![vec![1.0, 0.2], vec![0.2, 1.0]],
                sigma_u_mle: vec![vec![1.0, 0.2], vec![0.2, 1.0]],
                m: 0,
                spectral_radius: 0.9,
                aic: 0.0,
            },
            aic_by_order: vec![],
            n_used: 0,
        };
        let mut rng = StdRng::seed_from_u64(9);
        let (s, d) = simulate_wind(&truth, 30_000, &mut rng).unwrap();
        assert!(s.iter().all(|v| *v >= 0.0) && d.iter().all(|v| (0.0..360.0).contains(v)));
        let whole = 0..s.len();
        let all = std::slice::from_ref(&whole);
        let fit = fit_wind(&s, Some(&d), all, WindRepresentation::Components, 4).unwrap();
        assert!(fit.mean_resultant_length < 0.5, "{fit:?}");
        let se = 4.0 * ((1.0 - 0.81) / 30_000f64).sqrt();
        for (r, c, want) in [(0, 0, 0.9), (1, 1, 0.9), (0, 1, 0.0), (1, 0, 0.0)] {
            assert!((fit.var.phi[0][r][c] - want).abs() < se, "phi[{r}][{c}] {fit:?}");
        }
        let e = fit_wind(&s, Some(&d), all, WindRepresentation::SpeedRelativeDirection, 4).unwrap_err();
        assert!(e.to_string().contains("Components"), "{e}");
    }
}
