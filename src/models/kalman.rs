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

const MAXS: usize = 5;

/// Map unconstrained reals to the coefficients phi_1..phi_n of a stationary AR polynomial
/// 1 - phi_1 L - .. - phi_n L^n: r_k = u_k / sqrt(1 + u_k^2) are partial autocorrelations, turned into
/// coefficients by the Durbin-Levinson recursion.
pub fn constrain_stationary(u: &[f64]) -> Vec<f64> {
    constrain_stationary_jacobian(u).0
}

/// [`constrain_stationary`] and its Jacobian J[j][k] = d phi_j / d u_k (the Durbin-Levinson
/// recursion differentiated step by step; dr_k/du_k = (1 + u_k^2)^(-3/2)).
pub fn constrain_stationary_jacobian(u: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = u.len();
    let mut phi: Vec<f64> = Vec::with_capacity(n);
    let mut jac: Vec<Vec<f64>> = Vec::with_capacity(n);
    for (k, &uk) in u.iter().enumerate() {
        let s = uk * uk + 1.0;
        let r = uk / s.sqrt();
        let dr = 1.0 / (s * s.sqrt());
        let (prev, dprev) = (phi.clone(), jac.clone());
        for j in 0..k {
            phi[j] = prev[j] - r * prev[k - 1 - j];
            for c in 0..n {
                jac[j][c] = dprev[j][c] - r * dprev[k - 1 - j][c];
            }
            jac[j][k] -= dr * prev[k - 1 - j];
        }
        phi.push(r);
        let mut row = vec![0.0; n];
        row[k] = dr;
        jac.push(row);
    }
    (phi, jac)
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
struct System {
    /// State dimension m + d, m = max(p, q + 1).
    s: usize,
    /// AR coefficients padded with zeros to m.
    phi: [f64; MAXS],
    /// R of the ARMA block, [1, theta_1, .., theta_{m-1}].
    r: [f64; MAXS],
    /// Initial covariance: the ARMA block's stationary covariance, the level's 1e6 (d = 1).
    p0: [[f64; MAXS]; MAXS],
}

/// Solve X = T X T' + C for each C of `rhs` (T the m x m companion matrix of `phi`, m <= 5) by
/// Gauss-Jordan elimination on the m^2 linear system (I - T (x) T) vec X = vec C. `None` if singular
/// (non-stationary).
fn stein(phi: &[f64; MAXS], m: usize, rhs: &[[[f64; MAXS]; MAXS]]) -> Option<Vec<[[f64; MAXS]; MAXS]>> {
    let mut t = [[0.0; MAXS]; MAXS];
    for i in 0..m {
        t[i][0] = phi[i];
        if i + 1 < m {
            t[i][i + 1] = 1.0;
        }
    }
    let nn = m * m;
    let nr = rhs.len();
    let mut a = vec![vec![0.0; nn + nr]; nn];
    for i in 0..m {
        for j in 0..m {
            let row = i * m + j;
            for k in 0..m {
                for l in 0..m {
                    a[row][k * m + l] -= t[i][k] * t[j][l];
                }
            }
            a[row][row] += 1.0;
            for (c, rh) in rhs.iter().enumerate() {
                a[row][nn + c] = rh[i][j];
            }
        }
    }
    for c in 0..nn {
        let piv = (c..nn).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if !(a[piv][c].abs() > 1e-14) {
            return None;
        }
        a.swap(c, piv);
        for rr in 0..nn {
            if rr != c {
                let f = a[rr][c] / a[c][c];
                if f != 0.0 {
                    for cc in c..nn + nr {
                        let x = f * a[c][cc];
                        a[rr][cc] -= x;
                    }
                }
            }
        }
    }
    let mut out = vec![[[0.0; MAXS]; MAXS]; nr];
    for (c, o) in out.iter_mut().enumerate() {
        for i in 0..m {
            for j in 0..m {
                o[i][j] = a[i * m + j][nn + c] / a[i * m + j][i * m + j];
            }
        }
    }
    Some(out)
}

fn system(ar: &[f64], ma: &[f64], d: usize) -> Option<System> {
    let m = ar.len().max(ma.len() + 1);
    let s = m + d;
    if s > MAXS || d > 1 {
        return None;
    }
    let mut phi = [0.0; MAXS];
    phi[..ar.len()].copy_from_slice(ar);
    let mut r = [0.0; MAXS];
    r[0] = 1.0;
    r[1..=ma.len()].copy_from_slice(ma);
    let mut rr = [[0.0; MAXS]; MAXS];
    for i in 0..m {
        for j in 0..m {
            rr[i][j] = r[i] * r[j];
        }
    }
    let pa = stein(&phi, m, &[rr])?.pop()?;
    let mut p0 = [[0.0; MAXS]; MAXS];
    for i in 0..m {
        for j in 0..m {
            p0[i + d][j + d] = pa[i][j];
        }
    }
    if d == 1 {
        p0[0][0] = 1e6;
    }
    Some(System { s, phi, r, p0 })
}

/// Sums of the Kalman filter with unit innovation variance.
#[derive(Clone, Copy, Debug)]
pub struct FilterSums {
    /// Number of observations entering the likelihood (non-missing, less the first d observed).
    pub n: usize,
    /// Sum of ln F_t.
    pub sum_ln_f: f64,
    /// Sum of v_t^2 / F_t.
    pub sum_v2_f: f64,
}

impl FilterSums {
    /// Concentrated log-likelihood (sigma^2 profiled out) and the ML sigma^2.
    pub fn concentrated(&self) -> (f64, f64) {
        let n = self.n as f64;
        let s2 = self.sum_v2_f / n;
        let ll = -0.5 * n * ((2.0 * std::f64::consts::PI).ln() + 1.0) - 0.5 * self.sum_ln_f - 0.5 * n * s2.ln();
        (ll, s2)
    }

    /// Log-likelihood at a given sigma^2.
    pub fn loglike(&self, sigma2: f64) -> f64 {
        let n = self.n as f64;
        -0.5 * n * (2.0 * std::f64::consts::PI).ln() - 0.5 * self.sum_ln_f - 0.5 * n * sigma2.ln() - 0.5 * self.sum_v2_f / sigma2
    }
}

/// Largest number of parameters of [`filter_grad`] (mu, 3 AR, 3 MA), padded to a lane width.
pub const NGRAD: usize = 8;

/// [`FilterSums`] with their exact derivatives with respect to the natural parameters
/// theta = [mu (d = 0 only), phi_1..phi_p, theta_1..theta_q] (in this order; unused lanes are 0).
#[derive(Clone, Copy, Debug)]
pub struct FilterGrad {
    /// The sums themselves.
    pub sums: FilterSums,
    /// d sum ln F_t / d theta.
    pub d_ln_f: [f64; NGRAD],
    /// d sum v_t^2 / F_t / d theta.
    pub d_v2_f: [f64; NGRAD],
}

impl FilterGrad {
    /// Gradient of the concentrated log-likelihood of [`FilterSums::concentrated`]:
    /// -(d sum ln F) / 2 - n (d sum v^2/F) / (2 sum v^2/F).
    pub fn concentrated_grad(&self) -> [f64; NGRAD] {
        let c = 0.5 * self.sums.n as f64 / self.sums.sum_v2_f;
        let mut g = [0.0; NGRAD];
        for l in 0..NGRAD {
            g[l] = -0.5 * self.d_ln_f[l] - c * self.d_v2_f[l];
        }
        g
    }
}

/// Run the filter on `y` (NaN = missing) for the ARIMA with AR coefficients `ar`, MA coefficients
/// `ma`, differencing `d` (0 or 1) and mean `mu` (used only for d = 0). `None` for an unsupported or
/// non-stationary system or a degenerate prediction variance.
pub fn filter(y: &[f64], ar: &[f64], ma: &[f64], d: usize, mu: f64) -> Option<FilterSums> {
    let sys = system(ar, ma, d)?;
    filter_system(y, &sys, d, mu, false)
}

/// [`filter`] with the exact gradient of its sums (the score by the filter's derivative recursion,
/// forward mode: each step also propagates d a_t and d P_t, and in the steady state d K and d F are
/// frozen with K and F). The initial covariance's derivative solves the differentiated Lyapunov
/// equation dP = T dP T' + dT P T' + T P dT' + d(R R').
pub fn filter_grad(y: &[f64], ar: &[f64], ma: &[f64], d: usize, mu: f64) -> Option<FilterGrad> {
    let sys = system(ar, ma, d)?;
    let (p, q) = (ar.len(), ma.len());
    let m = sys.s - d;
    let nm = usize::from(d == 0);
    if nm + p + q > NGRAD {
        return None;
    }
    // Right-hand sides of the differentiated Lyapunov equation of the ARMA block (block indices).
    let pa: [[f64; MAXS]; MAXS] = std::array::from_fn(|i| std::array::from_fn(|j| if i < m && j < m { sys.p0[i + d][j + d] } else { 0.0 }));
    let mut tp = [0.0; MAXS]; // (T P)[l][0]
    for l in 0..m {
        tp[l] = sys.phi[l] * pa[0][0] + if l + 1 < m { pa[l + 1][0] } else { 0.0 };
    }
    let mut rhs = vec![[[0.0; MAXS]; MAXS]; p + q];
    for jj in 0..p {
        for l in 0..m {
            rhs[jj][jj][l] += tp[l];
            rhs[jj][l][jj] += tp[l];
        }
    }
    for ii in 0..q {
        let c = ii + 1;
        for l in 0..m {
            rhs[p + ii][c][l] += sys.r[l];
            rhs[p + ii][l][c] += sys.r[l];
        }
    }
    let dpa = stein(&sys.phi, m, &rhs)?;
    let mut dp0 = [[[0.0; NGRAD]; MAXS]; MAXS];
    for (k, x) in dpa.iter().enumerate() {
        for i in 0..m {
            for j in 0..m {
                dp0[i + d][j + d][nm + k] = x[i][j];
            }
        }
    }
    let np = Params { nm, p, q };
    match (sys.s, d) {
        (1, 0) => run_grad::<1, 0>(y, &sys, &dp0, mu, np),
        (2, 0) => run_grad::<2, 0>(y, &sys, &dp0, mu, np),
        (3, 0) => run_grad::<3, 0>(y, &sys, &dp0, mu, np),
        (4, 0) => run_grad::<4, 0>(y, &sys, &dp0, mu, np),
        (5, 0) => run_grad::<5, 0>(y, &sys, &dp0, mu, np),
        (2, 1) => run_grad::<2, 1>(y, &sys, &dp0, mu, np),
        (3, 1) => run_grad::<3, 1>(y, &sys, &dp0, mu, np),
        (4, 1) => run_grad::<4, 1>(y, &sys, &dp0, mu, np),
        (5, 1) => run_grad::<5, 1>(y, &sys, &dp0, mu, np),
        _ => None,
    }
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

fn filter_system(y: &[f64], sys: &System, d: usize, mu: f64, burn_periods: bool) -> Option<FilterSums> {
    // One copy per (state dimension, d): with the loop bounds and the sparsity pattern of T known
    // at compile time the small matrix products are unrolled and skip the structural zeros.
    match (sys.s, d) {
        (1, 0) => run::<1, 0>(y, sys, mu, burn_periods),
        (2, 0) => run::<2, 0>(y, sys, mu, burn_periods),
        (3, 0) => run::<3, 0>(y, sys, mu, burn_periods),
        (4, 0) => run::<4, 0>(y, sys, mu, burn_periods),
        (5, 0) => run::<5, 0>(y, sys, mu, burn_periods),
        (2, 1) => run::<2, 1>(y, sys, mu, burn_periods),
        (3, 1) => run::<3, 1>(y, sys, mu, burn_periods),
        (4, 1) => run::<4, 1>(y, sys, mu, burn_periods),
        (5, 1) => run::<5, 1>(y, sys, mu, burn_periods),
        _ => None,
    }
}

/// Steps between two tests of the steady state (the switch happens at most this many steps after
/// the predicted covariance stops changing; the switch is exact to the test's 1e-15).
const CHECK_EVERY: usize = 4;

/// Running sum of ln F_t kept as a product, renormalised by a logarithm before it leaves
/// [1e-200, 1e200] (one `ln` per few hundred steps instead of one per step).
struct LnProd {
    prod: f64,
    sum: f64,
}

impl LnProd {
    #[inline(always)]
    fn push(&mut self, f: f64) {
        self.prod *= f;
        if !(self.prod < 1e200 && self.prod > 1e-200) {
            self.sum += self.prod.ln();
            self.prod = 1.0;
        }
    }
    fn total(&self) -> f64 {
        self.sum + self.prod.ln()
    }
}

/// The filter proper, state dimension `S`, differencing `D`. Row i of T (0-based, block row
/// j = i - D): i < D the level row (cols 0 and 1 are 1); else phi_j in column D and 1 in column
/// i + 1 (when i + 1 < S). Z picks columns 0 and D. P is kept symmetric (upper triangle computed,
/// mirrored).
///
/// Steady state: when the predicted covariance P_{t+1|t} equals P_{t|t-1} to 1e-15 (relative to
/// its largest entry), the gain and F are frozen until the next missing value, after which the
/// covariance recursion restarts from the fixed point exactly (a missing step only predicts). The
/// ln F_t are accumulated as a product ([`LnProd`]) and as n ln F in the steady state.
///
/// `burn_periods`: the first d time steps leave the likelihood (statsmodels); else the first d observed values.
fn run<const S: usize, const D: usize>(y: &[f64], sys: &System, mu: f64, burn_periods: bool) -> Option<FilterSums> {
    let mut phi = [0.0; S];
    phi[D..S].copy_from_slice(&sys.phi[..(S - D)]);
    let mut rr = [[0.0; S]; S];
    for i in D..S {
        for j in D..S {
            rr[i][j] = sys.r[i - D] * sys.r[j - D];
        }
    }
    // T x for a vector (or a column) x.
    let tmul = |x: &[f64; S], i: usize| -> f64 {
        if i < D {
            x[0] + x[1]
        } else if i + 1 < S {
            phi[i] * x[D] + x[i + 1]
        } else {
            phi[i] * x[D]
        }
    };
    let mut p = [[0.0; S]; S];
    for i in 0..S {
        for j in 0..S {
            p[i][j] = sys.p0[i][j];
        }
    }
    let mut a = [0.0; S];
    let mut out = FilterSums { n: 0, sum_ln_f: 0.0, sum_v2_f: 0.0 };
    let mut lnf = LnProd { prod: 1.0, sum: 0.0 };
    let mut n_ss = 0usize;
    let mut converged = false;
    let (mut k_ss, mut f_ss, mut finv_ss) = ([0.0; S], 1.0, 1.0);
    let mut n_seen = 0usize;
    for (step, &yt) in y.iter().enumerate() {
        let observed = yt.is_finite();
        let check = !converged && observed && step % CHECK_EVERY == 0;
        let p_before = if check { Some(p) } else { None };
        let (mut k, mut f, mut finv) = ([0.0; S], 1.0, 1.0);
        if observed {
            let counted = if burn_periods { step >= D } else { n_seen >= D };
            let obs = if D == 0 { yt - mu } else { yt };
            let v = obs - if D == 1 { a[0] + a[1] } else { a[0] };
            if converged {
                (k, f, finv) = (k_ss, f_ss, finv_ss);
                if counted {
                    n_ss += 1;
                }
            } else {
                let mut pz = [0.0; S];
                for i in 0..S {
                    pz[i] = if D == 1 { p[i][0] + p[i][1] } else { p[i][0] };
                }
                f = if D == 1 { pz[0] + pz[1] } else { pz[0] };
                if !(f > 0.0) || !f.is_finite() {
                    return None;
                }
                finv = 1.0 / f;
                for i in 0..S {
                    k[i] = pz[i] * finv;
                }
                for i in 0..S {
                    for j in i..S {
                        p[i][j] -= k[i] * pz[j];
                        p[j][i] = p[i][j];
                    }
                }
                if counted {
                    lnf.push(f);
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
        let mut an = [0.0; S];
        for i in 0..S {
            an[i] = tmul(&a, i);
        }
        a = an;
        if converged {
            // Steady state: the predicted covariance stays at its fixed point p.
            continue;
        }
        let mut tp = [[0.0; S]; S];
        for i in 0..S {
            tp[i] = std::array::from_fn(|j| {
                if i < D {
                    p[0][j] + p[1][j]
                } else if i + 1 < S {
                    phi[i] * p[D][j] + p[i + 1][j]
                } else {
                    phi[i] * p[D][j]
                }
            });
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
                    delta = delta.max((pn[i][j] - pb[i][j]).abs());
                    scale = scale.max(pn[i][j].abs());
                }
            }
            if delta <= 1e-15 * scale {
                converged = true;
                (k_ss, f_ss, finv_ss) = (k, f, finv);
            }
        }
        p = pn;
    }
    out.sum_ln_f += lnf.total();
    if n_ss > 0 {
        out.sum_ln_f += f_ss.ln() * n_ss as f64;
    }
    Some(out)
}

/// Parameter layout of [`run_grad`]: lane 0 is mu when `nm` = 1 (d = 0), then p AR and q MA lanes.
#[derive(Clone, Copy)]
struct Params {
    nm: usize,
    p: usize,
    q: usize,
}

type Lanes = [f64; NGRAD];

/// `T x` lane-wise for a column of derivative vectors (as `tmul` of [`run`]).
#[inline(always)]
fn tmul_lanes<const S: usize, const D: usize>(phi: &[f64; S], x: &[Lanes; S], i: usize) -> Lanes {
    let mut o = [0.0; NGRAD];
    for l in 0..NGRAD {
        o[l] = if i < D {
            x[0][l] + x[1][l]
        } else if i + 1 < S {
            phi[i] * x[D][l] + x[i + 1][l]
        } else {
            phi[i] * x[D][l]
        };
    }
    o
}

/// [`run`] (with `burn_periods` = false) propagating the derivatives of a, P, v and F with respect
/// to the [`Params`] lanes. The update: dv = -dmu - Z da, dF = Z dP Z', dK = (dP Z' - K dF) / F,
/// da+ = da + dK v + K dv, dP+ = dP - dK (P Z')' - K (dP Z')'. The prediction: da' = T da+ + dT a+,
/// dP' = T dP+ T' + dT P+ T' + T P+ dT' + d(R R') (dT has one entry, row D + j of column D, per AR
/// lane; d(R R') = e R' + R e' per MA lane). The steady state also requires dP to be stationary
/// (to 1e-12 of its largest entry).
fn run_grad<const S: usize, const D: usize>(y: &[f64], sys: &System, dp0: &[[Lanes; MAXS]; MAXS], mu: f64, np: Params) -> Option<FilterGrad> {
    let z = [0.0; NGRAD];
    let mut phi = [0.0; S];
    phi[D..S].copy_from_slice(&sys.phi[..(S - D)]);
    let mut rfull = [0.0; S];
    rfull[D..S].copy_from_slice(&sys.r[..(S - D)]);
    let mut rr = [[0.0; S]; S];
    for i in 0..S {
        for j in 0..S {
            rr[i][j] = rfull[i] * rfull[j];
        }
    }
    let tmul = |x: &[f64; S], i: usize| -> f64 {
        if i < D {
            x[0] + x[1]
        } else if i + 1 < S {
            phi[i] * x[D] + x[i + 1]
        } else {
            phi[i] * x[D]
        }
    };
    let mut p = [[0.0; S]; S];
    let mut dp = [[z; S]; S];
    for i in 0..S {
        for j in 0..S {
            p[i][j] = sys.p0[i][j];
            dp[i][j] = dp0[i][j];
        }
    }
    let mut dmu = z;
    if D == 0 {
        dmu[0] = 1.0;
    }
    let mut a = [0.0; S];
    let mut da = [z; S];
    let mut out = FilterSums { n: 0, sum_ln_f: 0.0, sum_v2_f: 0.0 };
    let (mut d_ln_f, mut d_v2_f) = (z, z);
    let mut lnf = LnProd { prod: 1.0, sum: 0.0 };
    let mut n_ss = 0usize;
    let mut converged = false;
    let (mut k_ss, mut f_ss, mut finv_ss, mut dk_ss, mut df_ss) = ([0.0; S], 1.0, 1.0, [z; S], z);
    let mut n_seen = 0usize;
    // From `tail_from` on no value is missing: a steady state reached there lasts to the end, and
    // its derivatives are summed backwards ([`steady_tail`]) instead of propagated forwards.
    let tail_from = y.iter().rposition(|v| !v.is_finite()).map_or(0, |i| i + 1);
    let mut tail_start = None;
    for (step, &yt) in y.iter().enumerate() {
        let observed = yt.is_finite();
        let check = !converged && observed && step % CHECK_EVERY == 0;
        let before = if check { Some((p, dp)) } else { None };
        let (mut k, mut f, mut finv, mut dk, mut df) = ([0.0; S], 1.0, 1.0, [z; S], z);
        if observed {
            let counted = n_seen >= D;
            let obs = if D == 0 { yt - mu } else { yt };
            let v = obs - if D == 1 { a[0] + a[1] } else { a[0] };
            let mut dv = [0.0; NGRAD];
            for l in 0..NGRAD {
                dv[l] = -dmu[l] - if D == 1 { da[0][l] + da[1][l] } else { da[0][l] };
            }
            if converged {
                (k, f, finv, dk, df) = (k_ss, f_ss, finv_ss, dk_ss, df_ss);
                if counted {
                    n_ss += 1;
                }
            } else {
                let mut pz = [0.0; S];
                let mut dpz = [z; S];
                for i in 0..S {
                    pz[i] = if D == 1 { p[i][0] + p[i][1] } else { p[i][0] };
                    for l in 0..NGRAD {
                        dpz[i][l] = if D == 1 { dp[i][0][l] + dp[i][1][l] } else { dp[i][0][l] };
                    }
                }
                f = if D == 1 { pz[0] + pz[1] } else { pz[0] };
                if !(f > 0.0) || !f.is_finite() {
                    return None;
                }
                for l in 0..NGRAD {
                    df[l] = if D == 1 { dpz[0][l] + dpz[1][l] } else { dpz[0][l] };
                }
                finv = 1.0 / f;
                for i in 0..S {
                    k[i] = pz[i] * finv;
                    for l in 0..NGRAD {
                        dk[i][l] = (dpz[i][l] - k[i] * df[l]) * finv;
                    }
                }
                for i in 0..S {
                    for j in i..S {
                        p[i][j] -= k[i] * pz[j];
                        p[j][i] = p[i][j];
                        for l in 0..NGRAD {
                            dp[i][j][l] -= dk[i][l] * pz[j] + k[i] * dpz[j][l];
                        }
                        dp[j][i] = dp[i][j];
                    }
                }
                if counted {
                    lnf.push(f);
                    for l in 0..NGRAD {
                        d_ln_f[l] += df[l] * finv;
                    }
                }
            }
            if counted {
                out.n += 1;
                let (c1, c2) = (2.0 * v * finv, v * v * finv * finv);
                out.sum_v2_f += v * v * finv;
                for l in 0..NGRAD {
                    d_v2_f[l] += c1 * dv[l] - c2 * df[l];
                }
            }
            n_seen += 1;
            for i in 0..S {
                a[i] += k[i] * v;
                for l in 0..NGRAD {
                    da[i][l] += dk[i][l] * v + k[i] * dv[l];
                }
            }
        } else if converged {
            converged = false;
            out.sum_ln_f += f_ss.ln() * n_ss as f64;
            for l in 0..NGRAD {
                d_ln_f[l] += df_ss[l] * finv_ss * n_ss as f64;
            }
            n_ss = 0;
        }
        let ad = a[D];
        let mut an = [0.0; S];
        let mut dan = [z; S];
        for i in 0..S {
            an[i] = tmul(&a, i);
            dan[i] = tmul_lanes::<S, D>(&phi, &da, i);
        }
        for jj in 0..np.p {
            dan[D + jj][np.nm + jj] += ad;
        }
        a = an;
        da = dan;
        if converged {
            continue;
        }
        let mut tp = [[0.0; S]; S];
        let mut dtp = [[z; S]; S];
        for i in 0..S {
            tp[i] = std::array::from_fn(|j| {
                if i < D {
                    p[0][j] + p[1][j]
                } else if i + 1 < S {
                    phi[i] * p[D][j] + p[i + 1][j]
                } else {
                    phi[i] * p[D][j]
                }
            });
            for j in 0..S {
                for l in 0..NGRAD {
                    dtp[i][j][l] = if i < D {
                        dp[0][j][l] + dp[1][j][l]
                    } else if i + 1 < S {
                        phi[i] * dp[D][j][l] + dp[i + 1][j][l]
                    } else {
                        phi[i] * dp[D][j][l]
                    };
                }
            }
        }
        let mut pn = rr;
        let mut dpn = [[z; S]; S];
        for i in 0..S {
            for j in i..S {
                pn[i][j] += tmul(&tp[i], j);
                pn[j][i] = pn[i][j];
                dpn[i][j] = tmul_lanes::<S, D>(&phi, &dtp[i], j);
            }
        }
        // dT P+ T' + T P+ dT': row and column D + jj get (T P+)[., D] in AR lane nm + jj.
        for jj in 0..np.p {
            let (r, l) = (D + jj, np.nm + jj);
            for c in 0..S {
                let (i, j) = if r <= c { (r, c) } else { (c, r) };
                dpn[i][j][l] += tp[c][D];
                if c == r {
                    dpn[i][j][l] += tp[c][D];
                }
            }
        }
        // d(R R') = e R' + R e' for MA lane nm + p + ii (R's entry D + 1 + ii is theta_{ii+1}).
        for ii in 0..np.q {
            let (r, l) = (D + 1 + ii, np.nm + np.p + ii);
            for c in 0..S {
                let (i, j) = if r <= c { (r, c) } else { (c, r) };
                dpn[i][j][l] += rfull[c];
                if c == r {
                    dpn[i][j][l] += rfull[c];
                }
            }
        }
        for i in 0..S {
            for j in 0..i {
                dpn[i][j] = dpn[j][i];
            }
        }
        if let Some((pb, dpb)) = before {
            let (mut delta, mut scale) = (0.0f64, 0.0f64);
            for i in 0..S {
                for j in i..S {
                    delta = delta.max((pn[i][j] - pb[i][j]).abs());
                    scale = scale.max(pn[i][j].abs());
                }
            }
            if delta <= 1e-15 * scale {
                let (mut dd, mut ds) = (0.0f64, 0.0f64);
                for i in 0..S {
                    for j in i..S {
                        for l in 0..NGRAD {
                            dd = dd.max((dpn[i][j][l] - dpb[i][j][l]).abs());
                            ds = ds.max(dpn[i][j][l].abs());
                        }
                    }
                }
                if dd <= 1e-12 * ds {
                    converged = true;
                    (k_ss, f_ss, finv_ss, dk_ss, df_ss) = (k, f, finv, dk, df);
                    if step + 1 >= tail_from && n_seen >= D {
                        tail_start = Some(step + 1);
                        break;
                    }
                }
            }
        }
        p = pn;
        dp = dpn;
    }
    if let Some(t0) = tail_start {
        let ss = Steady { phi, k: k_ss, f: f_ss, dk: dk_ss, df: df_ss, dmu };
        let tail = steady_tail::<S, D>(&y[t0..], &ss, a, &da, mu, np);
        out.n += tail.sums.n;
        out.sum_v2_f += tail.sums.sum_v2_f;
        out.sum_ln_f += tail.sums.sum_ln_f;
        for l in 0..NGRAD {
            d_ln_f[l] += tail.d_ln_f[l];
            d_v2_f[l] += tail.d_v2_f[l];
        }
    }
    out.sum_ln_f += lnf.total();
    if n_ss > 0 {
        out.sum_ln_f += f_ss.ln() * n_ss as f64;
        for l in 0..NGRAD {
            d_ln_f[l] += df_ss[l] * finv_ss * n_ss as f64;
        }
    }
    Some(FilterGrad { sums: out, d_ln_f, d_v2_f })
}

/// The frozen steady state of [`run_grad`]: gain, F, their derivatives, the AR coefficients and dmu.
struct Steady<const S: usize> {
    phi: [f64; S],
    k: [f64; S],
    f: f64,
    dk: [Lanes; S],
    df: Lanes,
    dmu: Lanes,
}

/// The sums and their derivatives over a gap-free tail `y` that starts in the steady state with
/// predicted state `a` and its derivative `da`, by reverse accumulation (the adjoint of the
/// derivative recursion): O(S) per step whatever the number of parameters.
///
/// With A = T (I - K Z), the derivative recursion is da_{t+1} = A da_t + b_t with
/// b_t = T dK v_t - T K dmu + dT a+_t, and dv_t = -dmu - Z da_t. The needed sum
/// J = sum_t v_t Z da_t equals mu_0' da_0 + sum_t mu_{t+1}' b_t for the backward recursion
/// mu_t = Z' v_t + A' mu_{t+1} (mu_N = 0); so J = mu_0' da_0 + (T' M1)' dK - (T' M2)' K dmu + M3
/// (AR lanes), with M1 = sum v_t mu_{t+1}, M2 = sum mu_{t+1}, M3 = sum a+_{t,D} mu_{t+1}. Then
/// sum v dv = -dmu sum v - J, d sum v^2/F = 2 sum v dv / F - dF sum v^2 / F^2, d sum ln F = n dF / F.
fn steady_tail<const S: usize, const D: usize>(y: &[f64], ss: &Steady<S>, mut a: [f64; S], da: &[Lanes; S], mu: f64, np: Params) -> FilterGrad {
    let phi = &ss.phi;
    let k = &ss.k;
    let finv = 1.0 / ss.f;
    let tmul = |x: &[f64; S], i: usize| -> f64 {
        if i < D {
            x[0] + x[1]
        } else if i + 1 < S {
            phi[i] * x[D] + x[i + 1]
        } else {
            phi[i] * x[D]
        }
    };
    // T' x.
    let tt = |x: &[f64; S]| -> [f64; S] {
        let mut u = [0.0; S];
        for i in 0..S {
            if i < D {
                u[0] += x[i];
                u[1] += x[i];
            } else {
                u[D] += phi[i] * x[i];
                if i + 1 < S {
                    u[i + 1] += x[i];
                }
            }
        }
        u
    };
    let n = y.len();
    let mut vs = Vec::with_capacity(n);
    let mut ads = Vec::with_capacity(n);
    let (mut sv, mut sv2) = (0.0, 0.0);
    for &yt in y {
        let obs = if D == 0 { yt - mu } else { yt };
        let v = obs - if D == 1 { a[0] + a[1] } else { a[0] };
        sv += v;
        sv2 += v * v;
        for i in 0..S {
            a[i] += k[i] * v;
        }
        vs.push(v);
        ads.push(a[D]);
        let mut an = [0.0; S];
        for i in 0..S {
            an[i] = tmul(&a, i);
        }
        a = an;
    }
    let mut m = [0.0; S];
    let (mut m1, mut m2, mut m3) = ([0.0; S], [0.0; S], [0.0; S]);
    for t in (0..n).rev() {
        let v = vs[t];
        let ad = ads[t];
        for i in 0..S {
            m1[i] += v * m[i];
            m2[i] += m[i];
            m3[i] += ad * m[i];
        }
        // mu_t = Z' v_t + (I - Z' K') T' mu_{t+1}.
        let mut u = tt(&m);
        let c: f64 = (0..S).map(|i| k[i] * u[i]).sum();
        u[0] += v - c;
        if D == 1 {
            u[1] += v - c;
        }
        m = u;
    }
    let (t1, t2) = (tt(&m1), tt(&m2));
    let t2k: f64 = (0..S).map(|i| t2[i] * k[i]).sum();
    let mut out =
        FilterGrad { sums: FilterSums { n, sum_ln_f: n as f64 * ss.f.ln(), sum_v2_f: sv2 * finv }, d_ln_f: [0.0; NGRAD], d_v2_f: [0.0; NGRAD] };
    for l in 0..NGRAD {
        let mut j = 0.0;
        for i in 0..S {
            j += m[i] * da[i][l] + t1[i] * ss.dk[i][l];
        }
        j -= t2k * ss.dmu[l];
        if l >= np.nm && l < np.nm + np.p {
            j += m3[D + l - np.nm];
        }
        let svdv = -ss.dmu[l] * sv - j;
        out.d_v2_f[l] = 2.0 * finv * svdv - ss.df[l] * sv2 * finv * finv;
        out.d_ln_f[l] = n as f64 * ss.df[l] * finv;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ARMA-like test series with a leading gap, an inner gap and an isolated missing value.
    fn series(n: usize, d: usize) -> Vec<f64> {
        let mut e = 0.7f64;
        let mut w = vec![0.0; n];
        for t in 0..n {
            // A deterministic pseudo-random innovation (logistic map), so the test needs no RNG.
            e = 3.99 * e * (1.0 - e);
            let prev = if t > 0 { w[t - 1] } else { 0.0 };
            let prev2 = if t > 1 { w[t - 2] } else { 0.0 };
            w[t] = 0.6 * prev - 0.2 * prev2 + (e - 0.5);
        }
        let mut y: Vec<f64> = if d == 1 {
            w.iter()
                .scan(100.0, |s, v| {
                    *s += v;
                    Some(*s)
                })
                .collect()
        } else {
            w.iter().map(|v| v + 5.0).collect()
        };
        for t in [0, 1, 2, 150, 400, 401, 402, 403, 404, 405].into_iter().filter(|&t| t < n) {
            y[t] = f64::NAN;
        }
        y
    }

    /// The derivative recursion against finite differences of the value filter, per parameter, in
    /// the transient (60 steps), across steady states broken by gaps (forward mode) and in the
    /// gap-free steady tail (reverse accumulation): agreement 1e-6 (1 + |derivative|). The
    /// five-point stencil with h = 1e-3 has truncation O(h^4 f^(5)) ~ 1e-12 and rounding
    /// O(eps 1e6 / h) ~ 1e-7 (the d = 1 level's 1e6 prior variance cancels to O(1) in F, leaving
    /// about 1e-10 absolute error in each value); 1e-6 leaves margin. The sums themselves equal the
    /// value filter's to 1e-12 relative (the steady-state switch may happen at other steps).
    #[test]
    fn gradient_matches_central_differences() {
        let cases: [(&[f64], &[f64], usize, f64); 5] = [
            (&[0.5], &[0.3], 0, 5.1),
            (&[0.6, -0.2], &[], 0, 4.9),
            (&[1.2, -0.5, 0.1], &[-0.4, 0.2], 0, 5.0),
            (&[0.4], &[0.3, -0.2, 0.1], 1, 0.0),
            (&[0.6, -0.3], &[0.95], 1, 0.0),
        ];
        for n in [60usize, 3000] {
            for &(ar, ma, d, mu) in &cases {
                let y = series(n, d);
                let g = filter_grad(&y, ar, ma, d, mu).unwrap();
                let v = filter(&y, ar, ma, d, mu).unwrap();
                assert_eq!(g.sums.n, v.n);
                assert!((g.sums.sum_ln_f - v.sum_ln_f).abs() < 1e-12 * (1.0 + v.sum_ln_f.abs()));
                assert!((g.sums.sum_v2_f - v.sum_v2_f).abs() < 1e-12 * v.sum_v2_f);
                let nm = usize::from(d == 0);
                let mut theta: Vec<f64> = if d == 0 { vec![mu] } else { vec![] };
                theta.extend(ar);
                theta.extend(ma);
                let eval = |th: &[f64]| {
                    let mu = if d == 0 { th[0] } else { 0.0 };
                    let s = filter(&y, &th[nm..nm + ar.len()], &th[nm + ar.len()..], d, mu).unwrap();
                    (s.sum_ln_f, s.sum_v2_f, s.concentrated().0)
                };
                let cg = g.concentrated_grad();
                for l in 0..theta.len() {
                    let h = 1e-3;
                    let at = |c: f64| {
                        let mut t = theta.clone();
                        t[l] += c * h;
                        eval(&t)
                    };
                    let (a, b, a2, b2) = (at(1.0), at(-1.0), at(2.0), at(-2.0));
                    let st = |x: f64, y: f64, x2: f64, y2: f64| (8.0 * (x - y) - (x2 - y2)) / (12.0 * h);
                    let num = [st(a.0, b.0, a2.0, b2.0), st(a.1, b.1, a2.1, b2.1), st(a.2, b.2, a2.2, b2.2)];
                    let ana = [g.d_ln_f[l], g.d_v2_f[l], cg[l]];
                    for (k, (x, z)) in num.iter().zip(&ana).enumerate() {
                        assert!((x - z).abs() < 1e-6 * (1.0 + x.abs()), "n {n} ar {ar:?} ma {ma:?} d {d} lane {l} sum {k}: numeric {x} analytic {z}");
                    }
                }
                for l in theta.len()..NGRAD {
                    assert_eq!((g.d_ln_f[l], g.d_v2_f[l]), (0.0, 0.0));
                }
            }
        }
    }

    #[test]
    fn jacobian_of_the_transform() {
        let u = [0.7, -1.3, 2.1];
        let (phi, jac) = constrain_stationary_jacobian(&u);
        assert_eq!(phi, constrain_stationary(&u));
        for k in 0..3 {
            let h = 1e-6;
            let (mut up, mut um) = (u, u);
            up[k] += h;
            um[k] -= h;
            let (a, b) = (constrain_stationary(&up), constrain_stationary(&um));
            for j in 0..3 {
                let num = (a[j] - b[j]) / (2.0 * h);
                // Central differences: error O(h^2) ~ 1e-12 plus rounding 1e-16 / h ~ 1e-10.
                assert!((num - jac[j][k]).abs() < 1e-8, "d phi_{j} / d u_{k}: {num} vs {}", jac[j][k]);
            }
        }
    }
}
