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
pub(crate) mod tests {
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

    /// Standard errors of the OLS estimates, as statsmodels `VARResults.bse`: the square roots of the
    /// diagonal of (X'X)^-1 (x) Sigma_u (Luetkepohl 2005, eq. 3.2.21), X the regressors [1, y_{t-1}, ...,
    /// y_{t-p}] of the pooled rows. Computed here from the data, not by the code under test. Returns (se of
    /// c[r], se of phi[j][r][s]).
    pub(crate) fn coef_se(segments: &[Vec<&[f64]>], fit: &Var) -> (Vec<f64>, Vec<Vec<Vec<f64>>>) {
        let (k, p) = (fit.k(), fit.p);
        let nc = 1 + k * p;
        let mut xtx = Mat::<f64>::zeros(nc, nc);
        for seg in segments.iter().filter(|s| !s.is_empty()) {
            for t in p..seg[0].len() {
                let x: Vec<f64> = std::iter::once(1.0).chain((0..p).flat_map(|j| (0..k).map(move |s| seg[s][t - j - 1]))).collect();
                for a in 0..nc {
                    for b in 0..nc {
                        xtx[(a, b)] += x[a] * x[b];
                    }
                }
            }
        }
        let inv = lstsq(xtx.as_ref(), Mat::<f64>::identity(nc, nc).as_ref()).unwrap();
        let se = |i: usize, r: usize| (inv[(i, i)] * fit.sigma_u[r][r]).sqrt();
        let c = (0..k).map(|r| se(0, r)).collect();
        let phi = (0..p).map(|j| (0..k).map(|r| (0..k).map(|s| se(1 + j * k + s, r)).collect()).collect()).collect();
        (c, phi)
    }

    /// Standard error of sigma_u[r][s] for Gaussian innovations: sqrt((s_rr s_ss + s_rs^2) / m).
    fn sigma_se(fit: &Var, r: usize, s: usize) -> f64 {
        let v = &fit.sigma_u;
        ((v[r][r] * v[s][s] + v[r][s] * v[r][s]) / fit.m as f64).sqrt()
    }

    /// The |z| a correct estimator exceeds in any of `checks` normal z-scores with probability at most
    /// 1 % (Bonferroni with the Mills-ratio tail bound P(|Z| > z) < 2 phi(z) / z): 3.31 for 10 checks,
    /// 3.82 for 70.
    pub(crate) fn family_z(checks: usize) -> f64 {
        let tail = |z: f64| checks as f64 * 2.0 * (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt() / z;
        let (mut lo, mut hi) = (1.0, 10.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if tail(mid) > 0.01 { lo = mid } else { hi = mid }
        }
        hi
    }

    /// z-scores (estimate - truth) / se of named estimates over several seeds, checked together at 1 %
    /// family-wise ([`family_z`]): with K estimates on S seeds, every |z| below `family_z(S K)` (3.82 for
    /// the 70 of `recovers_known_parameters_and_order`), and the mean z of each estimate over the S seeds,
    /// N(0, 1/S) for a correct estimator and se, below `family_z(K) / sqrt(S)` (1.5 se at 14 estimates on
    /// 5 seeds: a bias of 1.5 se per seed fails).
    #[derive(Default)]
    pub(crate) struct ZScores(std::collections::BTreeMap<String, Vec<f64>>);

    impl ZScores {
        pub(crate) fn push(&mut self, what: String, got: f64, truth: f64, se: f64) {
            assert!(se > 0.0 && se.is_finite(), "{what}: se {se}");
            self.0.entry(what).or_default().push((got - truth) / se);
        }

        pub(crate) fn check(&self) {
            let k = self.0.len();
            let all = self.0.values().map(|z| z.len()).sum();
            let (each, mean_bound) = (family_z(all), family_z(k));
            for (what, z) in &self.0 {
                let s = z.len() as f64;
                let mean = z.iter().sum::<f64>() / s;
                assert!(z.iter().all(|v| v.abs() < each), "{what}: z-scores {z:.2?} (bound {each:.2})");
                assert!(
                    mean.abs() < mean_bound / s.sqrt(),
                    "{what}: mean z {mean:.2} over {s} seeds, bound {:.2} (z {z:.2?})",
                    mean_bound / s.sqrt()
                );
            }
        }
    }

    #[test]
    fn family_bound() {
        assert!((family_z(70) - 3.82).abs() < 0.01 && (family_z(10) - 3.31).abs() < 0.01, "{} {}", family_z(70), family_z(10));
    }

    #[test]
    fn recovers_known_parameters_and_order() {
        // Tolerance: z-scores against the standard error of each estimate (`ZScores`: 3.8 se on each of 5
        // seeds, 1.5 se on their mean), m = 20000. Coefficients: `coef_se`, statsmodels' bse formula,
        // checked against the spread over replications in `standard_errors_match_the_spread`; phi se
        // 0.005-0.01, so per seed 0.019-0.038 and on the mean 0.008-0.015, where the old fixed 0.08 was 8-16
        // se on every seed. Covariances: the Gaussian se of a sample covariance. The unconditional mean: its long-run se
        // sqrt(diag((I - sum Phi)^-1 Sigma (I - sum Phi)^-T) / m).
        let t = truth();
        let mu = t.mean().unwrap();
        let a: Vec<Vec<f64>> =
            (0..2).map(|r| (0..2).map(|s| f64::from(u8::from(r == s)) - t.phi.iter().map(|m| m[r][s]).sum::<f64>()).collect()).collect();
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let ai = [[a[1][1] / det, -a[0][1] / det], [-a[1][0] / det, a[0][0] / det]];
        let lr = |i: usize| (0..2).map(|r| (0..2).map(|s| ai[i][r] * t.sigma_u[r][s] * ai[i][s]).sum::<f64>()).sum::<f64>();
        let mut zs = ZScores::default();
        for seed in [1u64, 2, 3, 4, 5] {
            let mut rng = StdRng::seed_from_u64(seed);
            let y = simulate_var(&t, 20_200, &mu, &mut rng).unwrap();
            let cols: Vec<&[f64]> = y.iter().map(|c| &c[200..]).collect();
            let (p, aics) = select_order_aic(std::slice::from_ref(&cols), 6).unwrap();
            // AIC is not consistent (it may overfit) but does not underfit at this sample size.
            assert!((2..=6).contains(&p), "{aics:?}");
            assert!(aics[2] < aics[1] - 0.01 && aics[1] < aics[0]);
            let fit = fit_var(&cols, 2).unwrap();
            let (_, se) = coef_se(std::slice::from_ref(&cols), &fit);
            for j in 0..2 {
                for r in 0..2 {
                    for s in 0..2 {
                        zs.push(format!("phi[{j}][{r}][{s}]"), fit.phi[j][r][s], t.phi[j][r][s], se[j][r][s]);
                    }
                }
            }
            for r in 0..2 {
                for s in 0..2 {
                    zs.push(format!("sigma_u[{r}][{s}]"), fit.sigma_u[r][s], t.sigma_u[r][s], sigma_se(&fit, r, s));
                }
            }
            let fm = fit.mean().unwrap();
            for i in 0..2 {
                zs.push(format!("mean[{i}]"), fm[i], mu[i], (lr(i) / fit.m as f64).sqrt());
            }
            assert!(fit.spectral_radius < 1.0);
        }
        zs.check();
    }

    /// The standard-error formula the truth tests use is the real sampling error: over 400 replications
    /// of m = 2000, the spread (sd) of every estimate agrees with the mean formula se within 3 standard
    /// errors of a sample sd, sd / sqrt(2 (R - 1)) = 3.5 % each: 11 % in all (an se off by 2x fails), and
    /// the mean estimate is within 3 sd / sqrt(R) of the truth (unbiased at this m up to the O(1/m) OLS
    /// bias, ~0.002 here).
    #[test]
    fn standard_errors_match_the_spread() {
        let t = truth();
        let mu = t.mean().unwrap();
        let reps = 400;
        let mut rng = StdRng::seed_from_u64(77);
        // Per coefficient (c0, c1, then phi[j][r][s]): sum of estimates, of squares, of formula se.
        let mut acc = vec![(0.0, 0.0, 0.0); 2 + 8];
        for _ in 0..reps {
            let y = simulate_var(&t, 2_100, &mu, &mut rng).unwrap();
            let cols: Vec<&[f64]> = y.iter().map(|c| &c[100..]).collect();
            let fit = fit_var(&cols, 2).unwrap();
            let (sc, sp) = coef_se(std::slice::from_ref(&cols), &fit);
            let mut est = vec![(fit.c[0], sc[0]), (fit.c[1], sc[1])];
            for j in 0..2 {
                for r in 0..2 {
                    for s in 0..2 {
                        est.push((fit.phi[j][r][s], sp[j][r][s]));
                    }
                }
            }
            for (a, (v, se)) in acc.iter_mut().zip(est) {
                *a = (a.0 + v, a.1 + v * v, a.2 + se);
            }
        }
        let mut want = vec![t.c[0], t.c[1]];
        want.extend(t.phi.iter().flat_map(|m| m.iter().flat_map(|r| r.iter().copied())));
        let r = reps as f64;
        for (i, ((s1, s2, sse), w)) in acc.iter().zip(want).enumerate() {
            let mean = s1 / r;
            let sd = ((s2 - r * mean * mean) / (r - 1.0)).sqrt();
            let se = sse / r;
            let tol = 3.0 / (2.0 * (r - 1.0)).sqrt();
            assert!((sd / se - 1.0).abs() < tol, "estimate {i}: spread {sd} vs formula se {se} (ratio {})", sd / se);
            assert!((mean - w).abs() < 3.0 * sd / r.sqrt(), "estimate {i}: mean {mean} vs truth {w} (sd {sd})");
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
