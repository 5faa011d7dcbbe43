//! Topography from noisy GNSS altitude: the AR(1) grade of eq. 2.22 (Appendix A.1.1) as a state-space model
//! over distance, with the altitude its integral and the altitude observed with white noise; exact Gaussian
//! likelihood by a Kalman filter, maximised over (phi, sigma_e^2, sigma_n^2, mean grade).
//!
//! Model, per grid cell k of spacing L_s (grade in %, altitude in m, `a = L_s / 100`):
//! ```text
//!   u_k = Y_k - mu,          u_{k+1} = phi u_k + e_k,      e_k ~ N(0, sigma_e^2)   (eq. 2.22, mean mu)
//!   h_{k+1} = h_k + a (mu + u_k)                                                    (altitude = integral of grade)
//!   z_j = sum_{k=-K..K} w_k h_{j m + k} + n_j,   n_j ~ N(0, sigma_n^2)               (observed every m cells)
//! ```
//! The grid altitude is not the raw fix altitude but ingest's tricube local-linear intercept over a window of
//! `grade_window_m` (default 300 m, `ingest::road`): for fixes placed symmetrically about the cell that is the
//! tricube-weighted mean of the fixes, so the observation equation carries the smoother's weights `w_k`
//! (`Design`; K = 14 for 300 m on 10 m cells; `window_m = 0` gives `z_j = h_{j m} + n_j`). Without them (the
//! first version of this module) the smoother's loss of the altitude's curvature read as a smoother grade:
//! on 500 m hills with 0.5 m fix noise phi came out 1.9 of its SEs above the noise-free oracle and the noise
//! variance at 0; with them 0.6 (`tests/topography_altitude.rs`).
//! Why the observations are thinned to every `m = ceil(obs_spacing_m / L_s)` cells: the smoothed altitude's
//! noise is correlated over +-window/2; two grid points at least one window apart share no fix with non-zero
//! weight, so with `obs_spacing_m >= grade_window_m` the noise of the used points is independent (white, as
//! the model says) and their windows do not overlap (`m >= 2 K + 1`). sigma_n^2 is then the noise variance
//! of the smoothed altitude (about a tenth of the fix noise variance with a fix every 20 m), not of the fixes.
//!
//! Likelihood: each finite run of the altitude (NaN = missing: GNSS outage, or the separator between pooled
//! missions) is a segment with its own start: the altitude is diffuse (its first observation fixes it,
//! and contributes no likelihood term: the exact diffuse limit, see `sums`), the grade starts from its
//! stationary law `N(0, sigma_e^2 / (1 - phi^2))`. Between observations the state is propagated over the gap
//! between two windows at once (`T^g`, drift `g a mu`, covariance `sum T^i Q T'^i`) and through the window
//! with the weighted sum as a third state (`window_map`). sigma_e^2 is concentrated out while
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
use crate::models::optim::bfgs;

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
type M3 = [[f64; 3]; 3];

/// How the grid altitude relates to the true altitude: cells of `a = L_s / 100` m per % of grade, used
/// observations `m` cells apart, and the smoother's weights on the true altitude of cells `-K..=K` around the
/// observed cell (`kernel.len() = 2 K + 1`, sum 1; `[1.0]` = the altitude observed at the cell itself).
#[derive(Clone, Debug)]
struct Design {
    a: f64,
    m: usize,
    kernel: Vec<f64>,
}

impl Design {
    /// `window_m`: full width of ingest's tricube local-linear smoother (`grade_window_m`); below two cells the
    /// altitude is taken as observed at the cell. For fixes placed symmetrically about the cell the
    /// local-linear intercept equals the tricube-weighted mean of the fixes (the slope term vanishes with the
    /// weighted mean offset), so the grid altitude is `sum_k w_k h_{c+k}` plus noise with
    /// `w_k = tricube(k L_s / (window / 2))` normalised; the fixes are replaced by the cells (dense-fix limit:
    /// with a fix every 20 m on 10 m cells a Riemann sum of the same kernel).
    fn new(spacing_m: f64, m: usize, window_m: f64) -> Design {
        let half = window_m / 2.0;
        let kc = if half >= spacing_m { (half / spacing_m).ceil() as usize - 1 } else { 0 };
        let mut kernel: Vec<f64> = (0..=2 * kc)
            .map(|i| {
                let u = ((i as f64 - kc as f64) * spacing_m / half.max(spacing_m)).abs();
                if u >= 1.0 { 0.0 } else { (1.0 - u * u * u).powi(3) }
            })
            .collect();
        let sum: f64 = kernel.iter().sum();
        kernel.iter_mut().for_each(|w| *w /= sum);
        Design { a: spacing_m / 100.0, m, kernel }
    }

    fn half(&self) -> usize {
        (self.kernel.len() - 1) / 2
    }
}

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

/// The walk through one smoother window, from [h, u] at cell c - K to [h, u, S] at cell c + K with
/// `S = sum_k w_k h_{c+k}`: `y = A x + d mean + eta`, eta ~ N(0, Q) (unit sigma_e^2). Returned as 3x3 with the
/// input's third component (S at the window start) ignored (it starts at 0).
fn window_map(phi: f64, d: &Design) -> (M3, [f64; 3], M3) {
    let mut am: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
    let mut dm = [0.0; 3];
    let mut q: M3 = [[0.0; 3]; 3];
    let t: M3 = [[1.0, d.a, 0.0], [0.0, phi, 0.0], [0.0, 0.0, 1.0]];
    for (i, &w) in d.kernel.iter().enumerate() {
        // Accumulate S += w h: row 2 += w row 0 (of A, d and Q's rows and columns).
        for j in 0..3 {
            am[2][j] += w * am[0][j];
        }
        dm[2] += w * dm[0];
        for j in 0..3 {
            q[2][j] += w * q[0][j];
        }
        for j in 0..3 {
            q[j][2] += w * q[j][0];
        }
        if i + 1 == d.kernel.len() {
            break;
        }
        // Advance one cell: y <- T y + [a mean, 0, 0] + [0, e, 0].
        am = mul3(&t, &am);
        dm = [dm[0] + d.a * dm[1] + d.a, phi * dm[1], dm[2]];
        q = mul3_t(&mul3(&t, &q), &t);
        q[1][1] += 1.0;
    }
    // The drift coefficient of u is zero (u is the centred grade): dm[1] stays 0.
    (am, dm, q)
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

fn mul3(x: &M3, y: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| x[i][k] * y[k][j]).sum();
        }
    }
    r
}

/// x y'
fn mul3_t(x: &M3, y: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| x[i][k] * y[j][k]).sum();
        }
    }
    r
}

/// Kalman sums with sigma_e^2 = 1 and noise ratio `ratio = sigma_n^2 / sigma_e^2`: (n, sum ln F, sum v^2 / F).
///
/// Per segment the state [h, u] is carried at the end cell (c + K) of each observation's smoother window;
/// from there the gap of `m - 2K` cells (`propagate`) and the next window (`window_map`) give the prediction
/// of [h, u, S], S observed with noise. The first observation: the altitude is diffuse, so (exact diffuse
/// limit, no likelihood term) with `S = h_{c-K} + S_rel` (the weights sum to 1) the walk is run from
/// h_{c-K} = 0 and then `h_{c+K} = z_0 - n_0 + (h_rel - S_rel)`; u keeps its stationary law.
fn sums(obs: &[Vec<f64>], phi: f64, ratio: f64, mean: f64, d: &Design) -> Option<(usize, f64, f64)> {
    if !(phi.abs() < 1.0 && ratio >= 0.0 && ratio.is_finite() && mean.is_finite()) {
        return None;
    }
    let kh = d.half();
    if d.m < 2 * kh + 1 {
        return None;
    }
    let (tg, drift_g, qg) = propagate(phi, d.a, d.m - 2 * kh);
    let (aw, dw, qw) = window_map(phi, d);
    let var_u = 1.0 / (1.0 - phi * phi);
    // First observation, relative walk from [0, u ~ N(0, var_u)].
    let mean_rel = [dw[0] * mean, 0.0, dw[2] * mean];
    let mut c_rel = qw;
    for i in 0..3 {
        for j in 0..3 {
            c_rel[i][j] += aw[i][1] * var_u * aw[j][1];
        }
    }
    // D = h_rel - S_rel; state after the first observation: [z_0 + E D, E u] with Var(h) = Var(D) + ratio.
    let var_dd = c_rel[0][0] - 2.0 * c_rel[0][2] + c_rel[2][2];
    let cov_du = c_rel[0][1] - c_rel[2][1];
    let p_first: M2 = [[var_dd + ratio, cov_du], [cov_du, c_rel[1][1]]];
    let (mut n, mut sln, mut sv2) = (0usize, 0.0, 0.0);
    for z in obs {
        let mut x = [z[0] + mean_rel[0] - mean_rel[2], 0.0];
        let mut p = p_first;
        for &zj in &z[1..] {
            // Gap: [h, u] from window end to the next window's start.
            let x2 = [tg[0][0] * x[0] + tg[0][1] * x[1] + drift_g * mean, tg[1][1] * x[1]];
            let mut p2 = mul_t(&mul(&tg, &p), &tg);
            for i in 0..2 {
                for j in 0..2 {
                    p2[i][j] += qg[i][j];
                }
            }
            // Window: [h, u, S].
            let y = [
                aw[0][0] * x2[0] + aw[0][1] * x2[1] + dw[0] * mean,
                aw[1][0] * x2[0] + aw[1][1] * x2[1] + dw[1] * mean,
                aw[2][0] * x2[0] + aw[2][1] * x2[1] + dw[2] * mean,
            ];
            let mut p3 = qw;
            for i in 0..3 {
                for j in 0..3 {
                    p3[i][j] += (0..2).map(|k| (0..2).map(|l| aw[i][k] * p2[k][l] * aw[j][l]).sum::<f64>()).sum::<f64>();
                }
            }
            let f = p3[2][2] + ratio;
            if !(f > 0.0 && f.is_finite()) {
                return None;
            }
            let v = zj - y[2];
            n += 1;
            sln += f.ln();
            sv2 += v * v / f;
            let k = [p3[0][2] / f, p3[1][2] / f];
            x = [y[0] + k[0] * v, y[1] + k[1] * v];
            p = [[p3[0][0] - k[0] * p3[2][0], p3[0][1] - k[0] * p3[2][1]], [p3[1][0] - k[1] * p3[2][0], p3[1][1] - k[1] * p3[2][1]]];
            // Symmetrise against rounding.
            let off = 0.5 * (p[0][1] + p[1][0]);
            p[0][1] = off;
            p[1][0] = off;
        }
    }
    Some((n, sln, sv2))
}

/// Exact log-likelihood of the thinned observations at the natural parameters.
fn loglike_obs(obs: &[Vec<f64>], p: &AltitudeParams, d: &Design) -> Option<f64> {
    if !(p.sigma2_e > 0.0) {
        return None;
    }
    let (n, sln, sv2) = sums(obs, p.phi, p.sigma2_n / p.sigma2_e, p.mean, d)?;
    let n = n as f64;
    Some(-0.5 * (n * (2.0 * std::f64::consts::PI).ln() + sln + n * p.sigma2_e.ln() + sv2 / p.sigma2_e))
}

/// Exact log-likelihood of the altitude segments (NaN = missing; each finite run restarts) at `p`, observed
/// every `step_cells` cells on a grid of `spacing_m`, the grid altitude being a tricube smoother of full
/// width `window_m` (0: the altitude itself). `None` outside the parameter space or when the windows of two
/// used observations overlap.
pub fn altitude_loglike(segments: &[&[f64]], spacing_m: f64, step_cells: usize, window_m: f64, p: &AltitudeParams) -> Option<f64> {
    let d = Design::new(spacing_m, step_cells.max(1), window_m);
    let obs = thinned(segments, d.m);
    loglike_obs(&obs, p, &d)
}

/// Maximum-likelihood fit. `obs_spacing_m`: distance between used observations (rounded up to whole cells;
/// at least `window_m`); `window_m`: full width of ingest's altitude smoother (`grade_window_m`, 0 = the grid
/// altitude is the raw altitude); `min_cells`: fewer grid cells spanned by the used observations (or fewer
/// than 10 likelihood terms) gives `Err` with the reason (too little
/// data is not an input error, the caller reports it as not fitted). Starting values: a grid of hill lengths
/// 0.3-10 km and noise variances 0.1-10 m^2, the best by concentrated likelihood refined by BFGS.
pub fn fit_altitude_topography(
    segments: &[&[f64]],
    spacing_m: f64,
    obs_spacing_m: f64,
    window_m: f64,
    min_cells: usize,
) -> Result<AltitudeFit, String> {
    let m = ((obs_spacing_m / spacing_m).ceil() as usize).max(1);
    let d = Design::new(spacing_m, m, window_m);
    if m < 2 * d.half() + 1 {
        return Err(format!(
            "altitude observations {:.0} m apart overlap the smoother window of {window_m} m (need at least {:.0} m)",
            m as f64 * spacing_m,
            (2 * d.half() + 1) as f64 * spacing_m
        ));
    }
    let obs = thinned(segments, m);
    let n_obs: usize = obs.iter().map(|o| o.len() - 1).sum();
    // `min_cells` keeps the meaning of the grade fit's minimum (grid cells of data, `min_ar1_samples`): the
    // used observations must span at least that many cells; below 10 likelihood terms the four parameters
    // are not estimable whatever the distance.
    if n_obs * m < min_cells || n_obs < 10 {
        return Err(format!(
            "{n_obs} altitude observations {:.0} m apart in {} segment(s) ({} cells), need at least 10 and {min_cells} cells",
            m as f64 * spacing_m,
            obs.len(),
            n_obs * m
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
        match sums(&obs, phi, x[1].max(-40.0).exp(), x[2], &d) {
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
    let Some((_, x0)) = best else {
        return Err("likelihood not finite at any start".into());
    };
    let res = bfgs(conc, &x0, 1e-9, 500);
    if !res.converged || !res.f.is_finite() {
        return Err(format!("likelihood maximisation did not converge in {} iterations", res.iterations));
    }
    let phi = res.x[0].tanh();
    if phi >= 1.0 - 1e-12 {
        return Err(format!("grade AR(1) not stationary: phi at the unit-root boundary ({phi})"));
    }
    let ratio = res.x[1].max(-40.0).exp();
    let mean = res.x[2];
    let (n, _, sv2) = sums(&obs, phi, ratio, mean, &d).ok_or("likelihood not finite at the optimum")?;
    let sigma2_e = sv2 / n as f64;
    let params = AltitudeParams { phi, sigma2_e, sigma2_n: ratio * sigma2_e, mean };
    let loglike = loglike_obs(&obs, &params, &d).ok_or("likelihood not finite at the optimum")?;
    let cov = observed_information_cov(&obs, &params, &d);
    Ok(AltitudeFit { params, cov, loglike, n_obs, n_segments: obs.len(), step_cells: m, iterations: res.iterations })
}

/// Covariance of the natural parameters from the numerical Hessian of the log-likelihood in
/// u = (atanh phi, ln sigma_e^2, ln sigma_n^2, mean) (central differences, step 1e-3; the likelihood is exactly
/// quadratic in the mean), mapped by the delta method: Cov = D H_u^{-1} D, D = diag(1 - phi^2, sigma_e^2,
/// sigma_n^2, 1).
fn observed_information_cov(obs: &[Vec<f64>], p: &AltitudeParams, d: &Design) -> Option<[[f64; 4]; 4]> {
    let u0 = [p.phi.atanh(), p.sigma2_e.ln(), p.sigma2_n.max(1e-300).ln(), p.mean];
    let f = |u: &[f64; 4]| -> f64 {
        let q = AltitudeParams { phi: u[0].tanh(), sigma2_e: u[1].exp(), sigma2_n: u[2].exp(), mean: u[3] };
        loglike_obs(obs, &q, d).map_or(f64::NAN, |l| -l)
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
        let got = altitude_loglike(&[seg.as_slice()], a * 100.0, m, 0.0, &AltitudeParams { phi, sigma2_e: s2e, sigma2_n: s2n, mean: mu }).unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    /// With a smoother window the diffuse Kalman likelihood equals the Gaussian density of the contrasts
    /// z_j - z_0 (the diffuse altitude is a common constant of all z: the weights sum to 1), computed here by
    /// brute force from the explicit linear map of the grade path to the contrasts.
    #[test]
    fn smoothed_likelihood_equals_brute_force_contrasts() {
        let (phi, s2e, s2n, mu, ls) = (0.95f64, 0.03, 0.2, -0.4, 10.0);
        let (window, m, nobs) = (100.0, 11usize, 5usize);
        let d = Design::new(ls, m, window);
        let kh = d.half();
        assert_eq!(d.kernel.len(), 9, "window 100 m on 10 m cells: k = -4..4 (tricube 0 at +-5)");
        assert!((d.kernel.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let a = ls / 100.0;
        let z: Vec<f64> = (0..nobs).map(|j| 100.0 + 0.37 * j as f64 - 0.2 * ((j * j) % 3) as f64).collect();
        let mut seg = vec![0.0; (nobs - 1) * m + 1];
        for (j, &zj) in z.iter().enumerate() {
            seg[j * m] = zj;
        }
        let got = altitude_loglike(&[seg.as_slice()], ls, m, window, &AltitudeParams { phi, sigma2_e: s2e, sigma2_n: s2n, mean: mu }).unwrap();
        // Grade cells from the first window's start (global index 0 = cell -K of observation 0).
        let g = (nobs - 1) * m + 2 * kh + 1;
        let vu = s2e / (1.0 - phi * phi);
        let jn = nobs - 1;
        let mut b = vec![vec![0.0; g]; jn];
        for (jj, row) in b.iter_mut().enumerate() {
            let j = jj + 1;
            for (ki, &w) in d.kernel.iter().enumerate() {
                // h at global index q = h_0 + a sum_{i<q} (mu + u_i); observation j uses q = j m + ki.
                for (i, bi) in row.iter_mut().enumerate() {
                    let inc = |q: usize| if i < q { 1.0 } else { 0.0 };
                    *bi += a * w * (inc(j * m + ki) - inc(ki));
                }
            }
        }
        let mut c = vec![vec![0.0; jn]; jn];
        for r in 0..jn {
            for s in 0..jn {
                let mut acc = 0.0;
                for i in 0..g {
                    for k in 0..g {
                        acc += b[r][i] * vu * phi.powi((i as i32 - k as i32).abs()) * b[s][k];
                    }
                }
                c[r][s] = acc + s2n * if r == s { 2.0 } else { 1.0 };
            }
        }
        let resid: Vec<f64> = (1..nobs).map(|j| z[j] - z[0] - a * mu * (j * m) as f64).collect();
        // Cholesky.
        let mut l = vec![vec![0.0; jn]; jn];
        for i in 0..jn {
            for j in 0..=i {
                let s: f64 = c[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
                l[i][j] = if i == j { s.sqrt() } else { s / l[j][j] };
            }
        }
        let mut y = vec![0.0; jn];
        for i in 0..jn {
            y[i] = (resid[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
        }
        let logdet: f64 = (0..jn).map(|i| 2.0 * l[i][i].ln()).sum();
        let want = -0.5 * (jn as f64 * (2.0 * std::f64::consts::PI).ln() + logdet + y.iter().map(|v| v * v).sum::<f64>());
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        // Overlapping windows are refused.
        assert!(altitude_loglike(&[seg.as_slice()], ls, 8, window, &AltitudeParams { phi, sigma2_e: s2e, sigma2_n: s2n, mean: mu }).is_none());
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
