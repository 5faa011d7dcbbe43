//! Topography: Gaussian AR(1) of the road grade over the distance grid (thesis eq. 2.22-2.24,
//! Johannesson, Podgórski, Rychlik 2017).
//!
//! `Y_k = c + phi Y_{k-1} + e_k`, `e_k ~ N(0, sigma_e^2)`, k = grid cell. The thesis writes eq. 2.22 without
//! intercept (zero-mean grade); we fit the intercept as well (the mean grade of a mission is not exactly zero)
//! and report it. Hill length (eq. 2.23) `L_h = 4 pi L_s / (pi - 2 arcsin phi)`, i.e. `phi = cos(2 pi L_s / L_h)`;
//! topography amplitude (eq. 2.24) `sigma_Y^2 = sigma_e^2 / (1 - phi^2)`. phi depends on the grid spacing L_s
//! (notes sect. 6): it is stored with L_s; on another spacing L' it becomes `phi^(L'/L_s)`.
//!
//! Estimation: pooled OLS (statsmodels `AutoReg(lags=1, trend='c')` per segment, one common parameter set)
//! over the finite segments of the grade signal: NaN cells split the record, no difference spans a gap.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::grid::finite_segments;
use super::topography_kalman::{derived_se, fit_altitude_topography};
use super::{Fit, RoadEstimateError, UsedUnit};
use crate::models::EstimateError;
use crate::models::ar1::{self, Ar1};

/// Fitted topography model (eq. 2.22-2.24). Grades in %.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Topography {
    /// Grid spacing L_s the model refers to, m.
    pub spacing_m: f64,
    /// AR coefficient phi_Y (eq. 2.22) at spacing L_s.
    pub phi: f64,
    /// Asymptotic standard error of phi, `sqrt((1 - phi^2) / n)`.
    pub phi_se: f64,
    /// Innovation variance sigma_eY^2, %^2.
    pub sigma2_e_pct2: f64,
    /// Intercept c, %.
    pub c_pct: f64,
    /// Mean grade c / (1 - phi), %.
    pub mean_pct: f64,
    /// Topography amplitude sigma_Y^2 = sigma_e^2 / (1 - phi^2) (eq. 2.24), %^2.
    pub variance_pct2: f64,
    /// Hill length L_h (eq. 2.23), m.
    pub hill_length_m: f64,
    /// Plain (population) variance of the fitted cells about their mean, %^2, for comparison with eq. 2.24.
    pub sample_variance_pct2: f64,
    /// Number of finite segments pooled.
    pub n_segments: usize,
    /// Which estimator produced the parameters (absent in files written before it existed: `grade_ols`).
    #[serde(default)]
    pub method: TopographyMethod,
    /// Standard error of sigma_e^2, %^2 (OLS: `sigma_e^2 sqrt(2 / n)`; altitude fit: observed information).
    #[serde(default)]
    pub sigma2_e_se_pct2: f64,
    /// Standard error of sigma_Y^2, %^2 (delta method; OLS: `sqrt(2 (1 + phi^2) / (n (1 - phi^2))) sigma_Y^2`).
    #[serde(default)]
    pub variance_se_pct2: f64,
    /// Standard error of the mean grade, % (OLS: `sqrt(sigma_Y^2 (1 + phi) / (n (1 - phi)))`).
    #[serde(default)]
    pub mean_se_pct: f64,
    /// Standard error of L_h by the delta method from se(phi), m.
    #[serde(default)]
    pub hill_length_se_m: f64,
    /// Altitude-noise part of the altitude state-space fit (None for the grade fit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<AltitudeNoise>,
}

/// Estimator of the topography parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TopographyMethod {
    /// Pooled OLS of the AR(1) on the grid grade: right for a noise-free grade (e.g. an imported VECTO cycle),
    /// biased by GNSS altitude noise.
    #[default]
    GradeOls,
    /// Exact Kalman-filter likelihood of the altitude with the grade AR(1) as its derivative and white altitude
    /// noise estimated jointly (`topography_kalman`).
    AltitudeKalman,
}

/// Noise and likelihood facts of the altitude state-space fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AltitudeNoise {
    /// Noise variance of the grid altitude at the used points, m^2 (ingest's smoothed altitude: about
    /// `s^2 sum l_j^2` for fix noise s^2 and the smoother's intercept weights l_j).
    pub noise_var_m2: f64,
    /// Its standard error (observed information), m^2; None at the boundary 0 (nearly noise-free altitude).
    pub noise_var_se_m2: Option<f64>,
    /// Distance between used altitude observations, m (a whole number of cells).
    pub obs_spacing_m: f64,
    /// Altitude observations in the likelihood.
    pub n_obs: usize,
    /// Maximised log-likelihood.
    pub loglike: f64,
}

/// Hill length `L_h = 4 pi L_s / (pi - 2 arcsin phi)` (eq. 2.23), m.
pub fn hill_length_m(phi: f64, spacing_m: f64) -> f64 {
    4.0 * std::f64::consts::PI * spacing_m / (std::f64::consts::PI - 2.0 * phi.clamp(-1.0, 1.0).asin())
}

/// Inverse of eq. 2.23: `phi = cos(2 pi L_s / L_h)`.
pub fn phi_from_hill_length(hill_length_m: f64, spacing_m: f64) -> f64 {
    (2.0 * std::f64::consts::PI * spacing_m / hill_length_m).cos()
}

/// phi of the same process on another grid spacing: `phi^(to / from)` (notes sect. 6; phi > 0).
pub fn phi_at_spacing(phi: f64, from_spacing_m: f64, to_spacing_m: f64) -> f64 {
    phi.powf(to_spacing_m / from_spacing_m)
}

/// Fit from a grade grid signal (NaN = missing): splits at NaN and pools.
/// `min_samples`: fewer regression pairs (grade differences) gives `NotFitted`; `n_used` counts those pairs.
pub fn fit_topography(grade_pct: &[f64], spacing_m: f64, min_samples: usize) -> Result<Fit<Topography>, RoadEstimateError> {
    fit_topography_segments(&[grade_pct], spacing_m, min_samples)
}

/// Fit from finite segments (e.g. the runs of one road type, each split at NaN).
pub fn fit_topography_segments(segments: &[&[f64]], spacing_m: f64, min_samples: usize) -> Result<Fit<Topography>, RoadEstimateError> {
    let mut segs: Vec<&[f64]> = Vec::new();
    for s in segments {
        if let Some(index) = s.iter().position(|x| x.is_infinite()) {
            return Err(EstimateError::NonFinite { model: "topography", index }.into());
        }
        for r in finite_segments(s) {
            if r.len() >= 2
                && let Some(p) = s.get(r)
            {
                segs.push(p);
            }
        }
    }
    let pairs: usize = segs.iter().map(|s| s.len() - 1).sum();
    if pairs < min_samples.max(3) {
        return Ok(Fit::not_fitted(format!("{pairs} grade differences, need at least {}", min_samples.max(3))));
    }
    let m: Ar1 = match ar1::fit_ols_segments(&segs) {
        Ok(m) => m,
        Err(EstimateError::Singular { detail, .. }) => return Ok(Fit::not_fitted(format!("constant grade: {detail}"))),
        Err(EstimateError::NotStationary { detail, .. }) => {
            return Ok(Fit::not_fitted(format!("AR(1) estimate not stationary: {detail}")));
        }
        Err(e) => return Err(e.into()),
    };
    let sample_var = sample_variance(&segs);
    let n = pairs as f64;
    let p2 = m.phi * m.phi;
    let var = m.variance();
    let phi_se = ((1.0 - p2) / n).sqrt();
    Ok(Fit::Fitted {
        params: Topography {
            spacing_m,
            phi: m.phi,
            phi_se,
            sigma2_e_pct2: m.sigma2_e,
            c_pct: m.c,
            mean_pct: m.mean(),
            variance_pct2: var,
            hill_length_m: hill_length_m(m.phi, spacing_m),
            sample_variance_pct2: sample_var,
            n_segments: segs.len(),
            method: TopographyMethod::GradeOls,
            sigma2_e_se_pct2: m.sigma2_e * (2.0 / n).sqrt(),
            variance_se_pct2: (2.0 * (1.0 + p2) / (n * (1.0 - p2))).sqrt() * var,
            mean_se_pct: (var * (1.0 + m.phi) / (n * (1.0 - m.phi))).sqrt(),
            hill_length_se_m: hill_length_slope(m.phi, spacing_m) * phi_se,
            altitude: None,
        },
        n_used: pairs as u64,
        unit: UsedUnit::Samples,
    })
}

fn sample_variance(segs: &[&[f64]]) -> f64 {
    let cells: usize = segs.iter().map(|s| s.len()).sum();
    let mean = segs.iter().flat_map(|s| s.iter()).sum::<f64>() / cells as f64;
    segs.iter().flat_map(|s| s.iter()).map(|x| (x - mean) * (x - mean)).sum::<f64>() / cells as f64
}

/// dL_h / dphi of eq. 2.23, m.
fn hill_length_slope(phi: f64, spacing_m: f64) -> f64 {
    hill_length_m(phi, spacing_m) * 2.0 / ((1.0 - phi * phi).sqrt() * (std::f64::consts::PI - 2.0 * phi.asin()))
}

/// Fit from the grid altitude (m, NaN = missing) by the exact state-space likelihood (`topography_kalman`):
/// grade AR(1) per cell, altitude its integral, white altitude noise estimated jointly. `altitude` and `grade`
/// are matching segments (same cells; e.g. the runs of one road type); every finite run of the altitude starts
/// afresh (outages, mission separators). `obs_spacing_m`: used altitude points at least this far apart
/// (at least ingest's `grade_window_m`, see the module doc of `topography_kalman`). `smoothing_window_m`:
/// full width of the tricube smoother that made the grid altitude (ingest's `grade_window_m`; 0 = raw
/// altitude), modelled in the observation equation. `min_samples`: fewest
/// grid cells spanned by the used altitude observations (the grade fit's `min_ar1_samples` in the same unit).
/// The grade only gives `sample_variance_pct2` (for comparison).
pub fn fit_topography_altitude(
    altitude: &[&[f64]],
    grade: &[&[f64]],
    spacing_m: f64,
    obs_spacing_m: f64,
    smoothing_window_m: f64,
    min_samples: usize,
) -> Result<Fit<Topography>, RoadEstimateError> {
    for s in altitude.iter().chain(grade) {
        if let Some(index) = s.iter().position(|x| x.is_infinite()) {
            return Err(EstimateError::NonFinite { model: "topography", index }.into());
        }
    }
    let f = match fit_altitude_topography(altitude, spacing_m, obs_spacing_m, smoothing_window_m, min_samples) {
        Ok(f) => f,
        Err(reason) => return Ok(Fit::not_fitted(format!("altitude state-space fit: {reason}"))),
    };
    let p = f.params;
    let se = derived_se(&f, spacing_m).unwrap_or([f64::NAN; 6]);
    if [se[0], se[1], se[3], se[4], se[5]].iter().any(|v| !v.is_finite()) {
        return Ok(Fit::not_fitted(format!(
            "altitude state-space fit: observed information not positive definite at phi {}, sigma_e^2 {} %^2, noise {} m^2",
            p.phi, p.sigma2_e, p.sigma2_n
        )));
    }
    // The grade's correlation is not identified when the SE of atanh(phi) (the scale the likelihood was
    // maximised on; atanh phi ~ ln(2 / (1 - phi)) / 2) exceeds 1, i.e. (1 - phi) uncertain by a factor of
    // e^2 either way: seen on a 12 km sample mission (phi 0.21, se(phi) 349, L_h 46 m). Such an estimate says
    // the data do not tell, not that the road has 46 m hills.
    let se_atanh = se[0] / (1.0 - p.phi * p.phi);
    if !(se_atanh <= 1.0) {
        return Ok(Fit::not_fitted(format!(
            "altitude state-space fit: grade correlation not identified by the altitude (phi {:.4}, se of atanh phi \
             {se_atanh:.2} > 1): too little altitude data",
            p.phi
        )));
    }
    let gsegs: Vec<&[f64]> = grade.iter().flat_map(|&s| finite_segments(s).into_iter().filter_map(move |r| s.get(r))).collect();
    let sample_var = if gsegs.is_empty() { p.sigma2_e / (1.0 - p.phi * p.phi) } else { sample_variance(&gsegs) };
    Ok(Fit::Fitted {
        params: Topography {
            spacing_m,
            phi: p.phi,
            phi_se: se[0],
            sigma2_e_pct2: p.sigma2_e,
            c_pct: p.mean * (1.0 - p.phi),
            mean_pct: p.mean,
            variance_pct2: p.sigma2_e / (1.0 - p.phi * p.phi),
            hill_length_m: hill_length_m(p.phi, spacing_m),
            sample_variance_pct2: sample_var,
            n_segments: f.n_segments,
            method: TopographyMethod::AltitudeKalman,
            sigma2_e_se_pct2: se[1],
            variance_se_pct2: se[4],
            mean_se_pct: se[3],
            hill_length_se_m: se[5],
            altitude: Some(AltitudeNoise {
                noise_var_m2: p.sigma2_n,
                noise_var_se_m2: se[2].is_finite().then_some(se[2]),
                obs_spacing_m: f.step_cells as f64 * spacing_m,
                n_obs: f.n_obs,
                loglike: f.loglike,
            }),
        },
        n_used: f.n_obs as u64,
        unit: UsedUnit::Samples,
    })
}

/// Simulate `n_cells` grade values (%) on the model's spacing, starting from the stationary distribution.
pub fn simulate_topography<R: Rng + ?Sized>(model: &Topography, n_cells: usize, rng: &mut R) -> Vec<f64> {
    let ar = Ar1 { c: model.c_pct, phi: model.phi, sigma2_e: model.sigma2_e_pct2, n: 0 };
    let x0 = Normal::new(model.mean_pct, model.variance_pct2.max(0.0).sqrt()).map_or(model.mean_pct, |d| d.sample(rng));
    ar1::simulate(&ar, n_cells, x0, rng)
}

/// A topography model from thesis parameters (L_h, sigma_Y^2, mean) on spacing L_s (for synthesis and tests).
pub fn topography_from_hill(hill_length_m: f64, variance_pct2: f64, mean_pct: f64, spacing_m: f64) -> Topography {
    let phi = phi_from_hill_length(hill_length_m, spacing_m);
    Topography {
        spacing_m,
        phi,
        phi_se: 0.0,
        sigma2_e_pct2: variance_pct2 * (1.0 - phi * phi),
        c_pct: mean_pct * (1.0 - phi),
        mean_pct,
        variance_pct2,
        hill_length_m,
        sample_variance_pct2: variance_pct2,
        n_segments: 0,
        method: TopographyMethod::GradeOls,
        sigma2_e_se_pct2: 0.0,
        variance_se_pct2: 0.0,
        mean_se_pct: 0.0,
        hill_length_se_m: 0.0,
        altitude: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn hill_length_formula() {
        // notes sect. 6: phi 0.5 -> L_h / L_s = 6, phi 0.9 -> 13.93.
        assert!((hill_length_m(0.5, 1.0) - 6.0).abs() < 1e-12);
        assert!((hill_length_m(0.9, 1.0) - 13.93).abs() < 0.01);
        assert!((phi_from_hill_length(hill_length_m(0.97, 10.0), 10.0) - 0.97).abs() < 1e-12);
        assert!((phi_at_spacing(0.9, 10.0, 20.0) - 0.81).abs() < 1e-12);
    }

    /// Known truth: L_h = 400 m on a 10 m grid (phi = cos(2 pi / 40) = 0.9877), sigma_Y^2 = 4 %^2, mean 0.3 %,
    /// 100 000 cells cut by 20 NaN gaps; 5 seeds. Tolerance 4 asymptotic s.e.: phi: sqrt((1-phi^2)/n);
    /// sigma_Y^2: sqrt(2 (1+phi^2) / (n (1-phi^2))) sigma_Y^2; L_h by the delta method from phi.
    #[test]
    fn known_truth_topography() {
        let truth = topography_from_hill(400.0, 4.0, 0.3, 10.0);
        for seed in 20..25u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let mut g = simulate_topography(&truth, 100_000, &mut rng);
            for k in 1..=20 {
                for c in g.iter_mut().skip(k * 4_700).take(30) {
                    *c = f64::NAN;
                }
            }
            let Fit::Fitted { params: m, n_used, .. } = fit_topography(&g, 10.0, 100).unwrap() else { panic!() };
            assert_eq!(m.n_segments, 21);
            let n = n_used as f64;
            let p = truth.phi;
            let se_phi = ((1.0 - p * p) / n).sqrt();
            assert!((m.phi - p).abs() < 4.0 * se_phi, "seed {seed}: phi {} vs {p}", m.phi);
            let se_v = (2.0 * (1.0 + p * p) / (n * (1.0 - p * p))).sqrt() * 4.0;
            assert!((m.variance_pct2 - 4.0).abs() < 4.0 * se_v, "seed {seed}: var {}", m.variance_pct2);
            let dldphi = truth.hill_length_m * 2.0 / ((1.0 - p * p).sqrt() * (std::f64::consts::PI - 2.0 * p.asin()));
            assert!((m.hill_length_m - 400.0).abs() < 4.0 * dldphi * se_phi, "seed {seed}: L_h {}", m.hill_length_m);
        }
    }

    #[test]
    fn too_short_or_constant_is_not_fitted() {
        assert!(!fit_topography(&[1.0, f64::NAN, 2.0, f64::NAN], 10.0, 10).unwrap().is_fitted());
        assert!(!fit_topography(&[1.0; 100], 10.0, 10).unwrap().is_fitted());
        assert!(fit_topography(&[1.0, f64::INFINITY, 2.0, 3.0, 4.0, 1.0], 10.0, 1).is_err());
    }
}
