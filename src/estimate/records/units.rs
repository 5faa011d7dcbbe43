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
            Quantity::Direction => &[("deg", 1.0, 0.0)],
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
}
