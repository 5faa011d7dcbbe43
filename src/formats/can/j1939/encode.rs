//! Encoders for the parameter groups [`super::decode_standard`] reads (sample-log generator, round-trip tests).
//!
//! Every encoder fills unused bytes with 0xFF (not available). A `None` parameter is encoded as not available
//! (all ones), a non-finite value as the error indicator (0xFE in the top byte), and a finite value is rounded to
//! the nearest raw step and clamped into the valid range of the parameter (SAE J1939-71 parameter ranges).

/// Raw value for an `n`-byte parameter (`n` in 1, 2, 4): see the module doc.
fn raw(value: Option<f64>, factor: f64, offset: f64, bytes: u32) -> u32 {
    let top_shift = 8 * (bytes - 1);
    let all_ones = if bytes >= 4 { u32::MAX } else { (1u32 << (8 * bytes)) - 1 };
    let max_valid = (0xFAu32 << top_shift) | ((1u32 << top_shift) - 1);
    match value {
        None => all_ones,
        Some(v) if !v.is_finite() => (0xFEu32 << top_shift) | ((1u32 << top_shift) - 1),
        Some(v) => {
            let r = ((v - offset) / factor).round();
            if r <= 0.0 {
                0
            } else if r >= f64::from(max_valid) {
                max_valid
            } else {
                // In range 0 < r < max_valid <= u32::MAX, so the cast is exact.
                r as u32
            }
        }
    }
}

/// Writes the `bytes` low bytes of `v` little-endian at 1-based byte `n` of `frame`.
fn put(frame: &mut [u8; 8], n: usize, v: u32, bytes: usize) {
    for (i, b) in v.to_le_bytes().iter().take(bytes).enumerate() {
        if let Some(slot) = frame.get_mut(n - 1 + i) {
            *slot = *b;
        }
    }
}

/// CCVS1 (PGN 65265): SPN 84 wheel-based vehicle speed, given in m/s, sent as 1/256 km/h in bytes 2-3.
pub fn encode_ccvs1(speed_mps: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 2, raw(speed_mps.map(|v| v * 3.6), 1.0 / 256.0, 0.0, 2), 2);
    f
}

/// EEC1 (PGN 61444): SPN 512 driver's demand torque % (byte 2), SPN 513 actual engine torque % (byte 3),
/// both 1 %/bit offset -125; SPN 190 engine speed, 0.125 rpm/bit (bytes 4-5).
pub fn encode_eec1(engine_speed_rpm: Option<f64>, actual_torque_pct: Option<f64>, driver_demand_torque_pct: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 2, raw(driver_demand_torque_pct, 1.0, -125.0, 1), 1);
    put(&mut f, 3, raw(actual_torque_pct, 1.0, -125.0, 1), 1);
    put(&mut f, 4, raw(engine_speed_rpm, 0.125, 0.0, 2), 2);
    f
}

/// LFE1 (PGN 65266): SPN 183 engine fuel rate, 0.05 L/h per bit (bytes 1-2).
pub fn encode_lfe1(fuel_rate_lph: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 1, raw(fuel_rate_lph, 0.05, 0.0, 2), 2);
    f
}

/// AMB (PGN 65269): SPN 108 barometric pressure, 0.5 kPa/bit (byte 1); SPN 171 ambient air temperature,
/// 0.03125 C/bit offset -273 (bytes 4-5).
pub fn encode_amb(barometric_pressure_kpa: Option<f64>, ambient_temp_c: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 1, raw(barometric_pressure_kpa, 0.5, 0.0, 1), 1);
    put(&mut f, 4, raw(ambient_temp_c, 0.03125, -273.0, 2), 2);
    f
}

/// VP (PGN 65267): SPN 584 latitude (bytes 1-4) and SPN 585 longitude (bytes 5-8), 1e-7 deg/bit offset -210.
pub fn encode_vp(latitude_deg: Option<f64>, longitude_deg: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 1, raw(latitude_deg, 1e-7, -210.0, 4), 4);
    put(&mut f, 5, raw(longitude_deg, 1e-7, -210.0, 4), 4);
    f
}

/// VDHR (PGN 65217): SPN 917 high-resolution total vehicle distance, 5 m/bit (bytes 1-4); trip distance
/// (SPN 918, bytes 5-8) is left not available.
pub fn encode_vdhr(total_distance_m: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 1, raw(total_distance_m, 5.0, 0.0, 4), 4);
    f
}

/// CVW (PGN 65136): SPN 1760 gross combination vehicle weight, 10 kg/bit (bytes 3-4); powered vehicle weight
/// (SPN 1585, bytes 1-2) is left not available.
pub fn encode_cvw(combination_weight_kg: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 3, raw(combination_weight_kg, 10.0, 0.0, 2), 2);
    f
}

/// ETC2 (PGN 61445): SPN 523 transmission current gear, offset -125 (byte 4); negative = reverse, 0 = neutral.
/// Park is never encoded (see [`super::GEAR_PARK_RAW`]).
pub fn encode_etc2(current_gear: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 4, raw(current_gear, 1.0, -125.0, 1), 1);
    f
}

/// VDC2 (PGN 61449): SPN 1808 yaw rate, 1/8192 rad/s per bit offset -3.92 (bytes 4-5).
pub fn encode_vdc2(yaw_rate_radps: Option<f64>) -> [u8; 8] {
    let mut f = [0xFF; 8];
    put(&mut f, 4, raw(yaw_rate_radps, 1.0 / 8192.0, -3.92, 2), 2);
    f
}
