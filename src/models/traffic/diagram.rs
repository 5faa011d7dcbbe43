//! Fundamental diagrams of the traffic stream (thesis Sect. 2.3.4: "other choices are also
//! possible" than Greenshields' eq. 2.39), each fitted by least squares of speed on density over the
//! same samples, and the rule that picks one.
//!
//! | diagram | speed v(k), km/h | parameters |
//! |---|---|---|
//! | Greenshields (eq. 2.39, the default) | `v_f (1 - k / k_j)`, 0 beyond k_j | v_f, k_j |
//! | Greenberg, capped | `min(v_max, v_c ln(k_j / k))`, 0 beyond k_j | v_c, k_j, v_max |
//! | Underwood | `v_f exp(-k / k_c)` | v_f, k_c |
//! | triangular (Daganzo/Newell) | `q = min(v_f k, w (k_j - k))`, i.e. `v = min(v_f, w (k_j / k - 1))` | v_f, w, k_j |
//!
//! Greenberg's logarithm grows without bound as k -> 0, so the diagram is capped at a free speed
//! v_max: below the breakpoint density k_b = k_j exp(-v_max / v_c) the stream runs at v_max. The cap
//! is a fitted parameter (the speed of the free-flow branch), so Greenberg has three parameters; a
//! density of 0 is on the capped branch.
//!
//! Least squares (speed residuals, km/h). Greenshields is linear (OLS). Underwood is linear in v_f
//! at a fixed k_c: v_f is profiled out and the one-dimensional residual sum of squares minimised over
//! ln k_c (a grid around the log-linear estimate, then golden section). Capped Greenberg and the
//! triangular diagram are linear in their two speeds at a fixed breakpoint k_b (free branch for
//! k <= k_b, congested beyond): for Greenberg `v = v_max + v_c ln(k_b / k)`, for the triangular
//! `v = v_f k_b / k + w (k_b / k - 1)` on k > k_b; both speeds are profiled out and the residual sum
//! of squares minimised over k_b (a grid of density quantiles, then golden section between the
//! neighbours of the best grid point).
//!
//! Choice (`auto`): the lowest AIC on the same residuals, `AIC = n ln(RSS / n) + 2 (p + 1)` with p
//! the diagram's parameters and one more for the residual variance (Gaussian residuals, constants
//! dropped; every candidate is fitted on the same n samples, so the AICs compare).
//!
//! Units: density veh/km/lane, speed km/h.

use crate::models::EstimateError;
use crate::models::fit::{Fit, UsedUnit};

/// Greenshields speed (eq. 2.39), km/h: `v_f (1 - k / k_j)`, clipped at 0.
pub fn greenshields_speed_kmph(free_flow_speed_kmph: f64, jam_density_veh_per_km: f64, density_veh_per_km: f64) -> f64 {
    (free_flow_speed_kmph * (1.0 - density_veh_per_km / jam_density_veh_per_km)).max(0.0)
}

/// Capped Greenberg speed, km/h: `min(v_max, v_c ln(k_j / k))`, v_max at k <= 0, 0 beyond k_j.
pub fn greenberg_speed_kmph(capacity_speed_kmph: f64, jam_density_veh_per_km: f64, max_speed_kmph: f64, density_veh_per_km: f64) -> f64 {
    if density_veh_per_km <= 0.0 {
        return max_speed_kmph;
    }
    (capacity_speed_kmph * (jam_density_veh_per_km / density_veh_per_km).ln()).min(max_speed_kmph).max(0.0)
}

/// Underwood speed, km/h: `v_f exp(-k / k_c)`.
pub fn underwood_speed_kmph(free_flow_speed_kmph: f64, critical_density_veh_per_km: f64, density_veh_per_km: f64) -> f64 {
    free_flow_speed_kmph * (-density_veh_per_km.max(0.0) / critical_density_veh_per_km).exp()
}

/// Triangular (Daganzo/Newell) speed, km/h: `min(v_f, w (k_j / k - 1))`, v_f at k <= 0, 0 beyond k_j.
pub fn triangular_speed_kmph(free_flow_speed_kmph: f64, wave_speed_kmph: f64, jam_density_veh_per_km: f64, density_veh_per_km: f64) -> f64 {
    if density_veh_per_km <= 0.0 {
        return free_flow_speed_kmph;
    }
    (wave_speed_kmph * (jam_density_veh_per_km / density_veh_per_km - 1.0)).min(free_flow_speed_kmph).max(0.0)
}

/// Which diagram.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiagramKind {
    /// v = v_f (1 - k / k_j) (eq. 2.39).
    #[default]
    Greenshields,
    /// v = min(v_max, v_c ln(k_j / k)).
    Greenberg,
    /// v = v_f exp(-k / k_c).
    Underwood,
    /// q = min(v_f k, w (k_j - k)).
    Triangular,
}

impl DiagramKind {
    /// Every kind, in report order.
    pub const ALL: [DiagramKind; 4] = [DiagramKind::Greenshields, DiagramKind::Greenberg, DiagramKind::Underwood, DiagramKind::Triangular];

    /// The name used in TOML, JSON and the dOC metadata.
    pub fn name(self) -> &'static str {
        match self {
            DiagramKind::Greenshields => "greenshields",
            DiagramKind::Greenberg => "greenberg",
            DiagramKind::Underwood => "underwood",
            DiagramKind::Triangular => "triangular",
        }
    }

    /// The kind of `name`.
    pub fn from_name(name: &str) -> Option<DiagramKind> {
        DiagramKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Names of the parameters, in [`Diagram::params`] order, with units.
    pub fn param_names(self) -> &'static [&'static str] {
        match self {
            DiagramKind::Greenshields => &["free_flow_speed_kmph", "jam_density_veh_per_km"],
            DiagramKind::Greenberg => &["capacity_speed_kmph", "jam_density_veh_per_km", "max_speed_kmph"],
            DiagramKind::Underwood => &["free_flow_speed_kmph", "critical_density_veh_per_km"],
            DiagramKind::Triangular => &["free_flow_speed_kmph", "wave_speed_kmph", "jam_density_veh_per_km"],
        }
    }
}

/// The rule of `[estimate.traffic] diagram`: one diagram, or `auto` (lowest AIC).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiagramRule {
    /// Greenshields (eq. 2.39), the default.
    #[default]
    Greenshields,
    /// Capped Greenberg.
    Greenberg,
    /// Underwood.
    Underwood,
    /// Triangular.
    Triangular,
    /// The lowest AIC among the fitted candidates.
    Auto,
}

/// A fundamental diagram with its parameters (speed km/h, density veh/km/lane).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Diagram {
    /// Eq. 2.39.
    Greenshields {
        /// v_f, km/h.
        free_flow_speed_kmph: f64,
        /// k_j (the thesis' rho_c), veh/km/lane.
        jam_density_veh_per_km: f64,
    },
    /// Capped Greenberg.
    Greenberg {
        /// v_c, the speed at capacity (k = k_j / e), km/h.
        capacity_speed_kmph: f64,
        /// k_j, veh/km/lane.
        jam_density_veh_per_km: f64,
        /// v_max, the cap (free-flow branch), km/h.
        max_speed_kmph: f64,
    },
    /// Underwood.
    Underwood {
        /// v_f, km/h.
        free_flow_speed_kmph: f64,
        /// k_c, the density at capacity, veh/km/lane.
        critical_density_veh_per_km: f64,
    },
    /// Triangular (Daganzo/Newell).
    Triangular {
        /// v_f, km/h.
        free_flow_speed_kmph: f64,
        /// w, the backward wave speed, km/h.
        wave_speed_kmph: f64,
        /// k_j, veh/km/lane.
        jam_density_veh_per_km: f64,
    },
}

impl Diagram {
    /// The kind.
    pub fn kind(&self) -> DiagramKind {
        match self {
            Diagram::Greenshields { .. } => DiagramKind::Greenshields,
            Diagram::Greenberg { .. } => DiagramKind::Greenberg,
            Diagram::Underwood { .. } => DiagramKind::Underwood,
            Diagram::Triangular { .. } => DiagramKind::Triangular,
        }
    }

    /// Equilibrium speed at density `density_veh_per_km`, km/h (one function per diagram above).
    pub fn speed_kmph(&self, density_veh_per_km: f64) -> f64 {
        match *self {
            Diagram::Greenshields { free_flow_speed_kmph, jam_density_veh_per_km } => {
                greenshields_speed_kmph(free_flow_speed_kmph, jam_density_veh_per_km, density_veh_per_km)
            }
            Diagram::Greenberg { capacity_speed_kmph, jam_density_veh_per_km, max_speed_kmph } => {
                greenberg_speed_kmph(capacity_speed_kmph, jam_density_veh_per_km, max_speed_kmph, density_veh_per_km)
            }
            Diagram::Underwood { free_flow_speed_kmph, critical_density_veh_per_km } => {
                underwood_speed_kmph(free_flow_speed_kmph, critical_density_veh_per_km, density_veh_per_km)
            }
            Diagram::Triangular { free_flow_speed_kmph, wave_speed_kmph, jam_density_veh_per_km } => {
                triangular_speed_kmph(free_flow_speed_kmph, wave_speed_kmph, jam_density_veh_per_km, density_veh_per_km)
            }
        }
    }

    /// The parameters in [`DiagramKind::param_names`] order.
    pub fn params(&self) -> Vec<f64> {
        match *self {
            Diagram::Greenshields { free_flow_speed_kmph, jam_density_veh_per_km } => vec![free_flow_speed_kmph, jam_density_veh_per_km],
            Diagram::Greenberg { capacity_speed_kmph, jam_density_veh_per_km, max_speed_kmph } => {
                vec![capacity_speed_kmph, jam_density_veh_per_km, max_speed_kmph]
            }
            Diagram::Underwood { free_flow_speed_kmph, critical_density_veh_per_km } => vec![free_flow_speed_kmph, critical_density_veh_per_km],
            Diagram::Triangular { free_flow_speed_kmph, wave_speed_kmph, jam_density_veh_per_km } => {
                vec![free_flow_speed_kmph, wave_speed_kmph, jam_density_veh_per_km]
            }
        }
    }

    /// A diagram of `kind` from its parameters in [`DiagramKind::param_names`] order; every parameter
    /// must be finite and > 0 (the error names the first that is not).
    pub fn from_params(kind: DiagramKind, p: &[f64]) -> Result<Diagram, String> {
        let names = kind.param_names();
        if p.len() != names.len() {
            return Err(format!("{}: {} parameters given, {} needed ({})", kind.name(), p.len(), names.len(), names.join(", ")));
        }
        if let Some((n, v)) = names.iter().zip(p).find(|(_, v)| !(v.is_finite() && **v > 0.0)) {
            return Err(format!("{}: {n} = {v} must be finite and > 0", kind.name()));
        }
        Ok(match kind {
            DiagramKind::Greenshields => Diagram::Greenshields { free_flow_speed_kmph: p[0], jam_density_veh_per_km: p[1] },
            DiagramKind::Greenberg => Diagram::Greenberg { capacity_speed_kmph: p[0], jam_density_veh_per_km: p[1], max_speed_kmph: p[2] },
            DiagramKind::Underwood => Diagram::Underwood { free_flow_speed_kmph: p[0], critical_density_veh_per_km: p[1] },
            DiagramKind::Triangular => Diagram::Triangular { free_flow_speed_kmph: p[0], wave_speed_kmph: p[1], jam_density_veh_per_km: p[2] },
        })
    }

    /// (name, value) pairs of the parameters, as the dOC metadata carries them.
    pub fn named_params(&self) -> Vec<(&'static str, f64)> {
        self.kind().param_names().iter().copied().zip(self.params()).collect()
    }

    /// One line for reports: `underwood v_f 120.1 km/h, k_c 30.2 veh/km`.
    pub fn describe(&self) -> String {
        let p = self.params();
        match self.kind() {
            DiagramKind::Greenshields => format!("Greenshields v_f {:.2} km/h, jam density {:.2} veh/km", p[0], p[1]),
            DiagramKind::Greenberg => format!("Greenberg v_c {:.2} km/h, jam density {:.2} veh/km, capped at {:.2} km/h", p[0], p[1], p[2]),
            DiagramKind::Underwood => format!("Underwood v_f {:.2} km/h, critical density {:.2} veh/km", p[0], p[1]),
            DiagramKind::Triangular => format!("triangular v_f {:.2} km/h, wave speed {:.2} km/h, jam density {:.2} veh/km", p[0], p[1], p[2]),
        }
    }
}

/// One least-squares fit of a diagram.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramFit {
    /// The diagram and its parameters.
    pub diagram: Diagram,
    /// Residual sum of squares of speed, km^2/h^2.
    pub rss_kmph2: f64,
    /// AIC = n ln(RSS / n) + 2 (p + 1).
    pub aic: f64,
    /// Residual standard deviation sqrt(RSS / (n - p)), km/h.
    pub speed_residual_sd_kmph: f64,
    /// Parameters p.
    pub n_params: usize,
    /// Samples used.
    pub n: usize,
}

/// One candidate of [`DiagramChoice`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramCandidate {
    /// Which diagram.
    pub kind: DiagramKind,
    /// Its fit (or why not).
    pub fit: Fit<DiagramFit>,
}

/// Every diagram fitted on the same samples, and the one the dOC uses.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramChoice {
    /// The configured rule.
    pub rule: DiagramRule,
    /// The criterion `auto` uses (`aic`: n ln(RSS / n) + 2 (p + 1)).
    pub criterion: String,
    /// The chosen diagram (None: the configured one could not be fitted, see its candidate).
    pub chosen: Option<DiagramKind>,
    /// Every candidate, in [`DiagramKind::ALL`] order.
    pub candidates: Vec<DiagramCandidate>,
}

impl DiagramChoice {
    /// The chosen diagram's fit.
    pub fn chosen_fit(&self) -> Option<&DiagramFit> {
        let k = self.chosen?;
        self.candidates.iter().find(|c| c.kind == k).and_then(|c| c.fit.params())
    }
}

fn finite_pairs(model: &'static str, k: &[f64], v: &[f64]) -> Result<Vec<(f64, f64)>, EstimateError> {
    if k.len() != v.len() {
        return Err(EstimateError::InvalidInput { model, what: "speed_kmph", detail: "length differs from density".into() });
    }
    Ok(k.iter().zip(v).filter(|(k, v)| k.is_finite() && v.is_finite()).map(|(&k, &v)| (k, v)).collect())
}

fn finish(diagram: Diagram, pts: &[(f64, f64)]) -> DiagramFit {
    let rss: f64 = pts.iter().map(|&(k, v)| (v - diagram.speed_kmph(k)).powi(2)).sum();
    let n = pts.len();
    let p = diagram.kind().param_names().len();
    let nf = n as f64;
    DiagramFit {
        diagram,
        rss_kmph2: rss,
        aic: nf * (rss / nf).ln() + 2.0 * (p as f64 + 1.0),
        speed_residual_sd_kmph: (rss / (nf - p as f64)).sqrt(),
        n_params: p,
        n,
    }
}

/// Golden-section minimum of `f` on [a, b] (to a relative bracket of 1e-13).
fn golden(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-13 * (a.abs() + b.abs()).max(1e-300) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    if fc < fd { c } else { d }
}

/// Minimum of `f` over a grid, refined by golden section between the best point's neighbours.
fn grid_then_golden(f: &dyn Fn(f64) -> f64, grid: &[f64]) -> f64 {
    let vals: Vec<f64> = grid.iter().map(|&x| f(x)).collect();
    let best = (0..grid.len()).min_by(|&i, &j| vals[i].total_cmp(&vals[j])).unwrap_or(0);
    let (a, b) = (grid[best.saturating_sub(1)], grid[(best + 1).min(grid.len() - 1)]);
    let x = golden(f, a, b);
    if f(x) <= vals[best] { x } else { grid[best] }
}

/// Two-regressor least squares without intercept: (beta1, beta2, rss) of v on (x1, x2).
fn ls2(rows: impl Iterator<Item = (f64, f64, f64)>) -> (f64, f64, f64) {
    let (mut s11, mut s12, mut s22, mut s1v, mut s2v, mut svv) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (x1, x2, v) in rows {
        s11 += x1 * x1;
        s12 += x1 * x2;
        s22 += x2 * x2;
        s1v += x1 * v;
        s2v += x2 * v;
        svv += v * v;
    }
    let det = s11 * s22 - s12 * s12;
    if !(det.abs() > 1e-12 * (s11 * s22).abs()) {
        return (f64::NAN, f64::NAN, f64::INFINITY);
    }
    let b1 = (s22 * s1v - s12 * s2v) / det;
    let b2 = (s11 * s2v - s12 * s1v) / det;
    (b1, b2, (svv - b1 * s1v - b2 * s2v).max(0.0))
}

/// Greenshields (eq. 2.39) as a [`DiagramFit`]: OLS of speed on density (the thesis' fit); its RSS
/// and AIC are those of the diagram as used, clipped at 0 beyond k_j (as for every diagram).
pub fn fit_greenshields_diagram(density_veh_per_km: &[f64], speed_kmph: &[f64]) -> Result<DiagramFit, EstimateError> {
    let g = super::fit_greenshields(density_veh_per_km, speed_kmph)?;
    let pts = finite_pairs("greenshields", density_veh_per_km, speed_kmph)?;
    Ok(finish(Diagram::Greenshields { free_flow_speed_kmph: g.free_flow_speed_kmph, jam_density_veh_per_km: g.jam_density_veh_per_km }, &pts))
}

/// Underwood by least squares of speed (v_f profiled out, ln k_c searched).
pub fn fit_underwood(density_veh_per_km: &[f64], speed_kmph: &[f64]) -> Result<DiagramFit, EstimateError> {
    const MODEL: &str = "underwood";
    let pts = finite_pairs(MODEL, density_veh_per_km, speed_kmph)?;
    if pts.len() < 3 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 3, got: pts.len() });
    }
    // Start: OLS of ln v on k over v > 0 (slope -1 / k_c).
    let lp: Vec<(f64, f64)> = pts.iter().filter(|p| p.1 > 0.0).map(|&(k, v)| (k, v.ln())).collect();
    let n = lp.len() as f64;
    let (mk, ml) = (lp.iter().map(|p| p.0).sum::<f64>() / n, lp.iter().map(|p| p.1).sum::<f64>() / n);
    let skk: f64 = lp.iter().map(|p| (p.0 - mk).powi(2)).sum();
    let skl: f64 = lp.iter().map(|p| (p.0 - mk) * (p.1 - ml)).sum();
    let slope = skl / skk;
    if !(slope < 0.0) {
        return Err(EstimateError::Singular { model: MODEL, detail: format!("speed does not fall with density (log-linear slope {slope})") });
    }
    let kc0 = -1.0 / slope;
    // Profile: at fixed k_c, v_f = sum(v e) / sum(e^2), RSS = sum(v^2) - sum(v e)^2 / sum(e^2).
    let svv: f64 = pts.iter().map(|p| p.1 * p.1).sum();
    let profile = |lkc: f64| -> (f64, f64) {
        let kc = lkc.exp();
        let (mut sve, mut see) = (0.0, 0.0);
        for &(k, v) in &pts {
            let e = (-k.max(0.0) / kc).exp();
            sve += v * e;
            see += e * e;
        }
        (sve / see, svv - sve * sve / see)
    };
    let grid: Vec<f64> = (0..=240).map(|i| kc0.ln() + (i as f64 - 120.0) * (400f64.ln() / 240.0)).collect();
    let lkc = grid_then_golden(&|x| profile(x).1, &grid);
    let (vf, _) = profile(lkc);
    let kc = lkc.exp();
    if !(vf > 0.0 && kc.is_finite()) {
        return Err(EstimateError::Singular { model: MODEL, detail: format!("no positive fit (v_f {vf}, k_c {kc})") });
    }
    Ok(finish(Diagram::Underwood { free_flow_speed_kmph: vf, critical_density_veh_per_km: kc }, &pts))
}

/// The breakpoint diagrams: speed = b1 x1 + b2 x2 with (x1, x2) = `reg(k, k_b)`.
fn fit_breakpoint(
    model: &'static str,
    density_veh_per_km: &[f64],
    speed_kmph: &[f64],
    reg: &dyn Fn(f64, f64) -> (f64, f64),
    make: &dyn Fn(f64, f64, f64) -> Option<Diagram>,
) -> Result<DiagramFit, EstimateError> {
    let pts = finite_pairs(model, density_veh_per_km, speed_kmph)?;
    if pts.len() < 6 {
        return Err(EstimateError::TooFewSamples { model, needed: 6, got: pts.len() });
    }
    let mut ks: Vec<f64> = pts.iter().map(|p| p.0).filter(|k| *k > 0.0).collect();
    ks.sort_by(f64::total_cmp);
    ks.dedup();
    if ks.len() < 6 {
        return Err(EstimateError::Singular { model, detail: format!("{} distinct positive densities (6 needed for two branches)", ks.len()) });
    }
    // Breakpoints from the 3rd smallest to the 3rd largest distinct density: each branch keeps at
    // least two distinct densities.
    let (lo, hi) = (2, ks.len() - 3);
    let m = 400.min(hi - lo);
    let grid: Vec<f64> = (0..=m).map(|i| ks[lo + (i * (hi - lo)) / m]).collect();
    let rss = |kb: f64| {
        ls2(pts.iter().map(|&(k, v)| {
            let (a, b) = reg(k, kb);
            (a, b, v)
        }))
        .2
    };
    let kb = grid_then_golden(&rss, &grid);
    let (b1, b2, _) = ls2(pts.iter().map(|&(k, v)| {
        let (a, b) = reg(k, kb);
        (a, b, v)
    }));
    let above = pts.iter().filter(|p| p.0 > kb).count();
    match make(b1, b2, kb) {
        Some(d) if above >= 2 => Ok(finish(d, &pts)),
        _ => Err(EstimateError::InvalidInput {
            model,
            what: "speed_kmph",
            detail: format!(
                "the least-squares {model} diagram is not physical (breakpoint {kb:.3} veh/km, {above} samples above it; free-branch speed {b1:.3} km/h, congested-branch speed {b2:.3} km/h, which must be > 0): no {model} diagram with positive parameters fits these speeds"
            ),
        }),
    }
}

/// Capped Greenberg by least squares of speed (breakpoint searched, both speeds profiled out).
pub fn fit_greenberg(density_veh_per_km: &[f64], speed_kmph: &[f64]) -> Result<DiagramFit, EstimateError> {
    // k <= k_b: v = v_max; k > k_b: v = v_max + v_c ln(k_b / k).
    let reg = |k: f64, kb: f64| if k <= kb { (1.0, 0.0) } else { (1.0, (kb / k).ln()) };
    let make = |vmax: f64, vc: f64, kb: f64| {
        let kj = kb * (vmax / vc).exp();
        Diagram::from_params(DiagramKind::Greenberg, &[vc, kj, vmax]).ok()
    };
    fit_breakpoint("greenberg", density_veh_per_km, speed_kmph, &reg, &make)
}

/// Triangular (Daganzo/Newell) by least squares of speed (breakpoint searched, v_f and w profiled out).
pub fn fit_triangular(density_veh_per_km: &[f64], speed_kmph: &[f64]) -> Result<DiagramFit, EstimateError> {
    // k <= k_b: v = v_f; k > k_b: v = v_f k_b / k + w (k_b / k - 1); k_j = k_b (v_f + w) / w.
    let reg = |k: f64, kb: f64| if k <= kb { (1.0, 0.0) } else { (kb / k, kb / k - 1.0) };
    let make = |vf: f64, w: f64, kb: f64| Diagram::from_params(DiagramKind::Triangular, &[vf, w, kb * (vf + w) / w]).ok();
    fit_breakpoint("triangular", density_veh_per_km, speed_kmph, &reg, &make)
}

/// Fits `kind` on the same samples.
pub fn fit_diagram(kind: DiagramKind, density_veh_per_km: &[f64], speed_kmph: &[f64]) -> Result<DiagramFit, EstimateError> {
    match kind {
        DiagramKind::Greenshields => fit_greenshields_diagram(density_veh_per_km, speed_kmph),
        DiagramKind::Greenberg => fit_greenberg(density_veh_per_km, speed_kmph),
        DiagramKind::Underwood => fit_underwood(density_veh_per_km, speed_kmph),
        DiagramKind::Triangular => fit_triangular(density_veh_per_km, speed_kmph),
    }
}

/// Fits every diagram on the same samples and chooses by `rule` (a named diagram, or the lowest AIC).
pub fn choose_diagram(rule: DiagramRule, density_veh_per_km: &[f64], speed_kmph: &[f64]) -> DiagramChoice {
    let candidates: Vec<DiagramCandidate> = DiagramKind::ALL
        .into_iter()
        .map(|kind| DiagramCandidate { kind, fit: Fit::from_result(fit_diagram(kind, density_veh_per_km, speed_kmph), UsedUnit::Samples, |f| f.n) })
        .collect();
    let chosen = match rule {
        DiagramRule::Auto => candidates
            .iter()
            .filter_map(|c| c.fit.params().map(|f| (c.kind, f.aic)))
            .filter(|(_, a)| a.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k),
        r => {
            let k = match r {
                DiagramRule::Greenberg => DiagramKind::Greenberg,
                DiagramRule::Underwood => DiagramKind::Underwood,
                DiagramRule::Triangular => DiagramKind::Triangular,
                _ => DiagramKind::Greenshields,
            };
            candidates.iter().find(|c| c.kind == k && c.fit.is_fitted()).map(|c| c.kind)
        }
    };
    DiagramChoice { rule, criterion: "aic".into(), chosen, candidates }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, Normal, Uniform};

    /// Standard errors of the least-squares parameters at the truth: sigma^2 (J'J)^-1 with J the
    /// numerical Jacobian of v(k; theta) (central differences, step 1e-6 relative).
    fn standard_errors(d: &Diagram, k: &[f64], sigma: f64) -> Vec<f64> {
        let p = d.params();
        let m = p.len();
        let cols: Vec<Vec<f64>> = (0..m)
            .map(|j| {
                let h = 1e-6 * p[j].abs();
                let (mut a, mut b) = (p.clone(), p.clone());
                a[j] += h;
                b[j] -= h;
                let (da, db) = (Diagram::from_params(d.kind(), &a).unwrap(), Diagram::from_params(d.kind(), &b).unwrap());
                k.iter().map(|&x| (da.speed_kmph(x) - db.speed_kmph(x)) / (2.0 * h)).collect()
            })
            .collect();
        let jtj: Vec<Vec<f64>> = (0..m).map(|a| (0..m).map(|b| cols[a].iter().zip(&cols[b]).map(|(x, y)| x * y).sum()).collect()).collect();
        let inv = invert(jtj);
        (0..m).map(|j| sigma * inv[j][j].sqrt()).collect()
    }

    /// Gauss-Jordan inverse with partial pivoting (small symmetric positive-definite matrices).
    fn invert(mut a: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        let m = a.len();
        let mut inv: Vec<Vec<f64>> = (0..m).map(|i| (0..m).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
        for c in 0..m {
            let p = (c..m).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs())).unwrap();
            a.swap(c, p);
            inv.swap(c, p);
            let d = a[c][c];
            for j in 0..m {
                a[c][j] /= d;
                inv[c][j] /= d;
            }
            for r in 0..m {
                if r != c {
                    let f = a[r][c];
                    for j in 0..m {
                        a[r][j] -= f * a[c][j];
                        inv[r][j] -= f * inv[c][j];
                    }
                }
            }
        }
        inv
    }

    /// Known truth for every diagram: 4,000 densities uniform on [0.5, 0.95 k_j] (both branches of the
    /// kinked diagrams well covered), speeds = v(k) + N(0, 3 km/h). Each fitted parameter within 5
    /// standard errors of the truth (SE from the Jacobian at the truth: the asymptotic SE of nonlinear
    /// least squares; 5 SE: a false alarm less than once in a million per parameter, and the seeds are
    /// fixed), and `auto` (lowest AIC) picks the diagram that generated the data.
    #[test]
    fn every_diagram_recovers_known_truth_and_auto_picks_it() {
        let truths = [
            Diagram::Greenshields { free_flow_speed_kmph: 110.0, jam_density_veh_per_km: 90.0 },
            Diagram::Greenberg { capacity_speed_kmph: 35.0, jam_density_veh_per_km: 110.0, max_speed_kmph: 100.0 },
            Diagram::Underwood { free_flow_speed_kmph: 115.0, critical_density_veh_per_km: 28.0 },
            Diagram::Triangular { free_flow_speed_kmph: 105.0, wave_speed_kmph: 18.0, jam_density_veh_per_km: 120.0 },
        ];
        let sigma = 3.0;
        for (i, truth) in truths.iter().enumerate() {
            let mut rng = StdRng::seed_from_u64(100 + i as u64);
            let top = match *truth {
                Diagram::Underwood { critical_density_veh_per_km, .. } => 3.0 * critical_density_veh_per_km,
                Diagram::Greenshields { jam_density_veh_per_km, .. }
                | Diagram::Greenberg { jam_density_veh_per_km, .. }
                | Diagram::Triangular { jam_density_veh_per_km, .. } => 0.95 * jam_density_veh_per_km,
            };
            let u = Uniform::new(0.5, top).unwrap();
            let e = Normal::new(0.0, sigma).unwrap();
            let k: Vec<f64> = (0..4000).map(|_| u.sample(&mut rng)).collect();
            let v: Vec<f64> = k.iter().map(|&x| truth.speed_kmph(x) + e.sample(&mut rng)).collect();
            let fit = fit_diagram(truth.kind(), &k, &v).unwrap();
            let se = standard_errors(truth, &k, sigma);
            let names = truth.kind().param_names();
            for (j, ((est, tru), s)) in fit.diagram.params().iter().zip(truth.params()).zip(&se).enumerate() {
                println!("{} {}: fitted {est:.4}, truth {tru}, SE {s:.4}, {:.2} SE", truth.kind().name(), names[j], (est - tru) / s);
                assert!((est - tru).abs() < 5.0 * s, "{} {}: {est} vs {tru} (SE {s})", truth.kind().name(), names[j]);
            }
            let c = choose_diagram(DiagramRule::Auto, &k, &v);
            let aics: Vec<String> = c
                .candidates
                .iter()
                .map(|x| format!("{} {}", x.kind.name(), x.fit.params().map_or("-".into(), |f| format!("{:.1}", f.aic))))
                .collect();
            println!("auto on {} data: {:?}; AIC {}", truth.kind().name(), c.chosen, aics.join(", "));
            assert_eq!(c.chosen, Some(truth.kind()), "{aics:?}");
            // A configured rule keeps its diagram even when another fits better.
            assert_eq!(choose_diagram(DiagramRule::Greenshields, &k, &v).chosen, Some(DiagramKind::Greenshields));
        }
    }

    #[test]
    fn speed_functions_and_params_round_trip() {
        assert_eq!(greenshields_speed_kmph(100.0, 100.0, 150.0), 0.0);
        assert_eq!(greenberg_speed_kmph(30.0, 100.0, 90.0, 0.0), 90.0);
        assert!((greenberg_speed_kmph(30.0, 100.0, 90.0, 100.0 / std::f64::consts::E) - 30.0).abs() < 1e-12);
        assert_eq!(greenberg_speed_kmph(30.0, 100.0, 90.0, 200.0), 0.0);
        assert!((underwood_speed_kmph(100.0, 25.0, 25.0) - 100.0 / std::f64::consts::E).abs() < 1e-12);
        // Triangular: flow min(v_f k, w (k_j - k)); at k_j / 2 with w = v_f the two branches meet.
        assert_eq!(triangular_speed_kmph(100.0, 100.0, 100.0, 50.0), 100.0);
        assert!((triangular_speed_kmph(100.0, 20.0, 120.0, 60.0) - 20.0).abs() < 1e-12);
        for d in [
            Diagram::Greenberg { capacity_speed_kmph: 30.0, jam_density_veh_per_km: 100.0, max_speed_kmph: 90.0 },
            Diagram::Triangular { free_flow_speed_kmph: 100.0, wave_speed_kmph: 20.0, jam_density_veh_per_km: 120.0 },
        ] {
            assert_eq!(Diagram::from_params(d.kind(), &d.params()).unwrap(), d);
            let js = serde_json::to_string(&d).unwrap();
            assert_eq!(serde_json::from_str::<Diagram>(&js).unwrap(), d);
        }
        assert!(Diagram::from_params(DiagramKind::Underwood, &[100.0, f64::NAN]).unwrap_err().contains("critical_density_veh_per_km"));
        assert!(serde_json::from_str::<Diagram>(r#"{"kind":"greenshields","free_flow_speed_kmph":1,"jam_density_veh_per_km":2,"x":3}"#).is_err());
    }

    #[test]
    fn flat_speeds_are_not_fitted() {
        let k: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let v = vec![80.0; 50];
        let c = choose_diagram(DiagramRule::Auto, &k, &v);
        assert!(!c.candidates[0].fit.is_fitted() && !c.candidates[2].fit.is_fitted(), "{c:?}");
    }
}
