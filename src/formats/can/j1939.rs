//! SAE J1939 identifiers (J1939-21) and the standard parameters ingest extracts (J1939-71 / J1939DA).
//!
//! Conventions used throughout (SAE J1939-71, "parameter ranges"): bytes are numbered 1..=8, multi-byte
//! parameters are little-endian (Intel), and the raw range of an n-byte parameter is split into valid values
//! (1 byte `0..=0xFA`, 2 bytes `0..=0xFAFF`, 4 bytes `0..=0xFAFF_FFFF`), reserved (`0xFB..=0xFD` in the top
//! byte; reported here as [`SpnValue::Error`]), error indicator (`0xFE` in the top byte) and not available
//! (`0xFF` in the top byte).
//!
//! Scalings, offsets and byte positions were checked against the J1939DA digital annex (public 2018 CSV export),
//! the CSS Electronics J1939 demo DBC (`data/can/css/`, MIT) for SPN 84 and SPN 190, and public
//! J1939 decoders (per-PGN field models of EEC1, CCVS1, LFE1, AMB, VP, VDHR, CVW, ETC2, VDC2).
//!
//! The multi-packet transport protocol (TP.CM PGN 60416 / TP.DT PGN 60160, J1939-21 5.10) is reassembled by
//! [`TpReassembler`] (module `tp`) only for the vehicle and component identification ([`VehicleIdentification`],
//! module `ident`); none of the parameters decoded here needs it.

mod encode;
mod ident;
mod names;
#[cfg(test)]
mod tests;
mod tp;
#[cfg(test)]
mod tp_tests;

pub use encode::*;
pub use ident::*;
pub use names::*;
pub use tp::*;

use crate::oc::{CanFrame, Signal};

/// Torque/Speed Control 1 (TSC1).
pub const PGN_TSC1: u32 = 0;
/// Electronic Engine Controller 1 (EEC1).
pub const PGN_EEC1: u32 = 61444;
/// Electronic Transmission Controller 2 (ETC2).
pub const PGN_ETC2: u32 = 61445;
/// Vehicle Dynamic Stability Control 2 (VDC2).
pub const PGN_VDC2: u32 = 61449;
/// Combination Vehicle Weight (CVW).
pub const PGN_CVW: u32 = 65136;
/// High Resolution Vehicle Distance (VDHR).
pub const PGN_VDHR: u32 = 65217;
/// Cruise Control/Vehicle Speed 1 (CCVS1).
pub const PGN_CCVS1: u32 = 65265;
/// Fuel Economy (Liquid) 1 (LFE1).
pub const PGN_LFE1: u32 = 65266;
/// Vehicle Position 1 (VP).
pub const PGN_VP: u32 = 65267;
/// Ambient Conditions (AMB).
pub const PGN_AMB: u32 = 65269;
/// Transport Protocol, Connection Management (TP.CM); reassembled by [`TpReassembler`].
pub const PGN_TP_CM: u32 = 60416;
/// Transport Protocol, Data Transfer (TP.DT); reassembled by [`TpReassembler`].
pub const PGN_TP_DT: u32 = 60160;

/// A decoded 29-bit J1939 identifier (SAE J1939-21 5.2).
///
/// Layout, MSB first: priority (3 bits), extended data page (1), data page (1), PDU format PF (8),
/// PDU specific PS (8), source address (8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct J1939Id {
    /// Message priority, 0 (highest) ..= 7.
    pub priority: u8,
    /// Parameter group number (18 bits: EDP, DP, PF, and PS for PDU2; PS is 0 for PDU1).
    pub pgn: u32,
    /// Source address of the sender.
    pub source: u8,
    /// Destination address for PDU1 messages (PF < 240; 0xFF = global); `None` for PDU2 (broadcast).
    pub destination: Option<u8>,
}

impl J1939Id {
    /// Decodes a 29-bit identifier; bits above bit 28 are ignored.
    ///
    /// PDU1 (PF < 240): PS is the destination address and the PGN carries PS = 0.
    /// PDU2 (PF >= 240): PS is the group extension and part of the PGN.
    pub fn from_raw(id29: u32) -> J1939Id {
        let id = id29 & 0x1FFF_FFFF;
        let priority = ((id >> 26) & 0x7) as u8;
        let edp_dp = (id >> 24) & 0x3;
        let pf = (id >> 16) & 0xFF;
        let ps = (id >> 8) & 0xFF;
        let source = (id & 0xFF) as u8;
        let (pgn, destination) = if pf < 240 { ((edp_dp << 16) | (pf << 8), Some(ps as u8)) } else { ((edp_dp << 16) | (pf << 8) | ps, None) };
        J1939Id { priority, pgn, source, destination }
    }

    /// Encodes to a 29-bit identifier (inverse of [`J1939Id::from_raw`]).
    ///
    /// Priority is masked to 3 bits and the PGN to 18 bits. For a PDU1 PGN the low byte of `pgn` is replaced by
    /// the destination (0xFF, global, when `None`); for PDU2 `destination` is ignored.
    pub fn to_raw(&self) -> u32 {
        let pgn = self.pgn & 0x3_FFFF;
        let pf = (pgn >> 8) & 0xFF;
        let pgn_ps = if pf < 240 { (pgn & 0x3_FF00) | u32::from(self.destination.unwrap_or(0xFF)) } else { pgn };
        (u32::from(self.priority & 0x7) << 26) | (pgn_ps << 8) | u32::from(self.source)
    }

    /// True for PDU1 (destination-specific) parameter groups, PF < 240.
    pub fn is_pdu1(&self) -> bool {
        ((self.pgn >> 8) & 0xFF) < 240
    }
}

/// A decoded J1939 parameter (SPN) value, honouring the J1939-71 range conventions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpnValue {
    /// A valid value in engineering units (after scaling and offset).
    Value(f64),
    /// The sender does not provide the parameter (raw value all ones in the top byte, 0xFF..).
    NotAvailable,
    /// Error indicator (0xFE..) or a reserved raw value (0xFB..=0xFD..), which a compliant sender never uses.
    Error,
}

impl SpnValue {
    /// The value if valid.
    pub fn value(self) -> Option<f64> {
        match self {
            SpnValue::Value(v) => Some(v),
            _ => None,
        }
    }
}

/// Where a canonical signal comes from on a J1939 bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SpnSource {
    /// Parameter group number.
    pub pgn: u32,
    /// Suspect parameter number (SAE J1939-71).
    pub spn: u32,
}

/// The PGN and SPN [`decode_standard`] reads a signal from, `None` for signals not on the J1939 bus.
pub fn signal_source(signal: Signal) -> Option<SpnSource> {
    let (pgn, spn) = match signal {
        Signal::WheelSpeedMps => (PGN_CCVS1, 84),
        Signal::EngineSpeedRpm => (PGN_EEC1, 190),
        Signal::EngineTorquePct => (PGN_EEC1, 513),
        Signal::DriverDemandTorquePct => (PGN_EEC1, 512),
        Signal::FuelRateLph => (PGN_LFE1, 183),
        Signal::BarometricPressureKpa => (PGN_AMB, 108),
        Signal::AmbientTempC => (PGN_AMB, 171),
        Signal::LatitudeDeg => (PGN_VP, 584),
        Signal::LongitudeDeg => (PGN_VP, 585),
        Signal::TotalDistanceM => (PGN_VDHR, 917),
        Signal::CombinationWeightKg => (PGN_CVW, 1760),
        Signal::CurrentGear => (PGN_ETC2, 523),
        Signal::YawRateRadps => (PGN_VDC2, 1808),
        Signal::AltitudeM | Signal::SpeedLimitMps | Signal::RoadTypeCode => return None,
    };
    Some(SpnSource { pgn, spn })
}

/// Scales a 1-byte parameter: `0..=0xFA` valid, `0xFB..=0xFE` error/reserved, `0xFF` not available.
pub fn scale_u8(raw: u8, factor: f64, offset: f64) -> SpnValue {
    match raw {
        0..=0xFA => SpnValue::Value(f64::from(raw) * factor + offset),
        0xFB..=0xFE => SpnValue::Error,
        0xFF => SpnValue::NotAvailable,
    }
}

/// Scales a 2-byte parameter: `0..=0xFAFF` valid, `0xFB00..=0xFEFF` error/reserved, `0xFF00..` not available.
pub fn scale_u16(raw: u16, factor: f64, offset: f64) -> SpnValue {
    match raw {
        0..=0xFAFF => SpnValue::Value(f64::from(raw) * factor + offset),
        0xFB00..=0xFEFF => SpnValue::Error,
        0xFF00..=0xFFFF => SpnValue::NotAvailable,
    }
}

/// Scales a 4-byte parameter: `0..=0xFAFF_FFFF` valid, `0xFB00_0000..=0xFEFF_FFFF` error/reserved,
/// `0xFF00_0000..` not available.
pub fn scale_u32(raw: u32, factor: f64, offset: f64) -> SpnValue {
    match raw {
        0..=0xFAFF_FFFF => SpnValue::Value(f64::from(raw) * factor + offset),
        0xFB00_0000..=0xFEFF_FFFF => SpnValue::Error,
        0xFF00_0000..=0xFFFF_FFFF => SpnValue::NotAvailable,
    }
}

/// Byte `n` (1-based, as in the standard).
fn b1(data: &[u8], n: usize) -> Option<u8> {
    data.get(n.checked_sub(1)?).copied()
}

/// Little-endian u16 starting at byte `n` (1-based).
fn le16(data: &[u8], n: usize) -> Option<u16> {
    Some(u16::from_le_bytes([b1(data, n)?, b1(data, n + 1)?]))
}

/// Little-endian u32 starting at byte `n` (1-based).
fn le32(data: &[u8], n: usize) -> Option<u32> {
    Some(u32::from_le_bytes([b1(data, n)?, b1(data, n + 1)?, b1(data, n + 2)?, b1(data, n + 3)?]))
}

/// Raw value of SPN 523 (transmission current gear) meaning "park" (J1939DA: 251 indicates park).
pub const GEAR_PARK_RAW: u8 = 0xFB;

/// Decodes the parameters ingest needs from one J1939 payload of parameter group `pgn`.
///
/// Appends `(signal, value)` pairs to `out` and returns `true` if the PGN is one of those listed below, `false`
/// (appending nothing) otherwise. A parameter whose bytes lie beyond `data.len()` (short DLC) is not appended.
/// Positions are 1-based bytes, little-endian:
///
/// | PGN | SPN | bytes | scaling | signal |
/// |---|---|---|---|---|
/// | CCVS1 65265 | 84 wheel-based vehicle speed | 2-3 | 1/256 km/h, 0 | [`Signal::WheelSpeedMps`] (converted to m/s) |
/// | EEC1 61444 | 512 driver's demand engine percent torque | 2 | 1 %, -125 | [`Signal::DriverDemandTorquePct`] |
/// | EEC1 61444 | 513 actual engine percent torque | 3 | 1 %, -125 | [`Signal::EngineTorquePct`] |
/// | EEC1 61444 | 190 engine speed | 4-5 | 0.125 rpm, 0 | [`Signal::EngineSpeedRpm`] |
/// | LFE1 65266 | 183 engine fuel rate | 1-2 | 0.05 L/h, 0 | [`Signal::FuelRateLph`] |
/// | AMB 65269 | 108 barometric pressure | 1 | 0.5 kPa, 0 | [`Signal::BarometricPressureKpa`] |
/// | AMB 65269 | 171 ambient air temperature | 4-5 | 0.03125 C, -273 | [`Signal::AmbientTempC`] |
/// | VP 65267 | 584 latitude | 1-4 | 1e-7 deg, -210 | [`Signal::LatitudeDeg`] |
/// | VP 65267 | 585 longitude | 5-8 | 1e-7 deg, -210 | [`Signal::LongitudeDeg`] |
/// | VDHR 65217 | 917 total vehicle distance (high resolution) | 1-4 | 5 m, 0 | [`Signal::TotalDistanceM`] |
/// | CVW 65136 | 1760 gross combination vehicle weight | 3-4 | 10 kg, 0 | [`Signal::CombinationWeightKg`] |
/// | ETC2 61445 | 523 transmission current gear | 4 | 1, -125 | [`Signal::CurrentGear`] |
/// | VDC2 61449 | 1808 yaw rate | 4-5 | 1/8192 rad/s, -3.92 | [`Signal::YawRateRadps`] |
///
/// SPN 523: raw 251 ([`GEAR_PARK_RAW`], "park") is reported as gear 0 (no gear engaged, like neutral), the
/// other reserved values 252, 253 as [`SpnValue::Error`].
pub fn decode_standard(pgn: u32, data: &[u8], out: &mut Vec<(Signal, SpnValue)>) -> bool {
    let mut put = |s: Signal, v: Option<SpnValue>| {
        if let Some(v) = v {
            out.push((s, v));
        }
    };
    match pgn {
        PGN_CCVS1 => {
            // SPN 84, 1/256 km/h per bit; converted to m/s.
            let v = le16(data, 2).map(|r| match scale_u16(r, 1.0 / 256.0, 0.0) {
                SpnValue::Value(kmh) => SpnValue::Value(kmh / 3.6),
                other => other,
            });
            put(Signal::WheelSpeedMps, v);
        }
        PGN_EEC1 => {
            put(Signal::DriverDemandTorquePct, b1(data, 2).map(|r| scale_u8(r, 1.0, -125.0))); // SPN 512
            put(Signal::EngineTorquePct, b1(data, 3).map(|r| scale_u8(r, 1.0, -125.0))); // SPN 513
            put(Signal::EngineSpeedRpm, le16(data, 4).map(|r| scale_u16(r, 0.125, 0.0))); // SPN 190
        }
        PGN_LFE1 => put(Signal::FuelRateLph, le16(data, 1).map(|r| scale_u16(r, 0.05, 0.0))), // SPN 183
        PGN_AMB => {
            put(Signal::BarometricPressureKpa, b1(data, 1).map(|r| scale_u8(r, 0.5, 0.0))); // SPN 108
            put(Signal::AmbientTempC, le16(data, 4).map(|r| scale_u16(r, 0.03125, -273.0))); // SPN 171
        }
        PGN_VP => {
            put(Signal::LatitudeDeg, le32(data, 1).map(|r| scale_u32(r, 1e-7, -210.0))); // SPN 584
            put(Signal::LongitudeDeg, le32(data, 5).map(|r| scale_u32(r, 1e-7, -210.0))); // SPN 585
        }
        PGN_VDHR => put(Signal::TotalDistanceM, le32(data, 1).map(|r| scale_u32(r, 5.0, 0.0))), // SPN 917
        PGN_CVW => put(Signal::CombinationWeightKg, le16(data, 3).map(|r| scale_u16(r, 10.0, 0.0))), // SPN 1760
        PGN_ETC2 => {
            // SPN 523
            let v = b1(data, 4).map(|r| match r {
                GEAR_PARK_RAW => SpnValue::Value(0.0),
                _ => scale_u8(r, 1.0, -125.0),
            });
            put(Signal::CurrentGear, v);
        }
        PGN_VDC2 => put(Signal::YawRateRadps, le16(data, 4).map(|r| scale_u16(r, 1.0 / 8192.0, -3.92))), // SPN 1808
        _ => return false,
    }
    true
}

/// Decodes a logged frame with [`decode_standard`]: extended (29-bit) frames only, payload `data[..len]`.
///
/// Returns the decoded identifier when the frame's PGN is known, `None` otherwise (standard 11-bit frames,
/// unknown PGNs); decoded pairs are appended to `out`.
pub fn decode_frame(frame: &CanFrame, out: &mut Vec<(Signal, SpnValue)>) -> Option<J1939Id> {
    if !frame.extended {
        return None;
    }
    let id = J1939Id::from_raw(frame.id);
    let len = usize::from(frame.len).min(frame.data.len());
    let data = frame.data.get(..len)?;
    decode_standard(id.pgn, data, out).then_some(id)
}
