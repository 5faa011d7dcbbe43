//! VECTO CSV maps: fuel map (`.vmap`), full-load curve (`.vfld`) and acceleration limits (`.vacc`) through
//! their parsers, then looked up inside, at and beyond their ranges.
#![no_main]

use libfuzzer_sys::fuzz_target;
use opcycle::sim::{AccelLimits, FuelMap, FullLoadCurve};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(m) = FuelMap::parse(text) {
        let (lo, hi) = m.rpm_range();
        for rpm in [lo, hi, 0.5 * (lo + hi), lo - 100.0, hi + 100.0, f64::NAN] {
            for tq in [-1e3, 0.0, 250.0, 1e5, f64::NAN] {
                let _ = m.fuel_gph(rpm, tq);
            }
        }
    }
    if let Ok(c) = FullLoadCurve::parse(text) {
        let top = c.max_rpm();
        for rpm in [0.0, 600.0, top, top + 1.0, f64::NAN] {
            let _ = (c.full_nm(rpm), c.drag_nm(rpm));
        }
        let _ = c.max_torque_nm();
    }
    if let Ok(a) = AccelLimits::parse(text) {
        for v in [0.0, 10.0, 1e9, -1.0, f64::NAN] {
            let _ = (a.accel_max(v), a.decel_max(v));
        }
    }
});
