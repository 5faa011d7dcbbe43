//! Two-state (dry = 1, wet = 2) Markov chain of precipitation occurrence, thesis eq. (2.31)-(2.33)
//! and Appendix A.2, and the combined occurrence + amount simulator (eq. 2.34).

use crate::models::EstimateError;
use crate::models::gamma::GammaFit;
use rand::RngExt;

const MODEL: &str = "markov2";

/// Default wet threshold, mm/h: an hour is wet when its amount is at least 0.1 mm (the resolution of
/// the FMI gauge record and the usual WMO "measurable precipitation" limit). NYC amounts come in
/// 0.01 in = 0.254 mm steps, so any recorded amount is wet there.
pub const DEFAULT_WET_THRESHOLD_MM: f64 = 0.1;

/// Dry/wet Markov chain with the transition counts f_Hij (eq. 2.33) and probabilities p_H11, p_H22.
/// p_H12 = 1 - p_H11 and p_H21 = 1 - p_H22 (eq. 2.32). The counts are the primary (human-readable)
/// parameters; the probabilities are derived from them.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DryWetChain {
    /// f_H11: dry steps preceded by a dry step.
    pub f_h11: u64,
    /// f_H12: wet steps preceded by a dry step.
    pub f_h12: u64,
    /// f_H21: dry steps preceded by a wet step.
    pub f_h21: u64,
    /// f_H22: wet steps preceded by a wet step.
    pub f_h22: u64,
    /// p_H11 = f_H11 / (f_H11 + f_H12), eq. (2.33a).
    pub p_h11: f64,
    /// p_H22 = f_H22 / (f_H21 + f_H22), eq. (2.33b).
    pub p_h22: f64,
    /// Threshold used to classify a step as wet (amount >= threshold and > 0), in the amount unit
    /// (mm per step).
    pub wet_threshold_mm: f64,
}

impl DryWetChain {
    /// Build from counts (eq. 2.33). Errors when a row of counts is empty (state never left).
    pub fn from_counts(f_h11: u64, f_h12: u64, f_h21: u64, f_h22: u64, wet_threshold_mm: f64) -> Result<Self, EstimateError> {
        if f_h11 + f_h12 == 0 || f_h21 + f_h22 == 0 {
            let state = if f_h11 + f_h12 == 0 { "dry" } else { "wet" };
            return Err(EstimateError::InvalidInput {
                model: MODEL,
                what: "counts",
                detail: format!(
                    "no transition out of the {state} state (f = [{f_h11}, {f_h12}; {f_h21}, {f_h22}]); \
                     the record has no {state} step followed by an observed step"
                ),
            });
        }
        Ok(Self {
            f_h11,
            f_h12,
            f_h21,
            f_h22,
            p_h11: f_h11 as f64 / (f_h11 + f_h12) as f64,
            p_h22: f_h22 as f64 / (f_h21 + f_h22) as f64,
            wet_threshold_mm,
        })
    }

    /// Stationary probability of the wet state, (1 - p11) / (2 - p11 - p22).
    pub fn wet_share(&self) -> f64 {
        let d = 2.0 - self.p_h11 - self.p_h22;
        if d > 0.0 { (1.0 - self.p_h11) / d } else { 0.5 }
    }
}

/// Classify one amount: `Some(true)` wet, `Some(false)` dry, `None` missing (NaN). Negative amounts are
/// errors in [`fit_dry_wet_segments`].
pub fn is_wet(amount: f64, wet_threshold_mm: f64) -> Option<bool> {
    if amount.is_nan() { None } else { Some(amount > 0.0 && amount >= wet_threshold_mm) }
}

/// Count transitions inside each segment (consecutive steps, both observed; NaN = missing breaks the
/// pair) and form the chain. Segments are pooled; no transition spans two segments.
///
/// Errors: infinite or negative amounts (`NonFinite` / `InvalidInput`, index over the concatenation),
/// a negative or non-finite threshold, or a state that is never left (see [`DryWetChain::from_counts`]).
pub fn fit_dry_wet_segments(segments: &[&[f64]], wet_threshold_mm: f64) -> Result<DryWetChain, EstimateError> {
    if !(wet_threshold_mm >= 0.0) || !wet_threshold_mm.is_finite() {
        return Err(EstimateError::InvalidInput {
            model: MODEL,
            what: "wet_threshold_mm",
            detail: format!("{wet_threshold_mm} must be finite and >= 0"),
        });
    }
    let mut f = [[0u64; 2]; 2];
    let mut offset = 0;
    for s in segments {
        for (i, &v) in s.iter().enumerate() {
            if v.is_infinite() {
                return Err(EstimateError::NonFinite { model: MODEL, index: offset + i });
            }
            if v < 0.0 {
                return Err(EstimateError::InvalidInput { model: MODEL, what: "amount", detail: format!("sample {} is {v} < 0", offset + i) });
            }
        }
        for w in s.windows(2) {
            if let (Some(a), Some(b)) = (is_wet(w[0], wet_threshold_mm), is_wet(w[1], wet_threshold_mm)) {
                f[a as usize][b as usize] += 1;
            }
        }
        offset += s.len();
    }
    DryWetChain::from_counts(f[0][0], f[0][1], f[1][0], f[1][1], wet_threshold_mm)
}

/// Simulate `n` dry/wet states (true = wet) starting from `wet0`.
pub fn simulate_dry_wet<R: rand::Rng + ?Sized>(chain: &DryWetChain, n: usize, wet0: bool, rng: &mut R) -> Vec<bool> {
    let mut out = Vec::with_capacity(n);
    if n == 0 {
        return out;
    }
    let mut wet = wet0;
    out.push(wet);
    for _ in 1..n {
        let u: f64 = rng.random();
        wet = if wet { u < chain.p_h22 } else { u >= chain.p_h11 };
        out.push(wet);
    }
    out
}

/// Simulate `n` precipitation amounts: occurrence from the chain, wet amounts from the amount
/// distribution (eq. 2.34; truncated at its `lower`, the wet threshold, when the fit was: then every
/// simulated wet hour is wet again under the same threshold), dry amounts 0.
pub fn simulate_precipitation<R: rand::Rng + ?Sized>(
    chain: &DryWetChain,
    amount: &GammaFit,
    n: usize,
    wet0: bool,
    rng: &mut R,
) -> Result<Vec<f64>, EstimateError> {
    let dist = amount.sampler().map_err(|e| EstimateError::InvalidInput { model: MODEL, what: "amount", detail: e.to_string() })?;
    let states = simulate_dry_wet(chain, n, wet0, rng);
    Ok(states.into_iter().map(|w| if w { dist.sample(rng) } else { 0.0 }).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn counts_by_hand() {
        let x = [0.0, 0.0, 0.5, 0.7, f64::NAN, 0.0, 0.2, 0.0, 0.05];
        let c = fit_dry_wet_segments(&[&x], 0.1).unwrap();
        // pairs: dd, dw, ww, (w,nan) skip, (nan,d) skip, dw, wd, dd(0.05 dry)
        assert_eq!((c.f_h11, c.f_h12, c.f_h21, c.f_h22), (2, 2, 1, 1));
        assert_eq!(c.p_h11, 0.5);
        assert_eq!(c.p_h22, 0.5);
        // No pair spans segments.
        let c2 = fit_dry_wet_segments(&[&x[..3], &x[3..]], 0.1).unwrap();
        assert_eq!((c2.f_h12, c2.f_h22), (2, 0));
    }

    #[test]
    fn recovers_known_parameters() {
        // Tolerance 4 standard errors: se(p11) = sqrt(p11 (1-p11) / n_dry).
        let truth = DryWetChain::from_counts(90, 10, 30, 70, 0.1).unwrap();
        for seed in [1u64, 2, 3] {
            let mut rng = StdRng::seed_from_u64(seed);
            let s = simulate_dry_wet(&truth, 50_000, false, &mut rng);
            let x: Vec<f64> = s.iter().map(|&w| if w { 1.0 } else { 0.0 }).collect();
            let fit = fit_dry_wet_segments(&[&x], 0.1).unwrap();
            let n_dry = (fit.f_h11 + fit.f_h12) as f64;
            let n_wet = (fit.f_h21 + fit.f_h22) as f64;
            assert!((fit.p_h11 - 0.9).abs() < 4.0 * (0.09 / n_dry).sqrt(), "{fit:?}");
            assert!((fit.p_h22 - 0.7).abs() < 4.0 * (0.21 / n_wet).sqrt(), "{fit:?}");
            assert!((fit.wet_share() - 0.25).abs() < 0.02);
        }
    }

    #[test]
    fn input_errors() {
        assert!(matches!(fit_dry_wet_segments(&[&[0.0, -1.0]], 0.1), Err(EstimateError::InvalidInput { .. })));
        assert!(matches!(fit_dry_wet_segments(&[&[0.0, 0.0, 0.0]], 0.1), Err(EstimateError::InvalidInput { what: "counts", .. })));
        assert!(fit_dry_wet_segments(&[&[0.0, 1.0]], f64::NAN).is_err());
    }
}
