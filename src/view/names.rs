//! Readable series names with units from opcycle's snake-case names with a unit suffix
//! (`fuel_rate_lph` -> `fuel rate (l/h)`), and the distance lookup shared by the builders.

/// Unit suffixes of opcycle names, longest first where one is a suffix of another.
const UNITS: [(&str, &str); 26] = [
    ("_l_per_100km", "l/100 km"),
    ("_veh_per_km", "veh/km"),
    ("_veh_per_h", "veh/h"),
    ("_radps", "rad/s"),
    ("_pct2", "%^2"),
    ("_code", "code"),
    ("_kmh", "km/h"),
    ("_kmph", "km/h"),
    ("_mps", "m/s"),
    ("_lph", "l/h"),
    ("_kpa", "kPa"),
    ("_hpa", "hPa"),
    ("_rpm", "rpm"),
    ("_deg", "deg"),
    ("_1pm", "1/m"),
    ("_pct", "%"),
    ("_kg", "kg"),
    ("_kw", "kW"),
    ("_nm", "N m"),
    ("_km", "km"),
    ("_mm", "mm"),
    ("_c", "degC"),
    ("_m", "m"),
    ("_w", "W"),
    ("_l", "l"),
    ("_h", "h"),
];

/// `(words, unit)` of a name: `speed_limit_mps` -> (`speed limit`, `m/s`); unit empty when none.
pub fn split_unit(name: &str) -> (String, &'static str) {
    for (suffix, unit) in UNITS {
        if let Some(stem) = name.strip_suffix(suffix)
            && !stem.is_empty()
        {
            return (stem.replace('_', " "), unit);
        }
    }
    (name.replace('_', " "), "")
}

/// `words (unit)`, or `words` when there is no unit.
pub fn with_unit(words: &str, unit: &str) -> String {
    if unit.is_empty() { words.to_string() } else { format!("{words} ({unit})") }
}

/// The readable name of a snake-case name with a unit suffix.
pub fn readable(name: &str) -> String {
    let (w, u) = split_unit(name);
    with_unit(&w, u)
}

/// Distance at a time by linear interpolation over `(t ns, distance m)` knots sorted by time
/// (clamped at the ends); `None` without knots.
pub fn distance_at(knots: &[(u64, f64)], t: u64) -> Option<f64> {
    let first = knots.first()?;
    let last = knots.last()?;
    if t <= first.0 {
        return Some(first.1);
    }
    if t >= last.0 {
        return Some(last.1);
    }
    let i = knots.partition_point(|k| k.0 <= t);
    let (a, b) = (knots[i - 1], knots[i]);
    if b.0 == a.0 {
        return Some(a.1);
    }
    Some(a.1 + (b.1 - a.1) * (t - a.0) as f64 / (b.0 - a.0) as f64)
}

/// Whole metres of a distance for the distance timeline (`None` when not finite).
pub fn metres(d: f64) -> Option<i64> {
    if d.is_finite() { Some(d.round() as i64) } else { None }
}

/// A time in ns as a timeline value (`None` beyond i64).
pub fn nanos(t: u64) -> Option<i64> {
    i64::try_from(t).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_and_interpolation() {
        assert_eq!(readable("fuel_rate_lph"), "fuel rate (l/h)");
        assert_eq!(readable("speed_limit_mps"), "speed limit (m/s)");
        assert_eq!(readable("fuel_l_per_100km"), "fuel (l/100 km)");
        assert_eq!(readable("ambient_temp_c"), "ambient temp (degC)");
        assert_eq!(readable("observed"), "observed");
        assert_eq!(readable("draw_2_pct"), "draw 2 (%)");
        let k = [(10, 0.0), (20, 100.0), (30, 100.0)];
        assert_eq!(distance_at(&k, 15), Some(50.0));
        assert_eq!(distance_at(&k, 0), Some(0.0));
        assert_eq!(distance_at(&k, 99), Some(100.0));
        assert_eq!(distance_at(&k, 25), Some(100.0));
        assert_eq!(distance_at(&[], 5), None);
        assert_eq!(metres(12.6), Some(13));
        assert_eq!(metres(f64::NAN), None);
    }
}
