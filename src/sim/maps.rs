//! Engine maps and driver limits from VECTO CSV files: fuel map (`.vmap`), full-load and drag curve
//! (`.vfld`) and the driver's acceleration limits (`.vacc`). Parsing is from `&str`; no file I/O.
//!
//! Interpolation of the fuel map (method, documented as asked): VECTO fuel maps are measured along
//! engine-speed lines (every row of one line shares the same rpm, e.g. 560, 600, 800, ... 2100 rpm for
//! the generic 40 t engine). At a query (n, T) the map is interpolated linearly in torque along the two
//! speed lines that bracket n, and the two results are blended linearly in n. Outside the map the query
//! is clamped: n to [first line, last line], T to the torque range of each line. This needs no
//! triangulation, is exact at measured points, continuous, and monotone in T where the map is.

use super::SimError;

/// Parses a numeric CSV text with one header line (skipped), optional UTF-8 BOM, `#` comments and
/// at least `min_cols` numeric columns. Returns rows of the first `min_cols` values.
pub(crate) fn parse_numeric_csv(text: &str, what: &'static str, min_cols: usize) -> Result<Vec<Vec<f64>>, SimError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rows = Vec::new();
    let mut header_seen = false;
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() < min_cols {
            return Err(SimError::Csv { what, line: i + 1, msg: format!("expected {min_cols} fields, found {}", fields.len()) });
        }
        let mut row = Vec::with_capacity(min_cols);
        for f in &fields[..min_cols] {
            let v: f64 = f.parse().map_err(|_| SimError::Csv { what, line: i + 1, msg: format!("`{f}` is not a number") })?;
            if !v.is_finite() {
                return Err(SimError::Csv { what, line: i + 1, msg: format!("`{f}` is not finite") });
            }
            row.push(v);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(SimError::Csv { what, line: 0, msg: "no data rows".into() });
    }
    Ok(rows)
}

/// Linear interpolation in a table sorted by x; clamps outside.
pub(crate) fn interp_clamped(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return f64::NAN;
    }
    if n == 1 || x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let j = xs[..n].partition_point(|&v| v <= x).clamp(1, n - 1);
    let (x0, x1, y0, y1) = (xs[j - 1], xs[j], ys[j - 1], ys[j]);
    if x1 <= x0 {
        return y1;
    }
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// One engine-speed line of the fuel map.
#[derive(Clone, Debug, PartialEq)]
struct SpeedLine {
    rpm: f64,
    torque_nm: Vec<f64>,
    fuel_gph: Vec<f64>,
}

/// VECTO engine fuel map: fuel mass flow (g/h) over engine speed (rpm) and torque (Nm).
#[derive(Clone, Debug, PartialEq)]
pub struct FuelMap {
    lines: Vec<SpeedLine>,
}

impl FuelMap {
    /// Parses a `.vmap` text: columns engine speed [rpm], torque [Nm], fuel consumption [g/h].
    /// Rows of equal speed form a speed line; each needs distinct torques and fuel `>= 0`.
    pub fn parse(text: &str) -> Result<FuelMap, SimError> {
        let rows = parse_numeric_csv(text, "fuel map (.vmap)", 3)?;
        let mut pts: Vec<(f64, f64, f64)> = rows.iter().map(|r| (r[0], r[1], r[2])).collect();
        if let Some(p) = pts.iter().find(|p| p.0 <= 0.0 || p.2 < 0.0) {
            return Err(SimError::BadParam { what: "fuel map", msg: format!("point {p:?}: speed must be > 0 and fuel >= 0") });
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let mut lines: Vec<SpeedLine> = Vec::new();
        for (n, t, f) in pts {
            match lines.last_mut() {
                Some(l) if (l.rpm - n).abs() < 1e-3 => {
                    if l.torque_nm.last().is_some_and(|&lt| (lt - t).abs() < 1e-9) {
                        return Err(SimError::BadParam { what: "fuel map", msg: format!("duplicate point at {n} rpm, {t} Nm") });
                    }
                    l.torque_nm.push(t);
                    l.fuel_gph.push(f);
                }
                _ => lines.push(SpeedLine { rpm: n, torque_nm: vec![t], fuel_gph: vec![f] }),
            }
        }
        Ok(FuelMap { lines })
    }

    /// Fuel mass flow in g/h at `rpm` and `torque_nm` (see the module doc for the method; clamped).
    pub fn fuel_gph(&self, rpm: f64, torque_nm: f64) -> f64 {
        let ls = &self.lines;
        let Some(first) = ls.first() else { return 0.0 };
        let on_line = |l: &SpeedLine| interp_clamped(&l.torque_nm, &l.fuel_gph, torque_nm).max(0.0);
        if ls.len() == 1 || rpm <= first.rpm {
            return on_line(first);
        }
        let last = &ls[ls.len() - 1];
        if rpm >= last.rpm {
            return on_line(last);
        }
        let j = ls.partition_point(|l| l.rpm <= rpm).clamp(1, ls.len() - 1);
        let (a, b) = (&ls[j - 1], &ls[j]);
        let w = (rpm - a.rpm) / (b.rpm - a.rpm);
        on_line(a) * (1.0 - w) + on_line(b) * w
    }

    /// Speed range covered by the map, rpm.
    pub fn rpm_range(&self) -> (f64, f64) {
        match (self.lines.first(), self.lines.last()) {
            (Some(a), Some(b)) => (a.rpm, b.rpm),
            _ => (0.0, 0.0),
        }
    }
}

/// Full-load and drag torque over engine speed (`.vfld`), linearly interpolated and clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct FullLoadCurve {
    /// Engine speeds, rpm, increasing.
    pub rpm: Vec<f64>,
    /// Full-load (maximum) torque, Nm.
    pub full_nm: Vec<f64>,
    /// Drag (motoring) torque, Nm, negative.
    pub drag_nm: Vec<f64>,
}

impl FullLoadCurve {
    /// Parses a `.vfld` text: columns speed [rpm], full-load torque [Nm], drag torque [Nm] (, PT1 [s]).
    pub fn parse(text: &str) -> Result<FullLoadCurve, SimError> {
        let rows = parse_numeric_csv(text, "full-load curve (.vfld)", 3)?;
        let mut c = FullLoadCurve { rpm: vec![], full_nm: vec![], drag_nm: vec![] };
        for r in rows {
            if c.rpm.last().is_some_and(|&p| r[0] <= p) {
                return Err(SimError::BadParam {
                    what: "full-load curve",
                    msg: format!("speeds must increase, {} follows {:?}", r[0], c.rpm.last()),
                });
            }
            c.rpm.push(r[0]);
            c.full_nm.push(r[1].max(0.0));
            c.drag_nm.push(-r[2].abs());
        }
        Ok(c)
    }

    /// Full-load torque at `rpm`, Nm.
    pub fn full_nm(&self, rpm: f64) -> f64 {
        interp_clamped(&self.rpm, &self.full_nm, rpm)
    }

    /// Drag torque at `rpm`, Nm (negative).
    pub fn drag_nm(&self, rpm: f64) -> f64 {
        interp_clamped(&self.rpm, &self.drag_nm, rpm)
    }

    /// Largest full-load torque, Nm: used as the J1939 engine reference torque (SPN 544).
    pub fn max_torque_nm(&self) -> f64 {
        self.full_nm.iter().copied().fold(0.0, f64::max)
    }

    /// Highest speed of the curve, rpm.
    pub fn max_rpm(&self) -> f64 {
        self.rpm.last().copied().unwrap_or(0.0)
    }
}

/// VECTO driver acceleration and deceleration limits over speed (`.vacc`).
#[derive(Clone, Debug, PartialEq)]
pub struct AccelLimits {
    /// Speeds, m/s, increasing.
    pub speed_mps: Vec<f64>,
    /// Maximum acceleration, m/s^2 (> 0).
    pub accel_mps2: Vec<f64>,
    /// Maximum deceleration magnitude, m/s^2 (> 0; the file gives it negative).
    pub decel_mps2: Vec<f64>,
}

impl AccelLimits {
    /// Parses a `.vacc` text: columns v [km/h], acc [m/s^2], dec [m/s^2] (negative).
    pub fn parse(text: &str) -> Result<AccelLimits, SimError> {
        let rows = parse_numeric_csv(text, "acceleration limits (.vacc)", 3)?;
        let mut a = AccelLimits { speed_mps: vec![], accel_mps2: vec![], decel_mps2: vec![] };
        for r in rows {
            let v = r[0] / 3.6;
            if a.speed_mps.last().is_some_and(|&p| v <= p) || r[1] <= 0.0 || r[2] >= 0.0 {
                return Err(SimError::BadParam { what: "acceleration limits", msg: format!("row {r:?}: speeds must increase, acc > 0, dec < 0") });
            }
            a.speed_mps.push(v);
            a.accel_mps2.push(r[1]);
            a.decel_mps2.push(-r[2]);
        }
        Ok(a)
    }

    /// Maximum acceleration at `v_mps`, m/s^2.
    pub fn accel_max(&self, v_mps: f64) -> f64 {
        interp_clamped(&self.speed_mps, &self.accel_mps2, v_mps)
    }

    /// Maximum deceleration magnitude at `v_mps`, m/s^2.
    pub fn decel_max(&self, v_mps: f64) -> f64 {
        interp_clamped(&self.speed_mps, &self.decel_mps2, v_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = "n,T,fc\n600,0,1000\n600,1000,11000\n1000,0,3000\n1000,2000,43000\n";

    #[test]
    fn fuel_map_exact_at_points_and_blends() {
        let m = FuelMap::parse(MAP).unwrap();
        assert_eq!(m.fuel_gph(600.0, 0.0), 1000.0);
        assert_eq!(m.fuel_gph(1000.0, 2000.0), 43000.0);
        // midway in torque on the 600 line
        assert!((m.fuel_gph(600.0, 500.0) - 6000.0).abs() < 1e-9);
        // midway in speed at 0 Nm
        assert!((m.fuel_gph(800.0, 0.0) - 2000.0).abs() < 1e-9);
        // at 800 rpm, 1000 Nm: 600 line gives 11000, 1000 line gives 23000 -> 17000
        assert!((m.fuel_gph(800.0, 1000.0) - 17000.0).abs() < 1e-9);
        // clamped outside
        assert_eq!(m.fuel_gph(100.0, 5000.0), 11000.0);
        assert_eq!(m.fuel_gph(3000.0, -100.0), 3000.0);
        assert!(FuelMap::parse("n,T,fc\n600,0,1\n600,0,2\n").is_err());
    }

    #[test]
    fn vacc_and_vfld() {
        let a = AccelLimits::parse("v,acc,dec\n0,1,-1\n25,1,-1\n50,0.642857143,-1\n60,0.5,-0.5\n120,0.5,-0.5\n").unwrap();
        assert_eq!(a.accel_max(10.0 / 3.6), 1.0);
        assert!((a.decel_max(55.0 / 3.6) - 0.75).abs() < 1e-9);
        assert_eq!(a.decel_max(100.0), 0.5);
        let f = FullLoadCurve::parse("n,M,drag,pt1\n600,1000,-100,0.6\n1000,2000,-150,0.6\n").unwrap();
        assert_eq!(f.full_nm(800.0), 1500.0);
        assert_eq!(f.drag_nm(2000.0), -150.0);
        assert_eq!(f.max_torque_nm(), 2000.0);
        assert!(FullLoadCurve::parse("n,M,drag\n600,1,-1\n600,1,-1\n").is_err());
    }
}
