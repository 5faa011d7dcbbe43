//! SAE J1939 encoders for the sample generator (written independently of the ingest decoders).
//!
//! Layout and scaling per SAE J1939-71 (byte numbers 1-based as in the standard; little-endian;
//! bytes and bit fields the generator does not simulate are sent as "not available", all ones).
//! Checked against a public J1939 signal table derived from a DBC (nelisbrink/TopDrywer
//! `signals_j1939.h`: EEC1, EEC2, EEC3, ETC2, LFE, AMB, VDC2, EBC1, CCVS, EBC2 start bits and scalings
//! agree with the ones below) and, for CVW, a J1939 C header (SPN 1585 bytes 1-2, SPN 1760 bytes 3-4,
//! 10 kg/bit); the CSS Electronics demo DBC in `data/can/css/` agrees for SPN 190 and SPN 84.

/// Preferred source addresses (J1939 Appendix B) used by the generator.
pub mod sa {
    /// Engine #1.
    pub const ENGINE: u8 = 0x00;
    /// Transmission #1.
    pub const TRANSMISSION: u8 = 0x03;
    /// Brakes - system controller (EBS).
    pub const BRAKES: u8 = 0x0B;
    /// Retarder, driveline.
    pub const RETARDER: u8 = 0x10;
    /// Instrument cluster #1.
    pub const INSTRUMENT_CLUSTER: u8 = 0x17;
    /// Vehicle navigation (GNSS).
    pub const NAVIGATION: u8 = 0x1C;
    /// Body controller.
    pub const BODY: u8 = 0x21;
    /// Management computer #1 (fleet telematics).
    pub const MANAGEMENT: u8 = 0x27;
    /// Tachograph.
    pub const TACHOGRAPH: u8 = 0xEE;
}

/// PGNs used by the generator.
pub mod pgn {
    /// Electronic Engine Controller 1.
    pub const EEC1: u32 = 61444;
    /// Electronic Engine Controller 2.
    pub const EEC2: u32 = 61443;
    /// Electronic Engine Controller 3.
    pub const EEC3: u32 = 65247;
    /// Cruise Control/Vehicle Speed 1.
    pub const CCVS1: u32 = 65265;
    /// Fuel Economy (Liquid).
    pub const LFE1: u32 = 65266;
    /// Electronic Transmission Controller 1.
    pub const ETC1: u32 = 61442;
    /// Electronic Transmission Controller 2.
    pub const ETC2: u32 = 61445;
    /// Vehicle Dynamic Stability Control 2.
    pub const VDC2: u32 = 61449;
    /// Electronic Brake Controller 1.
    pub const EBC1: u32 = 61441;
    /// Wheel Speed Information (EBC2).
    pub const EBC2: u32 = 65215;
    /// Ambient Conditions.
    pub const AMB: u32 = 65269;
    /// High Resolution Vehicle Distance.
    pub const VDHR: u32 = 65217;
    /// Vehicle Position.
    pub const VP: u32 = 65267;
    /// Combination Vehicle Weight.
    pub const CVW: u32 = 65136;
    /// Engine Temperature 1.
    pub const ET1: u32 = 65262;
    /// Fuel Consumption (Liquid).
    pub const LFC: u32 = 65257;
    /// Vehicle Electrical Power 1.
    pub const VEP1: u32 = 65271;
    /// Dash Display.
    pub const DD: u32 = 65276;
    /// Inlet/Exhaust Conditions 1.
    pub const IC1: u32 = 65270;
    /// High Resolution Wheel Speed.
    pub const HRW: u32 = 65134;
    /// Electronic Retarder Controller 1.
    pub const ERC1: u32 = 61440;
    /// Tachograph.
    pub const TCO1: u32 = 65132;
}

/// 29-bit J1939 identifier: priority (3 bits), PGN (18 bits, PDU2 form), source address.
pub fn j1939_id(priority: u8, pgn: u32, source: u8) -> u32 {
    (u32::from(priority & 7) << 26) | ((pgn & 0x3_FFFF) << 8) | u32::from(source)
}

/// Raw value of a physical quantity: `round((x - offset) / res)` clamped to `0..=max_raw`; NaN gives
/// the "not available" pattern `na`.
fn raw(x: f64, res: f64, offset: f64, max_raw: u32, na: u32) -> u32 {
    if !x.is_finite() {
        return na;
    }
    let r = ((x - offset) / res).round();
    if r <= 0.0 {
        0
    } else if r >= f64::from(max_raw) {
        max_raw
    } else {
        r as u32
    }
}

fn put8(d: &mut [u8; 8], byte: usize, v: u32) {
    d[byte - 1] = (v & 0xFF) as u8;
}
fn put16(d: &mut [u8; 8], byte: usize, v: u32) {
    d[byte - 1..byte + 1].copy_from_slice(&((v & 0xFFFF) as u16).to_le_bytes());
}
fn put32(d: &mut [u8; 8], byte: usize, v: u32) {
    d[byte - 1..byte + 3].copy_from_slice(&v.to_le_bytes());
}
/// 2-bit state field at `bit` (0-based within the byte) of `byte`.
fn put2(d: &mut [u8; 8], byte: usize, bit: u8, v: u8) {
    let b = &mut d[byte - 1];
    *b = (*b & !(0b11 << bit)) | ((v & 0b11) << bit);
}

const U8_MAX: u32 = 0xFA;
const U16_MAX: u32 = 0xFAFF;
const U32_MAX: u32 = 0xFAFF_FFFF;

fn ff() -> [u8; 8] {
    [0xFF; 8]
}

/// EEC1: torque mode (SPN 899, byte 1 bits 1-4), driver's demand % (SPN 512, byte 2, offset -125),
/// actual % (SPN 513, byte 3, offset -125), engine speed (SPN 190, bytes 4-5, 0.125 rpm),
/// source of control (SPN 1483, byte 6), starter mode (SPN 1675, byte 7 bits 1-4, 0 = not requested),
/// engine demand % (SPN 2432, byte 8, offset -125).
pub fn eec1(torque_mode: u8, demand_pct: f64, actual_pct: f64, rpm: f64, engine_demand_pct: f64) -> [u8; 8] {
    let mut d = ff();
    d[0] = 0xF0 | (torque_mode & 0x0F);
    put8(&mut d, 2, raw(demand_pct, 1.0, -125.0, U8_MAX, 0xFF));
    put8(&mut d, 3, raw(actual_pct, 1.0, -125.0, U8_MAX, 0xFF));
    put16(&mut d, 4, raw(rpm, 0.125, 0.0, U16_MAX, 0xFFFF));
    d[6] = 0xF0;
    put8(&mut d, 8, raw(engine_demand_pct, 1.0, -125.0, U8_MAX, 0xFF));
    d
}

/// EEC2: accelerator pedal position 1 (SPN 91, byte 2, 0.4 %), percent load at current speed
/// (SPN 92, byte 3, 1 %).
pub fn eec2(pedal_pct: f64, load_pct: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 2, raw(pedal_pct, 0.4, 0.0, U8_MAX, 0xFF));
    put8(&mut d, 3, raw(load_pct, 1.0, 0.0, U8_MAX, 0xFF));
    d
}

/// EEC3: nominal friction percent torque (SPN 514, byte 1, offset -125).
pub fn eec3(friction_pct: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 1, raw(friction_pct, 1.0, -125.0, U8_MAX, 0xFF));
    d
}

/// CCVS1: parking brake switch (SPN 70, byte 1 bits 3-4), wheel-based speed (SPN 84, bytes 2-3,
/// 1/256 km/h), brake switch (SPN 597, byte 4 bits 5-6), clutch switch (SPN 598, byte 4 bits 7-8).
pub fn ccvs1(speed_kmh: f64, parking_brake: bool, brake_switch: bool) -> [u8; 8] {
    let mut d = ff();
    put2(&mut d, 1, 2, u8::from(parking_brake));
    put16(&mut d, 2, raw(speed_kmh, 1.0 / 256.0, 0.0, U16_MAX, 0xFFFF));
    put2(&mut d, 4, 4, u8::from(brake_switch));
    put2(&mut d, 4, 6, 0);
    d
}

/// LFE1: fuel rate (SPN 183, bytes 1-2, 0.05 L/h), instantaneous fuel economy (SPN 184, bytes 3-4,
/// 1/512 km/L; NaN = not available).
pub fn lfe1(fuel_lph: f64, inst_kmpl: f64) -> [u8; 8] {
    let mut d = ff();
    put16(&mut d, 1, raw(fuel_lph, 0.05, 0.0, U16_MAX, 0xFFFF));
    put16(&mut d, 3, raw(inst_kmpl, 1.0 / 512.0, 0.0, U16_MAX, 0xFFFF));
    d
}

/// ETC1: driveline engaged (SPN 560, byte 1 bits 1-2), output shaft speed (SPN 191, bytes 2-3,
/// 0.125 rpm), input shaft speed (SPN 161, bytes 6-7, 0.125 rpm).
pub fn etc1(engaged: bool, output_rpm: f64, input_rpm: f64) -> [u8; 8] {
    let mut d = ff();
    put2(&mut d, 1, 0, u8::from(engaged));
    put16(&mut d, 2, raw(output_rpm, 0.125, 0.0, U16_MAX, 0xFFFF));
    put16(&mut d, 6, raw(input_rpm, 0.125, 0.0, U16_MAX, 0xFFFF));
    d
}

/// ETC2: selected gear (SPN 524, byte 1, offset -125), actual gear ratio (SPN 526, bytes 2-3, 0.001;
/// NaN = not available), current gear (SPN 523, byte 4, offset -125; 0 = neutral).
pub fn etc2(selected_gear: i32, ratio: f64, current_gear: i32) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 1, raw(f64::from(selected_gear), 1.0, -125.0, U8_MAX, 0xFF));
    put16(&mut d, 2, raw(ratio, 0.001, 0.0, U16_MAX, 0xFFFF));
    put8(&mut d, 4, raw(f64::from(current_gear), 1.0, -125.0, U8_MAX, 0xFF));
    d
}

/// VDC2: steering wheel angle (SPN 1807, bytes 1-2, 1/1024 rad, offset -31.374), yaw rate
/// (SPN 1808, bytes 4-5, 1/8192 rad/s, offset -3.92), lateral acceleration (SPN 1809, bytes 6-7,
/// 1/2048 m/s^2, offset -15.687), longitudinal acceleration (SPN 1810, byte 8, 0.1 m/s^2, offset -12.5).
pub fn vdc2(steer_rad: f64, yaw_radps: f64, lat_mps2: f64, long_mps2: f64) -> [u8; 8] {
    let mut d = ff();
    put16(&mut d, 1, raw(steer_rad, 1.0 / 1024.0, -31.374, U16_MAX, 0xFFFF));
    put16(&mut d, 4, raw(yaw_radps, 1.0 / 8192.0, -3.92, U16_MAX, 0xFFFF));
    put16(&mut d, 6, raw(lat_mps2, 1.0 / 2048.0, -15.687, U16_MAX, 0xFFFF));
    put8(&mut d, 8, raw(long_mps2, 0.1, -12.5, U8_MAX, 0xFF));
    d
}

/// EBC1: EBS brake switch (SPN 1121, byte 1 bits 7-8), brake pedal position (SPN 521, byte 2, 0.4 %).
pub fn ebc1(brake_pedal_pct: f64) -> [u8; 8] {
    let mut d = ff();
    put2(&mut d, 1, 6, u8::from(brake_pedal_pct > 0.0));
    put8(&mut d, 2, raw(brake_pedal_pct, 0.4, 0.0, U8_MAX, 0xFF));
    d
}

/// EBC2: front axle speed (SPN 904, bytes 1-2, 1/256 km/h); relative wheel speeds (SPN 905-910,
/// bytes 3-8, 1/16 km/h, offset -7.8125) sent as 0.
pub fn ebc2(front_axle_kmh: f64) -> [u8; 8] {
    let mut d = ff();
    put16(&mut d, 1, raw(front_axle_kmh, 1.0 / 256.0, 0.0, U16_MAX, 0xFFFF));
    for b in 3..=8 {
        put8(&mut d, b, raw(0.0, 0.0625, -7.8125, U8_MAX, 0xFF));
    }
    d
}

/// AMB: barometric pressure (SPN 108, byte 1, 0.5 kPa), cab interior temperature (SPN 170, bytes 2-3),
/// ambient air temperature (SPN 171, bytes 4-5; both 0.03125 C, offset -273), air inlet temperature
/// (SPN 172, byte 6, 1 C, offset -40).
pub fn amb(baro_kpa: f64, cab_c: f64, ambient_c: f64, inlet_c: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 1, raw(baro_kpa, 0.5, 0.0, U8_MAX, 0xFF));
    put16(&mut d, 2, raw(cab_c, 0.03125, -273.0, U16_MAX, 0xFFFF));
    put16(&mut d, 4, raw(ambient_c, 0.03125, -273.0, U16_MAX, 0xFFFF));
    put8(&mut d, 6, raw(inlet_c, 1.0, -40.0, U8_MAX, 0xFF));
    d
}

/// VDHR: high-resolution total vehicle distance (SPN 917, bytes 1-4, 5 m) and trip distance
/// (SPN 918, bytes 5-8, 5 m).
pub fn vdhr(total_m: f64, trip_m: f64) -> [u8; 8] {
    let mut d = ff();
    put32(&mut d, 1, raw(total_m, 5.0, 0.0, U32_MAX, 0xFFFF_FFFF));
    put32(&mut d, 5, raw(trip_m, 5.0, 0.0, U32_MAX, 0xFFFF_FFFF));
    d
}

/// VP: latitude (SPN 584, bytes 1-4) and longitude (SPN 585, bytes 5-8), 1e-7 deg, offset -210 deg;
/// NaN = not available.
pub fn vp(lat_deg: f64, lon_deg: f64) -> [u8; 8] {
    let mut d = ff();
    put32(&mut d, 1, raw(lat_deg, 1e-7, -210.0, U32_MAX, 0xFFFF_FFFF));
    put32(&mut d, 5, raw(lon_deg, 1e-7, -210.0, U32_MAX, 0xFFFF_FFFF));
    d
}

/// CVW: powered vehicle weight (SPN 1585, bytes 1-2, not available) and gross combination vehicle
/// weight (SPN 1760, bytes 3-4, 10 kg).
pub fn cvw(gcvw_kg: f64) -> [u8; 8] {
    let mut d = ff();
    put16(&mut d, 3, raw(gcvw_kg, 10.0, 0.0, U16_MAX, 0xFFFF));
    d
}

/// ET1: engine coolant temperature (SPN 110, byte 1, 1 C, offset -40).
pub fn et1(coolant_c: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 1, raw(coolant_c, 1.0, -40.0, U8_MAX, 0xFF));
    d
}

/// LFC: trip fuel (SPN 182, bytes 1-4) and total fuel used (SPN 250, bytes 5-8), 0.5 L.
pub fn lfc(trip_l: f64, total_l: f64) -> [u8; 8] {
    let mut d = ff();
    put32(&mut d, 1, raw(trip_l, 0.5, 0.0, U32_MAX, 0xFFFF_FFFF));
    put32(&mut d, 5, raw(total_l, 0.5, 0.0, U32_MAX, 0xFFFF_FFFF));
    d
}

/// VEP1: battery potential / power input 1 (SPN 168, bytes 5-6, 0.05 V).
pub fn vep1(battery_v: f64) -> [u8; 8] {
    let mut d = ff();
    put16(&mut d, 5, raw(battery_v, 0.05, 0.0, U16_MAX, 0xFFFF));
    d
}

/// DD: fuel level 1 (SPN 96, byte 2, 0.4 %).
pub fn dd(fuel_level_pct: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 2, raw(fuel_level_pct, 0.4, 0.0, U8_MAX, 0xFF));
    d
}

/// IC1: intake manifold 1 pressure (SPN 102, byte 2, 2 kPa), intake manifold 1 temperature
/// (SPN 105, byte 3, 1 C, offset -40).
pub fn ic1(boost_kpa: f64, manifold_c: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 2, raw(boost_kpa, 2.0, 0.0, U8_MAX, 0xFF));
    put8(&mut d, 3, raw(manifold_c, 1.0, -40.0, U8_MAX, 0xFF));
    d
}

/// HRW: front axle left/right and rear axle left/right wheel speeds (SPN 1592-1595, 1/256 km/h).
pub fn hrw(speed_kmh: f64) -> [u8; 8] {
    let mut d = ff();
    for b in [1, 3, 5, 7] {
        put16(&mut d, b, raw(speed_kmh, 1.0 / 256.0, 0.0, U16_MAX, 0xFFFF));
    }
    d
}

/// ERC1: actual retarder percent torque (SPN 520, byte 2, offset -125).
pub fn erc1(retarder_pct: f64) -> [u8; 8] {
    let mut d = ff();
    put8(&mut d, 2, raw(retarder_pct, 1.0, -125.0, U8_MAX, 0xFF));
    d
}

/// TCO1: vehicle motion (SPN 1611, byte 2 bits 7-8), tachograph vehicle speed (SPN 1624, bytes 7-8,
/// 1/256 km/h).
pub fn tco1(speed_kmh: f64) -> [u8; 8] {
    let mut d = ff();
    put2(&mut d, 2, 6, u8::from(speed_kmh > 0.5));
    put16(&mut d, 7, raw(speed_kmh, 1.0 / 256.0, 0.0, U16_MAX, 0xFFFF));
    d
}

/// A proprietary-B frame (PGN 0xFF00-0xFFFF): a rolling counter and two engineering values, standing in
/// for the manufacturer traffic that fills real buses.
pub fn prop_b(counter: u8, a: f64, b: f64) -> [u8; 8] {
    let mut d = ff();
    d[0] = counter;
    put16(&mut d, 2, raw(a, 0.125, 0.0, U16_MAX, 0xFFFF));
    put16(&mut d, 4, raw(b, 1.0 / 256.0, 0.0, U16_MAX, 0xFFFF));
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_and_known_frames() {
        assert_eq!(j1939_id(3, pgn::EEC1, sa::ENGINE), 0x0CF0_0400);
        assert_eq!(j1939_id(6, pgn::CCVS1, sa::ENGINE), 0x18FE_F100);
        assert_eq!(j1939_id(6, pgn::ETC2, sa::TRANSMISSION), 0x18F0_0503);
        assert_eq!(j1939_id(6, pgn::CVW, sa::BRAKES), 0x18FE_700B);
        // Real idle frame from the CSS log: F0 FF 7D 00 00 FF FF FF (0 rpm, 0 % torque).
        let d = eec1(0, f64::NAN, 0.0, 0.0, f64::NAN);
        assert_eq!(&d[..5], &[0xF0, 0xFF, 0x7D, 0x00, 0x00]);
        let d = eec1(1, 40.0, 35.0, 1200.0, 35.0);
        assert_eq!(u16::from_le_bytes([d[3], d[4]]), 9600);
        assert_eq!(d[2], 160);
        let d = ccvs1(80.0, false, false);
        assert_eq!(u16::from_le_bytes([d[1], d[2]]), 20480);
        assert_eq!(d[0] & 0b1100, 0);
        let d = vp(57.7, 12.0);
        let lat = f64::from(u32::from_le_bytes([d[0], d[1], d[2], d[3]])) * 1e-7 - 210.0;
        assert!((lat - 57.7).abs() < 1e-7);
        let d = amb(101.0, 20.0, -5.0, 10.0);
        assert_eq!(d[0], 202);
        assert!((f64::from(u16::from_le_bytes([d[3], d[4]])) * 0.03125 - 273.0 + 5.0).abs() < 0.02);
        let d = vdc2(0.0, 0.05, 0.0, 0.0);
        let yaw = f64::from(u16::from_le_bytes([d[3], d[4]])) / 8192.0 - 3.92;
        assert!((yaw - 0.05).abs() < 1e-4);
        let d = etc2(0, f64::NAN, 0);
        assert_eq!((d[0], d[1], d[2], d[3]), (125, 0xFF, 0xFF, 125));
        let d = cvw(40000.0);
        assert_eq!((d[0], d[1], u16::from_le_bytes([d[2], d[3]])), (0xFF, 0xFF, 4000));
        assert_eq!(lfe1(f64::NAN, f64::NAN), [0xFF; 8]);
        assert_eq!(u16::from_le_bytes(lfe1(30.0, f64::NAN)[..2].try_into().unwrap()), 600);
    }
}
