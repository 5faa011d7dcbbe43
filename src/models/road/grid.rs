//! Grid helpers: finite segments (NaN = gap), resampling a variable-step piecewise-constant profile onto a
//! regular distance grid, and distance-weighted moments.

use std::ops::Range;

use super::RoadEstimateError;

/// Maximal index ranges of finite values in `x` (NaN cells separate them). Used to pool AR(1) fits over
/// segments without forming differences across a gap.
pub fn finite_segments(x: &[f64]) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, v) in x.iter().enumerate() {
        match (v.is_finite(), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(s..i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(s..x.len());
    }
    out
}

fn check_profile(s_m: &[f64], values: &[f64]) -> Result<(), RoadEstimateError> {
    let model = "grid_resample";
    if s_m.len() != values.len() {
        return Err(RoadEstimateError::LengthMismatch { model, signal: "values", expected: s_m.len(), got: values.len() });
    }
    if s_m.len() < 2 {
        return Err(RoadEstimateError::InvalidArgument { model, what: "s_m", detail: format!("need at least 2 profile points, got {}", s_m.len()) });
    }
    for i in 0..s_m.len() {
        let (s, v) = (s_m[i], values[i]);
        if !s.is_finite() || (i > 0 && s < s_m[i - 1]) {
            return Err(RoadEstimateError::InvalidValue { model, signal: "s_m", index: i, dist_m: s, value: s });
        }
        if v.is_infinite() {
            return Err(RoadEstimateError::InvalidValue { model, signal: "values", index: i, dist_m: s, value: v });
        }
    }
    Ok(())
}

/// Resample a variable-step profile onto a regular grid by distance weighting.
///
/// `values[i]` holds on `[s_m[i], s_m[i+1])` (piecewise constant, as a VECTO cycle's grade per step; the last
/// value has zero extent). The grid starts at `s_m[0]`; cell `k` covers `[s_0 + k L, s_0 + (k+1) L)` and gets the
/// overlap-length-weighted mean of the steps it overlaps. Only complete cells are produced
/// (`floor((s_last - s_0) / L)` of them). NaN steps propagate NaN into the cells they touch.
pub fn resample_piecewise_constant(s_m: &[f64], values: &[f64], spacing_m: f64) -> Result<Vec<f64>, RoadEstimateError> {
    check_profile(s_m, values)?;
    if !(spacing_m > 0.0 && spacing_m.is_finite()) {
        return Err(RoadEstimateError::InvalidArgument {
            model: "grid_resample",
            what: "spacing_m",
            detail: format!("must be finite and > 0, got {spacing_m}"),
        });
    }
    let s0 = s_m[0];
    let total = s_m[s_m.len() - 1] - s0;
    let n = (total / spacing_m).floor() as usize;
    let mut acc = vec![0.0; n];
    let mut i = 0usize; // current step
    for (k, cell) in acc.iter_mut().enumerate() {
        let (a, b) = (s0 + k as f64 * spacing_m, s0 + (k + 1) as f64 * spacing_m);
        while i + 1 < s_m.len() && s_m[i + 1] <= a {
            i += 1;
        }
        let mut j = i;
        let mut sum = 0.0;
        while j + 1 < s_m.len() && s_m[j] < b {
            let overlap = s_m[j + 1].min(b) - s_m[j].max(a);
            if overlap > 0.0 {
                sum += overlap * values[j];
            }
            j += 1;
        }
        *cell = sum / spacing_m;
    }
    Ok(acc)
}

/// Distance-weighted mean and variance (population, weights = step lengths) of a piecewise-constant profile
/// (`values[i]` on `[s_m[i], s_m[i+1])`). This is the "raw" grade variance of a cycle (notes sect. 6).
pub fn distance_weighted_moments(s_m: &[f64], values: &[f64]) -> Result<(f64, f64), RoadEstimateError> {
    check_profile(s_m, values)?;
    let (mut w, mut m) = (0.0, 0.0);
    for i in 0..s_m.len() - 1 {
        let d = s_m[i + 1] - s_m[i];
        w += d;
        m += d * values[i];
    }
    if w <= 0.0 {
        return Err(RoadEstimateError::InvalidArgument { model: "grid_resample", what: "s_m", detail: "profile has zero length".into() });
    }
    m /= w;
    let v = (0..s_m.len() - 1).map(|i| (s_m[i + 1] - s_m[i]) * (values[i] - m).powi(2)).sum::<f64>() / w;
    Ok((m, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_at_nan() {
        let x = [f64::NAN, 1.0, 2.0, f64::NAN, f64::NAN, 3.0];
        assert_eq!(finite_segments(&x), vec![1..3, 5..6]);
        assert!(finite_segments(&[]).is_empty());
    }

    #[test]
    fn resample_weights_by_overlap() {
        // 0..3 m value 1, 3..10 m value 2, 10..20 m value 4; grid 5 m.
        let s = [0.0, 3.0, 10.0, 20.0];
        let v = [1.0, 2.0, 4.0, 9.0];
        let g = resample_piecewise_constant(&s, &v, 5.0).unwrap();
        assert_eq!(g.len(), 4);
        assert!((g[0] - (3.0 * 1.0 + 2.0 * 2.0) / 5.0).abs() < 1e-12);
        assert!((g[1] - 2.0).abs() < 1e-12);
        assert!((g[2] - 4.0).abs() < 1e-12 && (g[3] - 4.0).abs() < 1e-12);
        let (m, var) = distance_weighted_moments(&s, &v).unwrap();
        let m_ref = (3.0 + 14.0 + 40.0) / 20.0;
        assert!((m - m_ref).abs() < 1e-12);
        let v_ref = (3.0 * (1.0f64 - m_ref).powi(2) + 7.0 * (2.0f64 - m_ref).powi(2) + 10.0 * (4.0f64 - m_ref).powi(2)) / 20.0;
        assert!((var - v_ref).abs() < 1e-12);
    }

    #[test]
    fn resample_rejects_bad_input() {
        assert!(resample_piecewise_constant(&[0.0, 2.0, 1.0], &[1.0, 1.0, 1.0], 1.0).is_err());
        assert!(resample_piecewise_constant(&[0.0, 2.0], &[1.0], 1.0).is_err());
        assert!(resample_piecewise_constant(&[0.0, 2.0], &[1.0, 1.0], 0.0).is_err());
        assert!(resample_piecewise_constant(&[0.0, 2.0], &[f64::INFINITY, 1.0], 1.0).is_err());
    }
}
