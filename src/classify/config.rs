//! Configuration of the bird's-eye view: the `[classify]` table of a pipeline TOML.
//!
//! Every field has a default; unknown fields are rejected; [`ClassifyConfig::validate`] runs before any
//! file is opened. Sources of the defaults are named per field (thesis, GTA, or ours).

use serde::{Deserialize, Serialize};

use super::BevError;

/// Which topography variance decides the GTA class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VarianceBasis {
    /// sigma_Y^2 (eq. 2.24) minus the grade variance that GNSS altitude noise adds, as ingest estimated it
    /// (`grade_noise_var_pct2`), floored at 0. The default: noise only ever adds variance.
    NoiseCorrected,
    /// sigma_Y^2 (eq. 2.24) of the stored grade as it is.
    Raw,
}

/// Bird's-eye-view settings. See docs/classify.md for a commented example.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifyConfig {
    /// Distance bin edges, km, ascending and > 0: bin k is `[edge_{k-1}, edge_k)` (edge_{-1} = 0) and a last
    /// open bin `>= edge_last` follows. Ours (the thesis names no edges): chosen so the case study's reference
    /// missions (Table 3.1: 17.4, 39, 67.2 km) fall into three different bins, 17.4 km into the first.
    pub distance_bins_km: Vec<f64>,
    /// Duration bin edges, h, same rule. Ours: Table 3.1's 0.6, 0.9, 2.15 h fall into bins 0, 0 and 2.
    pub duration_bins_h: Vec<f64>,
    /// Speed-limit band edges, km/h, ascending: band k is `(edge_{k-1}, edge_k]`, a last band `> edge_last`.
    /// Ours: urban (<= 50), rural (<= 70 and <= 90, the usual European truck limits), motorway (> 90).
    pub speed_limit_bands_kmh: Vec<f64>,
    /// Gross combination weight class edges, t, ascending: class k is `(edge_{k-1}, edge_k]`, a last class
    /// `> edge_last`. Ours, after the EU maximum weights (Directive 96/53/EC: 18 t two-axle rigid, 26 t
    /// three-axle rigid, 40 t five-axle combination, 44 t intermodal) and the Nordic 60 t combinations.
    pub gcw_classes_t: Vec<f64>,
    /// Which variance decides the class (both are always reported).
    pub variance: VarianceBasis,
    /// The class range reported beside the class spans `[raw - f * noise, raw]`, f this factor: the ingest
    /// estimate covers white altitude noise only, slowly varying receiver bias adds about as much again
    /// (measured on the sample fleet, docs/classify.md). Ours.
    pub noise_band_factor: f64,
    /// Least share of the mission's grid cells with a finite grade for a topography class (ours).
    pub min_grade_coverage: f64,
    /// Least graded distance for a topography class, km (ours: a hill length is hundreds of metres).
    pub min_grade_km: f64,
    /// Fuse the raw GNSS fixes with the force-balance grade where the log has the CAN signals
    /// (`models::road::fused_grade`, docs/classify.md "Grade from the vehicle"); the class is then taken
    /// from the fused variance when its standard error is known. Ours.
    pub grade_fusion: bool,
}

impl Default for ClassifyConfig {
    fn default() -> Self {
        ClassifyConfig {
            distance_bins_km: vec![25.0, 50.0, 100.0, 200.0],
            duration_bins_h: vec![1.0, 2.0, 4.0, 8.0],
            speed_limit_bands_kmh: vec![50.0, 70.0, 90.0],
            gcw_classes_t: vec![18.0, 26.0, 40.0, 44.0, 60.0],
            variance: VarianceBasis::NoiseCorrected,
            noise_band_factor: 2.0,
            min_grade_coverage: 0.5,
            min_grade_km: 1.0,
            grade_fusion: true,
        }
    }
}

fn check_edges(what: &'static str, edges: &[f64]) -> Result<(), BevError> {
    let ok = !edges.is_empty() && edges.iter().all(|x| x.is_finite() && *x > 0.0) && edges.windows(2).all(|w| w[0] < w[1]);
    if ok {
        Ok(())
    } else {
        Err(BevError::Config { field: what, detail: format!("need at least one finite, positive, strictly ascending edge, got {edges:?}") })
    }
}

impl ClassifyConfig {
    /// Checks every field; run before any work.
    pub fn validate(&self) -> Result<(), BevError> {
        check_edges("distance_bins_km", &self.distance_bins_km)?;
        check_edges("duration_bins_h", &self.duration_bins_h)?;
        check_edges("speed_limit_bands_kmh", &self.speed_limit_bands_kmh)?;
        check_edges("gcw_classes_t", &self.gcw_classes_t)?;
        if !(self.noise_band_factor >= 0.0 && self.noise_band_factor.is_finite()) {
            return Err(BevError::Config { field: "noise_band_factor", detail: format!("must be finite and >= 0, got {}", self.noise_band_factor) });
        }
        if !(0.0..=1.0).contains(&self.min_grade_coverage) {
            return Err(BevError::Config { field: "min_grade_coverage", detail: format!("must be in 0..=1, got {}", self.min_grade_coverage) });
        }
        if !(self.min_grade_km >= 0.0 && self.min_grade_km.is_finite()) {
            return Err(BevError::Config { field: "min_grade_km", detail: format!("must be finite and >= 0, got {}", self.min_grade_km) });
        }
        Ok(())
    }
}

/// Bin of `x` for lower-inclusive edges `[e_{k-1}, e_k)`; `edges.len()` is the open last bin. NaN: None.
pub fn bin_lower_inclusive(edges: &[f64], x: f64) -> Option<usize> {
    if x.is_nan() {
        return None;
    }
    Some(edges.iter().position(|&e| x < e).unwrap_or(edges.len()))
}

/// Bin of `x` for upper-inclusive edges `(e_{k-1}, e_k]`; `edges.len()` is the open last bin. NaN: None.
pub fn bin_upper_inclusive(edges: &[f64], x: f64) -> Option<usize> {
    if x.is_nan() {
        return None;
    }
    Some(edges.iter().position(|&e| x <= e).unwrap_or(edges.len()))
}

fn num(x: f64) -> String {
    format!("{x}")
}

/// Labels of lower-inclusive bins: `0-25 km`, `25-50 km`, ..., `>=200 km`.
pub fn labels_lower_inclusive(edges: &[f64], unit: &str) -> Vec<String> {
    let mut out = Vec::with_capacity(edges.len() + 1);
    let mut lo = 0.0;
    for &e in edges {
        out.push(format!("{}-{} {unit}", num(lo), num(e)));
        lo = e;
    }
    out.push(format!(">={} {unit}", num(lo)));
    out
}

/// Labels of upper-inclusive bins: `<=50 km/h`, `50-70 km/h`, ..., `>90 km/h`.
pub fn labels_upper_inclusive(edges: &[f64], unit: &str) -> Vec<String> {
    let mut out = Vec::with_capacity(edges.len() + 1);
    for (k, &e) in edges.iter().enumerate() {
        out.push(if k == 0 { format!("<={} {unit}", num(e)) } else { format!("{}-{} {unit}", num(edges[k - 1]), num(e)) });
    }
    out.push(format!(">{} {unit}", num(edges[edges.len() - 1])));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_and_labels() {
        let e = [25.0, 50.0];
        assert_eq!(bin_lower_inclusive(&e, 0.0), Some(0));
        assert_eq!(bin_lower_inclusive(&e, 24.999), Some(0));
        assert_eq!(bin_lower_inclusive(&e, 25.0), Some(1));
        assert_eq!(bin_lower_inclusive(&e, 50.0), Some(2));
        assert_eq!(bin_lower_inclusive(&e, f64::NAN), None);
        assert_eq!(bin_upper_inclusive(&e, 25.0), Some(0));
        assert_eq!(bin_upper_inclusive(&e, 25.1), Some(1));
        assert_eq!(bin_upper_inclusive(&e, 51.0), Some(2));
        assert_eq!(labels_lower_inclusive(&e, "km"), ["0-25 km", "25-50 km", ">=50 km"]);
        assert_eq!(labels_upper_inclusive(&[50.0, 70.0], "km/h"), ["<=50 km/h", "50-70 km/h", ">70 km/h"]);
    }

    #[test]
    fn validate_rejects_bad_tables() {
        assert!(ClassifyConfig::default().validate().is_ok());
        let mut c = ClassifyConfig { distance_bins_km: vec![50.0, 25.0], ..Default::default() };
        assert!(c.validate().unwrap_err().to_string().contains("distance_bins_km"));
        c = ClassifyConfig { duration_bins_h: vec![], ..Default::default() };
        assert!(c.validate().is_err());
        c = ClassifyConfig { noise_band_factor: f64::NAN, ..Default::default() };
        assert!(c.validate().is_err());
        c = ClassifyConfig { min_grade_coverage: 1.5, ..Default::default() };
        assert!(c.validate().is_err());
        let t: Result<ClassifyConfig, _> = toml::from_str("distance_bins_km = [10, 20]\nbogus = 1\n");
        assert!(t.is_err());
        let t: ClassifyConfig = toml::from_str("distance_bins_km = [10, 20]\nvariance = \"raw\"\n").unwrap();
        assert_eq!(t.variance, VarianceBasis::Raw);
        assert_eq!(t.duration_bins_h, ClassifyConfig::default().duration_bins_h);
    }
}
