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
    let mut phi: Vec<f64> = Vec::with_capacity(u.len());
    for (k, &uk) in u.iter().enumerate() {
        let r = uk / (1.0 + uk * uk).sqrt();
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

/// State-space system of an ARIMA(p, d, q) with unit innovation variance.
struct System {
    s: usize,
    t: [[f64; MAXS]; MAXS],
    r: [f64; MAXS],
    z: [f64; MAXS],
    p0: [[f64; MAXS]; MAXS],
}

/// Solve the stationary covariance P = T P T' + R R' of the ARMA block (dimension m <= 4) by Gaussian
/// elimination on the m^2 linear system. `None` if singular (non-stationary).
fn lyapunov(t: &[[f64; MAXS]; MAXS], r: &[f64; MAXS], m: usize) -> Option<[[f64; MAXS]; MAXS]> {
    let nn = m * m;
    let mut a = vec![vec![0.0; nn + 1]; nn];
    for i in 0..m {
        for j in 0..m {
            let row = i * m + j;
            for k in 0..m {
                for l in 0..m {
                    a[row][k * m + l] -= t[i][k] * t[j][l];
                }
            }
            a[row][row] += 1.0;
            a[row][nn] = r[i] * r[j];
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
                    for cc in c..=nn {
                        a[rr][cc] -= f * a[c][cc];
                    }
                }
            }
        }
    }
    let mut p = [[0.0; MAXS]; MAXS];
    for i in 0..m {
        for j in 0..m {
            p[i][j] = a[i * m + j][nn] / a[i * m + j][i * m + j];
        }
    }
    Some(p)
}

fn system(ar: &[f64], ma: &[f64], d: usize) -> Option<System> {
    let m = ar.len().max(ma.len() + 1);
    let s = m + d;
    if s > MAXS || d > 1 {
        return None;
    }
    let mut ta = [[0.0; MAXS]; MAXS];
    let mut ra = [0.0; MAXS];
    for (i, &v) in ar.iter().enumerate() {
        ta[i][0] = v;
    }
    for i in 0..m.saturating_sub(1) {
        ta[i][i + 1] = 1.0;
    }
    ra[0] = 1.0;
    for (i, &v) in ma.iter().enumerate() {
        ra[i + 1] = v;
    }
    let pa = lyapunov(&ta, &ra, m)?;
    let mut sys = System { s, t: [[0.0; MAXS]; MAXS], r: [0.0; MAXS], z: [0.0; MAXS], p0: [[0.0; MAXS]; MAXS] };
    for i in 0..m {
        for j in 0..m {
            sys.t[i + d][j + d] = ta[i][j];
            sys.p0[i + d][j + d] = pa[i][j];
        }
        sys.r[i + d] = ra[i];
    }
    sys.z[d] = 1.0;
    if d == 1 {
        sys.t[0][0] = 1.0;
        sys.t[0][1] = 1.0;
        sys.z[0] = 1.0;
        sys.p0[0][0] = 1e6;
    }
    Some(sys)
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

/// Run the filter on `y` (NaN = missing) for the ARIMA with AR coefficients `ar`, MA coefficients
/// `ma`, differencing `d` (0 or 1) and mean `mu` (used only for d = 0). `None` for an unsupported or
/// non-stationary system or a degenerate prediction variance.
pub fn filter(y: &[f64], ar: &[f64], ma: &[f64], d: usize, mu: f64) -> Option<FilterSums> {
    let sys = system(ar, ma, d)?;
    filter_system(y, sys, d, mu, false)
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
    filter_system(y, sys, d, mu, true).map(|s| s.loglike(sigma2))
}

fn filter_system(y: &[f64], sys: System, d: usize, mu: f64, burn_periods: bool) -> Option<FilterSums> {
    // One copy per state dimension: with the loop bounds known at compile time the small
    // matrix products are unrolled (same operations in the same order as a runtime bound).
    match sys.s {
        1 => run::<1>(y, &sys, d, mu, burn_periods),
        2 => run::<2>(y, &sys, d, mu, burn_periods),
        3 => run::<3>(y, &sys, d, mu, burn_periods),
        4 => run::<4>(y, &sys, d, mu, burn_periods),
        5 => run::<5>(y, &sys, d, mu, burn_periods),
        _ => None,
    }
}

/// `burn_periods`: the first d time steps leave the likelihood (statsmodels); else the first d observed values.
fn run<const S: usize>(y: &[f64], sys: &System, d: usize, mu: f64, burn_periods: bool) -> Option<FilterSums> {
    let s = S;
    let (t, r, z) = (&sys.t, &sys.r, &sys.z);
    let mut a = [0.0; MAXS];
    let mut p = sys.p0;
    let mut rr = [[0.0; MAXS]; MAXS];
    for i in 0..s {
        for j in 0..s {
            rr[i][j] = r[i] * r[j];
        }
    }
    let mut out = FilterSums { n: 0, sum_ln_f: 0.0, sum_v2_f: 0.0 };
    let mut converged = false;
    let (mut k_ss, mut f_ss) = ([0.0; MAXS], 0.0);
    let mut n_seen = 0usize;
    for (step, &yt) in y.iter().enumerate() {
        let observed = yt.is_finite();
        let obs = if d == 0 { yt - mu } else { yt };
        let p_before = p;
        let mut k = [0.0; MAXS];
        let mut f = 0.0;
        if observed {
            let za: f64 = (0..s).map(|i| z[i] * a[i]).sum();
            if converged {
                k = k_ss;
                f = f_ss;
            } else {
                let mut pz = [0.0; MAXS];
                for i in 0..s {
                    for j in 0..s {
                        pz[i] += p[i][j] * z[j];
                    }
                }
                f = (0..s).map(|i| z[i] * pz[i]).sum();
                if !(f > 0.0) || !f.is_finite() {
                    return None;
                }
                for i in 0..s {
                    k[i] = pz[i] / f;
                }
                for i in 0..s {
                    for j in 0..s {
                        p[i][j] -= k[i] * pz[j];
                    }
                }
            }
            let v = obs - za;
            if (burn_periods && step >= d) || (!burn_periods && n_seen >= d) {
                out.n += 1;
                out.sum_ln_f += f.ln();
                out.sum_v2_f += v * v / f;
            }
            n_seen += 1;
            for i in 0..s {
                a[i] += k[i] * v;
            }
        } else {
            converged = false;
        }
        let mut an = [0.0; MAXS];
        for i in 0..s {
            for j in 0..s {
                an[i] += t[i][j] * a[j];
            }
        }
        a = an;
        if converged {
            // Steady state: the predicted covariance stays at its fixed point p.
            continue;
        }
        let mut tp = [[0.0; MAXS]; MAXS];
        for i in 0..s {
            for j in 0..s {
                tp[i][j] = (0..s).map(|l| t[i][l] * p[l][j]).sum();
            }
        }
        let mut pn = rr;
        let (mut delta, mut scale) = (0.0f64, 0.0f64);
        for i in 0..s {
            for j in 0..s {
                pn[i][j] += (0..s).map(|l| tp[i][l] * t[j][l]).sum::<f64>();
                delta = delta.max((pn[i][j] - p_before[i][j]).abs());
                scale = scale.max(pn[i][j].abs());
            }
        }
        p = pn;
        if observed && delta <= 1e-15 * scale {
            converged = true;
            k_ss = k;
            f_ss = f;
        }
    }
    Some(out)
}
