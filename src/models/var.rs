//! Gaussian VAR(p) with constant, thesis eq. (2.35)-(2.36) and (A.15)-(A.16a):
//! Y_k = c + sum_{j=1..p} Phi_j Y_{k-j} + e_k, e_k ~ N(0, Sigma).
//!
//! Estimation by equation-wise OLS (= Gaussian conditional MLE), exactly as statsmodels
//! `VAR(Z).fit(maxlags=p, trend='c')`; order selection by AIC as statsmodels `VAR.select_order`.

use crate::models::EstimateError;
use crate::models::linalg::{cholesky_lower, lstsq, spectral_radius, to_rows};
use faer::Mat;
use rand_distr::{Distribution, StandardNormal};

const MODEL: &str = "var";

/// A fitted VAR(p) of dimension k (thesis eq. 2.35). Units: `c` in the series' units, `phi`
/// dimensionless (for equal units), covariances in units squared.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Var {
    /// Lag order p.
    pub p: usize,
    /// Constant c (length k), statsmodels `intercept`.
    pub c: Vec<f64>,
    /// AR matrices: `phi[j][r][s]` is the element (r, s) of Phi_{j+1} (effect of variable s at lag j+1
    /// on equation r), statsmodels `coefs[j]`.
    pub phi: Vec<Vec<Vec<f64>>>,
    /// Innovation covariance, df-adjusted: U'U / (m - k p - 1), statsmodels `sigma_u`.
    pub sigma_u: Vec<Vec<f64>>,
    /// Innovation covariance, ML: U'U / m, statsmodels `sigma_u_mle`.
    pub sigma_u_mle: Vec<Vec<f64>>,
    /// Number of equations (time steps with p lags available) m, statsmodels `nobs`.
    pub m: usize,
    /// Largest modulus of the companion-matrix eigenvalues (< 1: stable).
    pub spectral_radius: f64,
    /// AIC as statsmodels `info_criteria['aic']`: ln det(sigma_u_mle) + 2 (p k^2 + k) / m.
    pub aic: f64,
}

impl Var {
    /// Dimension k.
    pub fn k(&self) -> usize {
        self.c.len()
    }

    /// Unconditional mean (I - sum Phi_j)^{-1} c, or `None` if singular.
    pub fn mean(&self) -> Option<Vec<f64>> {
        let k = self.k();
        let a = Mat::from_fn(k, k, |r, s| f64::from(u8::from(r == s)) - self.phi.iter().map(|m| m[r][s]).sum::<f64>());
        let b = Mat::from_fn(k, 1, |r, _| self.c[r]);
        lstsq(a.as_ref(), b.as_ref()).map(|x| (0..k).map(|r| x[(r, 0)]).collect())
    }
}

/// Validate a segment of k columns; returns its length.
fn check_segment(seg: &[&[f64]], k: usize, offset: usize) -> Result<usize, EstimateError> {
    if seg.len() != k {
        return Err(EstimateError::InvalidInput {
            model: MODEL,
            what: "segments",
            detail: format!("segment has {} columns, expected {k}", seg.len()),
        });
    }
    let len = seg.first().map_or(0, |c| c.len());
    for col in seg {
        if col.len() != len {
            return Err(EstimateError::InvalidInput { model: MODEL, what: "segments", detail: "columns of a segment differ in length".into() });
        }
        if let Some(i) = col.iter().position(|v| !v.is_finite()) {
            return Err(EstimateError::NonFinite { model: MODEL, index: offset + i });
        }
    }
    Ok(len)
}

/// Fit with `skip` extra samples dropped at the start of every segment (used by order selection).
/// Segments with no columns are empty and ignored, like segments too short for p lags; no data
/// at all is `TooFewSamples`, never a panic.
fn fit_inner(segments: &[Vec<&[f64]>], p: usize, skip: usize) -> Result<Var, EstimateError> {
    let k = segments.iter().map(|s| s.len()).find(|&c| c > 0).unwrap_or(0);
    let used = || segments.iter().filter(|s| !s.is_empty());
    let mut rows = 0usize;
    let mut offset = 0;
    let mut total = 0;
    for seg in used() {
        let len = check_segment(seg, k, offset)?;
        offset += len;
        total += len;
        rows += len.saturating_sub(p.saturating_add(skip));
    }
    let ncoef = k.saturating_mul(p).saturating_add(1);
    if k == 0 || rows <= ncoef {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: ncoef.saturating_add(1).saturating_add(p), got: total });
    }
    let mut x = Mat::<f64>::zeros(rows, ncoef);
    let mut y = Mat::<f64>::zeros(rows, k);
    let mut r = 0;
    for seg in used() {
        let len = seg.first().map_or(0, |c| c.len());
        for t in (p + skip)..len {
            x[(r, 0)] = 1.0;
            for j in 0..p {
                for s in 0..k {
                    x[(r, 1 + j * k + s)] = seg[s][t - j - 1];
                }
            }
            for s in 0..k {
                y[(r, s)] = seg[s][t];
            }
            r += 1;
        }
    }
    let b = lstsq(x.as_ref(), y.as_ref()).ok_or_else(|| EstimateError::Singular {
        model: MODEL,
        detail: format!("VAR({p}) regressors are collinear (constant or duplicated series?)"),
    })?;
    let u = &y - &x * &b;
    let utu = u.transpose() * &u;
    let m = rows as f64;
    let df = m - ncoef as f64;
    let sigma_u_mle = Mat::from_fn(k, k, |i, j| utu[(i, j)] / m);
    let sigma_u = Mat::from_fn(k, k, |i, j| utu[(i, j)] / df);
    let c = (0..k).map(|s| b[(0, s)]).collect();
    let phi: Vec<Vec<Vec<f64>>> = (0..p).map(|j| (0..k).map(|r| (0..k).map(|s| b[(1 + j * k + s, r)]).collect()).collect()).collect();
    let radius = if p == 0 {
        0.0
    } else {
        let kp = k * p;
        let comp = Mat::from_fn(kp, kp, |i, jj| {
            if i < k {
                phi[jj / k][i][jj % k]
            } else if jj + k == i {
                1.0
            } else {
                0.0
            }
        });
        spectral_radius(comp.as_ref()).ok_or_else(|| EstimateError::NoConvergence {
            model: MODEL,
            iterations: 0,
            detail: "eigenvalues of the companion matrix".into(),
        })?
    };
    let aic = match cholesky_lower(sigma_u_mle.as_ref()) {
        Some(l) => {
            let ld: f64 = (0..k).map(|i| 2.0 * l[(i, i)].ln()).sum();
            ld + 2.0 * ((p * k * k + k) as f64) / m
        }
        None => f64::NEG_INFINITY,
    };
    Ok(Var { p, c, phi, sigma_u: to_rows(sigma_u.as_ref()), sigma_u_mle: to_rows(sigma_u_mle.as_ref()), m: rows, spectral_radius: radius, aic })
}

/// Fit VAR(p) with constant on one record given as k columns of equal length (no NaN), as statsmodels
/// `VAR(Z).fit(maxlags=p, trend='c')`. Errors: `NotStationary` when the companion matrix has an
/// eigenvalue of modulus >= 1, plus the input errors of [`fit_var_segments`].
pub fn fit_var(columns: &[&[f64]], p: usize) -> Result<Var, EstimateError> {
    fit_var_segments(&[columns.to_vec()], p)
}

/// Fit VAR(p) with constant on several gap-free segments pooled (each segment a `Vec` of k columns):
/// every segment contributes its time steps t >= p, with lags taken inside the segment, so no
/// regression row spans a gap. `m` counts the pooled rows; `sigma_u = U'U / (m - kp - 1)`.
pub fn fit_var_segments(segments: &[Vec<&[f64]>], p: usize) -> Result<Var, EstimateError> {
    let v = fit_inner(segments, p, 0)?;
    if v.spectral_radius >= 1.0 {
        return Err(EstimateError::NotStationary { model: MODEL, detail: format!("companion spectral radius {} >= 1", v.spectral_radius) });
    }
    Ok(v)
}

/// Order selection by AIC exactly as statsmodels `VAR(Z).select_order(maxlags).aic` with trend 'c':
/// every order p = 0..=maxlags is fitted on the same samples (the first `maxlags` samples of each
/// segment are only used as lags) and the p with the smallest AIC (first on ties) is returned with
/// the AIC values. Then refit with [`fit_var_segments`] at the chosen p.
pub fn select_order_aic(segments: &[Vec<&[f64]>], maxlags: usize) -> Result<(usize, Vec<f64>), EstimateError> {
    let longest = segments.iter().filter_map(|s| s.first()).map(|c| c.len()).max().unwrap_or(0);
    if maxlags >= longest {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: maxlags.saturating_add(2), got: longest });
    }
    let mut aics = Vec::with_capacity(maxlags + 1);
    for p in 0..=maxlags {
        aics.push(fit_inner(segments, p, maxlags - p)?.aic);
    }
    let best = (0..aics.len()).fold(0, |b, i| if aics[i] < aics[b] { i } else { b });
    Ok((best, aics))
}

/// Simulate `n` steps of the VAR; the first p steps are set to `start` (length k, e.g. the mean).
/// Returns k columns. Errors if sigma_u is not positive definite or `start` has the wrong length.
pub fn simulate_var<R: rand::Rng + ?Sized>(model: &Var, n: usize, start: &[f64], rng: &mut R) -> Result<Vec<Vec<f64>>, EstimateError> {
    let k = model.k();
    if start.len() != k {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "start", detail: format!("length {} != dimension {k}", start.len()) });
    }
    let s = Mat::from_fn(k, k, |i, j| model.sigma_u[i][j]);
    let l = cholesky_lower(s.as_ref()).ok_or_else(|| EstimateError::Singular { model: MODEL, detail: "sigma_u is not positive definite".into() })?;
    let mut out = vec![Vec::with_capacity(n); k];
    for t in 0..n {
        if t < model.p.max(1) {
            for (i, col) in out.iter_mut().enumerate() {
                col.push(start[i]);
            }
            continue;
        }
        let z: Vec<f64> = (0..k).map(|_| StandardNormal.sample(rng)).collect();
        for i in 0..k {
            let mut v = model.c[i];
            for (j, a) in model.phi.iter().enumerate() {
                for (s, col) in out.iter().enumerate() {
                    v += a[i][s] * col[t - j - 1];
                }
            }
            v += (0..=i).map(|j| l[(i, j)] * z[j]).sum::<f64>();
            out[i].push(v);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    fn truth() -> Var {
        Var {
            p: 2,
            c: vec![1.0, -0.5],
            phi: vec![vec![vec![0.5, 0.1], vec![-0.2, 0.4]], vec![vec![0.2, 0.0], vec![0.05, 0.1]]],
            sigma_u: vec![vec![1.0, 0.3], vec![0.3, 0.5]],
            sigma_u_mle: vec![vec![1.0, 0.3], vec![0.3, 0.5]],
            m: 0,
            spectral_radius: 0.0,
            aic: 0.0,
        }
    }

    #[test]
    fn recovers_known_parameters_and_order() {
        // Tolerance: 4 standard errors; for coefficient se ~ sqrt(sigma_ii / (m var(y))) < 0.02 at
        // m = 20000, we use 4 * 0.02 = 0.08 on AR coefficients, 0.05 on covariances.
        let t = truth();
        let mu = t.mean().unwrap();
        for seed in [1u64, 2, 3] {
            let mut rng = StdRng::seed_from_u64(seed);
            let y = simulate_var(&t, 20_200, &mu, &mut rng).unwrap();
            let cols: Vec<&[f64]> = y.iter().map(|c| &c[200..]).collect();
            let (p, aics) = select_order_aic(std::slice::from_ref(&cols), 6).unwrap();
            // AIC is not consistent (it may overfit) but does not underfit at this sample size.
            assert!((2..=6).contains(&p), "{aics:?}");
            assert!(aics[2] < aics[1] - 0.01 && aics[1] < aics[0]);
            let fit = fit_var(&cols, 2).unwrap();
            for j in 0..2 {
                for r in 0..2 {
                    for s in 0..2 {
                        assert!((fit.phi[j][r][s] - t.phi[j][r][s]).abs() < 0.08, "{fit:?}");
                    }
                }
            }
            for r in 0..2 {
                for s in 0..2 {
                    assert!((fit.sigma_u[r][s] - t.sigma_u[r][s]).abs() < 0.05);
                }
            }
            let fm = fit.mean().unwrap();
            assert!((fm[0] - mu[0]).abs() < 0.1 && (fm[1] - mu[1]).abs() < 0.1);
            assert!(fit.spectral_radius < 1.0);
        }
    }

    #[test]
    fn errors_and_segments() {
        let a = [1.0, 2.0, 3.0];
        assert!(matches!(fit_var(&[&a, &a], 1), Err(EstimateError::TooFewSamples { .. })));
        let b = [1.0, f64::NAN, 3.0, 4.0, 5.0, 6.0];
        assert!(matches!(fit_var(&[&b, &b], 1), Err(EstimateError::NonFinite { index: 1, .. })));
        assert!(fit_var(&[&a[..], &b[..]], 1).is_err());
        // Empty input of every shape is an error, never a panic.
        let e: &[f64] = &[];
        for segs in [vec![], vec![vec![]], vec![vec![], vec![e, e]], vec![vec![e, e], vec![]]] {
            assert!(matches!(fit_var_segments(&segs, 1), Err(EstimateError::TooFewSamples { .. })), "{segs:?}");
            assert!(select_order_aic(&segs, 2).is_err());
            assert!(select_order_aic(&segs, usize::MAX).is_err());
        }
        assert!(fit_var_segments(&[vec![&a[..], &a[..]]], usize::MAX).is_err());
        let x: Vec<f64> = (0..50).map(|i| ((i * 7919) % 13) as f64).collect();
        assert!(matches!(fit_var(&[&x, &x], 1), Err(EstimateError::Singular { .. })));
        // Splitting a record in two loses exactly p rows.
        let mut rng = StdRng::seed_from_u64(5);
        let y = simulate_var(&truth(), 400, &[0.0, 0.0], &mut rng).unwrap();
        let s1: Vec<&[f64]> = y.iter().map(|c| &c[..200]).collect();
        let s2: Vec<&[f64]> = y.iter().map(|c| &c[200..]).collect();
        let f = fit_var_segments(&[s1, s2], 2).unwrap();
        assert_eq!(f.m, 400 - 4);
    }
}
