//! Physical quantities of the estimate stages' inputs: accepted units, conversion to the
//! canonical unit, and the default plausible range (values outside it are dropped with a warning).

/// A quantity read from a station or detector record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Air temperature, canonical deg C.
    Temperature,
    /// Relative humidity, canonical %.
    RelativeHumidity,
    /// Atmospheric (sea-level) pressure, canonical hPa.
    Pressure,
    /// Precipitation amount in one sample interval, canonical mm.
    Precipitation,
    /// Wind speed, canonical m/s.
    WindSpeed,
    /// Wind direction (from), canonical deg.
    Direction,
    /// Traffic density, canonical veh/km (per lane).
    Density,
    /// Traffic speed, canonical km/h.
    TrafficSpeed,
    /// Traffic flow, canonical veh/h (per lane).
    Flow,
}

impl Quantity {
    /// The canonical unit.
    pub fn canonical(self) -> &'static str {
        match self {
            Quantity::Temperature => "degC",
            Quantity::RelativeHumidity => "%",
            Quantity::Pressure => "hPa",
            Quantity::Precipitation => "mm",
            Quantity::WindSpeed => "m/s",
            Quantity::Direction => "deg",
            Quantity::Density => "veh/km",
            Quantity::TrafficSpeed => "km/h",
            Quantity::Flow => "veh/h",
        }
    }

    /// Accepted unit names with (factor, offset): canonical = factor * value + offset.
    pub fn units(self) -> &'static [(&'static str, f64, f64)] {
        const F: f64 = 5.0 / 9.0;
        match self {
            Quantity::Temperature => &[("degC", 1.0, 0.0), ("C", 1.0, 0.0), ("degF", F, -32.0 * F), ("F", F, -32.0 * F), ("K", 1.0, -273.15)],
            Quantity::RelativeHumidity => &[("%", 1.0, 0.0), ("fraction", 100.0, 0.0)],
            Quantity::Pressure => {
                &[("hPa", 1.0, 0.0), ("mbar", 1.0, 0.0), ("kPa", 10.0, 0.0), ("Pa", 0.01, 0.0), ("inHg", 33.863_886_666_666_67, 0.0)]
            }
            Quantity::Precipitation => &[("mm", 1.0, 0.0), ("cm", 10.0, 0.0), ("in", 25.4, 0.0)],
            Quantity::WindSpeed => &[("m/s", 1.0, 0.0), ("km/h", 1.0 / 3.6, 0.0), ("mph", 0.447_04, 0.0), ("kn", 1852.0 / 3600.0, 0.0)],
            // `compass`: text points N, NNE, .. NNW (CSV only, see [`parse_compass`]).
            Quantity::Direction => &[("deg", 1.0, 0.0), ("compass", 1.0, 0.0)],
            Quantity::Density => &[("veh/km", 1.0, 0.0), ("veh/mi", 1.0 / 1.609_344, 0.0)],
            Quantity::TrafficSpeed => &[("km/h", 1.0, 0.0), ("mph", 1.609_344, 0.0), ("m/s", 3.6, 0.0)],
            Quantity::Flow => &[("veh/h", 1.0, 0.0), ("veh/min", 60.0, 0.0)],
        }
    }

    /// (factor, offset) of `unit`, or `None` when it is not accepted.
    pub fn conversion(self, unit: &str) -> Option<(f64, f64)> {
        self.units().iter().find(|u| u.0 == unit).map(|u| (u.1, u.2))
    }

    /// Names of the accepted units, for messages.
    pub fn unit_list(self) -> String {
        self.units().iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
    }

    /// Default plausible range in the canonical unit (inclusive). Outside it a value is a
    /// recording error, e.g. the 1048 mph (469 m/s) wind at EWR on 2013-02-12.
    pub fn plausible(self) -> (f64, f64) {
        match self {
            Quantity::Temperature => (-90.0, 60.0),
            Quantity::RelativeHumidity => (0.0, 100.0),
            Quantity::Pressure => (850.0, 1090.0),
            Quantity::Precipitation => (0.0, 400.0),
            Quantity::WindSpeed => (0.0, 75.0),
            Quantity::Direction => (0.0, 360.0),
            Quantity::Density => (0.0, 250.0),
            Quantity::TrafficSpeed => (0.0, 250.0),
            Quantity::Flow => (0.0, 4000.0),
        }
    }
}

/// The unit name of wind directions written as compass text.
pub const COMPASS: &str = "compass";

/// A wind direction written as compass text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Compass {
    /// One of the 16 points, as the direction the wind blows from, deg (N = 0, NNE = 22.5, .., NNW = 337.5).
    Deg(f64),
    /// `VRB`: variable direction (no single direction; read as missing).
    Variable,
    /// `calm` (also `C`, `CLM`): no wind, no direction (read as missing; the speed says calm).
    Calm,
}

/// The 16 compass points in clockwise order from north, 22.5 deg apart.
const POINTS: [&str; 16] = ["N", "NNE", "NE", "ENE", "E", "ESE", "SE", "SSE", "S", "SSW", "SW", "WSW", "W", "WNW", "NW", "NNW"];

/// Reads compass text as station and air-quality exports write it (case-insensitive): the 16
/// points `N`, `NNE`, .., `NNW`; `VRB` (variable); `calm`, `C` or `CLM`. `None` for anything else.
pub fn parse_compass(text: &str) -> Option<Compass> {
    let t = text.trim().to_ascii_uppercase();
    if let Some(k) = POINTS.iter().position(|p| *p == t) {
        return Some(Compass::Deg(22.5 * k as f64));
    }
    match t.as_str() {
        "VRB" => Some(Compass::Variable),
        "CALM" | "C" | "CLM" => Some(Compass::Calm),
        _ => None,
    }
}

/// Relative humidity (%) from air temperature and dew point (deg C) by the Magnus formula
/// e_s(T) = 6.1094 exp(17.625 T / (T + 243.04)) hPa with the constants of Alduchov and Eskridge
/// (1996, J. Appl. Meteor. 35, 601-609, their eq. 21, "AERK", for -40..50 deg C over water):
/// RH = 100 e_s(T_d) / e_s(T).
pub fn magnus_rh_pct(temp_c: f64, dew_point_c: f64) -> f64 {
    const B: f64 = 17.625;
    const C: f64 = 243.04;
    100.0 * (B * dew_point_c / (C + dew_point_c) - B * temp_c / (C + temp_c)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions() {
        let (f, o) = Quantity::Temperature.conversion("degF").unwrap();
        assert!((f * 212.0 + o - 100.0).abs() < 1e-12 && (f * 32.0 + o).abs() < 1e-12);
        let (f, _) = Quantity::WindSpeed.conversion("mph").unwrap();
        assert!(f * 1048.36 > Quantity::WindSpeed.plausible().1);
        assert_eq!(Quantity::Precipitation.conversion("in"), Some((25.4, 0.0)));
        assert!(Quantity::Pressure.conversion("psi").is_none());
    }

    #[test]
    fn compass_and_dew_point() {
        assert_eq!(parse_compass("N"), Some(Compass::Deg(0.0)));
        assert_eq!(parse_compass(" nne "), Some(Compass::Deg(22.5)));
        assert_eq!(parse_compass("SW"), Some(Compass::Deg(225.0)));
        assert_eq!(parse_compass("NNW"), Some(Compass::Deg(337.5)));
        assert_eq!(parse_compass("VRB"), Some(Compass::Variable));
        assert_eq!(parse_compass("Calm"), Some(Compass::Calm));
        assert_eq!(parse_compass("NWN"), None);
        assert_eq!(parse_compass("270"), None);
        // Saturation: RH 100 % when the dew point equals the temperature.
        assert!((magnus_rh_pct(12.3, 12.3) - 100.0).abs() < 1e-12);
        // Against the IAPWS saturation pressure over liquid water (Wagner and Pruss 2002, eq. 2.5),
        // an independent formula: Alduchov and Eskridge give Magnus-AERK relative errors of e_s below
        // 0.4 % over -40..50 deg C, and the ratio of two such values is within 0.1 %RH here.
        let iapws = |t_c: f64| {
            let (tc, pc) = (647.096, 22.064e6);
            let t = t_c + 273.15;
            let x = 1.0 - t / tc;
            let a = [-7.85951783, 1.84408259, -11.7866497, 22.6807411, -15.9618719, 1.80122502];
            pc * (tc / t * (a[0] * x + a[1] * x.powf(1.5) + a[2] * x.powi(3) + a[3] * x.powf(3.5) + a[4] * x.powi(4) + a[5] * x.powf(7.5))).exp()
        };
        for (t, td) in [(20.0, 10.0), (30.0, 20.0), (0.0, -5.0), (-10.0, -15.0), (35.0, 30.0)] {
            let want = 100.0 * iapws(td) / iapws(t);
            assert!((magnus_rh_pct(t, td) - want).abs() < 0.1, "{t} {td}: {} vs {want}", magnus_rh_pct(t, td));
        }
    }
}
