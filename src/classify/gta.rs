//! GTA topography classes from the topography amplitude sigma_Y^2 (thesis Sect. 2.2, 2.5, Table 2.3).
//!
//! The GTA system (Edlund and Fryk 2004) defines FLAT, P-FLAT, HILLY and V-HILLY by how much of the distance
//! has slopes below 3, 6 and 9 % (thesis Sect. 2.2). For a zero-mean Gaussian AR(1) grade (eq. 2.22) those
//! criteria become bounds on the stationary variance sigma_Y^2 (eq. 2.24) alone, tabulated in Table 2.3
//! (Pettersson, Johannesson et al. 2019): a normal grade exceeds 3, 6, 9 % on 2 % of the distance at
//! sigma^2 = (a / 2.32635)^2 = 1.663, 6.652, 14.967 %^2 (design notes sect. 6). The table's rounded values
//! are used, with its inclusive lower boundaries: FLAT < 1.66 <= P-FLAT < 6.65 <= HILLY < 14.98 <= V-HILLY.

use serde::{Deserialize, Serialize};

/// Lower boundary of P-FLAT, %^2 (Table 2.3).
pub const P_FLAT_FROM_PCT2: f64 = 1.66;
/// Lower boundary of HILLY, %^2 (Table 2.3).
pub const HILLY_FROM_PCT2: f64 = 6.65;
/// Lower boundary of V-HILLY, %^2 (Table 2.3).
pub const V_HILLY_FROM_PCT2: f64 = 14.98;

/// A GTA topography class (thesis Sect. 2.2), ordered from flat to very hilly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum GtaClass {
    /// sigma_Y^2 < 1.66 %^2.
    #[serde(rename = "FLAT")]
    Flat,
    /// 1.66 <= sigma_Y^2 < 6.65 %^2.
    #[serde(rename = "P-FLAT")]
    PFlat,
    /// 6.65 <= sigma_Y^2 < 14.98 %^2.
    #[serde(rename = "HILLY")]
    Hilly,
    /// 14.98 %^2 <= sigma_Y^2.
    #[serde(rename = "V-HILLY")]
    VHilly,
}

impl GtaClass {
    /// Every class, flat to very hilly.
    pub const ALL: [GtaClass; 4] = [GtaClass::Flat, GtaClass::PFlat, GtaClass::Hilly, GtaClass::VHilly];

    /// The class of a topography amplitude sigma_Y^2 in %^2 (Table 2.3). `None` for NaN or a negative value.
    pub fn from_variance(variance_pct2: f64) -> Option<GtaClass> {
        if variance_pct2.is_nan() || variance_pct2 < 0.0 {
            return None;
        }
        Some(if variance_pct2 < P_FLAT_FROM_PCT2 {
            GtaClass::Flat
        } else if variance_pct2 < HILLY_FROM_PCT2 {
            GtaClass::PFlat
        } else if variance_pct2 < V_HILLY_FROM_PCT2 {
            GtaClass::Hilly
        } else {
            GtaClass::VHilly
        })
    }

    /// The name as the thesis writes it (`FLAT`, `P-FLAT`, `HILLY`, `V-HILLY`).
    pub fn name(self) -> &'static str {
        match self {
            GtaClass::Flat => "FLAT",
            GtaClass::PFlat => "P-FLAT",
            GtaClass::Hilly => "HILLY",
            GtaClass::VHilly => "V-HILLY",
        }
    }

    /// Inverse of [`GtaClass::name`].
    pub fn from_name(name: &str) -> Option<GtaClass> {
        GtaClass::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Position in [`GtaClass::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The class's variance interval `[from, to)`, %^2 (Table 2.3).
    pub fn interval_pct2(self) -> (f64, f64) {
        match self {
            GtaClass::Flat => (0.0, P_FLAT_FROM_PCT2),
            GtaClass::PFlat => (P_FLAT_FROM_PCT2, HILLY_FROM_PCT2),
            GtaClass::Hilly => (HILLY_FROM_PCT2, V_HILLY_FROM_PCT2),
            GtaClass::VHilly => (V_HILLY_FROM_PCT2, f64::INFINITY),
        }
    }
}

impl std::fmt::Display for GtaClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2.3's boundaries are inclusive from below: just below each threshold is the lower class, the
    /// threshold itself the upper one.
    #[test]
    fn exact_boundaries() {
        let below = |x: f64| x.next_down();
        assert_eq!(GtaClass::from_variance(0.0), Some(GtaClass::Flat));
        assert_eq!(GtaClass::from_variance(below(1.66)), Some(GtaClass::Flat));
        assert_eq!(GtaClass::from_variance(1.66), Some(GtaClass::PFlat));
        assert_eq!(GtaClass::from_variance(below(6.65)), Some(GtaClass::PFlat));
        assert_eq!(GtaClass::from_variance(6.65), Some(GtaClass::Hilly));
        assert_eq!(GtaClass::from_variance(below(14.98)), Some(GtaClass::Hilly));
        assert_eq!(GtaClass::from_variance(14.98), Some(GtaClass::VHilly));
        assert_eq!(GtaClass::from_variance(1e9), Some(GtaClass::VHilly));
        assert_eq!(GtaClass::from_variance(f64::INFINITY), Some(GtaClass::VHilly));
        assert_eq!(GtaClass::from_variance(f64::NAN), None);
        assert_eq!(GtaClass::from_variance(-1e-12), None);
        // A "just below" a hundredth away too, as a user would type it.
        assert_eq!(GtaClass::from_variance(1.659), Some(GtaClass::Flat));
        assert_eq!(GtaClass::from_variance(6.649), Some(GtaClass::PFlat));
        assert_eq!(GtaClass::from_variance(14.979), Some(GtaClass::Hilly));
    }

    /// The table's values are the 2 %-exceedance variances of 3, 6, 9 % grade, rounded (notes sect. 6).
    #[test]
    fn thresholds_follow_from_the_gta_criteria() {
        let z98 = 2.326_347_874; // standard normal 0.99 quantile: |Y| > a on 2 % of the distance.
        for (a, t) in [(3.0, P_FLAT_FROM_PCT2), (6.0, HILLY_FROM_PCT2), (9.0, V_HILLY_FROM_PCT2)] {
            let v: f64 = (a / z98) * (a / z98);
            assert!((v - t).abs() < 0.015, "{a} %: {v} vs {t}");
        }
        for c in GtaClass::ALL {
            assert_eq!(GtaClass::from_name(c.name()), Some(c));
            let (lo, _) = c.interval_pct2();
            assert_eq!(GtaClass::from_variance(lo), Some(c));
        }
    }
}
