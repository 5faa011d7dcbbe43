//! Topography: Gaussian AR(1) of the road grade over the distance grid (thesis eq. 2.22-2.24,
//! Johannesson, Podgórski, Rychlik 2017).
//!
//! `Y_k = c + phi Y_{k-1} + e_k`, `e_k ~ N(0, sigma_e^2)`, k = grid cell. The thesis writes eq. 2.22 without
//! intercept (zero-mean grade); we fit the intercept as well (the mean grade of a mission is not exactly zero)
//! and report it. Hill length (eq. 2.23) `L_h = 4 pi L_s / (pi - 2 arcsin phi)`, i.e. `phi = cos(2 pi L_s / L_h)`;
//! topography amplitude (eq. 2.24) `sigma_Y^2 = sigma_e^2 / (1 - phi^2)`.
//!
//! **Estimation from the grade** (a noise-free grade, e.g. an imported VECTO cycle): pooled Yule-Walker
//! over the finite segments of the grade signal (NaN cells split the record, no product spans a gap):
//! mean m over all N cells, `r_0 = sum (y - m)^2 / N`, `r_1 = sum_within (y_k - m)(y_{k+1} - m) / P` over
//! the P within-segment pairs, `phi = r_1 / r_0`, `sigma_Y^2 = r_0`, `sigma_e^2 = r_0 (1 - phi^2)`
//! (= statsmodels `yule_walker(order=1, method="adjusted")` on one segment). Dividing r_1 by N instead (the
//! "mle" variant) shrinks phi by the factor `1 - segments / N`: for road-type runs of about 1000 cells
//! that is as much as 4 standard errors of phi near 1 (seen in the synth round trip). The same moments give the bird's-eye view's class
//! (`classify::mission::topography_ar1` calls [`grade_moments`]), so the sOC and the class report one
//! sigma_Y^2. The first version fitted OLS (statsmodels `AutoReg`): on a mission only a few hill lengths
//! long its phi comes close to 1 and the implied `sigma_e^2 / (1 - phi^2)` is unstable (a 32 km rural stretch
//! of the VECTO RegionalDelivery cycle: 12.6 %^2 for a grade variance of 5.4; also phi >= 1, no fit at all),
//! so synthetic roads came out hillier than the record (issue 10). Yule-Walker is always stationary and its
//! sigma_Y^2 is the record's grade variance, so a simulation reproduces it. OLS stays available
//! ([`fit_topography_ols`]) for comparison.
//!
//! **Grid spacing** (ours): the thesis's parameters are (L_h, sigma_Y^2) (Table 2.1); phi is their
//! discretisation on the grid, `phi = cos(2 pi L_s / L_h)`. The model moved to another spacing L' keeps L_h
//! and sigma_Y^2: `phi' = cos(2 pi L' / L_h)` ([`phi_at_spacing`]). A road's grade is smooth over the grid
//! spacing (vertical curves, ingest's smoothed altitude, a VECTO cycle's segments), and for a smooth grade
//! eq. 2.23 (twice the mean distance between sign changes of the sampled grade, exact for any Gaussian
//! sequence) gives the same L_h on a 10 m and on a 20 m grid (the known-truth test below). The first version
//! used `phi^(L'/L_s)`, the rule of a grade that is itself an AR(1) in continuous distance (a rough,
//! nowhere-differentiable path): on it L_h grows like sqrt(L_s) (400 m at 10 m became 567 m at 20 m).

use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::grid::finite_segments;
use super::topography_interval::{IntervalRules, TopographyIntervals, topography_intervals};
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
    /// 95 % intervals of phi, sigma_Y^2 and L_h by inverting the estimator's simulated distribution on the
    /// record's own layout (`topography_interval`; grade fits only, absent when turned off or too long).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intervals: Option<TopographyIntervals>,
}

/// Estimator of the topography parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TopographyMethod {
    /// Pooled OLS of the AR(1) on the grid grade (the first version's estimator; files written before
    /// `method` existed).
    #[default]
    GradeOls,
    /// Pooled Yule-Walker on the grid grade: right for a noise-free grade (e.g. an imported VECTO cycle),
    /// biased by GNSS altitude noise; sigma_Y^2 = the grade's sample variance (module doc).
    GradeYuleWalker,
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

/// phi of the same road on another grid spacing: L_h and sigma_Y^2 kept, `phi' = cos(2 pi L' / L_h)` =
/// `cos((L' / L_s) arccos phi)` (module doc). A spacing beyond L_h / 2 cannot hold a hill: phi' = -1 there.
pub fn phi_at_spacing(phi: f64, from_spacing_m: f64, to_spacing_m: f64) -> f64 {
    ((to_spacing_m / from_spacing_m) * phi.clamp(-1.0, 1.0).acos()).min(std::f64::consts::PI).cos()
}

/// Pooled moments of a grade signal's finite segments (module doc): cells, pairs, mean, r_0, r_1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradeMoments {
    /// Finite cells.
    pub n_cells: usize,
    /// Within-segment pairs (the AR(1)'s regression pairs).
    pub n_pairs: usize,
    /// Finite runs of at least two cells (the ones with pairs).
    pub n_segments: usize,
    /// Mean grade over the cells, %.
    pub mean: f64,
    /// Lag-0 autocovariance (population variance), %^2.
    pub r0: f64,
    /// Lag-1 autocovariance: the within-segment products divided by their number (the pairs), %^2.
    pub r1: f64,
}

impl GradeMoments {
    /// Yule-Walker phi = r_1 / r_0.
    pub fn phi(&self) -> f64 {
        self.r1 / self.r0
    }
}

fn finite_segs<'a>(segments: &[&'a [f64]], min_len: usize) -> Result<Vec<&'a [f64]>, RoadEstimateError> {
    let mut segs: Vec<&[f64]> = Vec::new();
    for s in segments {
        if let Some(index) = s.iter().position(|x| x.is_infinite()) {
            return Err(EstimateError::NonFinite { model: "topography", index }.into());
        }
        for r in finite_segments(s) {
            if r.len() >= min_len
                && let Some(p) = s.get(r)
            {
                segs.push(p);
            }
        }
    }
    Ok(segs)
}

/// The pooled moments of the finite runs of `segments` (NaN = missing): every finite cell in the mean and
/// r_0, the within-run pairs in r_1.
pub fn grade_moments(segments: &[&[f64]]) -> Result<GradeMoments, RoadEstimateError> {
    let segs = finite_segs(segments, 1)?;
    let n_cells: usize = segs.iter().map(|s| s.len()).sum();
    let n = n_cells.max(1) as f64;
    let mean = segs.iter().flat_map(|s| s.iter()).sum::<f64>() / n;
    let r0 = segs.iter().flat_map(|s| s.iter()).map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    let n_pairs = n_cells - segs.len();
    let r1 = segs.iter().flat_map(|s| s.windows(2)).map(|w| (w[0] - mean) * (w[1] - mean)).sum::<f64>() / n_pairs.max(1) as f64;
    let n_segments = segs.iter().filter(|s| s.len() >= 2).count();
    Ok(GradeMoments { n_cells, n_pairs, n_segments, mean, r0, r1 })
}

/// Fit from a grade grid signal (NaN = missing): splits at NaN and pools (Yule-Walker, module doc).
/// `min_samples`: fewer regression pairs (grade differences) gives `NotFitted`; `n_used` counts those pairs.
pub fn fit_topography(grade_pct: &[f64], spacing_m: f64, min_samples: usize) -> Result<Fit<Topography>, RoadEstimateError> {
    fit_topography_segments(&[grade_pct], spacing_m, min_samples)
}

/// Fit from finite segments (e.g. the runs of one road type, each split at NaN) by pooled Yule-Walker.
pub fn fit_topography_segments(segments: &[&[f64]], spacing_m: f64, min_samples: usize) -> Result<Fit<Topography>, RoadEstimateError> {
    fit_topography_segments_with(segments, spacing_m, min_samples, &IntervalRules { simulations: 0, ..IntervalRules::default() })
}

/// [`fit_topography_segments`] with the 95 % intervals of `topography_interval` simulated by `rules`
/// (none when `rules.simulations` is 0).
pub fn fit_topography_segments_with(
    segments: &[&[f64]],
    spacing_m: f64,
    min_samples: usize,
    rules: &IntervalRules,
) -> Result<Fit<Topography>, RoadEstimateError> {
    let fit = fit_topography_segments_plain(segments, spacing_m, min_samples)?;
    Ok(match fit {
        Fit::Fitted { mut params, n_used, unit } => {
            let layout: Vec<usize> = finite_segs(segments, 1)?.iter().map(|s| s.len()).collect();
            params.intervals = topography_intervals(&layout, params.phi, params.variance_pct2, spacing_m, rules);
            Fit::Fitted { params, n_used, unit }
        }
        other => other,
    })
}

fn fit_topography_segments_plain(segments: &[&[f64]], spacing_m: f64, min_samples: usize) -> Result<Fit<Topography>, RoadEstimateError> {
    let m = grade_moments(segments)?;
    let pairs = m.n_pairs;
    if pairs < min_samples.max(3) {
        return Ok(Fit::not_fitted(format!("{pairs} grade differences, need at least {}", min_samples.max(3))));
    }
    if !(m.r0 > 0.0) {
        return Ok(Fit::not_fitted("constant grade: no topography variance to estimate"));
    }
    let phi = m.phi();
    if !(phi.abs() < 1.0) {
        return Ok(Fit::not_fitted(format!("Yule-Walker phi {phi} not stationary")));
    }
    let var = m.r0;
    let ar = Ar1 { c: m.mean * (1.0 - phi), phi, sigma2_e: var * (1.0 - phi * phi), n: pairs };
    Ok(Fit::Fitted {
        params: topography_params(&ar, var, spacing_m, pairs, m.r0, m.n_segments, TopographyMethod::GradeYuleWalker),
        n_used: pairs as u64,
        unit: UsedUnit::Samples,
    })
}

/// The parameters and their asymptotic standard errors of a grade AR(1) fitted on `pairs` pairs.
fn topography_params(m: &Ar1, var: f64, spacing_m: f64, pairs: usize, sample_var: f64, n_segments: usize, method: TopographyMethod) -> Topography {
    let n = pairs as f64;
    let p2 = m.phi * m.phi;
    let phi_se = ((1.0 - p2) / n).sqrt();
    Topography {
        spacing_m,
        phi: m.phi,
        phi_se,
        sigma2_e_pct2: m.sigma2_e,
        c_pct: m.c,
        mean_pct: m.c / (1.0 - m.phi),
        variance_pct2: var,
        hill_length_m: hill_length_m(m.phi, spacing_m),
        sample_variance_pct2: sample_var,
        n_segments,
        method,
        sigma2_e_se_pct2: m.sigma2_e * (2.0 / n).sqrt(),
        variance_se_pct2: (2.0 * (1.0 + p2) / (n * (1.0 - p2))).sqrt() * var,
        mean_se_pct: (var * (1.0 + m.phi) / (n * (1.0 - m.phi))).sqrt(),
        hill_length_se_m: hill_length_slope(m.phi, spacing_m) * phi_se,
        altitude: None,
        intervals: None,
    }
}

/// The first version's estimator, for comparison: pooled OLS (statsmodels `AutoReg(lags=1, trend='c')` per
/// segment, one common parameter set); `NotFitted` when phi is not below 1.
pub fn fit_topography_ols(segments: &[&[f64]], spacing_m: f64, min_samples: usize) -> Result<Fit<Topography>, RoadEstimateError> {
    let segs = finite_segs(segments, 2)?;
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
    let p = topography_params(&m, m.variance(), spacing_m, pairs, sample_variance(&segs), segs.len(), TopographyMethod::GradeOls);
    Ok(Fit::Fitted { params: p, n_used: pairs as u64, unit: UsedUnit::Samples })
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
            intervals: None,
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
        intervals: None,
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
        // L_h kept: cos(2 arccos 0.9) = 2 0.9^2 - 1.
        assert!((phi_at_spacing(0.9, 10.0, 20.0) - 0.62).abs() < 1e-12);
        let phi = phi_from_hill_length(400.0, 10.0);
        assert!((hill_length_m(phi_at_spacing(phi, 10.0, 20.0), 20.0) - 400.0).abs() < 1e-9);
        assert_eq!(phi_at_spacing(phi, 10.0, 300.0), -1.0);
    }

    /// A smooth known-truth road: white noise on a 2 m base grid convolved with a Gaussian kernel of s.d.
    /// s = 56.3 m, so the grade's correlation is exactly `exp(-d^2 / (4 s^2))` and its Rice hill length
    /// (twice the mean distance between zero crossings) `2 pi sqrt(2) s` = 500 m; eq. 2.23 on the sampled
    /// grade gives 2 pi L_s / arccos(rho(L_s)): 499.9 m at 10 m and 499.6 m at 20 m. Scaled to sigma_Y^2 =
    /// 4 %^2, 1200 km, sampled at 10 m and at 20 m (every fifth and tenth base point), 4 seeds.
    /// Checked (bounds about 4 s.d. of the spread over seeds, measured on 8 seeds with numpy: L_h 0.9 %,
    /// sigma_Y^2 1.5 % = sqrt(2 int rho^2 / length) with int rho^2 = s sqrt(2 pi)): both fits' L_h within 4 %
    /// of the truth; the two fits of the same road within 1 % of each other (they share the road: measured
    /// -0.40 to -0.45 %, the Yule-Walker bias of phi); the 10 m model moved to 20 m by `phi_at_spacing` within
    /// 1 % of the 20 m fit's L_h while the first version's `phi^2` rule is 41 % off (> 30 % asserted); sigma_Y^2
    /// of both within 6 % of the truth and 0.5 % of each other (the 20 m cells are a subset of the 10 m).
    #[test]
    fn hill_length_and_variance_do_not_depend_on_the_grid() {
        let s = 500.0 / (2.0 * std::f64::consts::PI * 2f64.sqrt());
        let base = 2.0;
        let half = (4.0 * s / base).ceil() as usize;
        let w: Vec<f64> = (0..=2 * half).map(|j| (-((j as f64 - half as f64) * base).powi(2) / (2.0 * s * s)).exp()).collect();
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let n_base = 600_000usize;
        for seed in 60..64u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let z: Vec<f64> = (0..n_base + 2 * half).map(|_| rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng)).collect();
            let g: Vec<f64> = (0..n_base).map(|i| 2.0 * z[i..i + w.len()].iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / norm).collect();
            let g10: Vec<f64> = g.iter().step_by(5).copied().collect();
            let g20: Vec<f64> = g.iter().step_by(10).copied().collect();
            let f10 = *fit_topography(&g10, 10.0, 100).unwrap().params().unwrap();
            let f20 = *fit_topography(&g20, 20.0, 100).unwrap().params().unwrap();
            let truth = |ls: f64| 2.0 * std::f64::consts::PI * ls / (-(ls * ls) / (4.0 * s * s)).exp().acos();
            eprintln!(
                "seed {seed}: L_h {:.1} m at 10 m (truth {:.1}), {:.1} m at 20 m (truth {:.1}); 10 m model at 20 m {:.1} m (old rule {:.1}); sigma_Y^2 {:.4} / {:.4}",
                f10.hill_length_m,
                truth(10.0),
                f20.hill_length_m,
                truth(20.0),
                hill_length_m(phi_at_spacing(f10.phi, 10.0, 20.0), 20.0),
                hill_length_m(f10.phi * f10.phi, 20.0),
                f10.variance_pct2,
                f20.variance_pct2
            );
            assert!((f10.hill_length_m / truth(10.0) - 1.0).abs() < 0.04, "seed {seed}: {f10:?}");
            assert!((f20.hill_length_m / truth(20.0) - 1.0).abs() < 0.04, "seed {seed}: {f20:?}");
            assert!((f10.hill_length_m / f20.hill_length_m - 1.0).abs() < 0.01, "seed {seed}");
            let moved = hill_length_m(phi_at_spacing(f10.phi, 10.0, 20.0), 20.0);
            assert!((moved / f20.hill_length_m - 1.0).abs() < 0.01, "seed {seed}: {moved}");
            assert!((hill_length_m(f10.phi * f10.phi, 20.0) / f20.hill_length_m - 1.0).abs() > 0.3);
            assert!((f10.variance_pct2 / 4.0 - 1.0).abs() < 0.06 && (f20.variance_pct2 / 4.0 - 1.0).abs() < 0.06, "seed {seed}");
            assert!((f10.variance_pct2 / f20.variance_pct2 - 1.0).abs() < 0.005, "seed {seed}");
        }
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
