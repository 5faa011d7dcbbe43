//! 95 % intervals of the grade topography (phi, sigma_Y^2, L_h; eq. 2.22-2.24) by inverting the
//! estimator's own sampling distribution (Andrews 1993, "Exactly median-unbiased estimation of first order
//! autoregressive/unit root models", Econometrica 61: 139-165), simulated on the record's own layout.
//!
//! Why not estimate +- 1.96 SE: the pooled Yule-Walker estimator of `topography` on one road type is taken
//! from a few dozen hill lengths of road (rural road in the known-truth check: 40 km with L_h 500 m, phi
//! 0.9921 on a 10 m grid). There phi is biased low (the pooled mean eats the slow part of the grade) and
//! r_0 is a skewed, chi-square-like quantity with few effective degrees of freedom, so the Wald interval
//! with the asymptotic SE (`phi_se`, `variance_se_pct2`) covers the truth in only 76-86 % of known-truth
//! roads, and the block bootstrap's percentile interval in 64-76 % (session note of issue 13).
//!
//! The pooled Yule-Walker phi (`r_1 / r_0` after removing the pooled mean) is invariant to the grade's
//! mean and scale, so its distribution depends only on phi and on the layout (the lengths of the finite
//! segments the estimate was pooled over). For a candidate phi_c, `simulations` stationary AR(1) records
//! with that layout (the grade model of eq. 2.22, segments independent, each starting from the stationary
//! law) give the quantiles `q_a(phi_c)` of the estimate; common random numbers (the same standard normals
//! for every phi_c) make them smooth and monotone in phi_c. The interval is the set of phi_c whose central
//! 95 % range contains the observed estimate: `[phi_L, phi_U]` with `q_0.975(phi_L) = phi_obs` and
//! `q_0.025(phi_U) = phi_obs`; the median-unbiased estimate solves `q_0.5(phi_MU) = phi_obs` (Andrews'
//! estimator). Each root is found by bisection on atanh(phi_c).
//!
//! sigma_Y^2: the ratio `r_0 / sigma_Y^2` is free of the scale and its law depends on phi and the layout
//! only; at a given phi its quantiles give `[r_0 / Q_0.975(phi), r_0 / Q_0.025(phi)]`. phi is not known,
//! so the interval is the union of these over phi's interval, taken at seven evenly spaced points of
//! atanh phi (a projection of the joint confidence set, so conservative: 96-99 % in the unit test).
//! Tried and not kept: the plug-in of phi_MU alone (92.0 % in the unit test: a low phi estimate and a low
//! r_0 come together, and the ratio's law at the low phi is too narrow); a studentized pivot
//! `ln(r_0 / sigma_Y^2) / s_ln(phi_hat)` (bootstrap-t: 95.0 % in the unit test, but on synth's
//! motorway, phi 0.9991 over 4-5 runs of one correlation length, the SE at phi_hat -> 1 explodes: widths
//! of 1e53 and 70.6 % coverage). L_h: eq. 2.23 is increasing in phi, so its interval is
//! `[L_h(phi_L), L_h(phi_U)]`.
//!
//! Not for the altitude state-space fit (`topography_kalman`): its estimator is a BFGS maximisation per
//! record, far too costly to repeat thousands of times; its intervals stay the asymptotic SEs.

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::topography::hill_length_m;
use crate::models::special::quantile_sorted_type6 as quantile;

/// The intervals of one fitted grade topography (all at the 95 % level).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TopographyIntervals {
    /// 95 % interval of phi (per grid cell), by test inversion.
    pub phi_ci95: [f64; 2],
    /// Median-unbiased phi (Andrews 1993): the phi whose estimator's median is the estimate.
    pub phi_median_unbiased: f64,
    /// 95 % interval of sigma_Y^2 (eq. 2.24), %^2.
    pub variance_ci95_pct2: [f64; 2],
    /// 95 % interval of the hill length L_h (eq. 2.23), m.
    pub hill_length_ci95_m: [f64; 2],
    /// How they were made.
    pub method: IntervalMethod,
    /// Simulated records per candidate phi (0 for the asymptotic ones).
    pub simulations: usize,
    /// Seed of the simulations.
    pub seed: u64,
}

/// How [`TopographyIntervals`] were made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntervalMethod {
    /// Inversion of the simulated sampling distribution (module doc).
    Simulated,
    /// A record beyond `max_cell_draws`: phi by the Wald interval on atanh phi (SE `1 / sqrt(n (1 - phi^2))`),
    /// sigma_Y^2 by the Wald interval on ln sigma_Y^2 (SE `sqrt(2 (1 + phi^2) / (n (1 - phi^2)))`, the
    /// AR(1) variance formula of `topography`), phi_MU = the estimate. Long records only, where the
    /// estimator's bias and skew are small.
    Asymptotic,
}

/// How the intervals are simulated (`[estimate.road.topography_intervals]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntervalRules {
    /// Simulated records per candidate phi; 0 = no intervals. Default 999: with the type-6 quantile the
    /// 2.5 % and 97.5 % points are the 25th and 975th order statistics, exactly 2.5 % in each tail on
    /// average over seeds; for one seed the tail probability is off by its Monte Carlo error (sd 0.5 % at
    /// 999, 0.8 % at 399, 1.1 % at 199: with 199 a fixed seed gave 92.4 % coverage of phi over 1,500
    /// known-truth records).
    pub simulations: usize,
    /// Seed of the simulations (same seed, same intervals).
    pub seed: u64,
    /// Largest `simulations x cells` (default 2e7: 200 km of one road type on a 10 m grid at 999
    /// simulations, 80 MB of normals and about 1-2 s); beyond it the intervals are the asymptotic ones
    /// (`IntervalMethod::Asymptotic`).
    pub max_cell_draws: f64,
}

impl Default for IntervalRules {
    fn default() -> Self {
        IntervalRules { simulations: 999, seed: 1, max_cell_draws: 2e7 }
    }
}

impl IntervalRules {
    /// A reason the rules are unusable, if any.
    pub fn check(&self) -> Result<(), String> {
        if self.simulations != 0 && self.simulations < 40 {
            return Err(format!("simulations = {}: need 0 (off) or at least 40 for a 2.5 % quantile", self.simulations));
        }
        if !(self.max_cell_draws.is_finite() && self.max_cell_draws > 0.0) {
            return Err(format!("max_cell_draws = {}: need a positive number", self.max_cell_draws));
        }
        Ok(())
    }
}

/// The estimator's two statistics (phi, r_0 / sigma_Y^2) on each simulated record with autoregression
/// `phi`, in the same order for every phi (common random numbers: the standard normals are drawn once,
/// record `s` from its own stream `StdRng(seed ^ (s + 1) * 0x9E3779B97F4A7C15)`, the layout's cells in
/// order).
struct Simulator<'a> {
    layout: &'a [usize],
    cells: usize,
    /// The normals, kept in single precision (half the memory; 7 digits are plenty for a simulation).
    z: Vec<f32>,
}

impl<'a> Simulator<'a> {
    fn new(layout: &'a [usize], simulations: usize, seed: u64) -> Self {
        let cells: usize = layout.iter().sum();
        let mut z = Vec::with_capacity(cells * simulations);
        for s in 0..simulations {
            let mut rng = StdRng::seed_from_u64(seed ^ (s as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            z.extend((0..cells).map(|_| <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng) as f32));
        }
        Simulator { layout, cells, z }
    }

    /// Sorted estimates of phi and sorted variance ratios `r_0 / sigma_Y^2` over the simulations at `phi`.
    fn draw(&self, phi: f64) -> (Vec<f64>, Vec<f64>) {
        let innov = (1.0 - phi * phi).max(0.0).sqrt();
        let mut phis = Vec::with_capacity(self.z.len() / self.cells.max(1));
        let mut ratios = Vec::with_capacity(phis.capacity());
        for rec in self.z.chunks_exact(self.cells.max(1)) {
            // Sums over all cells and over the within-segment pairs (x_k, x_{k+1}).
            let (mut sx, mut sxx) = (0.0, 0.0);
            let (mut p, mut sp, mut spp) = (0usize, 0.0, 0.0);
            let mut at = 0;
            for &len in self.layout {
                let seg = &rec[at..at + len];
                at += len;
                let mut x = f64::from(seg[0]);
                sx += x;
                sxx += x * x;
                for &z in &seg[1..] {
                    let y = phi * x + innov * f64::from(z);
                    sx += y;
                    sxx += y * y;
                    sp += x + y;
                    spp += x * y;
                    x = y;
                }
                p += len - 1;
            }
            let n = self.cells as f64;
            let m = sx / n;
            let r0 = sxx / n - m * m;
            let r1 = (spp - m * sp + p as f64 * m * m) / p.max(1) as f64;
            phis.push(r1 / r0);
            ratios.push(r0);
        }
        phis.sort_by(f64::total_cmp);
        ratios.sort_by(f64::total_cmp);
        (phis, ratios)
    }
}

/// Intervals of phi between its ends at which the variance ratio's quantiles are taken (ends included).
const VARIANCE_POINTS: usize = 6;

/// The largest |phi| searched: L_h of about 1,400 km on a 10 m grid.
const PHI_EDGE: f64 = 1.0 - 1e-9;

/// Intervals of a pooled Yule-Walker topography fit: `layout` the lengths (cells) of the finite segments it
/// was pooled over, `phi` and `variance_pct2` its estimates. `None` when the rules turn them off or the
/// estimate is degenerate; asymptotic ones for a record beyond `max_cell_draws`.
pub fn topography_intervals(layout: &[usize], phi: f64, variance_pct2: f64, spacing_m: f64, rules: &IntervalRules) -> Option<TopographyIntervals> {
    let cells: usize = layout.iter().sum();
    let pairs = cells.saturating_sub(layout.len());
    if rules.simulations == 0 || pairs < 3 || !(phi.abs() < 1.0) || !(variance_pct2 > 0.0) {
        return None;
    }
    if rules.simulations as f64 * cells as f64 > rules.max_cell_draws {
        let n = pairs as f64;
        let p2 = phi * phi;
        let (t, se_t) = (phi.atanh(), 1.0 / (n * (1.0 - p2)).sqrt());
        let se_ln_v = (2.0 * (1.0 + p2) / (n * (1.0 - p2))).sqrt();
        let phi_ci95 = [(t - 1.96 * se_t).tanh(), (t + 1.96 * se_t).tanh()];
        return Some(TopographyIntervals {
            phi_ci95,
            phi_median_unbiased: phi,
            variance_ci95_pct2: [variance_pct2 * (-1.96 * se_ln_v).exp(), variance_pct2 * (1.96 * se_ln_v).exp()],
            hill_length_ci95_m: [hill_length_m(phi_ci95[0], spacing_m), hill_length_m(phi_ci95[1], spacing_m)],
            method: IntervalMethod::Asymptotic,
            simulations: 0,
            seed: rules.seed,
        });
    }
    if layout.contains(&0) {
        return None;
    }
    let sim = Simulator::new(layout, rules.simulations, rules.seed);
    // Search on atanh(phi) within +-8 asymptotic SEs of the estimate (SE of atanh phi = 1 / sqrt(n (1 - phi^2))),
    // clipped to the stationary region.
    let t_obs = phi.atanh();
    let se_t = 1.0 / (pairs as f64 * (1.0 - phi * phi)).sqrt();
    let (t_min, t_max) = ((t_obs - 8.0 * se_t).max((-PHI_EDGE).atanh()), (t_obs + 8.0 * se_t).min(PHI_EDGE.atanh()));
    // The estimator's 2.5 %, 50 % and 97.5 % points at phi_c = tanh(t); all three increase with t.
    let q_at = |t: f64| {
        let p = sim.draw(t.tanh()).0;
        [quantile(&p, 0.025), quantile(&p, 0.5), quantile(&p, 0.975)]
    };
    let (q_min, q_max) = (q_at(t_min), q_at(t_max));
    // The t in [lo, hi] where quantile `k` crosses the estimate (bisection to 0.02 SE of atanh phi); an end
    // of the range when it is not crossed inside.
    let root = |k: usize, mut lo: f64, mut hi: f64, f_lo: f64, f_hi: f64| -> f64 {
        if f_lo - phi >= 0.0 {
            return lo;
        }
        if f_hi - phi <= 0.0 {
            return hi;
        }
        while hi - lo > 0.02 * se_t {
            let mid = 0.5 * (lo + hi);
            if q_at(mid)[k] < phi {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    // The median first: phi_L lies below it (there the 97.5 % point is above the estimate), phi_U above.
    let t_mu = root(1, t_min, t_max, q_min[1], q_max[1]);
    let q_mu = q_at(t_mu);
    let phi_l = root(2, t_min, t_mu, q_min[2], q_mu[2]).tanh();
    let phi_u = root(0, t_mu, t_max, q_mu[0], q_max[0]).tanh();
    let phi_mu = t_mu.tanh();
    // sigma_Y^2: the union over phi_c in phi's interval of the ratio's central 95 % range at phi_c.
    let (t_l, t_u) = (phi_l.atanh(), phi_u.atanh());
    let (mut v_lo, mut v_hi) = (f64::INFINITY, 0.0f64);
    for k in 0..=VARIANCE_POINTS {
        let ratios = sim.draw((t_l + (t_u - t_l) * k as f64 / VARIANCE_POINTS as f64).tanh()).1;
        let (r_lo, r_hi) = (quantile(&ratios, 0.025), quantile(&ratios, 0.975));
        if !(r_lo > 0.0 && r_hi.is_finite()) {
            return None;
        }
        v_lo = v_lo.min(variance_pct2 / r_hi);
        v_hi = v_hi.max(variance_pct2 / r_lo);
    }
    Some(TopographyIntervals {
        phi_ci95: [phi_l, phi_u],
        phi_median_unbiased: phi_mu,
        variance_ci95_pct2: [v_lo, v_hi],
        hill_length_ci95_m: [hill_length_m(phi_l, spacing_m), hill_length_m(phi_u, spacing_m)],
        method: IntervalMethod::Simulated,
        simulations: rules.simulations,
        seed: rules.seed,
    })
}

#[cfg(test)]
mod tests {
    use super::super::topography::grade_moments;
    use super::*;

    /// The simulator's running sums give the same statistics as the estimator itself (`grade_moments`) on
    /// the same simulated record.
    #[test]
    fn simulator_statistics_equal_the_estimator() {
        let layout = [300usize, 1, 57, 1200];
        let phi = 0.97;
        let sim = Simulator::new(&layout, 1, 5);
        let (p, r) = sim.draw(phi);
        // The same record, rebuilt from the same stream.
        let mut rng = StdRng::seed_from_u64(5 ^ 1u64.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let innov = (1.0 - phi * phi).sqrt();
        let segs: Vec<Vec<f64>> = layout
            .iter()
            .map(|&len| {
                let mut x = f64::from(<StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng) as f32);
                let mut v = vec![x];
                for _ in 1..len {
                    let z = f64::from(<StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng) as f32);
                    x = phi * x + innov * z;
                    v.push(x);
                }
                v
            })
            .collect();
        let refs: Vec<&[f64]> = segs.iter().map(Vec::as_slice).collect();
        let m = grade_moments(&refs).unwrap();
        assert!((m.phi() - p[0]).abs() < 1e-12, "{} vs {}", m.phi(), p[0]);
        assert!((m.r0 - r[0]).abs() < 1e-12);
    }

    /// Known truth: over independent records of a short layout (phi 0.99, 10 segments of 300 cells, so
    /// about 15 effective observations and a clearly biased estimator) the default intervals (999
    /// simulations, seed 1) contain the true phi and the true variance in close to 95 % of 200 records;
    /// the Wald interval does not. Binomial SE of a 95 % coverage over 200 records: 1.5 %, plus the
    /// seed's Monte Carlo error (0.7 %); bound 90-99 %. `OPCYCLE_TOPO_RECORDS` for a larger run.
    #[test]
    fn intervals_cover_known_truth_on_a_short_layout() {
        let layout = vec![300usize; 10];
        let (phi, var): (f64, f64) = (0.99, 2.0);
        let rules = IntervalRules::default();
        let mut rng = StdRng::seed_from_u64(11);
        let (mut cover_phi, mut cover_var, mut cover_wald, mut n) = (0, 0, 0, 0);
        let records: usize = std::env::var("OPCYCLE_TOPO_RECORDS").ok().and_then(|v| v.parse().ok()).unwrap_or(200);
        for _ in 0..records {
            let segs: Vec<Vec<f64>> = layout
                .iter()
                .map(|&len| {
                    let mut x = var.sqrt() * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng);
                    let mut v = vec![x];
                    for _ in 1..len {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        x = phi * x + (var * (1.0 - phi * phi)).sqrt() * z;
                        v.push(x + 0.3);
                    }
                    v[0] += 0.3;
                    v
                })
                .collect();
            let refs: Vec<&[f64]> = segs.iter().map(Vec::as_slice).collect();
            let m = grade_moments(&refs).unwrap();
            let Some(iv) = topography_intervals(&layout, m.phi(), m.r0, 10.0, &rules) else { continue };
            n += 1;
            cover_phi += usize::from(iv.phi_ci95[0] <= phi && phi <= iv.phi_ci95[1]);
            cover_var += usize::from(iv.variance_ci95_pct2[0] <= var && var <= iv.variance_ci95_pct2[1]);
            let se = ((1.0 - m.phi() * m.phi()) / m.n_pairs as f64).sqrt();
            cover_wald += usize::from((m.phi() - phi).abs() <= 1.96 * se);
        }
        let share = |k: usize| k as f64 / n as f64;
        println!("phi {:.3}, variance {:.3}, Wald phi {:.3} of {n}", share(cover_phi), share(cover_var), share(cover_wald));
        assert_eq!(n, records);
        assert!((0.90..=0.99).contains(&share(cover_phi)), "phi coverage {}", share(cover_phi));
        assert!((0.90..=0.99).contains(&share(cover_var)), "variance coverage {}", share(cover_var));
        assert!(share(cover_wald) < share(cover_phi), "the Wald interval should cover less here");
    }

    #[test]
    fn same_seed_same_interval_and_off_when_asked() {
        let layout = [500usize, 700];
        let r = IntervalRules::default();
        let a = topography_intervals(&layout, 0.98, 1.5, 10.0, &r).unwrap();
        assert_eq!(a, topography_intervals(&layout, 0.98, 1.5, 10.0, &r).unwrap());
        assert!(a.phi_ci95[0] < a.phi_median_unbiased && a.phi_median_unbiased < a.phi_ci95[1]);
        assert!(a.variance_ci95_pct2[0] < 1.5 && 1.5 < a.variance_ci95_pct2[1]);
        assert!(a.hill_length_ci95_m[0] < a.hill_length_ci95_m[1]);
        assert!(topography_intervals(&layout, 0.98, 1.5, 10.0, &IntervalRules { simulations: 0, ..r }).is_none());
        let w = topography_intervals(&layout, 0.98, 1.5, 10.0, &IntervalRules { max_cell_draws: 1000.0, ..r }).unwrap();
        assert_eq!(w.method, IntervalMethod::Asymptotic);
        assert!(w.phi_ci95[0] < 0.98 && 0.98 < w.phi_ci95[1] && w.phi_ci95[1] < 1.0);
        assert!(w.variance_ci95_pct2[0] < 1.5 && 1.5 < w.variance_ci95_pct2[1]);
    }
}
