//! Road roughness: AR(1) with Laplace innovations (thesis Table 2.1 "Laplace AR(1)", 2 parameters; the
//! thesis defers to Johannesson, Podgórski, Rychlik 2016 and does not define it).
//!
//! Model used here: `X_k = c + phi X_{k-1} + e_k`, `e_k ~ Laplace(0, b)` (density `exp(-|e|/b) / (2b)`),
//! k = grid cell. The two sOC parameters are phi and b (innovation variance `2 b^2`). This is a simplification:
//! the cited work builds a Laplace *moving average* whose marginal is Laplace; here only the innovations are.
//!
//! Estimation (documented method): pooled OLS for (c, phi) over finite segments (consistent for any
//! finite-variance innovation), then the Laplace MLE of the residuals: location = median (added to c), scale
//! `b = mean |r - median r|`. Fitted only where a roughness signal exists; otherwise the RoadSoc reports absent.

use rand::Rng;
use rand_distr::{Distribution, Exp1};
use serde::{Deserialize, Serialize};

use super::grid::finite_segments;
use super::{Fit, RoadEstimateError, UsedUnit};
use crate::models::EstimateError;
use crate::models::ar1;

/// Fitted Laplace AR(1) roughness model (units of the roughness signal).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Roughness {
    /// Grid spacing L_s the model refers to, m.
    pub spacing_m: f64,
    /// Intercept c.
    pub c: f64,
    /// AR coefficient phi.
    pub phi: f64,
    /// Laplace scale b of the innovations.
    pub laplace_scale: f64,
    /// Innovation variance 2 b^2.
    pub sigma2_e: f64,
    /// Stationary mean c / (1 - phi).
    pub mean: f64,
    /// Stationary variance 2 b^2 / (1 - phi^2).
    pub variance: f64,
}

/// Fit the Laplace AR(1) from a roughness grid signal (NaN = missing). Fewer than `min_samples` regression
/// pairs gives `NotFitted`.
pub fn fit_roughness(x: &[f64], spacing_m: f64, min_samples: usize) -> Result<Fit<Roughness>, RoadEstimateError> {
    if let Some(index) = x.iter().position(|v| v.is_infinite()) {
        return Err(EstimateError::NonFinite { model: "roughness", index }.into());
    }
    let segs: Vec<&[f64]> = finite_segments(x).into_iter().filter(|r| r.len() >= 2).filter_map(|r| x.get(r)).collect();
    let pairs: usize = segs.iter().map(|s| s.len() - 1).sum();
    if pairs < min_samples.max(3) {
        return Ok(Fit::not_fitted(format!("{pairs} roughness differences, need at least {}", min_samples.max(3))));
    }
    let m = match ar1::fit_ols_segments(&segs) {
        Ok(m) => m,
        Err(EstimateError::Singular { detail, .. }) => return Ok(Fit::not_fitted(format!("constant roughness: {detail}"))),
        Err(EstimateError::NotStationary { detail, .. }) => {
            return Ok(Fit::not_fitted(format!("AR(1) estimate not stationary: {detail}")));
        }
        Err(e) => return Err(e.into()),
    };
    let mut r: Vec<f64> = segs.iter().flat_map(|s| s.windows(2).map(|w| w[1] - m.c - m.phi * w[0])).collect();
    r.sort_by(f64::total_cmp);
    let med = if r.len() % 2 == 1 { r[r.len() / 2] } else { 0.5 * (r[r.len() / 2 - 1] + r[r.len() / 2]) };
    let b = r.iter().map(|v| (v - med).abs()).sum::<f64>() / r.len() as f64;
    let c = m.c + med;
    Ok(Fit::Fitted {
        params: Roughness {
            spacing_m,
            c,
            phi: m.phi,
            laplace_scale: b,
            sigma2_e: 2.0 * b * b,
            mean: c / (1.0 - m.phi),
            variance: 2.0 * b * b / (1.0 - m.phi * m.phi),
        },
        n_used: pairs as u64,
        unit: UsedUnit::Samples,
    })
}

/// Simulate `n_cells` values starting at the stationary mean (Laplace = difference of two Exp(1), scaled).
pub fn simulate_roughness<R: Rng + ?Sized>(model: &Roughness, n_cells: usize, rng: &mut R) -> Vec<f64> {
    let mut prev = model.mean;
    (0..n_cells)
        .map(|_| {
            let a: f64 = Exp1.sample(rng);
            let b: f64 = Exp1.sample(rng);
            prev = model.c + model.phi * prev + model.laplace_scale * (a - b);
            prev
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    /// Known truth: phi 0.8, b 0.5, mean 2, 50 000 cells, 5 seeds. Tolerance 4 s.e.: phi `sqrt((1-phi^2)/n)`;
    /// b: the Laplace scale MLE has s.e. `b / sqrt(n)`.
    #[test]
    fn known_truth_roughness() {
        let t = Roughness { spacing_m: 10.0, c: 0.4, phi: 0.8, laplace_scale: 0.5, sigma2_e: 0.5, mean: 2.0, variance: 0.0 };
        for seed in 40..45u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let x = simulate_roughness(&t, 50_000, &mut rng);
            let Fit::Fitted { params: m, n_used, .. } = fit_roughness(&x, 10.0, 100).unwrap() else { panic!() };
            let n = n_used as f64;
            assert!((m.phi - 0.8).abs() < 4.0 * (0.36 / n).sqrt(), "seed {seed}: {m:?}");
            assert!((m.laplace_scale - 0.5).abs() < 4.0 * 0.5 / n.sqrt(), "seed {seed}: {m:?}");
            assert!((m.mean - 2.0).abs() < 0.1);
        }
        assert!(!fit_roughness(&[f64::NAN; 10], 10.0, 5).unwrap().is_fitted());
    }
}
