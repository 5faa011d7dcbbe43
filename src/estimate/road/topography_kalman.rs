//! Topography from noisy GNSS altitude: the AR(1) grade of eq. 2.22 (Appendix A.1.1) as a state-space model
//! over distance, with the altitude its integral and the altitude observed with white noise; exact Gaussian
//! likelihood by a Kalman filter, maximised over (phi, sigma_e^2, sigma_n^2, mean grade).
//!
//! Model, per grid cell k of spacing L_s (grade in %, altitude in m, `a = L_s / 100`):
//! ```text
//!   u_k = Y_k - mu,          u_{k+1} = phi u_k + e_k,      e_k ~ N(0, sigma_e^2)   (eq. 2.22, mean mu)
//!   h_{k+1} = h_k + a (mu + u_k)                                                    (altitude = integral of grade)
//!   z_j = h_{j m} + n_j,     n_j ~ N(0, sigma_n^2)                                  (observed every m cells)
//! ```
//! Why the observations are thinned to every `m = ceil(obs_spacing_m / L_s)` cells: the altitude on the
//! mission grid is not the raw fix altitude but ingest's tricube local-linear intercept over a window of
//! `grade_window_m` (default 300 m, `ingest::road`), so its noise is correlated over +-window/2. Two grid points
//! at least one window apart share no fix with non-zero weight, so with `obs_spacing_m >= grade_window_m` the
//! noise of the used points is independent (white, as the model says); the smoother's bias on the true
//! altitude is of order h'' x (window/2)^2 x 0.14, centimetres for hills of a kilometre and more. sigma_n^2 is
//! then the noise variance of the smoothed altitude (about a tenth of the fix noise variance with a fix every
//! 20 m), not of the fixes.
//!
//! Likelihood: each finite run of the altitude (NaN = missing: GNSS outage, or the separator between pooled
//! missions) is a segment with its own start: the altitude is diffuse (its first observation fixes it,
//! `h_0 | z_0 ~ N(z_0, sigma_n^2)`, and contributes no likelihood term: the exact diffuse limit), the grade starts
//! from its stationary law `N(0, sigma_e^2 / (1 - phi^2))`. Between observations the state is propagated m
//! cells at once (`T^m`, drift `m a mu`, covariance `sum T^i Q T'^i`). sigma_e^2 is concentrated out while
//! optimising (all variances scale together), then the observed information (numerical Hessian of the full
//! log-likelihood in (atanh phi, ln sigma_e^2, ln sigma_n^2, mu), mapped to the natural parameters by the delta
//! method) gives the standard errors of phi, sigma_e^2, sigma_n^2, mu and, by the delta method, of
//! sigma_Y^2 (eq. 2.24) and L_h (eq. 2.23).
//!
//! A slowly varying receiver bias is not in the model: a bias that changes over kilometres is altitude to any
//! altitude-only method and is absorbed into the topography (tests quantify it).

use serde::{Deserialize, Serialize};

use super::grid::finite_segments;
use super::topography::hill_length_m;
use crate::estimate::optim::bfgs;

/// Natural parameters of the altitude state-space topography model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AltitudeParams {
    /// AR(1) coefficient of the grade per grid cell.
    pub phi: f64,
    /// Innovation variance of the grade per grid cell, %^2.
    pub sigma2_e: f64,
    /// Noise variance of the observed altitude, m^2.
    pub sigma2_n: f64,
    /// Mean grade, %.
    pub mean: f64,
}

/// Result of [`fit_altitude_topography`].
#[derive(Clone, Debug, PartialEq)]
pub struct AltitudeFit {
    /// Maximum-likelihood estimate.
    pub params: AltitudeParams,
    /// Covariance of (phi, sigma2_e, sigma2_n, mean) from the observed information; `None` when the Hessian is
    /// not positive definite.
    pub cov: Option<[[f64; 4]; 4]>,
    /// Log-likelihood at the estimate.
    pub loglike: f64,
    /// Observations entering the likelihood (each segment's first observation excluded).
    pub n_obs: usize,
    /// Segments (finite runs with at least two observations).
    pub n_segments: usize,
    /// Cells between two used observations.
    pub step_cells: usize,
    /// BFGS iterations of the best start.
    pub iterations: usize,
}

/// Observations of one segment: every `step`-th cell of a finite run.
fn thinned(segments: &[&[f64]], step: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for s in segments {
        for r in finite_segments(s) {
            let Some(run) = s.get(r) else { continue };
            let obs: Vec<f64> = run.iter().step_by(step).copied().collect();
            if obs.len() >= 2 {
                out.push(obs);
            }
        }
    }
    out
}

type M2 = [[f64; 2]; 2];

/// m-step transition, drift per unit mean and covariance of the state [h, u] (unit sigma_e^2).
fn propagate(phi: f64, a: f64, m: usize) -> (M2, f64, M2) {
    let t: M2 = [[1.0, a], [0.0, phi]];
    let mut tm: M2 = [[1.0, 0.0], [0.0, 1.0]];
    let mut q: M2 = [[0.0; 2]; 2];
    for _ in 0..m {
        // q <- T q T' + diag(0, 1); tm <- T tm
        let tq = mul(&t, &q);
        q = mul_t(&tq, &t);
        q[1][1] += 1.0;
        tm = mul(&t, &tm);
    }
    (tm, m as f64 * a, q)
}

fn mul(x: &M2, y: &M2) -> M2 {
    let mut r = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            r[i][j] = x[i][0] * y[0][j] + x[i][1] * y[1][j];
        }
    }
    r
}

/// x y'
fn mul_t(x: &M2, y: &M2) -> M2 {
    let mut r = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            r[i][j] = x[i][0] * y[j][0] + x[i][1] * y[j][1];
        }
    }
    r
}

/// Kalman sums with sigma_e^2 = 1 and noise ratio `ratio = sigma_n^2 / sigma_e^2`: (n, sum ln F, sum v^2 / F).
fn sums(obs: &[Vec<f64>], phi: f64, ratio: f64, mean: f64, a: f64, m: usize) -> Option<(usize, f64, f64)> {
    if !(phi.abs() < 1.0 && ratio >= 0.0 && ratio.is_finite() && mean.is_finite()) {
        return None;
    }
    let (tm, drift, q) = propagate(phi, a, m);
    let var_u = 1.0 / (1.0 - phi * phi);
    let (mut n, mut sln, mut sv2) = (0usize, 0.0, 0.0);
    for z in obs {
        let mut x = [z[0], 0.0];
        let mut p: M2 = [[ratio, 0.0], [0.0, var_u]];
        for &zj in &z[1..] {
            x = [tm[0][0] * x[0] + tm[0][1] * x[1] + drift * mean, tm[1][1] * x[1]];
            let tp = mul(&tm, &p);
            p = mul_t(&tp, &tm);
            for i in 0..2 {
                for j in 0..2 {
                    p[i][j] += q[i][j];
                }
            }
            let f = p[0][0] + ratio;
            if !(f > 0.0 && f.is_finite()) {
                return None;
            }
            let v = zj - x[0];
            n += 1;
            sln += f.ln();
            sv2 += v * v / f;
            let k = [p[0][0] / f, p[1][0] / f];
            x = [x[0] + k[0] * v, x[1] + k[1] * v];
            let (p00, p01, p11) = (p[0][0], p[0][1], p[1][1]);
            p = [[p00 - k[0] * p00, p01 - k[0] * p01], [p01 - k[0] * p01, p11 - k[1] * p01]];
        }
    }
    Some((n, sln, sv2))
}

/// Exact log-likelihood of the thinned observations at the natural parameters.
fn loglike_obs(obs: &[Vec<f64>], p: &AltitudeParams, a: f64, m: usize) -> Option<f64> {
    if !(p.sigma2_e > 0.0) {
        return None;
    }
    let (n, sln, sv2) = sums(obs, p.phi, p.sigma2_n / p.sigma2_e, p.mean, a, m)?;
    let n = n as f64;
    Some(-0.5 * (n * (2.0 * std::f64::consts::PI).ln() + sln + n * p.sigma2_e.ln() + sv2 / p.sigma2_e))
}

/// Exact log-likelihood of the altitude segments (NaN = missing; each finite run restarts) at `p`, observed
/// every `step_cells` cells on a grid of `spacing_m`. `None` outside the parameter space.
pub fn altitude_loglike(segments: &[&[f64]], spacing_m: f64, step_cells: usize, p: &AltitudeParams) -> Option<f64> {
    let obs = thinned(segments, step_cells.max(1));
    loglike_obs(&obs, p, spacing_m / 100.0, step_cells.max(1))
}

/// Maximum-likelihood fit. `obs_spacing_m`: distance between used observations (rounded up to whole cells);
/// `min_obs`: fewer likelihood terms gives `Err` with the reason (too little data is not an input error, the
/// caller reports it as not fitted). Starting values: a grid of hill lengths 0.3-10 km and noise variances
/// 0.1-10 m^2, the best by concentrated likelihood refined by BFGS.
pub fn fit_altitude_topography(
    segments: &[&[f64]],
    spacing_m: f64,
    obs_spacing_m: f64,
    min_obs: usize,
) -> Result<AltitudeFit, String> {
    let m = ((obs_spacing_m / spacing_m).ceil() as usize).max(1);
    let a = spacing_m / 100.0;
    let obs = thinned(segments, m);
    let n_obs: usize = obs.iter().map(|o| o.len() - 1).sum();
    if n_obs < min_obs.max(10) {
        return Err(format!(
            "{n_obs} altitude observations {:.0} m apart in {} segment(s), need at least {}",
            m as f64 * spacing_m,
            obs.len(),
            min_obs.max(10)
        ));
    }
    // Mean grade start: total rise over total run.
    let (mut rise, mut run) = (0.0, 0.0);
    for o in &obs {
        rise += o[o.len() - 1] - o[0];
        run += (o.len() - 1) as f64 * m as f64 * spacing_m;
    }
    let mean0 = 100.0 * rise / run;
    // Concentrated objective in (atanh phi, ln ratio, mean), per observation.
    let conc = |x: &[f64]| -> f64 {
        let phi = x[0].tanh();
        match sums(&obs, phi, x[1].max(-40.0).exp(), x[2], a, m) {
            Some((n, sln, sv2)) if sv2 > 0.0 => {
                let nf = n as f64;
                0.5 * (sln / nf + (sv2 / nf).ln())
            }
            _ => f64::NAN,
        }
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    for lh in [300.0, 1000.0, 3000.0, 10_000.0] {
        let phi = (2.0 * std::f64::consts::PI * spacing_m / lh).cos();
        // sigma_e^2 for a 1 %^2 grade variance; the noise ratio from sigma_n^2 in 0.1..10 m^2.
        let s2e = 1.0 - phi * phi;
        for s2n in [0.1, 1.0, 10.0] {
            let x = vec![phi.atanh(), (s2n / s2e).ln(), mean0];
            let f = conc(&x);
            if f.is_finite() && best.as_ref().is_none_or(|b| f < b.0) {
                best = Some((f, x));
            }
        }
    }
    let Some((_, x0)) = best else { return Err("likelihood not finite at any start".into()) };
    let res = bfgs(conc, &x0, 1e-9, 500);
    if !res.converged || !res.f.is_finite() {
        return Err(format!("likelihood maximisation did not converge in {} iterations", res.iterations));
    }
    let phi = res.x[0].tanh();
    if phi >= 1.0 - 1e-12 {
        return Err(format!("grade AR(1) at the unit-root boundary (phi = {phi})"));
    }
    let ratio = res.x[1].max(-40.0).exp();
    let mean = res.x[2];
    let (n, _, sv2) = sums(&obs, phi, ratio, mean, a, m).ok_or("likelihood not finite at the optimum")?;
    let sigma2_e = sv2 / n as f64;
    let params = AltitudeParams { phi, sigma2_e, sigma2_n: ratio * sigma2_e, mean };
    let loglike = loglike_obs(&obs, &params, a, m).ok_or("likelihood not finite at the optimum")?;
    let cov = observed_information_cov(&obs, &params, a, m);
    Ok(AltitudeFit { params, cov, loglike, n_obs, n_segments: obs.len(), step_cells: m, iterations: res.iterations })
}

/// Covariance of the natural parameters from the numerical Hessian of the log-likelihood in
/// u = (atanh phi, ln sigma_e^2, ln sigma_n^2, mean) (central differences, step 1e-3; the likelihood is exactly
/// quadratic in the mean), mapped by the delta method: Cov = D H_u^{-1} D, D = diag(1 - phi^2, sigma_e^2,
/// sigma_n^2, 1).
fn observed_information_cov(obs: &[Vec<f64>], p: &AltitudeParams, a: f64, m: usize) -> Option<[[f64; 4]; 4]> {
    let u0 = [p.phi.atanh(), p.sigma2_e.ln(), p.sigma2_n.max(1e-300).ln(), p.mean];
    let f = |u: &[f64; 4]| -> f64 {
        let q = AltitudeParams { phi: u[0].tanh(), sigma2_e: u[1].exp(), sigma2_n: u[2].exp(), mean: u[3] };
        loglike_obs(obs, &q, a, m).map_or(f64::NAN, |l| -l)
    };
    let h = [1e-3, 1e-3, 1e-3, 1e-2];
    // At the boundary sigma_n^2 -> 0 (a nearly noise-free altitude) the likelihood is flat in ln sigma_n^2:
    // the information of the other three is then taken with sigma_n^2 held at its estimate, and its own
    // standard error is NaN (reported as absent).
    let free: Vec<usize> = if p.sigma2_n > 1e-8 * p.sigma2_e { vec![0, 1, 2, 3] } else { vec![0, 1, 3] };
    let f0 = f(&u0);
    let mut hess = [[0.0; 4]; 4];
    for (ii, &i) in free.iter().enumerate() {
        for &j in &free[ii..] {
            let v = if i == j {
                let mut up = u0;
                up[i] += h[i];
                let mut um = u0;
                um[i] -= h[i];
                (f(&up) - 2.0 * f0 + f(&um)) / (h[i] * h[i])
            } else {
                let mut acc = 0.0;
                for (si, sj, w) in [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)] {
                    let mut u = u0;
                    u[i] += si * h[i];
                    u[j] += sj * h[j];
                    acc += w * f(&u);
                }
                acc / (4.0 * h[i] * h[j])
            };
            hess[i][j] = v;
            hess[j][i] = v;
        }
    }
    if hess.iter().flatten().any(|v| !v.is_finite()) {
        return None;
    }
    if free.len() == 3 {
        // Fill the fixed parameter's row and column with the identity to invert, then mark it NaN.
        hess[2][2] = 1.0;
    }
    let inv = invert_spd4(&hess)?;
    let d = [1.0 - p.phi * p.phi, p.sigma2_e, p.sigma2_n, 1.0];
    let mut cov = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            cov[i][j] = d[i] * inv[i][j] * d[j];
        }
    }
    if free.len() == 3 {
        for k in 0..4 {
            cov[2][k] = f64::NAN;
            cov[k][2] = f64::NAN;
        }
    }
    Some(cov)
}

/// Inverse of a symmetric positive-definite 4x4 matrix by Cholesky; `None` if not positive definite.
fn invert_spd4(a: &[[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let mut l = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // Solve L L' X = I column by column.
    let mut inv = [[0.0; 4]; 4];
    for c in 0..4 {
        let mut y = [0.0; 4];
        for i in 0..4 {
            let b = if i == c { 1.0 } else { 0.0 };
            y[i] = (b - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
        }
        let mut x = [0.0; 4];
        for i in (0..4).rev() {
            x[i] = (y[i] - (i + 1..4).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
        }
        for i in 0..4 {
            inv[i][c] = x[i];
        }
    }
    Some(inv)
}

/// Standard errors of the derived thesis parameters from [`AltitudeFit::cov`] by the delta method:
/// (se phi, se sigma_e^2, se sigma_n^2, se mean, se sigma_Y^2, se L_h); se sigma_n^2 is NaN when the noise
/// variance is at its boundary 0.
pub fn derived_se(fit: &AltitudeFit, spacing_m: f64) -> Option<[f64; 6]> {
    let c = fit.cov?;
    let AltitudeParams { phi, sigma2_e, .. } = fit.params;
    let one = 1.0 - phi * phi;
    // sigma_Y^2 = s2e / (1 - phi^2): gradient in (phi, s2e).
    let gv = [2.0 * phi * sigma2_e / (one * one), 1.0 / one];
    let var_v = gv[0] * gv[0] * c[0][0] + 2.0 * gv[0] * gv[1] * c[0][1] + gv[1] * gv[1] * c[1][1];
    // L_h = 4 pi L_s / (pi - 2 asin phi): dL/dphi = L_h * 2 / (sqrt(1 - phi^2) (pi - 2 asin phi)).
    let lh = hill_length_m(phi, spacing_m);
    let dl = lh * 2.0 / (one.sqrt() * (std::f64::consts::PI - 2.0 * phi.asin()));
    let se = |v: f64| if v >= 0.0 { v.sqrt() } else { f64::NAN };
    Some([se(c[0][0]), se(c[1][1]), se(c[2][2]), se(c[3][3]), se(var_v), dl.abs() * se(c[0][0])])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The m-step propagation equals m single steps, and the likelihood of a two-observation segment equals the
    /// closed form: z_1 - z_0 = a m mu + a sum_{i<m} u_i + n_1 - n_0 given z_0... (diffuse h_0): F = var of the
    /// integrated grade over m cells + 2 sigma_n^2.
    #[test]
    fn two_observation_likelihood_closed_form() {
        let (phi, s2e, s2n, mu, a, m) = (0.9f64, 0.04, 0.5, 0.3, 0.1, 5usize);
        // Var(a sum_{i=0}^{m-1} u_i), u stationary AR(1) with variance s2e / (1 - phi^2).
        let vu = s2e / (1.0 - phi * phi);
        let mut var = 0.0;
        for i in 0..m {
            for j in 0..m {
                var += vu * phi.powi((i as i32 - j as i32).abs());
            }
        }
        let f = a * a * var + 2.0 * s2n;
        let (z0, z1) = (10.0, 10.7);
        let v = z1 - z0 - a * m as f64 * mu;
        let want = -0.5 * ((2.0 * std::f64::consts::PI).ln() + f.ln() + v * v / f);
        let seg = {
            let mut s = vec![f64::NAN; m + 1];
            s[0] = z0;
            s[m] = z1;
            // Fill the cells between with anything finite: thinning uses cells 0 and m only.
            for c in s.iter_mut().take(m).skip(1) {
                *c = 0.0;
            }
            s
        };
        let got = altitude_loglike(&[seg.as_slice()], a * 100.0, m, &AltitudeParams { phi, sigma2_e: s2e, sigma2_n: s2n, mean: mu })
            .unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    #[test]
    fn spd_inverse() {
        let a = [[4.0, 1.0, 0.5, 0.0], [1.0, 3.0, 0.2, 0.1], [0.5, 0.2, 2.0, 0.3], [0.0, 0.1, 0.3, 1.0]];
        let inv = invert_spd4(&a).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                let s: f64 = (0..4).map(|k| a[i][k] * inv[k][j]).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        assert!(invert_spd4(&[[1.0, 2.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]).is_none());
    }
}
