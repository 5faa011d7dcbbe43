//! Secondary traffic model, thesis Sect. 2.3.4: density rho_t per road type and season (eq. 2.37:
//! mean + daily sinusoid + AR(1) residual, eq. 2.38) and the Greenshields fundamental diagram
//! (eq. 2.39).
//!
//! Eq. (2.39) reads v_e = v_f (1 - rho / rho_c) and calls rho_c the "critical density"; in that form
//! v_e = 0 at rho = rho_c, so the thesis' rho_c is what traffic-flow texts call the *jam density* k_j.
//! The density at capacity (maximum flow), often called critical density, is k_j / 2 with capacity
//! q_max = v_f k_j / 4. Both are reported.
//!
//! Other fundamental diagrams (Greenberg, Underwood, triangular) and the rule that picks one live in
//! [`diagram`]; Greenshields stays the default and is always reported in `fundamental`.
//!
//! Sect. 2.3.4 fits the density "for each combination of road type, speed sign and season": a record
//! that carries more than one posted speed limit gets one density model per (limit, season) in
//! `per_speed_limit` besides the road type's pooled one ([`fit_road_type`]).
//!
//! Units: density veh/km/lane, speed km/h, flow veh/h/lane, time in hours.

pub mod diagram;

pub use diagram::{
    Diagram, DiagramChoice, DiagramFit, DiagramKind, DiagramRule, choose_diagram, fit_diagram, greenberg_speed_kmph, greenshields_speed_kmph,
    triangular_speed_kmph, underwood_speed_kmph,
};

use crate::models::EstimateError;
use crate::models::ar1::{Ar1, fit_ols_segments};
use crate::models::fit::{Fit, PerSeason, UsedUnit};
use crate::models::season::Season;
use crate::models::sinusoid::{Sinusoids, fit_sinusoids};
use rand_distr::{Distribution, StandardNormal};

/// Density model of one road type and season (eq. 2.37-2.38).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DensityModel {
    /// mu_rho, daily harmonic rho_d, phi_rho_d (no annual term), veh/km/lane.
    pub deterministic: Sinusoids,
    /// AR(1) of the residual, at the sampling step `step_h`.
    pub residual: Ar1,
    /// Sampling step of the record the AR(1) was fitted on, h (phi depends on it).
    pub step_h: f64,
}

/// Greenshields fundamental diagram v = v_f (1 - k / k_j) (eq. 2.39).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Greenshields {
    /// Free-flow speed v_f, km/h.
    pub free_flow_speed_kmph: f64,
    /// Jam density k_j (= rho_c of thesis eq. 2.39), veh/km/lane.
    pub jam_density_veh_per_km: f64,
    /// Density at capacity k_j / 2, veh/km/lane.
    pub capacity_density_veh_per_km: f64,
    /// Capacity q_max = v_f k_j / 4, veh/h/lane.
    pub capacity_veh_per_h: f64,
    /// Residual standard deviation of the speed regression, km/h.
    pub speed_residual_sd_kmph: f64,
    /// Samples used.
    pub n: usize,
}

impl Greenshields {
    /// Equilibrium speed at density k, km/h (clipped at 0 beyond jam density).
    pub fn speed_kmph(&self, density_veh_per_km: f64) -> f64 {
        diagram::greenshields_speed_kmph(self.free_flow_speed_kmph, self.jam_density_veh_per_km, density_veh_per_km)
    }
}

/// Least squares of speed on density (speed = a + b k; v_f = a, k_j = -a / b), over samples where
/// both are finite. Errors: fewer than 3 samples, no density spread, or a non-negative slope (no
/// speed drop with density: `Singular`).
pub fn fit_greenshields(density_veh_per_km: &[f64], speed_kmph: &[f64]) -> Result<Greenshields, EstimateError> {
    const MODEL: &str = "greenshields";
    if density_veh_per_km.len() != speed_kmph.len() {
        return Err(EstimateError::InvalidInput { model: MODEL, what: "speed_kmph", detail: "length differs from density".into() });
    }
    let pts: Vec<(f64, f64)> =
        density_veh_per_km.iter().zip(speed_kmph).filter(|(k, v)| k.is_finite() && v.is_finite()).map(|(&k, &v)| (k, v)).collect();
    let n = pts.len();
    if n < 3 {
        return Err(EstimateError::TooFewSamples { model: MODEL, needed: 3, got: n });
    }
    let nf = n as f64;
    let (mk, mv) = (pts.iter().map(|p| p.0).sum::<f64>() / nf, pts.iter().map(|p| p.1).sum::<f64>() / nf);
    let skk: f64 = pts.iter().map(|p| (p.0 - mk).powi(2)).sum();
    let skv: f64 = pts.iter().map(|p| (p.0 - mk) * (p.1 - mv)).sum();
    if !(skk > 0.0) {
        return Err(EstimateError::Singular { model: MODEL, detail: "density has no spread".into() });
    }
    let b = skv / skk;
    let a = mv - b * mk;
    if !(b < 0.0) || !(a > 0.0) {
        return Err(EstimateError::Singular { model: MODEL, detail: format!("speed does not fall with density (intercept {a}, slope {b})") });
    }
    let kj = -a / b;
    let ssr: f64 = pts.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
    Ok(Greenshields {
        free_flow_speed_kmph: a,
        jam_density_veh_per_km: kj,
        capacity_density_veh_per_km: kj / 2.0,
        capacity_veh_per_h: a * kj / 4.0,
        speed_residual_sd_kmph: (ssr / (nf - 2.0)).sqrt(),
        n,
    })
}

/// The AR(1) segments of a density residual: a NaN or a time jump other than `step_h` (within 1 %)
/// breaks a segment; segments of one sample are dropped.
pub fn density_segments<'a>(t_h: &[f64], resid: &'a [f64], step_h: f64) -> Vec<&'a [f64]> {
    let mut segs = Vec::new();
    let mut start = 0;
    for i in 0..=resid.len() {
        let brk = i == resid.len() || !resid[i].is_finite() || (i > start && ((t_h[i] - t_h[i - 1]) - step_h).abs() > 0.01 * step_h);
        if brk {
            if i > start + 1 {
                segs.push(&resid[start..i]);
            }
            start = if i < resid.len() && resid[i].is_finite() { i } else { i + 1 };
        }
    }
    segs
}

/// Fit the density model on samples at times `t_h` (hours since 1970 local, increasing), NaN =
/// missing. Consecutive samples are those `step_h` apart (within 1 %); any larger time jump (e.g.
/// overnight in a 06:00-21:00 record) or a NaN starts a new AR(1) segment: nothing is interpolated.
pub fn fit_density(t_h: &[f64], density_veh_per_km: &[f64], step_h: f64) -> Result<DensityModel, EstimateError> {
    if !(step_h > 0.0) {
        return Err(EstimateError::InvalidInput { model: "traffic", what: "step_h", detail: format!("{step_h} must be > 0") });
    }
    let det = fit_sinusoids(t_h, density_veh_per_km, false)?;
    let resid = det.residuals(t_h, density_veh_per_km);
    let segs = density_segments(t_h, &resid, step_h);
    let residual = fit_ols_segments(&segs)?;
    Ok(DensityModel { deterministic: det, residual, step_h })
}

/// Density models of one posted speed limit of a road type (Sect. 2.3.4: per road type, speed sign
/// and season).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitDensity {
    /// The posted speed limit, km/h.
    pub speed_limit_kmph: f64,
    /// Samples of the record at this limit.
    pub samples: usize,
    /// Density model per season (not fitted, `absent: ...`, where the record has no such samples).
    pub density: PerSeason<Fit<DensityModel>>,
}

/// Traffic of one road type: the fundamental diagram and the density per season.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoadTypeTraffic {
    /// Road type label (e.g. speed-limit class).
    pub road_type: String,
    /// Greenshields diagram (depends on the road type only; the default diagram, always reported).
    pub fundamental: Fit<Greenshields>,
    /// Every fundamental diagram fitted on the same samples and the one chosen (sOC format 3; None in
    /// a format-2 file: Greenshields is the diagram).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagrams: Option<DiagramChoice>,
    /// Density model per season (every sample of the road type, whatever its speed limit).
    pub density: PerSeason<Fit<DensityModel>>,
    /// The distinct posted speed limits of the record, km/h, ascending (empty: not known).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub speed_limits_kmph: Vec<f64>,
    /// Density per (speed limit, season), when the record has more than one limit.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_speed_limit: Vec<LimitDensity>,
}

impl RoadTypeTraffic {
    /// The diagram the dOC uses: the chosen one, or Greenshields for a format-2 sOC (None: not fitted).
    pub fn chosen_diagram(&self) -> Option<Diagram> {
        match &self.diagrams {
            Some(c) => c.chosen_fit().map(|f| f.diagram),
            None => self
                .fundamental
                .params()
                .map(|g| Diagram::Greenshields { free_flow_speed_kmph: g.free_flow_speed_kmph, jam_density_veh_per_km: g.jam_density_veh_per_km }),
        }
    }

    /// Why [`Self::chosen_diagram`] is None.
    pub fn diagram_absent_reason(&self) -> String {
        match &self.diagrams {
            Some(c) => {
                let want = match c.rule {
                    DiagramRule::Auto => return "auto: no candidate diagram could be fitted".into(),
                    DiagramRule::Greenshields => DiagramKind::Greenshields,
                    DiagramRule::Greenberg => DiagramKind::Greenberg,
                    DiagramRule::Underwood => DiagramKind::Underwood,
                    DiagramRule::Triangular => DiagramKind::Triangular,
                };
                match c.candidates.iter().find(|x| x.kind == want).map(|x| &x.fit) {
                    Some(Fit::NotFitted { reason }) => format!("{}: {reason}", want.name()),
                    _ => format!("{}: not fitted", want.name()),
                }
            }
            None => match &self.fundamental {
                Fit::NotFitted { reason } => reason.clone(),
                Fit::Fitted { .. } => String::new(),
            },
        }
    }
}

/// Rounds a posted limit to 0.1 km/h (mph limits converted to km/h compare equal).
pub fn limit_key_kmph(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// The traffic sOC T_s (eq. 2.14): one entry per road type.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrafficSoc {
    /// Per road type.
    pub road_types: Vec<RoadTypeTraffic>,
}

const SEASON_NAMES: [&str; 4] = ["DJF", "MAM", "JJA", "SON"];

/// Density per season over the samples where `keep` holds (others missing: AR(1) segments break
/// there). A season without any kept sample is `absent: ...` (`what` names the subset).
fn density_per_season(
    t_h: &[f64],
    season: &[Season],
    density_veh_per_km: &[f64],
    step_h: f64,
    keep: &dyn Fn(usize) -> bool,
    what: &str,
) -> PerSeason<Fit<DensityModel>> {
    PerSeason::from_fn(|s| {
        let x: Vec<f64> =
            density_veh_per_km.iter().zip(season).enumerate().map(|(i, (&d, &ss))| if ss == s && keep(i) { d } else { f64::NAN }).collect();
        if !what.is_empty() && !x.iter().any(|v| v.is_finite()) {
            return Fit::not_fitted(format!("absent: the record has no samples {what} in {}", SEASON_NAMES[s.index()]));
        }
        Fit::from_result(fit_density(t_h, &x, step_h), UsedUnit::Samples, |m| m.deterministic.n)
    })
}

/// Fit one road type from a record with per-sample season, density, speed and (optionally) posted
/// speed limit (km/h; None or every value missing: not known). The diagrams are fitted by `rule`
/// ([`choose_diagram`]); with more than one distinct limit (0.1 km/h apart) the density is also
/// fitted per (limit, season), and every (limit, season) without samples is reported `absent`.
#[allow(clippy::too_many_arguments)]
pub fn fit_road_type(
    road_type: &str,
    t_h: &[f64],
    season: &[Season],
    density_veh_per_km: &[f64],
    speed_kmph: &[f64],
    step_h: f64,
    rule: DiagramRule,
    speed_limit_kmph: Option<&[f64]>,
) -> Result<RoadTypeTraffic, EstimateError> {
    if season.len() != t_h.len() || density_veh_per_km.len() != t_h.len() || speed_limit_kmph.is_some_and(|l| l.len() != t_h.len()) {
        return Err(EstimateError::InvalidInput { model: "traffic", what: "season", detail: "lengths differ".into() });
    }
    let density = density_per_season(t_h, season, density_veh_per_km, step_h, &|_| true, "");
    let mut limits: Vec<f64> = speed_limit_kmph.unwrap_or(&[]).iter().filter(|v| v.is_finite()).map(|&v| limit_key_kmph(v)).collect();
    limits.sort_by(f64::total_cmp);
    limits.dedup();
    let mut per_speed_limit = Vec::new();
    if let (Some(lim), true) = (speed_limit_kmph, limits.len() > 1) {
        for &l in &limits {
            let at = |i: usize| limit_key_kmph(lim[i]) == l;
            per_speed_limit.push(LimitDensity {
                speed_limit_kmph: l,
                samples: (0..lim.len()).filter(|&i| at(i)).count(),
                density: density_per_season(t_h, season, density_veh_per_km, step_h, &at, &format!("at {l} km/h")),
            });
        }
    }
    Ok(RoadTypeTraffic {
        road_type: road_type.to_string(),
        fundamental: Fit::from_result(fit_greenshields(density_veh_per_km, speed_kmph), UsedUnit::Samples, |g| g.n),
        diagrams: Some(choose_diagram(rule, density_veh_per_km, speed_kmph)),
        density,
        speed_limits_kmph: limits,
        per_speed_limit,
    })
}

/// Simulate densities at times `t_h` (local hours, ascending): sinusoid + AR(1) residual (eq.
/// 2.37-2.38). Negative densities are clipped to 0.
///
/// * The residual starts from its stationary distribution N(mu, sigma_e^2 / (1 - phi^2)) with
///   mu = c / (1 - phi), as a record sampled at an arbitrary time would (issue 13: a start at 0 made
///   the first hours of every dOC calmer than the record).
/// * Time gaps are respected: two samples `k = round(dt / step_h)` steps apart are joined by the
///   AR(1) stepped k times, in closed form `r' = mu + phi^k (r - mu) + sqrt(sigma_e^2 (1 - phi^2k) /
///   (1 - phi^2)) e` (one normal draw per sample), so an overnight gap in the time axis loses the
///   memory of the evening as the record's AR(1) would. `k = 0` (a repeated time) keeps the residual.
/// * A non-stationary residual (|phi| >= 1, refused by synth's validation) starts at 0 and is stepped
///   k single steps.
pub fn simulate_density<R: rand::Rng + ?Sized>(model: &DensityModel, t_h: &[f64], rng: &mut R) -> Vec<f64> {
    let a = &model.residual;
    let sd = a.sigma2_e.max(0.0).sqrt();
    let stationary = a.phi.abs() < 1.0;
    let mu = if stationary { a.mean() } else { 0.0 };
    let mut r = 0.0;
    let mut out = Vec::with_capacity(t_h.len());
    for (i, &t) in t_h.iter().enumerate() {
        if i == 0 {
            if stationary {
                let e: f64 = StandardNormal.sample(rng);
                r = mu + a.variance().max(0.0).sqrt() * e;
            }
        } else {
            let dt = t - t_h[i - 1];
            let k = if dt.is_finite() && dt > 0.0 { (dt / model.step_h).round().max(1.0) } else { 0.0 };
            if k > 0.0 {
                if stationary {
                    let pk = a.phi.powi(k.min(i32::MAX as f64) as i32);
                    let v = a.variance().max(0.0) * (1.0 - pk * pk).max(0.0);
                    let e: f64 = StandardNormal.sample(rng);
                    r = mu + pk * (r - mu) + v.sqrt() * e;
                } else {
                    for _ in 0..(k as u64).min(1_000_000) {
                        let e: f64 = StandardNormal.sample(rng);
                        r = a.c + a.phi * r + sd * e;
                    }
                }
            }
        }
        out.push((model.deterministic.eval(t) + r).max(0.0));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::sinusoid::Harmonic;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn greenshields_exact_and_noisy() {
        let k: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let v: Vec<f64> = k.iter().map(|&x| 100.0 * (1.0 - x / 120.0)).collect();
        let g = fit_greenshields(&k, &v).unwrap();
        assert!((g.free_flow_speed_kmph - 100.0).abs() < 1e-9 && (g.jam_density_veh_per_km - 120.0).abs() < 1e-9);
        assert!((g.capacity_veh_per_h - 3000.0).abs() < 1e-6);
        assert!(fit_greenshields(&k, &vec![1.0; 50]).is_err());
    }

    #[test]
    fn density_known_truth() {
        // 60 days of 5-min samples 06:00-21:00; tolerance 4 se: se(phi) ~ sqrt((1-phi^2)/m) ~ 0.003.
        let truth = DensityModel {
            deterministic: Sinusoids { mean: 20.0, daily: Harmonic { amplitude: 8.0, phase_rad: -1.5 }, annual: None, n: 0 },
            residual: Ar1 { c: 0.0, phi: 0.9, sigma2_e: 1.0, n: 0 },
            step_h: 1.0 / 12.0,
        };
        for seed in [1u64, 2, 3] {
            let mut rng = StdRng::seed_from_u64(seed);
            let mut t = Vec::new();
            let mut x = Vec::new();
            for day in 0..60 {
                let tt: Vec<f64> = (0..180).map(|i| 24.0 * (19_000 + day) as f64 + 6.0 + i as f64 / 12.0).collect();
                x.extend(simulate_density(&truth, &tt, &mut rng));
                t.extend(tt);
            }
            let fit = fit_density(&t, &x, 1.0 / 12.0).unwrap();
            let m = x.len() as f64;
            assert!((fit.residual.phi - 0.9).abs() < 4.0 * (0.19 / m).sqrt() + 0.01, "{fit:?}");
            assert!((fit.deterministic.daily.amplitude - 8.0).abs() < 0.5, "{fit:?}");
            assert!((fit.deterministic.mean - 20.0).abs() < 0.5);
        }
    }

    fn flat(phi: f64, sigma2_e: f64, c: f64) -> DensityModel {
        DensityModel {
            // A high flat mean keeps every draw far from the clip at 0 (100 veh/km against a residual
            // sd of 2.3), so the output minus 100 is the residual itself.
            deterministic: Sinusoids { mean: 100.0, daily: Harmonic { amplitude: 0.0, phase_rad: 0.0 }, annual: None, n: 0 },
            residual: Ar1 { c, phi, sigma2_e, n: 0 },
            step_h: 1.0 / 12.0,
        }
    }

    /// Sample mean, variance and the correlation of two columns over seeds.
    fn moments(pairs: &[(f64, f64)]) -> (f64, f64, f64, f64) {
        let n = pairs.len() as f64;
        let (ma, mb) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
        let va = pairs.iter().map(|p| (p.0 - ma).powi(2)).sum::<f64>() / (n - 1.0);
        let vb = pairs.iter().map(|p| (p.1 - mb).powi(2)).sum::<f64>() / (n - 1.0);
        let cab = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum::<f64>() / (n - 1.0);
        (ma, va, vb, cab / (va * vb).sqrt())
    }

    /// Known truth: the first sample of a simulated record is a draw from the stationary distribution
    /// N(c / (1 - phi), sigma_e^2 / (1 - phi^2)) = N(2, 5.263) for phi 0.9, sigma_e^2 1, c 0.2.
    /// Over N = 20,000 seeds the sample variance has standard error var sqrt(2 / (N - 1)) = 0.053
    /// (normal data) and the sample mean sqrt(var / N) = 0.016; both are asserted within 4 SE (a false
    /// alarm about once in 16,000 runs; the seeds are fixed, so the test is deterministic). A start at
    /// 0 (the old simulator) gives variance 0 and mean 0, 100 and 120 SE away.
    #[test]
    fn density_starts_from_the_stationary_distribution() {
        let m = flat(0.9, 1.0, 0.2);
        let n = 20_000;
        let pairs: Vec<(f64, f64)> = (0..n)
            .map(|seed| {
                let mut rng = StdRng::seed_from_u64(seed);
                let x = simulate_density(&m, &[1000.0, 1000.0 + 1.0 / 12.0], &mut rng);
                (x[0] - 100.0, x[1] - 100.0)
            })
            .collect();
        let (mean, var0, var1, rho) = moments(&pairs);
        let (mu, v) = (m.residual.mean(), m.residual.variance());
        let (se_v, se_m) = (v * (2.0 / (n as f64 - 1.0)).sqrt(), (v / n as f64).sqrt());
        println!(
            "stationary start: first-sample mean {mean:.3} (truth {mu:.3}, SE {se_m:.3}), variance {var0:.3} (truth {v:.3}, SE {se_v:.3}); lag-1 variance {var1:.3}, correlation {rho:.3} (truth 0.9)"
        );
        assert!((mean - mu).abs() < 4.0 * se_m, "mean {mean} vs {mu}");
        assert!((var0 - v).abs() < 4.0 * se_v, "variance {var0} vs {v}");
        assert!((var1 - v).abs() < 4.0 * se_v, "variance after one step {var1} vs {v}");
        // SE of a sample correlation ~ (1 - rho^2) / sqrt(N) = 0.0013.
        assert!((rho - 0.9).abs() < 4.0 * (1.0 - 0.81) / (n as f64).sqrt(), "lag-1 correlation {rho}");
    }

    /// Known truth: two samples k = 10 steps apart (a 50-minute gap in a 5-minute record) are
    /// correlated phi^10 = 0.349, not phi = 0.9 as a simulator stepping once per sample would make
    /// them; the second sample is still stationary. N = 20,000 seeds: SE of the correlation
    /// (1 - rho^2) / sqrt(N) = 0.0062, of the variance 0.053 as above; asserted within 4 SE (one step
    /// per sample would give 0.9, 90 SE away). A negative phi checks that phi^k keeps its sign
    /// (phi^3 = -0.343).
    #[test]
    fn density_respects_time_gaps() {
        let n = 20_000;
        for (phi, k) in [(0.9f64, 10i32), (-0.7, 3)] {
            let m = flat(phi, 1.0, 0.0);
            let pairs: Vec<(f64, f64)> = (0..n)
                .map(|seed| {
                    let mut rng = StdRng::seed_from_u64(10_000 + seed);
                    let x = simulate_density(&m, &[500.0, 500.0 + k as f64 / 12.0], &mut rng);
                    (x[0] - 100.0, x[1] - 100.0)
                })
                .collect();
            let (_, _, var1, rho) = moments(&pairs);
            let truth = phi.powi(k);
            let v = m.residual.variance();
            let se_rho = (1.0 - truth * truth) / (n as f64).sqrt();
            println!("gap of {k} steps, phi {phi}: correlation {rho:.3} (truth {truth:.3}, SE {se_rho:.3}), variance {var1:.3} (truth {v:.3})");
            assert!((rho - truth).abs() < 4.0 * se_rho, "phi {phi}, gap {k}: correlation {rho} vs {truth}");
            assert!((var1 - v).abs() < 4.0 * v * (2.0 / (n as f64 - 1.0)).sqrt(), "variance after the gap {var1} vs {v}");
        }
        // A repeated time keeps the residual.
        let m = flat(0.9, 1.0, 0.0);
        let x = simulate_density(&m, &[1.0, 1.0], &mut StdRng::seed_from_u64(3));
        assert_eq!(x[0], x[1]);
    }
}
