//! The bundled VECTO data (`data/vecto/`: cycles via TUMFTM/TruckBatteryDesign, vehicles via
//! CLIMA-VECTO/vecto-sim; EUPL-1.1) and the one check of the cycles' grade variance.
#![allow(dead_code)]

use opcycle::formats::vecto::{VectoPoint, parse_vdri};

/// The three mission cycles and their distance-weighted grade variance in the design notes (sect. 6),
/// %^2, to 2 decimals.
pub const NOTES_GRADE_VARIANCE: [(&str, f64); 3] = [("LongHaul", 2.36), ("RegionalDelivery", 3.06), ("UrbanDelivery", 5.03)];

/// A file of `data/vecto/` as text (read lossily: Truck.vacc has a Latin-1 byte in its header).
pub fn text(rel: &str) -> String {
    super::data_text(&format!("vecto/{rel}"))
}

/// The points of `cycles/<name>.vdri`.
pub fn cycle(name: &str) -> Vec<VectoPoint> {
    parse_vdri(&text(&format!("cycles/{name}.vdri"))).unwrap_or_else(|e| panic!("{name}.vdri: {e}"))
}

/// Distance-weighted mean and population variance of a piecewise-constant profile, `values[i]` held on
/// `[s_m[i], s_m[i+1])` (the last value only ends the profile), computed here directly and not by the
/// code under test: sum(ds g) / sum(ds), sum(ds g^2) / sum(ds) - mean^2.
pub fn profile_moments(s_m: &[f64], values: &[f64]) -> (f64, f64) {
    assert_eq!(s_m.len(), values.len());
    let (mut w, mut m1, mut m2) = (0.0, 0.0, 0.0);
    for i in 1..s_m.len() {
        let ds = s_m[i] - s_m[i - 1];
        assert!(ds >= 0.0, "profile goes backwards at {i}");
        w += ds;
        m1 += ds * values[i - 1];
        m2 += ds * values[i - 1] * values[i - 1];
    }
    assert!(w > 0.0, "profile of zero length");
    (m1 / w, m2 / w - (m1 / w).powi(2))
}

/// The cycle's distance-weighted grade variance, %^2, checked against the notes' figure within 0.01
/// (their rounding to 2 decimals; RegionalDelivery gives 3.0545 with the forward step used here, 3.0560
/// if each grade is held over the step before it, which is the notes' 3.06).
pub fn grade_variance(name: &str) -> f64 {
    let p = cycle(name);
    let s: Vec<f64> = p.iter().map(|x| x.s_m).collect();
    let g: Vec<f64> = p.iter().map(|x| x.grade_pct).collect();
    let (_, var) = profile_moments(&s, &g);
    let want = NOTES_GRADE_VARIANCE.iter().find(|c| c.0 == name).unwrap_or_else(|| panic!("{name}: not in the notes")).1;
    assert!((var - want).abs() < 0.01, "{name}: distance-weighted grade variance {var} vs the notes' {want}");
    var
}
