//! The road grade fused from the raw GNSS altitude fixes and the vehicle's longitudinal force balance, by a
//! Kalman smoother whose time axis is the log's own (issue 13, "grade from the vehicle, not only from GNSS").
//! Pure: per-time-bin drive data and the raw fixes in, the fused topography amplitude with its standard
//! error out.
//!
//! **State space** (one step per time bin of the mission's time series, 1 s; `d_k` the bin's distance):
//! ```text
//!   state  x = (h, y, c, mu, b)
//!   h   altitude at d_k, m               h' = h + a (mu + (y + y') / 2),  a = (d_{k+1} - d_k) / 100
//!   y   grade less its mean, %           y' = phi^(dd / L_s) y + e,  Var e = s_y^2 (1 - phi^(2 dd / L_s))   (eq. 2.22)
//!   c   receiver's vertical bias, m      c' = exp(-dt / tau) c + n,  Var n = s_c^2 (1 - exp(-2 dt / tau))
//!   mu  mean grade, %; b  force offset, % (constants)
//!   fix j in bin k:   alt_j = h + (y + mu) (d_j - d_k) / 100 + c + eps_j,   Var eps = r_a   (white, per fix)
//!   driving bin k:    z_k = K u_k - w_k = y + mu + b + nu_k,             Var nu = r_f
//! ```
//! The grade is an AR(1) over **distance** (eq. 2.22, the thesis's topography model), the GNSS bias an
//! Ornstein-Uhlenbeck process in **time** (a receiver's vertical error drifts with time, not with road: it
//! keeps drifting while the truck stands), the fix noise white at the fix rate. Because the fixes carry their
//! time, the three are separately identifiable: white noise decorrelates from one fix to the next, the bias
//! over minutes, and the topography over distance (it does not move while the truck stands). The force grade
//! (`models::road::grade_fusion::force_feature`, thesis eq. 2.6, 2.11-2.13 with the documented
//! [`VehiclePriors`]) observes the grade where the engine drives; its scale `K = eta T_ref` is not in the
//! logged messages and is estimated in the likelihood: the altitude gained over each hill, which the fixes
//! measure up to the bias, is `K` times the integrated force feature. The offset `b` (rolling resistance
//! and the constant part of every prior's error) is a state, so it is estimated exactly (linear).
//!
//! **K** ([`ScaleEstimate`]) is estimated first, by maximum likelihood on the **driving runs** alone
//! (`run_loglike`): inside a run of consecutive driving bins the altitude follows the force grade,
//! `h' = h + a ((z_k + z_{k+1}) / 2 - b)`, each run restarts the altitude diffuse, and the bias runs on in time;
//! parameters (K, tau, s_c^2, r_a, r_f), K searched over [`K_RANGE_NM`] (a profile for the start, then BFGS)
//! and refused outside it. Conditioning on the force grade is the point: the full likelihood, which also
//! models the grade where the engine does not drive, put K 20-60 % too high on every sample mission
//! (log-likelihood 10-100 above the generator's eta T_ref): descents are where the force balance is blind,
//! and an AR(1) fitted to the driven grade calls them improbable, so a too large K with a too large grade
//! variance explained them more cheaply. On the driving runs K came within 0-19 % (1-2 SE) of the
//! generator's eta T_ref.
//!
//! **The other hyperparameters** `(phi, s_y^2, tau, s_c^2, r_a, r_f)` then maximise the exact Gaussian
//! likelihood of the fixes and of the force grade with K held; `h`, `mu` and `b` start diffuse (variance
//! `1e6 m^2`, `1e2 %^2`). No prior enters; the starts are generic values. Standard errors come from the
//! observed information (central-difference Hessian in the transformed parameters; a parameter at the edge
//! of its domain, e.g. a force noise variance driven to 0, is held).
//!
//! **The topography amplitude** `sigma_Y^2` (eq. 2.24) of the mission is the variance over its grid cells
//! of the true grade; its posterior given the data and the estimated hyperparameters is sampled by the
//! simulation smoother of Durbin and Koopman (2002) (`draws` paths, fixed seed): the reported value is the
//! posterior mean of the cells' variance, its standard error combines the posterior spread (the grade the
//! data leave unknown: downhill cells without a force grade, GNSS outages) and the hyperparameters'
//! uncertainty (delta method, the gradient by central differences of the draws' mean with common random
//! numbers, since the mean of the smoothed cells' spread plus their posterior variance also counts the
//! posterior variance of the mission's mean grade, which grows along the phi / s_y^2 ridge) and `K`'s SE
//! (delta method in ln K).
//!
//! **Limits (measured, docs/classify.md):** the SE is too small (|fused - true| <= 2 SE on 71 % of 17
//! fresh missions) and the variance tends to be low on long descents, where the grade is interpolated by
//! the AR(1) of the driven road; a mission whose information matrix is not positive definite gets no SE
//! (the classifier then keeps the GNSS class).
//!
//! **Which source dominated**: the smoother is run with each source alone at the fused hyperparameters; the
//! force share is `I_f / (I_f + I_g)`, `I = mean(1 / V_y) - 1 / s_y^2` over the cells (the information
//! each source adds to the prior). The GNSS-only estimate is the same model fitted without the force
//! observations (five hyperparameters).

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::grade_fusion::{Dominant, DriveBin, FusionRules, VehiclePriors, force_feature};
use crate::models::optim::bfgs;
use crate::models::uncertainty::{hessian, invert};

const NS: usize = 5;
/// The range of K = eta T_ref of road vehicles with a J1939 engine, Nm: reference torques of light-duty
/// to the largest heavy-duty diesels (about 250-3500 Nm, VECTO's generic engines 600-2500 Nm) times a
/// driveline efficiency of 0.85-0.98, with margin. Used to start the search and to refuse an estimate.
const K_RANGE_NM: (f64, f64) = (200.0, 8000.0);
/// Draws per evaluation of the variance's gradient (common random numbers: the differences of nearby
/// hyperparameters carry little Monte Carlo noise).
const GRAD_DRAWS: usize = 50;
type V = [f64; NS];
type M = [[f64; NS]; NS];
const H_: usize = 0;
const Y_: usize = 1;
const C_: usize = 2;
const MU_: usize = 3;
const B_: usize = 4;

/// One raw GNSS altitude fix as the fusion reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltitudeFix {
    /// Time from the centre of the first time bin, s.
    pub t_s: f64,
    /// Distance along the route at the fix (the vehicle distance at its time, as ingest projects fixes), m.
    pub dist_m: f64,
    /// Altitude, m.
    pub alt_m: f64,
}

/// Settings of the fusion (documented defaults).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FusionSettings {
    /// Simulation-smoother draws of the posterior grade (the Monte Carlo error of the posterior mean of
    /// sigma_Y^2 is its posterior sd over sqrt(draws)).
    pub draws: usize,
    /// Seed of the simulation smoother.
    pub seed: u64,
    /// Fewest driving bins for a force observation model (below it the force grade is not used).
    pub min_force_bins: usize,
    /// Fewest fixes with an altitude.
    pub min_fixes: usize,
    /// BFGS iterations.
    pub max_iter: usize,
    /// K = eta T_ref when known (e.g. from the engine's reference torque, J1939 EC1 SPN 544, and a driveline
    /// efficiency), Nm: then it is not estimated. `None` (the default): estimated in the likelihood.
    pub known_k_nm: Option<f64>,
}

impl Default for FusionSettings {
    fn default() -> Self {
        FusionSettings { draws: 200, seed: 13, min_force_bins: 60, min_fixes: 200, max_iter: 400, known_k_nm: None }
    }
}

/// Hyperparameters of the state space (natural units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusionParams {
    /// K = eta T_ref, Nm (NaN in the GNSS-only model).
    pub k_nm: f64,
    /// AR(1) coefficient of the grade per grid spacing.
    pub phi: f64,
    /// Stationary variance of the grade (eq. 2.24 of the model), %^2.
    pub grade_var_pct2: f64,
    /// Time constant of the GNSS vertical bias, s.
    pub bias_tau_s: f64,
    /// Stationary variance of the GNSS vertical bias, m^2.
    pub bias_var_m2: f64,
    /// White noise variance of a fix's altitude, m^2.
    pub fix_var_m2: f64,
    /// Noise variance of the force grade per time bin, %^2 (NaN in the GNSS-only model).
    pub force_var_pct2: f64,
}

/// Standard errors of [`FusionParams`] (observed information, delta method); NaN where not estimated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusionParamsSe {
    /// SE of K, Nm.
    pub k_nm: f64,
    /// SE of phi.
    pub phi: f64,
    /// SE of the grade variance, %^2.
    pub grade_var_pct2: f64,
    /// SE of the bias time constant, s.
    pub bias_tau_s: f64,
    /// SE of the bias variance, m^2.
    pub bias_var_m2: f64,
    /// SE of the fix noise variance, m^2.
    pub fix_var_m2: f64,
    /// SE of the force noise variance, %^2.
    pub force_var_pct2: f64,
}

/// One fitted state space (fused, or GNSS only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GradeEstimate {
    /// Posterior mean of the cells' grade variance sigma_Y^2, %^2 (module docs).
    pub variance_pct2: f64,
    /// Its standard error, %^2 (posterior spread and hyperparameter uncertainty combined; NaN when the
    /// observed information is not positive definite).
    pub variance_se_pct2: f64,
    /// The posterior part of the SE (sd of the draws), %^2.
    pub posterior_sd_pct2: f64,
    /// The hyperparameter part of the SE (delta method), %^2 (NaN when not available).
    pub param_se_pct2: f64,
    /// The hyperparameters.
    pub params: FusionParams,
    /// Their SEs (`None` when the observed information is not positive definite).
    pub params_se: Option<FusionParamsSe>,
    /// Posterior mean of the force offset b, %.
    pub offset_pct: f64,
    /// Log-likelihood at the estimate.
    pub loglike: f64,
    /// Whether BFGS met its stopping test.
    pub converged: bool,
    /// Smoothed grade per grid cell, %.
    #[serde(skip)]
    pub grade_pct: Vec<f64>,
}

/// The fused grade of one mission with its GNSS-only counterpart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusedTopography {
    /// K from the driving runs.
    pub scale: ScaleEstimate,
    /// The fusion of fixes and force grade.
    pub fused: GradeEstimate,
    /// The same state space on the fixes alone.
    pub gnss_only: GradeEstimate,
    /// Force share of the information added over the prior (module docs).
    pub force_share: f64,
    /// The source that dominated.
    pub dominant: Dominant,
    /// Time bins with a force observation.
    pub force_bins: usize,
    /// Fixes with an altitude.
    pub fixes: usize,
    /// Time bins.
    pub bins: usize,
}

/// Observations of the model, per bin.
struct Data {
    /// Distance of each bin, m.
    d: Vec<f64>,
    /// Fixes of bin k: `fix_at[k]..fix_at[k + 1]` into `fix_delta`, `fix_alt`.
    fix_at: Vec<usize>,
    fix_delta: Vec<f64>,
    fix_alt: Vec<f64>,
    /// Force feature (u, w) per bin (NaN = not driving).
    u: Vec<f64>,
    w: Vec<f64>,
    step_s: f64,
    spacing_m: f64,
}

#[derive(Clone, Copy, Debug)]
struct Model {
    k: f64,
    phi: f64,
    var_y: f64,
    tau: f64,
    var_c: f64,
    r_a: f64,
    r_f: f64,
    use_fix: bool,
    use_force: bool,
}

/// Parameter vector layout: [ln K, atanh phi, ln s_y^2, ln tau, ln s_c^2, ln r_a, ln r_f] (fused) or the
/// five without K and r_f (GNSS only).
fn model_of(x: &[f64], with_force: bool) -> Option<Model> {
    if x.iter().any(|v| !v.is_finite() || v.abs() > 40.0) {
        return None;
    }
    let (k, rest) = if with_force { (x[0].exp(), &x[1..]) } else { (f64::NAN, x) };
    if rest[0].abs() > 9.0 {
        return None;
    }
    Some(Model {
        k,
        phi: rest[0].tanh(),
        var_y: rest[1].exp(),
        tau: rest[2].exp(),
        var_c: rest[3].exp(),
        r_a: rest[4].exp(),
        r_f: if with_force { rest[5].exp() } else { f64::NAN },
        use_fix: true,
        use_force: with_force,
    })
}

/// Transition matrix and process noise from bin k to k + 1.
fn transition(m: &Model, dd: f64, dt: f64, spacing_m: f64) -> (M, M) {
    let a = dd / 100.0;
    let ph = m.phi.powf(dd / spacing_m);
    let pc = (-dt / m.tau).exp();
    let qy = m.var_y * (1.0 - ph * ph);
    let qc = m.var_c * (1.0 - pc * pc);
    let mut t = [[0.0; NS]; NS];
    t[H_][H_] = 1.0;
    t[H_][Y_] = a * (1.0 + ph) / 2.0;
    t[H_][MU_] = a;
    t[Y_][Y_] = ph;
    t[C_][C_] = pc;
    t[MU_][MU_] = 1.0;
    t[B_][B_] = 1.0;
    let mut q = [[0.0; NS]; NS];
    q[Y_][Y_] = qy;
    q[H_][Y_] = a / 2.0 * qy;
    q[Y_][H_] = a / 2.0 * qy;
    q[H_][H_] = a * a / 4.0 * qy;
    q[C_][C_] = qc;
    (t, q)
}

fn tpt(t: &M, p: &M, q: &M) -> M {
    let mut tp = [[0.0; NS]; NS];
    for i in 0..NS {
        for j in 0..NS {
            let mut s = 0.0;
            for k in 0..NS {
                s += t[i][k] * p[k][j];
            }
            tp[i][j] = s;
        }
    }
    let mut out = [[0.0; NS]; NS];
    for i in 0..NS {
        for j in i..NS {
            let mut s = q[i][j];
            for k in 0..NS {
                s += tp[i][k] * t[j][k];
            }
            out[i][j] = s;
            out[j][i] = s;
        }
    }
    out
}

fn mv(a: &M, v: &V) -> V {
    let mut o = [0.0; NS];
    for i in 0..NS {
        for k in 0..NS {
            o[i] += a[i][k] * v[k];
        }
    }
    o
}

fn mtv(a: &M, v: &V) -> V {
    let mut o = [0.0; NS];
    for i in 0..NS {
        for k in 0..NS {
            o[i] += a[k][i] * v[k];
        }
    }
    o
}

fn dot(a: &V, b: &V) -> f64 {
    (0..NS).map(|i| a[i] * b[i]).sum()
}

/// One scalar observation as the filter saw it.
#[derive(Clone, Copy)]
struct Obs {
    hv: V,
    f: f64,
    kg: V,
    /// Index into the data: fix index, or `usize::MAX - k` for the force observation of bin k.
    src: usize,
}

/// Forward pass: gains (data-independent given the model and the pattern), innovations, log-likelihood.
struct Pass {
    loglike: f64,
    /// Per bin: predicted covariance, the transition into the bin, and its observations.
    p_pred: Vec<M>,
    trans: Vec<M>,
    obs_at: Vec<usize>,
    obs: Vec<Obs>,
    x0: V,
}

fn initial(m: &Model, alt0: f64) -> (V, M) {
    let mut p = [[0.0; NS]; NS];
    p[H_][H_] = 1e6;
    p[Y_][Y_] = m.var_y;
    p[C_][C_] = m.var_c;
    p[MU_][MU_] = 1e2;
    p[B_][B_] = 1e2;
    ([alt0, 0.0, 0.0, 0.0, 0.0], p)
}

/// The observation vector of a fix and of the force grade.
fn h_fix(delta: f64) -> V {
    let mut h = [0.0; NS];
    h[H_] = 1.0;
    h[Y_] = delta;
    h[C_] = 1.0;
    h[MU_] = delta;
    h
}

fn h_force() -> V {
    let mut h = [0.0; NS];
    h[Y_] = 1.0;
    h[MU_] = 1.0;
    h[B_] = 1.0;
    h
}

/// Observed values of the data (`z` of the force grade from K).
fn value(d: &Data, m: &Model, src: usize) -> f64 {
    if src >= usize::MAX / 2 {
        let k = usize::MAX - src;
        m.k * d.u[k] - d.w[k]
    } else {
        d.fix_alt[src]
    }
}

/// Kalman filter. With `keep`, stores what the smoothers need.
fn filter(d: &Data, m: &Model, keep: bool) -> Pass {
    let n = d.d.len();
    let alt0 = d.fix_alt.first().copied().unwrap_or(0.0);
    let (x0, p0) = initial(m, alt0);
    let (mut x, mut p) = (x0, p0);
    let ln2pi = (2.0 * std::f64::consts::PI).ln();
    let mut ll = 0.0;
    let mut pass = Pass { loglike: 0.0, p_pred: Vec::new(), trans: Vec::new(), obs_at: Vec::new(), obs: Vec::new(), x0 };
    if keep {
        pass.p_pred.reserve(n);
        pass.trans.reserve(n);
        pass.obs_at.reserve(n + 1);
    }
    for k in 0..n {
        let t = if k > 0 {
            let (t, q) = transition(m, (d.d[k] - d.d[k - 1]).max(0.0), d.step_s, d.spacing_m);
            x = mv(&t, &x);
            p = tpt(&t, &p, &q);
            t
        } else {
            let mut i = [[0.0; NS]; NS];
            (0..NS).for_each(|j| i[j][j] = 1.0);
            i
        };
        if keep {
            pass.p_pred.push(p);
            pass.trans.push(t);
            pass.obs_at.push(pass.obs.len());
        }
        let mut update = |hv: V, y: f64, r: f64, src: usize, x: &mut V, p: &mut M| {
            let ph = mv(p, &hv);
            let f = dot(&hv, &ph) + r;
            let v = y - dot(&hv, x);
            ll -= 0.5 * (ln2pi + f.ln() + v * v / f);
            let kg: V = ph.map(|e| e / f);
            for i in 0..NS {
                x[i] += kg[i] * v;
                for j in 0..NS {
                    p[i][j] -= kg[i] * ph[j];
                }
            }
            if keep {
                pass.obs.push(Obs { hv, f, kg, src });
            }
        };
        if m.use_fix {
            for j in d.fix_at[k]..d.fix_at[k + 1] {
                update(h_fix(d.fix_delta[j]), d.fix_alt[j], m.r_a, j, &mut x, &mut p);
            }
        }
        if m.use_force && d.u[k].is_finite() {
            let src = usize::MAX - k;
            update(h_force(), value(d, m, src), m.r_f, src, &mut x, &mut p);
        }
    }
    if keep {
        pass.obs_at.push(pass.obs.len());
    }
    pass.loglike = ll;
    pass
}

/// Smoothed grade deviation `y` per bin for observation values `vals` (indexed like `pass.obs`), from the
/// stored gains: the fixed-interval smoother in its inverse-free form (de Jong 1989: `r` recursion).
fn smooth_mean(pass: &Pass, vals: &[f64], x_start: V) -> Vec<f64> {
    let n = pass.p_pred.len();
    // Forward: predicted means and innovations.
    let mut xp = Vec::with_capacity(n);
    let mut innov = vec![0.0; pass.obs.len()];
    let mut x = x_start;
    for k in 0..n {
        if k > 0 {
            x = mv(&pass.trans[k], &x);
        }
        xp.push(x);
        for j in pass.obs_at[k]..pass.obs_at[k + 1] {
            let o = &pass.obs[j];
            let v = vals[j] - dot(&o.hv, &x);
            innov[j] = v;
            for i in 0..NS {
                x[i] += o.kg[i] * v;
            }
        }
    }
    let mut out = vec![0.0; n];
    let mut r = [0.0; NS];
    for k in (0..n).rev() {
        for j in (pass.obs_at[k]..pass.obs_at[k + 1]).rev() {
            let o = &pass.obs[j];
            // r <- H v / F + (I - K H')' r
            let kr = dot(&o.kg, &r);
            for i in 0..NS {
                r[i] += o.hv[i] * (innov[j] / o.f - kr);
            }
        }
        let pr = mv(&pass.p_pred[k], &r);
        out[k] = xp[k][Y_] + pr[Y_];
        r = mtv(&pass.trans[k], &r);
    }
    out
}

/// Smoothed variance of `y` per bin (the `N` recursion).
fn smooth_var(pass: &Pass) -> Vec<f64> {
    let n = pass.p_pred.len();
    let mut out = vec![0.0; n];
    let mut nm = [[0.0; NS]; NS];
    for k in (0..n).rev() {
        for j in (pass.obs_at[k]..pass.obs_at[k + 1]).rev() {
            let o = &pass.obs[j];
            // N <- H H' / F + L' N L, L = I - K H'
            let mut l = [[0.0; NS]; NS];
            for a in 0..NS {
                for b in 0..NS {
                    l[a][b] = f64::from(u8::from(a == b)) - o.kg[a] * o.hv[b];
                }
            }
            let zero = [[0.0; NS]; NS];
            let lnl = tpt_t(&l, &nm, &zero);
            for a in 0..NS {
                for b in 0..NS {
                    nm[a][b] = lnl[a][b] + o.hv[a] * o.hv[b] / o.f;
                }
            }
        }
        let p = &pass.p_pred[k];
        let pn = mm(p, &nm);
        let pnp_yy: f64 = (0..NS).map(|i| pn[Y_][i] * p[i][Y_]).sum();
        out[k] = (p[Y_][Y_] - pnp_yy).max(0.0);
        let zero = [[0.0; NS]; NS];
        nm = tpt_t(&pass.trans[k], &nm, &zero);
    }
    out
}

fn mm(a: &M, b: &M) -> M {
    let mut c = [[0.0; NS]; NS];
    for i in 0..NS {
        for j in 0..NS {
            for k in 0..NS {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

/// `T' N T + q`.
fn tpt_t(t: &M, n: &M, q: &M) -> M {
    let mut tt = [[0.0; NS]; NS];
    for i in 0..NS {
        for j in 0..NS {
            tt[i][j] = t[j][i];
        }
    }
    tpt(&tt, n, q)
}

/// Cell values (cell centres `(i + 1/2) L_s`) of a per-bin series, linear in distance between bins.
fn to_cells(d: &[f64], v: &[f64], spacing_m: f64, n_cells: usize) -> Vec<f64> {
    (0..n_cells)
        .map(|i| {
            let x = (i as f64 + 0.5) * spacing_m;
            let k = d.partition_point(|&di| di <= x);
            if k == 0 {
                return v[0];
            }
            if k >= d.len() {
                return v[d.len() - 1];
            }
            let (d0, d1) = (d[k - 1], d[k]);
            let f = if d1 > d0 { (x - d0) / (d1 - d0) } else { 0.0 };
            v[k - 1] + f * (v[k] - v[k - 1])
        })
        .collect()
}

fn cell_variance(c: &[f64]) -> f64 {
    let n = c.len() as f64;
    let m = c.iter().sum::<f64>() / n;
    c.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n
}

fn obs_values(d: &Data, m: &Model, pass: &Pass) -> Vec<f64> {
    pass.obs.iter().map(|o| value(d, m, o.src)).collect()
}

/// Information each source adds: `mean(1 / V_y) - 1 / s_y^2` over the cells.
fn information(d: &Data, m: &Model, n_cells: usize) -> f64 {
    let pv = smooth_var(&filter(d, m, true));
    let c = to_cells(&d.d, &pv, d.spacing_m, n_cells);
    (c.iter().map(|v| 1.0 / v.max(1e-12)).sum::<f64>() / n_cells as f64 - 1.0 / m.var_y).max(0.0)
}

/// Durbin-Koopman simulation smoother: realised cell variances of `draws` posterior grade paths.
fn posterior_draws(d: &Data, m: &Model, pass: &Pass, y_hat: &[f64], n_cells: usize, s: &FusionSettings) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(s.seed);
    let n = d.d.len();
    let mut nrm = || -> f64 { StandardNormal.sample(&mut rng) };
    let mut out = Vec::with_capacity(s.draws);
    for _ in 0..s.draws {
        // Unconditional draw of the state path (diffuse states at 0) and of the observations.
        let mut x: V = [0.0, m.var_y.sqrt() * nrm(), m.var_c.sqrt() * nrm(), 0.0, 0.0];
        let mut ys = vec![0.0; n];
        let mut vals = vec![0.0; pass.obs.len()];
        for k in 0..n {
            if k > 0 {
                let dd = (d.d[k] - d.d[k - 1]).max(0.0);
                let a = dd / 100.0;
                let ph = m.phi.powf(dd / d.spacing_m);
                let pc = (-d.step_s / m.tau).exp();
                let y1 = ph * x[Y_] + (m.var_y * (1.0 - ph * ph)).sqrt() * nrm();
                x[H_] += a * (x[MU_] + (x[Y_] + y1) / 2.0);
                x[Y_] = y1;
                x[C_] = pc * x[C_] + (m.var_c * (1.0 - pc * pc)).sqrt() * nrm();
            }
            ys[k] = x[Y_];
            for j in pass.obs_at[k]..pass.obs_at[k + 1] {
                let o = &pass.obs[j];
                let r = if o.src >= usize::MAX / 2 { m.r_f } else { m.r_a };
                vals[j] = dot(&o.hv, &x) + r.sqrt() * nrm();
            }
        }
        let ys_hat = smooth_mean(pass, &vals, [0.0; NS]);
        let path: Vec<f64> = (0..n).map(|k| y_hat[k] + ys[k] - ys_hat[k]).collect();
        out.push(cell_variance(&to_cells(&d.d, &path, d.spacing_m, n_cells)));
    }
    out
}

/// Posterior mean and sd of the cells' grade variance under model `m` (simulation smoother, `draws`
/// paths from `seed`: the same seed at nearby `m` gives common random numbers, so the mean is a smooth
/// function of the hyperparameters and can be differentiated numerically).
fn draw_variance(d: &Data, m: &Model, n_cells: usize, s: &FusionSettings, draws: usize) -> (f64, f64) {
    let pass = filter(d, m, true);
    let vals = obs_values(d, m, &pass);
    let y_hat = smooth_mean(&pass, &vals, pass.x0);
    let v = posterior_draws(d, m, &pass, &y_hat, n_cells, &FusionSettings { draws, ..*s });
    let nd = v.len() as f64;
    let mean = v.iter().sum::<f64>() / nd;
    (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nd - 1.0).max(1.0)).sqrt())
}

/// Estimate of K from the driving runs (module docs, "K").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScaleEstimate {
    /// K = eta T_ref, Nm.
    pub k_nm: f64,
    /// Its standard error (observed information), Nm; NaN when the information is not positive definite.
    pub k_se_nm: f64,
    /// Driving runs used (at least two fixes each).
    pub runs: usize,
    /// Fixes inside them.
    pub fixes: usize,
}

/// Log-likelihood of the fixes inside the driving runs given the force grade, state (h, c, b): inside a run
/// the altitude follows the force grade, `h' = h + a ((z_k + z_{k+1}) / 2 - b)` (plus the integrated force
/// noise `a^2 r_f`), and restarts diffuse at each run's start; the bias `c` runs on in time. Parameters
/// [ln K, ln tau, ln s_c^2, ln r_a, ln r_f].
fn run_loglike(d: &Data, x: &[f64]) -> Option<(f64, usize, usize)> {
    if x.iter().any(|v| !v.is_finite() || v.abs() > 40.0) {
        return None;
    }
    let (k, tau, var_c, r_a, r_f) = (x[0].exp(), x[1].exp(), x[2].exp(), x[3].exp(), x[4].exp());
    let z: Vec<f64> = (0..d.d.len()).map(|i| k * d.u[i] - d.w[i]).collect();
    // States: 0 h, 1 c, 2 b.
    let mut xs = [0.0f64; 3];
    let mut p = [[0.0f64; 3]; 3];
    p[1][1] = var_c;
    p[2][2] = 1e2;
    let ln2pi = (2.0 * std::f64::consts::PI).ln();
    let (mut ll, mut runs, mut used) = (0.0, 0usize, 0usize);
    let mut in_run = false;
    let mut run_fixes = 0usize;
    for i in 0..d.d.len() {
        let pc = if i > 0 { (-d.step_s / tau).exp() } else { 1.0 };
        // Bias: OU in time, every bin.
        xs[1] *= pc;
        for j in 0..3 {
            p[1][j] *= pc;
            p[j][1] *= pc;
        }
        p[1][1] += var_c * (1.0 - pc * pc);
        if !z[i].is_finite() {
            if in_run && run_fixes >= 2 {
                runs += 1;
            }
            in_run = false;
            continue;
        }
        if in_run {
            let a = (d.d[i] - d.d[i - 1]).max(0.0) / 100.0;
            // h' = h - a b + a (z_{i-1} + z_i) / 2
            xs[0] += a * (0.5 * (z[i - 1] + z[i]) - xs[2]);
            let (p00, p02, p22) = (p[0][0], p[0][2], p[2][2]);
            let p01 = p[0][1];
            let p21 = p[2][1];
            p[0][0] = p00 - 2.0 * a * p02 + a * a * p22 + a * a * r_f;
            p[0][2] = p02 - a * p22;
            p[2][0] = p[0][2];
            p[0][1] = p01 - a * p21;
            p[1][0] = p[0][1];
        } else {
            // A new run: the altitude restarts diffuse.
            in_run = true;
            run_fixes = 0;
            xs[0] = d.fix_alt.get(d.fix_at[i]).copied().unwrap_or(0.0);
            for j in 0..3 {
                p[0][j] = 0.0;
                p[j][0] = 0.0;
            }
            p[0][0] = 1e6;
        }
        for j in d.fix_at[i]..d.fix_at[i + 1] {
            let dl = d.fix_delta[j];
            // alt = h + dl (z_i - b) + c
            let hv = [1.0, 1.0, -dl];
            let y = d.fix_alt[j] - dl * z[i];
            let ph = [0, 1, 2].map(|r| (0..3).map(|c| p[r][c] * hv[c]).sum::<f64>());
            let f = hv[0] * ph[0] + hv[1] * ph[1] + hv[2] * ph[2] + r_a;
            let v = y - (xs[0] + xs[1] - dl * xs[2]);
            if run_fixes > 0 {
                ll -= 0.5 * (ln2pi + f.ln() + v * v / f);
                used += 1;
            }
            run_fixes += 1;
            for r in 0..3 {
                xs[r] += ph[r] / f * v;
                for c in 0..3 {
                    p[r][c] -= ph[r] * ph[c] / f;
                }
            }
        }
    }
    if in_run && run_fixes >= 2 {
        runs += 1;
    }
    ll.is_finite().then_some((ll, runs, used))
}

/// K by maximum likelihood on the driving runs ([`run_loglike`]): conditioning on the force grade where the
/// engine drives avoids modelling the grade where it does not (steep descents, the road the force balance
/// never sees; an AR(1) fitted to the driven grade would call them improbable, and a too large K with a
/// too large grade variance would then fit better).
fn fit_scale_runs(d: &Data, s: &FusionSettings) -> Result<ScaleEstimate, String> {
    let nll = |x: &[f64]| run_loglike(d, x).map_or(f64::NAN, |v| -v.0);
    let rest = [300.0f64.ln(), 4.0f64.ln(), 1.0f64.ln(), 0.01f64.ln()];
    let mut best = (f64::INFINITY, 2000.0f64.ln());
    for i in 0..=24 {
        let lk = K_RANGE_NM.0.ln() + (K_RANGE_NM.1 / K_RANGE_NM.0).ln() * i as f64 / 24.0;
        let mut x = vec![lk];
        x.extend_from_slice(&rest);
        let v = nll(&x);
        if v < best.0 {
            best = (v, lk);
        }
    }
    let mut x0 = vec![best.1];
    x0.extend_from_slice(&rest);
    let min = bfgs(nll, &x0, 1e-5, s.max_iter);
    let (_, runs, fixes) = run_loglike(d, &min.x).ok_or("the driving-run likelihood has no finite maximum")?;
    let k = min.x[0].exp();
    if !(K_RANGE_NM.0..=K_RANGE_NM.1).contains(&k) {
        return Err(format!(
            "K = eta T_ref from the driving runs is {k:.0} Nm, outside {:.0}-{:.0} Nm: the force balance does not follow the altitude",
            K_RANGE_NM.0, K_RANGE_NM.1
        ));
    }
    let se = covariance(&nll, &min.x, None).map_or(f64::NAN, |c| if c[0][0] > 0.0 { k * c[0][0].sqrt() } else { f64::NAN });
    Ok(ScaleEstimate { k_nm: k, k_se_nm: se, runs, fixes })
}

/// A transformed parameter is at the edge of its domain (a variance below 1e-6 of its unit or above 1e6,
/// |atanh phi| > 7): the likelihood is flat there, so it is held fixed for the observed information.
fn at_boundary(x: f64, is_phi: bool) -> bool {
    if is_phi { x.abs() > 7.0 } else { x.abs() > 13.8 }
}

/// Covariance of the transformed parameters from the observed information, over the parameters not at
/// a boundary (the others get variance 0: held at their estimate); `None` when not positive definite.
fn covariance(nll: &dyn Fn(&[f64]) -> f64, x: &[f64], phi_index: Option<usize>) -> Option<Vec<Vec<f64>>> {
    let free: Vec<usize> = (0..x.len()).filter(|&i| !at_boundary(x[i], Some(i) == phi_index)).collect();
    let sub = |y: &[f64]| {
        let mut z = x.to_vec();
        for (k, &i) in free.iter().enumerate() {
            z[i] = y[k];
        }
        nll(&z)
    };
    let y0: Vec<f64> = free.iter().map(|&i| x[i]).collect();
    let finite = |y: &[f64]| Some(sub(y)).filter(|v| v.is_finite());
    let c = invert(&hessian(&finite, &y0, &vec![1e-3; y0.len()])?)?;
    if !(0..c.len()).all(|i| c[i][i] > 0.0 && c[i][i].is_finite()) {
        return None;
    }
    let mut full = vec![vec![0.0; x.len()]; x.len()];
    for (a, &i) in free.iter().enumerate() {
        for (b, &j) in free.iter().enumerate() {
            full[i][j] = c[a][b];
        }
    }
    Some(full)
}

/// Fits one state space (fused when `with_force`) and summarises it (module docs).
fn fit(d: &Data, with_force: bool, n_cells: usize, s: &FusionSettings) -> Result<GradeEstimate, String> {
    let n_force = d.u.iter().filter(|u| u.is_finite()).count() as f64;
    let known = if with_force { s.known_k_nm.map(f64::ln) } else { None };
    // With a known K the optimiser sees the other parameters only.
    let full = |x: &[f64]| -> Vec<f64> {
        match known {
            Some(lk) => std::iter::once(lk).chain(x.iter().copied()).collect(),
            None => x.to_vec(),
        }
    };
    let nll_full = |x: &[f64]| -> f64 {
        let Some(m) = model_of(x, with_force) else { return f64::NAN };
        let ll = filter(d, &m, false).loglike;
        let jac = if with_force { n_force * m.k.ln() } else { 0.0 };
        -(ll + jac)
    };
    let nll = |x: &[f64]| nll_full(&full(x));
    // Generic starts: L_h of a few km (phi 0.99 per 10 m), grade sd 1.5 %, a receiver bias of a few m over
    // minutes, fix noise of 1 m, force noise of 0.3 %.
    let base = [0.99f64.atanh(), 2.0f64.ln(), 300.0f64.ln(), 4.0f64.ln(), 1.0f64.ln()];
    let x0: Vec<f64> = if known.is_some() {
        let mut x = base.to_vec();
        x.push(0.1f64.ln());
        x
    } else if with_force {
        // Coarse profile over K (log-spaced 200-8000 Nm) at the generic values.
        let mut best = (f64::INFINITY, 2000.0f64.ln());
        for i in 0..=24 {
            let lk = K_RANGE_NM.0.ln() + (K_RANGE_NM.1 / K_RANGE_NM.0).ln() * i as f64 / 24.0;
            let mut x = vec![lk];
            x.extend_from_slice(&base);
            x.push(0.1f64.ln());
            let v = nll_full(&x);
            if v < best.0 {
                best = (v, lk);
            }
        }
        let mut x = vec![best.1];
        x.extend_from_slice(&base);
        x.push(0.1f64.ln());
        x
    } else {
        base.to_vec()
    };
    let min = bfgs(nll, &x0, 1e-4, s.max_iter);
    if !min.f.is_finite() {
        return Err("the fusion likelihood has no finite maximum".into());
    }
    let xr = min.x.clone();
    let xh = full(&xr);
    let m = model_of(&xh, with_force).ok_or("the estimate left the parameter domain")?;
    let pass = filter(d, &m, true);
    let vals = obs_values(d, &m, &pass);
    let y_hat = smooth_mean(&pass, &vals, pass.x0);
    let draws = posterior_draws(d, &m, &pass, &y_hat, n_cells, s);
    let nd = draws.len() as f64;
    let variance = draws.iter().sum::<f64>() / nd;
    let post_sd = (draws.iter().map(|v| (v - variance).powi(2)).sum::<f64>() / (nd - 1.0).max(1.0)).sqrt();
    // Observed information in the transformed parameters.
    let phi_index = if with_force && known.is_none() { 1 } else { 0 };
    let cov = covariance(&nll, &xr, Some(phi_index));
    let (param_se, params_se) = match &cov {
        Some(c) => {
            let hstep = 1e-2;
            let grad: Vec<f64> = (0..xr.len())
                .map(|i| {
                    let mut a = xr.clone();
                    let mut b = xr.clone();
                    a[i] += hstep;
                    b[i] -= hstep;
                    let (a, b) = (full(&a), full(&b));
                    let va = model_of(&a, with_force).map_or(f64::NAN, |m| draw_variance(d, &m, n_cells, s, GRAD_DRAWS).0);
                    let vb = model_of(&b, with_force).map_or(f64::NAN, |m| draw_variance(d, &m, n_cells, s, GRAD_DRAWS).0);
                    (va - vb) / (2.0 * hstep)
                })
                .collect();
            let var: f64 = (0..xr.len()).map(|i| (0..xr.len()).map(|j| grad[i] * c[i][j] * grad[j]).sum::<f64>()).sum();
            // Natural-parameter SEs: d exp(x) = exp(x) dx, d tanh(x) = (1 - tanh^2) dx.
            let est_k = with_force && known.is_none();
            let off = usize::from(est_k);
            let sd = |i: usize| c[i][i].sqrt();
            let pse = FusionParamsSe {
                k_nm: if est_k { m.k * sd(0) } else { f64::NAN },
                phi: (1.0 - m.phi * m.phi) * sd(off),
                grade_var_pct2: m.var_y * sd(off + 1),
                bias_tau_s: m.tau * sd(off + 2),
                bias_var_m2: m.var_c * sd(off + 3),
                fix_var_m2: m.r_a * sd(off + 4),
                force_var_pct2: if with_force { m.r_f * sd(off + 5) } else { f64::NAN },
            };
            (if var.is_finite() && var >= 0.0 { var.sqrt() } else { f64::NAN }, Some(pse))
        }
        None => (f64::NAN, None),
    };
    // mu and b are constant states: their smoothed values are the filtered ones at the end.
    let x_end = {
        let mut x = pass.x0;
        for k in 0..pass.p_pred.len() {
            if k > 0 {
                x = mv(&pass.trans[k], &x);
            }
            for j in pass.obs_at[k]..pass.obs_at[k + 1] {
                let o = &pass.obs[j];
                let v = vals[j] - dot(&o.hv, &x);
                for i in 0..NS {
                    x[i] += o.kg[i] * v;
                }
            }
        }
        x
    };
    let (offset, mu_cells) = (if with_force { x_end[B_] } else { f64::NAN }, x_end[MU_]);
    let grade_pct = to_cells(&d.d, &y_hat, d.spacing_m, n_cells).iter().map(|y| y + mu_cells).collect();
    Ok(GradeEstimate {
        variance_pct2: variance,
        variance_se_pct2: (post_sd * post_sd + param_se * param_se).sqrt(),
        posterior_sd_pct2: post_sd,
        param_se_pct2: param_se,
        params: FusionParams {
            k_nm: m.k,
            phi: m.phi,
            grade_var_pct2: m.var_y,
            bias_tau_s: m.tau,
            bias_var_m2: m.var_c,
            fix_var_m2: m.r_a,
            force_var_pct2: m.r_f,
        },
        params_se,
        offset_pct: offset,
        loglike: -min.f,
        converged: min.converged,
        grade_pct,
    })
}

/// Adds K's uncertainty (from the driving runs) to the fused variance's SE: delta method in ln K, the other
/// hyperparameters held at their estimate (their own part is already in `param_se_pct2`).
fn add_k_uncertainty(data: &Data, fused: &mut GradeEstimate, scale: &ScaleEstimate, n_cells: usize, s: &FusionSettings) {
    let xf = [
        fused.params.k_nm.ln(),
        fused.params.phi.atanh(),
        fused.params.grade_var_pct2.ln(),
        fused.params.bias_tau_s.ln(),
        fused.params.bias_var_m2.ln(),
        fused.params.fix_var_m2.ln(),
        fused.params.force_var_pct2.ln(),
    ];
    if scale.k_se_nm.is_nan() {
        fused.param_se_pct2 = f64::NAN;
        fused.variance_se_pct2 = f64::NAN;
    } else if scale.k_se_nm > 0.0 {
        let h = 1e-2;
        let at = |dk: f64| {
            let mut x = xf;
            x[0] += dk;
            model_of(&x, true).map_or(f64::NAN, |m| draw_variance(data, &m, n_cells, s, GRAD_DRAWS).0)
        };
        let g = (at(h) - at(-h)) / (2.0 * h);
        let k_part = g * scale.k_se_nm / scale.k_nm;
        fused.param_se_pct2 = (fused.param_se_pct2.powi(2) + k_part * k_part).sqrt();
        fused.variance_se_pct2 = (fused.posterior_sd_pct2.powi(2) + fused.param_se_pct2.powi(2)).sqrt();
        if let Some(se) = fused.params_se.as_mut() {
            se.k_nm = scale.k_se_nm;
        }
    }
}

/// Fuses the raw fixes with the force grade of the drive bins (module docs). `bins` are the mission's time
/// bins in order (bin k centred `k step_s` after bin 0), `fixes` its raw altitude fixes; the grade
/// variance refers to `n_cells` grid cells of `spacing_m` from the mission start.
#[allow(clippy::too_many_arguments)]
pub fn fuse_fixes(
    bins: &[DriveBin],
    step_s: f64,
    fixes: &[AltitudeFix],
    spacing_m: f64,
    n_cells: usize,
    p: &VehiclePriors,
    r: &FusionRules,
    s: &FusionSettings,
) -> Result<FusedTopography, String> {
    let n = bins.len();
    if n < 3 || n_cells < 3 || !(step_s > 0.0) || !(spacing_m > 0.0) {
        return Err(format!("{n} time bins and {n_cells} cells: nothing to fuse"));
    }
    let d: Vec<f64> = bins.iter().map(|b| b.dist_m).collect();
    if d.iter().any(|x| !x.is_finite()) || d.windows(2).any(|w| w[1] < w[0]) {
        return Err("the time bins' distance is not finite and non-decreasing".into());
    }
    let mut f: Vec<&AltitudeFix> = fixes.iter().filter(|f| f.alt_m.is_finite() && f.t_s.is_finite() && f.dist_m.is_finite()).collect();
    f.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    if f.len() < s.min_fixes {
        return Err(format!("{} fixes with an altitude, need {} (min_fixes)", f.len(), s.min_fixes));
    }
    let mut fix_at = vec![0usize; n + 1];
    let (mut fix_delta, mut fix_alt) = (Vec::with_capacity(f.len()), Vec::with_capacity(f.len()));
    let mut j = 0usize;
    for k in 0..n {
        fix_at[k] = fix_delta.len();
        let hi = (k as f64 + 0.5) * step_s;
        while j < f.len() && (f[j].t_s < hi || k + 1 == n) {
            if f[j].t_s >= -0.5 * step_s {
                fix_delta.push((f[j].dist_m - d[k]) / 100.0);
                fix_alt.push(f[j].alt_m);
            }
            j += 1;
        }
    }
    fix_at[n] = fix_delta.len();
    let (mut u, mut w) = (vec![f64::NAN; n], vec![f64::NAN; n]);
    for (k, b) in bins.iter().enumerate() {
        if let Some((uu, ww)) = force_feature(b, p, r) {
            u[k] = uu;
            w[k] = ww;
        }
    }
    let force_bins = u.iter().filter(|x| x.is_finite()).count();
    if force_bins < s.min_force_bins {
        return Err(format!("{force_bins} time bins in which the engine drives, need {} (min_force_bins)", s.min_force_bins));
    }
    let data = Data { d, fix_at, fix_delta, fix_alt, u, w, step_s, spacing_m };
    let scale = match s.known_k_nm {
        Some(k) => ScaleEstimate { k_nm: k, k_se_nm: 0.0, runs: 0, fixes: 0 },
        None => fit_scale_runs(&data, s)?,
    };
    let mut fused = fit(&data, true, n_cells, &FusionSettings { known_k_nm: Some(scale.k_nm), ..*s })?;
    let gnss_only = fit(&data, false, n_cells, s)?;
    let xf = [
        fused.params.k_nm.ln(),
        fused.params.phi.atanh(),
        fused.params.grade_var_pct2.ln(),
        fused.params.bias_tau_s.ln(),
        fused.params.bias_var_m2.ln(),
        fused.params.fix_var_m2.ln(),
        fused.params.force_var_pct2.ln(),
    ];
    let m = model_of(&xf, true).ok_or("the fused estimate left the parameter domain")?;
    add_k_uncertainty(&data, &mut fused, &scale, n_cells, s);
    let i_g = information(&data, &Model { use_force: false, ..m }, n_cells);
    let i_f = information(&data, &Model { use_fix: false, ..m }, n_cells);
    let force_share = if i_g + i_f > 0.0 { i_f / (i_g + i_f) } else { 0.0 };
    Ok(FusedTopography {
        scale,
        fused,
        gnss_only,
        force_share,
        dominant: if force_share > 0.5 { Dominant::Force } else { Dominant::Gnss },
        force_bins,
        fixes: data.fix_alt.len(),
        bins: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Data simulated from the state space itself: speed 8-25 m/s with standstills, a fix per second,
    /// the force grade in 60 % of the bins.
    fn simulate(seed: u64, k_true: f64, r_f: f64) -> (Data, Vec<f64>, usize) {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut nrm = || -> f64 { StandardNormal.sample(&mut rng) };
        let (n, ds) = (2400usize, 10.0);
        let (phi, var_y, tau, var_c, r_a, mu, b) = (0.996f64, 3.0f64, 600.0f64, 16.0f64, 2.25f64, 0.3, 0.7);
        let mut d = vec![0.0; n];
        let (mut y, mut c, mut h) = (var_y.sqrt() * nrm(), var_c.sqrt() * nrm(), 50.0);
        let (mut fix_at, mut fix_delta, mut fix_alt) = (vec![0usize; n + 1], Vec::new(), Vec::new());
        let (mut u, mut w) = (vec![f64::NAN; n], vec![f64::NAN; n]);
        let mut ys = vec![0.0; n];
        for k in 0..n {
            let t = k as f64;
            let v = if (600.0..700.0).contains(&t) || (1500.0..1560.0).contains(&t) { 0.0 } else { 16.5 + 8.5 * (t / 97.0).sin() };
            if k > 0 {
                let dd = v;
                d[k] = d[k - 1] + dd;
                let ph = phi.powf(dd / ds);
                let pc = (-1.0 / tau).exp();
                let y1 = ph * y + (var_y * (1.0 - ph * ph)).sqrt() * nrm();
                h += dd / 100.0 * (mu + (y + y1) / 2.0);
                y = y1;
                c = pc * c + (var_c * (1.0 - pc * pc)).sqrt() * nrm();
            }
            ys[k] = y;
            fix_at[k] = fix_alt.len();
            fix_delta.push(0.0);
            fix_alt.push(h + c + r_a.sqrt() * nrm());
            if v > 5.0 && (k % 10) < 6 {
                let wk = 0.5 + 0.001 * v * v + 0.3 * nrm();
                w[k] = wk;
                u[k] = (y + mu + b + wk + r_f.sqrt() * nrm()) / k_true;
            }
        }
        fix_at[n] = fix_alt.len();
        let cells = (d[n - 1] / ds) as usize;
        (Data { d, fix_at, fix_delta, fix_alt, u, w, step_s: 1.0, spacing_m: ds }, ys, cells)
    }

    /// Known truth (data from the model itself, K = 2000 Nm): K from the driving runs and the fused
    /// sigma_Y^2 (against the realised variance of the simulated grade on the cells) each within 3 of their
    /// SEs, on four seeds. Measured: K 1964-2016 Nm with SEs of 21-28 Nm by the full likelihood; the bound is
    /// the usual 3 SE of a normal estimator (0.3 % false alarm per check).
    #[test]
    fn recovers_k_and_the_variance_on_its_own_model() {
        for seed in 1..=4 {
            let (data, ys, cells) = simulate(seed, 2000.0, 0.02);
            let s = FusionSettings { draws: 100, ..FusionSettings::default() };
            let k = fit_scale_runs(&data, &s).unwrap();
            let mut f = fit(&data, true, cells, &FusionSettings { known_k_nm: Some(k.k_nm), ..s }).unwrap();
            add_k_uncertainty(&data, &mut f, &k, cells, &s);
            let truth = cell_variance(&to_cells(&data.d, &ys, 10.0, cells));
            println!(
                "seed {seed}: K {:.0} +- {:.0} ({} runs), truth {truth:.3}, fused {:.3} +- {:.3}",
                k.k_nm, k.k_se_nm, k.runs, f.variance_pct2, f.variance_se_pct2
            );
            assert!((k.k_nm - 2000.0).abs() < 3.0 * k.k_se_nm, "seed {seed}: {k:?}");
            assert!(
                (f.variance_pct2 - truth).abs() < 3.0 * f.variance_se_pct2,
                "seed {seed}: {} +- {} vs {truth}",
                f.variance_pct2,
                f.variance_se_pct2
            );
        }
    }
}
