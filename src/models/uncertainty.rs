//! Asymptotic standard errors of the weather and traffic sOC parameters (issue 13, "uncertainty of every
//! parameter"): plain data and a fitted model in, one [`StandardError`] per parameter out. Kept apart from
//! the estimators (which stay as they are) and computed from the same data pieces they use.
//!
//! Methods (the `method` of each entry):
//! * `ols`: AR(1) by OLS (eq. A.2), c and phi from sigma_e^2 (X'X)^-1 with X = [1, x_{k-1}] over the
//!   pooled pairs (statsmodels `AutoReg(...).fit().bse`, scale ssr / m); sigma_e^2 by the Gaussian
//!   sigma_e^2 sqrt(2 / m). The greenshields diagram (eq. 2.39): s^2 (X'X)^-1, X = [1, k], s^2 = ssr / (n - 2).
//! * `ols_ar1_errors`: the sinusoid regressions (eq. 2.27-2.28, 2.37) have strongly autocorrelated
//!   residuals (phi 0.9-0.97 per hour), so the iid OLS covariance would be 6-8 times too small. The
//!   covariance is the sandwich (X'X)^-1 X' Omega X (X'X)^-1 with Omega the residual's AR(1) autocovariance,
//!   approximated for regressors that are sinusoids at frequency w_j (Grenander 1954: least squares on
//!   harmonics is asymptotically efficient, X'_i Omega X_j ~ sqrt(S(w_i) S(w_j)) X'_i X_j) by
//!   D^1/2 (X'X)^-1 D^1/2, D = diag S(w_j), S(w) = sigma_e^2 / (1 - 2 phi cos w + phi^2) the AR(1) spectrum
//!   (w = 0 for the mean). Amplitude and phase by the delta method. With a record of one or two years
//!   the annual harmonic rests on one or two cycles: its SE is then rough.
//! * `binomial`: Markov transition probabilities p_H11, p_H22 (eq. 2.33): sqrt(p (1 - p) / n_i), n_i the
//!   transitions out of state i (multinomial rows of two cells).
//! * `observed_information`: the Gamma amounts (truncated at the wet threshold) and the pressure ARIMA:
//!   square roots of the diagonal of the inverse of minus the Hessian of the exact log-likelihood at the
//!   estimate (central second differences). The ARIMA's is over statsmodels' parameters [const, ar, ma,
//!   sigma2], as statsmodels `ARIMA(...).filter(params, cov_type='approx').bse`.
//! * `var_ols`: the wind VAR (eq. 2.35), statsmodels `VARResults.bse`: sqrt((X'X)^-1_ii sigma_u,rr) for
//!   equation r; the innovation covariance sigma_u,rs by the Gaussian sqrt((s_rr s_ss + s_rs^2) / m).
//! * `delta_method`: derived parameters (the jam density -a / b of the diagram, its capacity values).
//!
//! Not here (they have no asymptotic SE that the data support, or none at all): the season shares (the
//! calendar of the record, not a random quantity), the wind's mean direction and resultant length (left to
//! the block bootstrap, `estimate weather --bootstrap`), the ARIMA order and information criteria.
//! Every SE is a large-sample one; `tests/it/uncertainty.rs` checks the coverage of estimate +- 1.96 SE on
//! known-truth simulations.

use std::f64::consts::PI;
use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::models::ar1::{Ar1, fit_ols_segments};
use crate::models::arima::{Arima, loglike as arima_loglike};
use crate::models::fit::Fit;
use crate::models::gamma::GammaFit;
use crate::models::markov2::{DryWetChain, is_wet};
use crate::models::season::{Season, finite_runs, season_runs};
use crate::models::sinusoid::{OMEGA_D_RAD_PER_H, Sinusoids, day_number, hour_of_day};
use crate::models::traffic::{DensityModel, Greenshields, RoadTypeTraffic, density_segments};
use crate::models::var::Var;
use crate::models::weather::{WeatherRecord, WeatherSoc};
use crate::models::wind::{WindModel, var_variables};

/// How a standard error was obtained (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeMethod {
    /// Ordinary least squares with iid errors.
    Ols,
    /// Least squares on harmonics with AR(1) errors (sandwich through the AR(1) spectrum).
    OlsAr1Errors,
    /// Binomial rows of a Markov chain's transition counts.
    Binomial,
    /// Inverse of the observed information (numerical Hessian of the log-likelihood).
    ObservedInformation,
    /// VAR OLS (statsmodels `bse`) and the Gaussian SE of the innovation covariance.
    VarOls,
    /// Delta method through a derived parameter.
    DeltaMethod,
}

/// The standard error of one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StandardError {
    /// Path of the parameter in the sOC file, e.g. `soc.temperature.params.residual.djf.params.phi`
    /// (array items by index, road types by name: the paths of the bootstrap documents).
    pub path: String,
    /// The estimate (the value at that path).
    pub estimate: f64,
    /// Asymptotic standard error; an approximate 95 % interval is estimate +- 1.96 se.
    pub se: f64,
    /// How it was obtained.
    pub method: SeMethod,
}

struct Out<'a>(&'a mut Vec<StandardError>);

impl Out<'_> {
    fn push(&mut self, path: String, estimate: f64, se: f64, method: SeMethod) {
        if se.is_finite() && se >= 0.0 && estimate.is_finite() {
            self.0.push(StandardError { path, estimate, se, method });
        }
    }
}

/// Inverse of a small symmetric matrix by Gauss-Jordan elimination with partial pivoting; `None` when
/// singular (a pivot below 1e-13 of the largest diagonal element).
pub fn invert(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let scale = (0..n).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    if !(scale > 0.0) {
        return None;
    }
    let mut m: Vec<Vec<f64>> =
        a.iter().enumerate().map(|(i, r)| r.iter().copied().chain((0..n).map(|j| f64::from(u8::from(i == j)))).collect()).collect();
    for c in 0..n {
        let piv = (c..n).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if !(m[piv][c].abs() > 1e-13 * scale) {
            return None;
        }
        m.swap(c, piv);
        let d = m[c][c];
        for v in m[c].iter_mut() {
            *v /= d;
        }
        for r in 0..n {
            if r != c {
                let f = m[r][c];
                if f != 0.0 {
                    for j in 0..2 * n {
                        m[r][j] -= f * m[c][j];
                    }
                }
            }
        }
    }
    let inv: Vec<Vec<f64>> = m.into_iter().map(|r| r[n..].to_vec()).collect();
    inv.iter().all(|r| r.iter().all(|v| v.is_finite())).then_some(inv)
}

/// SEs of (c, phi, sigma_e^2) of an AR(1) fitted by OLS on `segments` (pairs inside each segment).
pub fn ar1_se(segments: &[&[f64]], a: &Ar1) -> Option<[f64; 3]> {
    let pairs = || segments.iter().flat_map(|s| s.windows(2));
    let m = pairs().count() as f64;
    if m < 3.0 {
        return None;
    }
    let xbar = pairs().map(|w| w[0]).sum::<f64>() / m;
    let sxx: f64 = pairs().map(|w| (w[0] - xbar).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let s2 = a.sigma2_e;
    Some([(s2 * (1.0 / m + xbar * xbar / sxx)).sqrt(), (s2 / sxx).sqrt(), s2 * (2.0 / m).sqrt()])
}

fn push_ar1(out: &mut Out<'_>, path: &str, segments: &[&[f64]], a: &Ar1) {
    if let Some([c, phi, s2]) = ar1_se(segments, a) {
        out.push(format!("{path}.c"), a.c, c, SeMethod::Ols);
        out.push(format!("{path}.phi"), a.phi, phi, SeMethod::Ols);
        out.push(format!("{path}.sigma2_e"), a.sigma2_e, s2, SeMethod::Ols);
    }
}

/// AR(1) spectrum S(w) = sigma_e^2 / (1 - 2 phi cos w + phi^2) (the long-run variance at w = 0).
fn ar1_spectrum(a: &Ar1, w: f64) -> f64 {
    a.sigma2_e / (1.0 - 2.0 * a.phi * w.cos() + a.phi * a.phi)
}

/// SEs of the sinusoids' (mean, daily amplitude, daily phase, annual amplitude, annual phase) fitted on
/// the finite samples of `x` at `t_h`, with residual AR(1) `resid` at one sample per `step_h` hours
/// (method `ols_ar1_errors`). `None` when the design is singular.
pub fn sinusoid_se(t_h: &[f64], x: &[f64], fit: &Sinusoids, resid: &Ar1, step_h: f64) -> Option<Vec<f64>> {
    let annual = fit.annual.is_some();
    let k = if annual { 5 } else { 3 };
    let mut xtx = vec![vec![0.0; k]; k];
    for (&t, &v) in t_h.iter().zip(x) {
        if !v.is_finite() {
            continue;
        }
        let ud = OMEGA_D_RAD_PER_H * hour_of_day(t);
        let uy = crate::models::sinusoid::OMEGA_Y_RAD_PER_DAY * day_number(t);
        let row = [1.0, ud.sin(), ud.cos(), uy.sin(), uy.cos()];
        for i in 0..k {
            for j in 0..k {
                xtx[i][j] += row[i] * row[j];
            }
        }
    }
    let inv = invert(&xtx)?;
    // Frequencies per sample: the mean 0, the daily harmonic 2 pi step / 24, the annual 2 pi step / 8760.
    let wd = OMEGA_D_RAD_PER_H * step_h;
    let wy = 2.0 * PI * step_h / (365.0 * 24.0);
    let sd: Vec<f64> = [0.0, wd, wd, wy, wy][..k].iter().map(|&w| ar1_spectrum(resid, w).sqrt()).collect();
    let cov = |i: usize, j: usize| sd[i] * inv[i][j] * sd[j];
    let harm = |a: f64, b: f64, i: usize| {
        // A = hypot(a, b), phase = atan2(b, a), a the sin and b the cos coefficient.
        let (vaa, vbb, vab) = (cov(i, i), cov(i + 1, i + 1), cov(i, i + 1));
        let a2 = a * a + b * b;
        let va = (a * a * vaa + b * b * vbb + 2.0 * a * b * vab) / a2;
        let vp = (b * b * vaa + a * a * vbb - 2.0 * a * b * vab) / (a2 * a2);
        [va.max(0.0).sqrt(), vp.max(0.0).sqrt()]
    };
    let coef = |h: &crate::models::sinusoid::Harmonic| (h.amplitude * h.phase_rad.cos(), h.amplitude * h.phase_rad.sin());
    let (a, b) = coef(&fit.daily);
    let mut se = vec![cov(0, 0).sqrt()];
    se.extend(harm(a, b, 1));
    if let Some(h) = &fit.annual {
        let (a, b) = coef(h);
        se.extend(harm(a, b, 3));
    }
    Some(se)
}

fn push_sinusoids(out: &mut Out<'_>, path: &str, t_h: &[f64], x: &[f64], fit: &Sinusoids, resid: &Ar1, step_h: f64) {
    let Some(se) = sinusoid_se(t_h, x, fit, resid, step_h) else {
        return;
    };
    let m = SeMethod::OlsAr1Errors;
    out.push(format!("{path}.mean"), fit.mean, se[0], m);
    out.push(format!("{path}.daily.amplitude"), fit.daily.amplitude, se[1], m);
    out.push(format!("{path}.daily.phase_rad"), fit.daily.phase_rad, se[2], m);
    if let Some(h) = &fit.annual {
        out.push(format!("{path}.annual.amplitude"), h.amplitude, se[3], m);
        out.push(format!("{path}.annual.phase_rad"), h.phase_rad, se[4], m);
    }
}

/// SEs of p_H11 and p_H22 (method `binomial`).
pub fn markov_se(c: &DryWetChain) -> [f64; 2] {
    let b = |p: f64, n: u64| (p * (1.0 - p) / n as f64).sqrt();
    [b(c.p_h11, c.f_h11 + c.f_h12), b(c.p_h22, c.f_h21 + c.f_h22)]
}

/// SEs of the Gamma's (shape, rate) from the observed information of the amounts `x` (the
/// distribution's own truncated likelihood, [`GammaFit::observed_se`]).
/// `None` at the shape -> 0 boundary (shape below 1e-4, rounded records, see [`crate::models::gamma`]),
/// where the large-sample theory does not hold.
pub fn gamma_se(g: &GammaFit, x: &[f64]) -> Option<(f64, f64)> {
    if !(g.shape >= 1e-4) {
        return None;
    }
    g.observed_se(x)
}

/// Central-difference Hessian of `f` at `x` (steps `h`); `None` where `f` is undefined nearby. Shared by
/// the weather SEs and the fused grade's (`road::fused_grade`).
pub(crate) fn hessian(f: &dyn Fn(&[f64]) -> Option<f64>, x: &[f64], h: &[f64]) -> Option<Vec<Vec<f64>>> {
    let n = x.len();
    let at = |d: &[(usize, f64)]| {
        let mut y = x.to_vec();
        for &(i, s) in d {
            y[i] += s;
        }
        f(&y)
    };
    let f0 = at(&[])?;
    let mut hm = vec![vec![0.0; n]; n];
    for i in 0..n {
        hm[i][i] = (at(&[(i, h[i])])? - 2.0 * f0 + at(&[(i, -h[i])])?) / (h[i] * h[i]);
        for j in 0..i {
            let v = (at(&[(i, h[i]), (j, h[j])])? - at(&[(i, h[i]), (j, -h[j])])? - at(&[(i, -h[i]), (j, h[j])])? + at(&[(i, -h[i]), (j, -h[j])])?)
                / (4.0 * h[i] * h[j]);
            hm[i][j] = v;
            hm[j][i] = v;
        }
    }
    Some(hm)
}

/// SEs of an ARIMA's parameters in statsmodels order [const (d = 0), ar.L1.., ma.L1.., sigma2] from the
/// observed information: minus the inverse of the Hessian of the exact log-likelihood
/// ([`crate::models::arima::loglike`]) at the estimate, by central differences with steps
/// h = rel max(|theta|, 0.01) and 2h combined by Richardson extrapolation (4 H(h) - H(2h)) / 3 (cancels
/// the O(h^2) truncation error). The filter's likelihood is smooth only to ~1e-9 relative (its
/// steady-state switch), and that noise over h^2 grows as h shrinks, so no one step suits every series
/// (Newark's near-unit-root (2, 0, 2) wants rel ~1e-4, Jokioinen's (2, 1, 1) ~1e-3): the SEs are computed
/// at rel = 1e-3, 3e-4 and 1e-4, and the smaller step of the two neighbours that agree best is returned
/// (within 1e-3 of statsmodels' complex-step values on both, `tests/it/uncertainty.rs`). `None` when the
/// likelihood is undefined next to the estimate (a root on the unit circle) or the Hessian is not
/// negative definite.
pub fn arima_se(y: &[f64], m: &Arima) -> Option<Vec<f64>> {
    let tries: Vec<Option<Vec<f64>>> = [1e-3, 3e-4, 1e-4].iter().map(|&r| arima_se_steps(y, m, r, true)).collect();
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| ((x - y) / y).abs()).fold(0.0, f64::max);
    let mut best: Option<(f64, &Vec<f64>)> = None;
    for w in tries.windows(2) {
        if let [Some(a), Some(b)] = w {
            let d = diff(a, b);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, b));
            }
        }
    }
    match best {
        Some((_, v)) => Some(v.clone()),
        None => tries.into_iter().flatten().next(),
    }
}

/// [`arima_se`] with relative step `rel` and, when `richardson`, the extrapolation from `rel` and `2 rel`
/// (exposed for the step study of `tests/it/uncertainty.rs`).
pub fn arima_se_steps(y: &[f64], m: &Arima, rel: f64, richardson: bool) -> Option<Vec<f64>> {
    let (p, q, d) = (m.p, m.q, m.d);
    let x0 = m.statsmodels_params();
    let off = usize::from(d == 0);
    let f = |x: &[f64]| {
        let mean = if d == 0 { x[0] } else { 0.0 };
        let s2 = x[off + p + q];
        if !(s2 > 0.0) {
            return None;
        }
        arima_loglike(y, d, mean, &x[off..off + p], &x[off + p..off + p + q], s2).filter(|v| v.is_finite())
    };
    let h: Vec<f64> = x0.iter().map(|v| rel * v.abs().max(0.01)).collect();
    let mut hm = hessian(&f, &x0, &h)?;
    if richardson {
        let h2: Vec<f64> = h.iter().map(|v| 2.0 * v).collect();
        let hm2 = hessian(&f, &x0, &h2)?;
        for (r, r2) in hm.iter_mut().zip(&hm2) {
            for (v, v2) in r.iter_mut().zip(r2) {
                *v = (4.0 * *v - v2) / 3.0;
            }
        }
    }
    let neg: Vec<Vec<f64>> = hm.iter().map(|r| r.iter().map(|v| -v).collect()).collect();
    let inv = invert(&neg)?;
    let se: Vec<f64> = (0..x0.len()).map(|i| inv[i][i]).collect();
    se.iter().all(|v| *v > 0.0 && v.is_finite()).then(|| se.iter().map(|v| v.sqrt()).collect())
}

/// SEs of a VAR's constant `c[r]` and coefficients `phi[j][r][s]`, and of `sigma_u[r][s]` (method
/// `var_ols`), from the pooled regression rows of `segments` (each a Vec of k columns, rows t >= p).
#[allow(clippy::type_complexity)]
pub fn var_se(segments: &[Vec<&[f64]>], v: &Var) -> Option<(Vec<f64>, Vec<Vec<Vec<f64>>>, Vec<Vec<f64>>)> {
    let (k, p) = (v.k(), v.p);
    let nc = 1 + k * p;
    let mut xtx = vec![vec![0.0; nc]; nc];
    let mut row = vec![0.0; nc];
    for seg in segments.iter().filter(|s| s.len() == k) {
        let len = seg[0].len();
        for t in p..len {
            row[0] = 1.0;
            for j in 0..p {
                for s in 0..k {
                    row[1 + j * k + s] = seg[s][t - j - 1];
                }
            }
            for a in 0..nc {
                for b in 0..nc {
                    xtx[a][b] += row[a] * row[b];
                }
            }
        }
    }
    let inv = invert(&xtx)?;
    let se = |i: usize, r: usize| (inv[i][i] * v.sigma_u[r][r]).sqrt();
    let c = (0..k).map(|r| se(0, r)).collect();
    let phi = (0..p).map(|j| (0..k).map(|r| (0..k).map(|s| se(1 + j * k + s, r)).collect()).collect()).collect();
    let su = &v.sigma_u;
    let mf = v.m as f64;
    let sig = (0..k).map(|r| (0..k).map(|s| ((su[r][r] * su[s][s] + su[r][s] * su[r][s]) / mf).sqrt()).collect()).collect();
    Some((c, phi, sig))
}

fn push_var(out: &mut Out<'_>, path: &str, segments: &[Vec<&[f64]>], v: &Var) {
    let Some((c, phi, sig)) = var_se(segments, v) else {
        return;
    };
    let m = SeMethod::VarOls;
    for r in 0..v.k() {
        out.push(format!("{path}.c.{r}"), v.c[r], c[r], m);
    }
    for (j, pj) in v.phi.iter().enumerate() {
        for (r, pr) in pj.iter().enumerate() {
            for (s, &x) in pr.iter().enumerate() {
                out.push(format!("{path}.phi.{j}.{r}.{s}"), x, phi[j][r][s], m);
            }
        }
    }
    for (r, row) in v.sigma_u.iter().enumerate() {
        for (s, &x) in row.iter().enumerate() {
            out.push(format!("{path}.sigma_u.{r}.{s}"), x, sig[r][s], m);
        }
    }
}

/// The wind VAR's regression segments, rebuilt as [`crate::models::wind::fit_wind`] builds them.
fn wind_segments(
    rec: &WeatherRecord<'_>,
    dir: &[f64],
    ranges: &[Range<usize>],
    w: &WindModel,
    maxlags: usize,
) -> (Vec<f64>, Vec<f64>, Vec<Range<usize>>) {
    let (a, b) = var_variables(rec.wind_speed_mps, dir, w.representation, w.mean_direction_deg);
    let both: Vec<f64> = a.iter().zip(&b).map(|(x, y)| if y.is_finite() { *x } else { f64::NAN }).collect();
    let runs = ranges.iter().flat_map(|r| finite_runs(&both, r.clone(), maxlags + 2)).collect();
    (a, b, runs)
}

/// Every asymptotic SE of a weather sOC fitted by [`crate::models::weather::fit_weather_soc`] from `rec`
/// (paths under `soc.`, the sOC file's field).
pub fn weather_standard_errors(rec: &WeatherRecord<'_>, soc: &WeatherSoc) -> Vec<StandardError> {
    let mut v = Vec::new();
    let mut out = Out(&mut v);
    let cfg = &soc.config;
    let seasons: Vec<Season> = rec.t_s.iter().map(|&t| Season::from_unix_s(t, rec.utc_offset_s)).collect();
    let runs = season_runs(&seasons);
    let ranges = |s: Season| runs.iter().filter(|(rs, _)| *rs == s).map(|(_, r)| r.clone()).collect::<Vec<_>>();
    let t_h: Vec<f64> = rec.t_s.iter().map(|&t| (t + rec.utc_offset_s) as f64 / 3600.0).collect();
    for (name, fit, x) in [("temperature", &soc.temperature, rec.temp_c), ("humidity", &soc.humidity, rec.rh_pct)] {
        let Some(m) = fit.params() else { continue };
        let resid = m.deterministic.residuals(&t_h, x);
        let all: Vec<&[f64]> = finite_runs(&resid, 0..resid.len(), cfg.min_run_len).into_iter().map(|r| &resid[r]).collect();
        if let Ok(pooled) = fit_ols_segments(&all) {
            push_sinusoids(&mut out, &format!("soc.{name}.params.deterministic"), &t_h, x, &m.deterministic, &pooled, 1.0);
        }
        for s in Season::ALL {
            if let Some(a) = m.residual.get(s).params() {
                let segs: Vec<&[f64]> = ranges(s).into_iter().flat_map(|r| finite_runs(&resid, r, cfg.min_run_len)).map(|r| &resid[r]).collect();
                push_ar1(&mut out, &format!("soc.{name}.params.residual.{}.params", key(s)), &segs, a);
            }
        }
    }
    if let Some(sel) = soc.pressure.params()
        && let Some(se) = arima_se(rec.pressure_hpa, &sel.best)
    {
        let b = &sel.best;
        let path = "soc.pressure.params.best";
        let mut i = 0;
        let m = SeMethod::ObservedInformation;
        if let Some(mu) = b.mean {
            out.push(format!("{path}.mean"), mu, se[0], m);
            i = 1;
        }
        for (j, &x) in b.ar.iter().enumerate() {
            out.push(format!("{path}.ar.{j}"), x, se[i + j], m);
        }
        for (j, &x) in b.ma.iter().enumerate() {
            out.push(format!("{path}.ma.{j}"), x, se[i + b.p + j], m);
        }
        out.push(format!("{path}.sigma2_e"), b.sigma2_e, se[i + b.p + b.q], m);
    }
    for s in Season::ALL {
        let path = format!("soc.precipitation.{}.params", key(s));
        if let Some(p) = soc.precipitation.get(s).params() {
            let [a, b] = markov_se(&p.occurrence);
            out.push(format!("{path}.occurrence.p_h11"), p.occurrence.p_h11, a, SeMethod::Binomial);
            out.push(format!("{path}.occurrence.p_h22"), p.occurrence.p_h22, b, SeMethod::Binomial);
            if let Fit::Fitted { params: g, .. } = &p.amount {
                let wet: Vec<f64> = ranges(s)
                    .into_iter()
                    .flat_map(|r| rec.precip_mm[r].iter().copied())
                    .filter(|&v| is_wet(v, cfg.wet_threshold_mm) == Some(true))
                    .collect();
                if let Some((sa, sb)) = gamma_se(g, &wet) {
                    out.push(format!("{path}.amount.params.shape"), g.shape, sa, SeMethod::ObservedInformation);
                    out.push(format!("{path}.amount.params.rate"), g.rate, sb, SeMethod::ObservedInformation);
                }
            }
        }
        if let (Some(w), Some(dir)) = (soc.wind.get(s).params(), rec.wind_dir_deg) {
            let (a, b, wr) = wind_segments(rec, dir, &ranges(s), w, cfg.var_maxlags);
            let segs: Vec<Vec<&[f64]>> = wr.iter().map(|r| vec![&a[r.clone()], &b[r.clone()]]).collect();
            push_var(&mut out, &format!("soc.wind.{}.params.var", key(s)), &segs, &w.var);
        }
    }
    v
}

/// The season's key in the sOC JSON (`djf`, ...).
pub fn key(s: Season) -> &'static str {
    match s {
        Season::Djf => "djf",
        Season::Mam => "mam",
        Season::Jja => "jja",
        Season::Son => "son",
    }
}

/// SEs of the Greenshields diagram fitted on (density, speed) (eq. 2.39): v_f (OLS), k_j = -a / b and the
/// capacity values (delta method), the residual s.d. (Gaussian s / sqrt(2 (n - 2))). Residuals over time
/// are autocorrelated too, so these are lower bounds when the record is a time series.
pub fn greenshields_se(density: &[f64], speed: &[f64], g: &Greenshields) -> Option<[f64; 5]> {
    let pts: Vec<(f64, f64)> = density.iter().zip(speed).filter(|(k, v)| k.is_finite() && v.is_finite()).map(|(&k, &v)| (k, v)).collect();
    let nf = pts.len() as f64;
    if nf < 3.0 {
        return None;
    }
    let mk = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let skk: f64 = pts.iter().map(|p| (p.0 - mk).powi(2)).sum();
    let s2 = g.speed_residual_sd_kmph.powi(2);
    let a = g.free_flow_speed_kmph;
    let b = -a / g.jam_density_veh_per_km;
    let (vaa, vbb, vab) = (s2 * (1.0 / nf + mk * mk / skk), s2 / skk, -s2 * mk / skk);
    let quad = |ga: f64, gb: f64| (ga * ga * vaa + gb * gb * vbb + 2.0 * ga * gb * vab).max(0.0).sqrt();
    let kj = quad(-1.0 / b, a / (b * b));
    let cap = quad(-a / (2.0 * b), a * a / (4.0 * b * b));
    Some([vaa.sqrt(), kj, kj / 2.0, cap, g.speed_residual_sd_kmph / (2.0 * (nf - 2.0)).sqrt()])
}

/// Every asymptotic SE of one road type's traffic fitted from (t_h, season, density, speed) (paths under
/// `soc.road_types.<road type>.`). Kept in one function so that other diagrams can add theirs beside it.
pub fn traffic_standard_errors(rt: &RoadTypeTraffic, t_h: &[f64], season: &[Season], density: &[f64], speed: &[f64]) -> Vec<StandardError> {
    let mut v = Vec::new();
    let mut out = Out(&mut v);
    let root = format!("soc.road_types.{}", rt.road_type);
    if let Some(g) = rt.fundamental.params()
        && let Some(se) = greenshields_se(density, speed, g)
    {
        let p = format!("{root}.fundamental.params");
        out.push(format!("{p}.free_flow_speed_kmph"), g.free_flow_speed_kmph, se[0], SeMethod::Ols);
        out.push(format!("{p}.jam_density_veh_per_km"), g.jam_density_veh_per_km, se[1], SeMethod::DeltaMethod);
        out.push(format!("{p}.capacity_density_veh_per_km"), g.capacity_density_veh_per_km, se[2], SeMethod::DeltaMethod);
        out.push(format!("{p}.capacity_veh_per_h"), g.capacity_veh_per_h, se[3], SeMethod::DeltaMethod);
        out.push(format!("{p}.speed_residual_sd_kmph"), g.speed_residual_sd_kmph, se[4], SeMethod::Ols);
    }
    for s in Season::ALL {
        let Some(m) = rt.density.get(s).params() else { continue };
        if season.len() != density.len() || t_h.len() != density.len() {
            break;
        }
        push_density(&mut out, &format!("{root}.density.{}.params", key(s)), t_h, season, density, s, m);
    }
    v
}

fn push_density(out: &mut Out<'_>, path: &str, t_h: &[f64], season: &[Season], density: &[f64], s: Season, m: &DensityModel) {
    let x: Vec<f64> = density.iter().zip(season).map(|(&d, &ss)| if ss == s { d } else { f64::NAN }).collect();
    push_sinusoids(out, &format!("{path}.deterministic"), t_h, &x, &m.deterministic, &m.residual, m.step_h);
    let resid = m.deterministic.residuals(t_h, &x);
    let segs = density_segments(t_h, &resid, m.step_h);
    push_ar1(out, &format!("{path}.residual"), &segs, &m.residual);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invert_small_matrices() {
        let a = vec![vec![4.0, 1.0, 0.5], vec![1.0, 3.0, 0.2], vec![0.5, 0.2, 2.0]];
        let inv = invert(&a).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let v: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                assert!((v - f64::from(u8::from(i == j))).abs() < 1e-13, "{i} {j} {v}");
            }
        }
        assert!(invert(&[vec![1.0, 2.0], vec![2.0, 4.0]]).is_none());
    }

    /// The binomial SE of a Markov row: p = 0.9 from 1000 transitions gives sqrt(0.09 / 1000).
    #[test]
    fn markov_binomial() {
        let c = DryWetChain::from_counts(900, 100, 30, 70, 0.1).unwrap();
        let [a, b] = markov_se(&c);
        assert!((a - (0.09f64 / 1000.0).sqrt()).abs() < 1e-15);
        assert!((b - (0.21f64 / 100.0).sqrt()).abs() < 1e-15);
    }
}
