//! Exact Gaussian likelihood of ARIMA(p, d, q), d in {0, 1}, by a Kalman filter on the state-space
//! form used by statsmodels SARIMAX (Harvey representation), with missing values (NaN) handled by
//! skipping the update step; and the stationarity/invertibility transform of Jones (1980) / Monahan
//! (1984) on partial autocorrelations.
//!
//! State (d = 0): alpha_t of dimension r = max(p, q + 1), y_t - mu = Z alpha_t, Z = e_1,
//! T = [phi | I; phi_r 0], R = [1, theta_1, .., theta_{r-1}]'.
//! State (d = 1): [y_{t-1}; alpha_t], y_t = y_{t-1} + Z alpha_t; the level is approximately diffuse
//! (variance 1e6 sigma^2) and the first d *observed* values are excluded from the likelihood
//! (statsmodels burns the first d periods, `loglikelihood_burn = d`; the two agree unless the record
//! starts with missing values, where statsmodels keeps the diffuse first observation: its term is
//! constant in the ARMA parameters but, with a concentrated sigma^2, would bias sigma^2 by
//! y_first^2 / (1e6 n)). The ARMA block starts from its stationary covariance.

use crate::models::dual::Real;

const MAXS: usize = 5;

/// Map unconstrained reals to the coefficients phi_1..phi_n of a stationary AR polynomial
/// 1 - phi_1 L - .. - phi_n L^n: r_k = u_k / sqrt(1 + u_k^2) are partial autocorrelations, turned into
/// coefficients by the Durbin-Levinson recursion.
pub fn constrain_stationary(u: &[f64]) -> Vec<f64> {
    constrain_stationary_real(u)
}

/// [`constrain_stationary`] in any [`Real`] arithmetic (with [`crate::models::dual::Dual`], it also
/// gives the Jacobian of the transform).
pub fn constrain_stationary_real<T: Real>(u: &[T]) -> Vec<T> {
    let mut phi: Vec<T> = Vec::with_capacity(u.len());
    for (k, &uk) in u.iter().enumerate() {
        let r = uk / (uk * uk + 1.0).sqrt();
        let prev = phi.clone();
        for j in 0..k {
            phi[j] = prev[j] - r * prev[k - 1 - j];
        }
        phi.push(r);
    }
    phi
}

/// Inverse of [`constrain_stationary`]; `None` when the polynomial is not strictly stationary.
pub fn unconstrain_stationary(phi: &[f64]) -> Option<Vec<f64>> {
    let n = phi.len();
    let mut a = phi.to_vec();
    let mut u = vec![0.0; n];
    for k in (0..n).rev() {
        let r = a[k];
        if !(r.abs() < 1.0) {
            return None;
        }
        u[k] = r / (1.0 - r * r).sqrt();
        let prev = a.clone();
        for j in 0..k {
            a[j] = (prev[j] + r * prev[k - 1 - j]) / (1.0 - r * r);
        }
        a.truncate(k);
    }
    Some(u)
}

/// State-space system of an ARIMA(p, d, q) with unit innovation variance, in the sparse form the
/// filter uses: the ARMA block's transition is the companion matrix (first column phi, ones on the
/// superdiagonal), below the level row [1, 1, 0, ..] when d = 1; R = [0 (d = 1); 1, theta_1, ..];
/// Z = [1 (d = 1); 1, 0, ..].
struct System<T> {
    /// State dimension m + d, m = max(p, q + 1).
    s: usize,
    /// AR coefficients padded with zeros to m.
    phi: [T; MAXS],
    /// R of the ARMA block, [1, theta_1, .., theta_{m-1}].
    r: [T; MAXS],
    /// Initial covariance: the ARMA block's stationary covariance, the level's 1e6 (d = 1).
    p0: [[T; MAXS]; MAXS],
}

/// Solve the stationary covariance P = T P T' + R R' of the ARMA block (dimension m <= 5, T the
/// companion matrix of `phi`) by Gaussian elimination on the m^2 linear system. `None` if singular
/// (non-stationary).
fn lyapunov<T: Real>(phi: &[T; MAXS], r: &[T; MAXS], m: usize) -> Option<[[T; MAXS]; MAXS]> {
    let zero = T::cst(0.0);
    let mut t = [[zero; MAXS]; MAXS];
    for i in 0..m {
        t[i][0] = phi[i];
        if i + 1 < m {
            t[i][i + 1] = T::cst(1.0);
        }
    }
    let nn = m * m;
    let mut a = vec![vec![zero; nn + 1]; nn];
    for i in 0..m {
        for j in 0..m {
            let row = i * m + j;
            for k in 0..m {
                for l in 0..m {
                    a[row][k * m + l] -= t[i][k] * t[j][l];
                }
            }
            a[row][row] += T::cst(1.0);
            a[row][nn] = r[i] * r[j];
        }
    }
    for c in 0..nn {
        let piv = (c..nn).max_by(|&x, &y| a[x][c].val().abs().total_cmp(&a[y][c].val().abs()))?;
        if !(a[piv][c].val().abs() > 1e-14) {
            return None;
        }
        a.swap(c, piv);
        for rr in 0..nn {
            if rr != c {
                let f = a[rr][c] / a[c][c];
                if !f.is_zero() {
                    for cc in c..=nn {
                        let x = f * a[c][cc];
                        a[rr][cc] -= x;
                    }
                }
            }
        }
    }
    let mut p = [[zero; MAXS]; MAXS];
    for i in 0..m {
        for j in 0..m {
            p[i][j] = a[i * m + j][nn] / a[i * m + j][i * m + j];
        }
    }
    Some(p)
}

fn system<T: Real>(ar: &[T], ma: &[T], d: usize) -> Option<System<T>> {
    let m = ar.len().max(ma.len() + 1);
    let s = m + d;
    if s > MAXS || d > 1 {
        return None;
    }
    let zero = T::cst(0.0);
    let mut phi = [zero; MAXS];
    phi[..ar.len()].copy_from_slice(ar);
    let mut r = [zero; MAXS];
    r[0] = T::cst(1.0);
    r[1..=ma.len()].copy_from_slice(ma);
    let pa = lyapunov(&phi, &r, m)?;
    let mut p0 = [[zero; MAXS]; MAXS];
    for i in 0..m {
        for j in 0..m {
            p0[i + d][j + d] = pa[i][j];
        }
    }
    if d == 1 {
        p0[0][0] = T::cst(1e6);
    }
    Some(System { s, phi, r, p0 })
}

/// Sums of the Kalman filter with unit innovation variance (`T = f64`, or a
/// [`crate::models::dual::Dual`] carrying their gradients).
#[derive(Clone, Copy, Debug)]
pub struct FilterSums<T = f64> {
    /// Number of observations entering the likelihood (non-missing, less the first d observed).
    pub n: usize,
    /// Sum of ln F_t.
    pub sum_ln_f: T,
    /// Sum of v_t^2 / F_t.
    pub sum_v2_f: T,
}

impl<T: Real> FilterSums<T> {
    /// Concentrated log-likelihood (sigma^2 profiled out) and the ML sigma^2.
    pub fn concentrated(&self) -> (T, T) {
        let n = self.n as f64;
        let s2 = self.sum_v2_f / T::cst(n);
        let ll = T::cst(-0.5 * n * ((2.0 * std::f64::consts::PI).ln() + 1.0)) - self.sum_ln_f * 0.5 - s2.ln() * (0.5 * n);
        (ll, s2)
    }
}

impl FilterSums<f64> {
    /// Log-likelihood at a given sigma^2.
    pub fn loglike(&self, sigma2: f64) -> f64 {
        let n = self.n as f64;
        -0.5 * n * (2.0 * std::f64::consts::PI).ln() - 0.5 * self.sum_ln_f - 0.5 * n * sigma2.ln() - 0.5 * self.sum_v2_f / sigma2
    }
}

/// Run the filter on `y` (NaN = missing) for the ARIMA with AR coefficients `ar`, MA coefficients
/// `ma`, differencing `d` (0 or 1) and mean `mu` (used only for d = 0). `None` for an unsupported or
/// non-stationary system or a degenerate prediction variance.
pub fn filter(y: &[f64], ar: &[f64], ma: &[f64], d: usize, mu: f64) -> Option<FilterSums> {
    filter_real(y, ar, ma, d, mu)
}

/// [`filter`] in any [`Real`] arithmetic: with [`crate::models::dual::Dual`] parameters the sums
/// carry their exact derivatives (forward mode), one pass for the likelihood and its gradient.
pub fn filter_real<T: Real>(y: &[f64], ar: &[T], ma: &[T], d: usize, mu: T) -> Option<FilterSums<T>> {
    let sys = system(ar, ma, d)?;
    filter_system(y, &sys, d, mu, false)
}

/// The log-likelihood exactly as statsmodels `ARIMA(y, order, trend).loglike(params)` computes it
/// (SARIMAX defaults: `use_exact_diffuse=False`, `initial_variance=1e6`, `loglikelihood_burn=d`), at
/// innovation variance `sigma2`. Two differences from [`filter`] (which keeps sigma^2 concentrable):
/// * the approximately diffuse level (d = 1) has variance 1e6 in the data's units, not 1e6 sigma^2 (the
///   cross-terms of the diffuse prior leave O(sigma^2 / 1e6) per step in the later terms: 0.0009 and
///   0.004 on two hourly d = 1 series of issue 13);
/// * the burn drops the first d *periods* (time steps), observed or not. A record that starts with
///   missing values therefore keeps the first observation's diffuse term
///   `-(ln 2 pi + ln(1e6 + ..) + v^2 / (1e6 + ..)) / 2`, about -7.8 (the 8.3 of the Jokioinen 2013 (2,1,1)
///   case).
pub fn loglike_statsmodels(y: &[f64], ar: &[f64], ma: &[f64], d: usize, mu: f64, sigma2: f64) -> Option<f64> {
    if !(sigma2 > 0.0 && sigma2.is_finite()) {
        return None;
    }
    let mut sys = system(ar, ma, d)?;
    if d == 1 {
        sys.p0[0][0] = 1e6 / sigma2;
    }
    filter_system(y, &sys, d, mu, true).map(|s| s.loglike(sigma2))
}

fn filter_system<T: Real>(y: &[f64], sys: &System<T>, d: usize, mu: T, burn_periods: bool) -> Option<FilterSums<T>> {
    // One copy per (state dimension, d): with the loop bounds and the sparsity pattern of T known
    // at compile time the small matrix products are unrolled and skip the structural zeros.
    match (sys.s, d) {
        (1, 0) => run::<1, 0, T>(y, sys, mu, burn_periods),
        (2, 0) => run::<2, 0, T>(y, sys, mu, burn_periods),
        (3, 0) => run::<3, 0, T>(y, sys, mu, burn_periods),
        (4, 0) => run::<4, 0, T>(y, sys, mu, burn_periods),
        (5, 0) => run::<5, 0, T>(y, sys, mu, burn_periods),
        (2, 1) => run::<2, 1, T>(y, sys, mu, burn_periods),
        (3, 1) => run::<3, 1, T>(y, sys, mu, burn_periods),
        (4, 1) => run::<4, 1, T>(y, sys, mu, burn_periods),
        (5, 1) => run::<5, 1, T>(y, sys, mu, burn_periods),
        _ => None,
    }
}

/// Steps between two tests of the steady state (the switch happens at most this many steps after
/// the predicted covariance stops changing; the switch is exact to the test's 1e-15).
const CHECK_EVERY: usize = 4;

/// The filter proper, state dimension `S`, differencing `D`. Row i of T (0-based, block row
/// j = i - D): i < D the level row (cols 0 and 1 are 1); else phi_j in column D and 1 in column
/// i + 1 (when i + 1 < S). Z picks columns 0 and D. P is kept symmetric (upper triangle computed,
/// mirrored).
///
/// Steady state: when the predicted covariance P_{t+1|t} equals P_{t|t-1} to 1e-15 (relative to
/// its largest entry; for derivatives, their largest entry to 1e-12), the gain and F are frozen
/// until the next missing value, after which the covariance recursion restarts from the fixed
/// point exactly (a missing step only predicts). The ln F_t are accumulated as a product
/// (renormalised by a logarithm before it leaves [1e-200, 1e200]) and as n ln F in the steady state.
///
/// `burn_periods`: the first d time steps leave the likelihood (statsmodels); else the first d observed values.
fn run<const S: usize, const D: usize, T: Real>(y: &[f64], sys: &System<T>, mu: T, burn_periods: bool) -> Option<FilterSums<T>> {
    let zero = T::cst(0.0);
    let one = T::cst(1.0);
    let mut phi = [zero; S];
    phi[D..S].copy_from_slice(&sys.phi[..(S - D)]);
    let mut rr = [[zero; S]; S];
    for i in D..S {
        for j in D..S {
            rr[i][j] = sys.r[i - D] * sys.r[j - D];
        }
    }
    // T x for a vector (or a column) x.
    let tmul = |x: &[T; S], i: usize| -> T {
        if i < D {
            x[0] + x[1]
        } else if i + 1 < S {
            phi[i] * x[D] + x[i + 1]
        } else {
            phi[i] * x[D]
        }
    };
    let mut p = [[zero; S]; S];
    for i in 0..S {
        for j in 0..S {
            p[i][j] = sys.p0[i][j];
        }
    }
    let mut a = [zero; S];
    let mut out = FilterSums { n: 0, sum_ln_f: zero, sum_v2_f: zero };
    let mut prod_f = one;
    let mut n_ss = 0usize;
    let mut converged = false;
    let (mut k_ss, mut f_ss, mut finv_ss) = ([zero; S], one, one);
    let mut n_seen = 0usize;
    for (step, &yt) in y.iter().enumerate() {
        let observed = yt.is_finite();
        let check = !converged && observed && step % CHECK_EVERY == 0;
        let p_before = if check { Some(p) } else { None };
        let (mut k, mut f, mut finv) = ([zero; S], one, one);
        if observed {
            let counted = if burn_periods { step >= D } else { n_seen >= D };
            let obs = if D == 0 { T::cst(yt) - mu } else { T::cst(yt) };
            let v = obs - if D == 1 { a[0] + a[1] } else { a[0] };
            if converged {
                (k, f, finv) = (k_ss, f_ss, finv_ss);
                if counted {
                    n_ss += 1;
                }
            } else {
                let mut pz = [zero; S];
                for i in 0..S {
                    pz[i] = if D == 1 { p[i][0] + p[i][1] } else { p[i][0] };
                }
                f = if D == 1 { pz[0] + pz[1] } else { pz[0] };
                if !(f.val() > 0.0) || !f.val().is_finite() {
                    return None;
                }
                finv = one / f;
                for i in 0..S {
                    k[i] = pz[i] * finv;
                }
                for i in 0..S {
                    for j in i..S {
                        let x = k[i] * pz[j];
                        p[i][j] -= x;
                        p[j][i] = p[i][j];
                    }
                }
                if counted {
                    prod_f *= f;
                    let pv = prod_f.val();
                    if !(pv < 1e200 && pv > 1e-200) {
                        out.sum_ln_f += prod_f.ln();
                        prod_f = one;
                    }
                }
            }
            if counted {
                out.n += 1;
                out.sum_v2_f += v * v * finv;
            }
            n_seen += 1;
            for i in 0..S {
                a[i] += k[i] * v;
            }
        } else if converged {
            converged = false;
            out.sum_ln_f += f_ss.ln() * n_ss as f64;
            n_ss = 0;
        }
        let mut an = [zero; S];
        for i in 0..S {
            an[i] = tmul(&a, i);
        }
        a = an;
        if converged {
            // Steady state: the predicted covariance stays at its fixed point p.
            continue;
        }
        let mut tp = [[zero; S]; S];
        for i in 0..S {
            for j in 0..S {
                tp[i][j] = if i < D {
                    p[0][j] + p[1][j]
                } else if i + 1 < S {
                    phi[i] * p[D][j] + p[i + 1][j]
                } else {
                    phi[i] * p[D][j]
                };
            }
        }
        let mut pn = rr;
        for i in 0..S {
            for j in i..S {
                pn[i][j] += tmul(&tp[i], j);
                pn[j][i] = pn[i][j];
            }
        }
        if let Some(pb) = p_before {
            let (mut delta, mut scale) = (0.0f64, 0.0f64);
            for i in 0..S {
                for j in i..S {
                    delta = delta.max((pn[i][j].val() - pb[i][j].val()).abs());
                    scale = scale.max(pn[i][j].val().abs());
                }
            }
            if delta <= 1e-15 * scale {
                let (mut dd, mut ds) = (0.0f64, 0.0f64);
                for i in 0..S {
                    for j in i..S {
                        let (x, z) = pn[i][j].deriv_dev(pb[i][j]);
                        dd = dd.max(x);
                        ds = ds.max(z);
                    }
                }
                if dd <= 1e-12 * ds {
                    converged = true;
                    (k_ss, f_ss, finv_ss) = (k, f, finv);
                }
            }
        }
        p = pn;
    }
    out.sum_ln_f += prod_f.ln();
    if n_ss > 0 {
        out.sum_ln_f += f_ss.ln() * n_ss as f64;
    }
    Some(out)
}
