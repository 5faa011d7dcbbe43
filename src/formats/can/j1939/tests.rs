use super::*;
use crate::oc::{CanFrame, Signal};

fn decode(pgn: u32, data: &[u8]) -> Vec<(Signal, SpnValue)> {
    let mut out = Vec::new();
    assert!(decode_standard(pgn, data, &mut out), "PGN {pgn} should be known");
    out
}

fn get(v: &[(Signal, SpnValue)], s: Signal) -> SpnValue {
    v.iter().find(|(x, _)| *x == s).map(|(_, v)| *v).unwrap_or_else(|| panic!("{s:?} missing in {v:?}"))
}

fn approx(v: SpnValue, want: f64, tol: f64) {
    match v {
        SpnValue::Value(x) => assert!((x - want).abs() <= tol, "got {x}, want {want}"),
        other => panic!("got {other:?}, want {want}"),
    }
}

#[test]
fn id_pdu2_priority_and_source() {
    let id = J1939Id::from_raw(0x0CF0_0400);
    assert_eq!(id, J1939Id { priority: 3, pgn: 61444, source: 0x00, destination: None });
    let id = J1939Id::from_raw(0x18FE_F147);
    assert_eq!(id, J1939Id { priority: 6, pgn: 65265, source: 0x47, destination: None });
    assert!(!id.is_pdu1());
    // DBC ids carry bit 31 (extended flag): ignored. 2364540158 = 0x8CF004FE.
    let id = J1939Id::from_raw(2_364_540_158);
    assert_eq!((id.priority, id.pgn, id.source), (3, 61444, 0xFE));
}

#[test]
fn id_pdu1_destination() {
    // Request (PF 0xEA = 234 < 240) to global 0xFF from SA 0x00.
    let id = J1939Id::from_raw(0x18EA_FF00);
    assert_eq!(id, J1939Id { priority: 6, pgn: 59904, source: 0, destination: Some(0xFF) });
    assert!(id.is_pdu1());
    // TSC1 (PGN 0) from 0x03 to the engine 0x00.
    let id = J1939Id::from_raw(0x0C00_0003);
    assert_eq!(id, J1939Id { priority: 3, pgn: 0, source: 3, destination: Some(0) });
    // TP.DT from 0x00 to global: PF 0xEB.
    assert_eq!(J1939Id::from_raw(0x1CEB_FF00).pgn, PGN_TP_DT);
    // PF 239 is still PDU1, PF 240 is PDU2.
    assert!(J1939Id::from_raw(0x18EF_1200).destination.is_some());
    assert_eq!(J1939Id::from_raw(0x18F0_1200).pgn, 0xF012);
}

#[test]
fn id_data_pages() {
    assert_eq!(J1939Id::from_raw(0x19FE_F100).pgn, 0x1_FEF1); // DP = 1
    assert_eq!(J1939Id::from_raw(0x1AFE_F100).pgn, 0x2_FEF1); // EDP = 1
    assert_eq!(J1939Id::from_raw(0x1BFE_F100).pgn, 0x3_FEF1);
    assert_eq!(J1939Id::from_raw(0x1BFE_F100).priority, 6);
    // Bits above 28 are masked.
    assert_eq!(J1939Id::from_raw(0xFFFF_FFFF).priority, 7);
}

#[test]
fn id_round_trip() {
    for raw in [0x0CF0_0400u32, 0x18FE_F147, 0x18EA_FF00, 0x0C00_0003, 0x1BFE_F1AB, 0x1DEB_21FE, 0x0000_0000] {
        assert_eq!(J1939Id::from_raw(raw).to_raw(), raw, "{raw:08X}");
    }
    let broadcast = J1939Id { priority: 6, pgn: 59904, source: 0x21, destination: None };
    assert_eq!(broadcast.to_raw(), 0x18EA_FF21);
    // PDU2 ignores a destination.
    let pdu2 = J1939Id { priority: 3, pgn: 61444, source: 0, destination: Some(9) };
    assert_eq!(pdu2.to_raw(), 0x0CF0_0400);
}

#[test]
fn spn_ranges() {
    assert_eq!(scale_u8(250, 1.0, 0.0), SpnValue::Value(250.0));
    for r in 0xFB..=0xFE {
        assert_eq!(scale_u8(r, 1.0, 0.0), SpnValue::Error);
    }
    assert_eq!(scale_u8(0xFF, 1.0, 0.0), SpnValue::NotAvailable);
    assert_eq!(scale_u16(0xFAFF, 1.0, 0.0), SpnValue::Value(64255.0));
    assert_eq!(scale_u16(0xFB00, 1.0, 0.0), SpnValue::Error);
    assert_eq!(scale_u16(0xFE00, 1.0, 0.0), SpnValue::Error);
    assert_eq!(scale_u16(0xFEFF, 1.0, 0.0), SpnValue::Error);
    assert_eq!(scale_u16(0xFF00, 1.0, 0.0), SpnValue::NotAvailable);
    assert_eq!(scale_u16(0xFFFF, 1.0, 0.0), SpnValue::NotAvailable);
    assert_eq!(scale_u32(0xFAFF_FFFF, 1.0, 0.0), SpnValue::Value(4_211_081_215.0));
    assert_eq!(scale_u32(0xFB00_0000, 1.0, 0.0), SpnValue::Error);
    assert_eq!(scale_u32(0xFE12_3456, 1.0, 0.0), SpnValue::Error);
    assert_eq!(scale_u32(0xFF00_0000, 1.0, 0.0), SpnValue::NotAvailable);
    assert_eq!(SpnValue::NotAvailable.value(), None);
}

#[test]
fn ccvs1() {
    // Bytes 2-3 = 0x1900 = 6400 -> 25 km/h.
    let v = decode(PGN_CCVS1, &[0xFF, 0x00, 0x19, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF]);
    assert_eq!(v.len(), 1);
    approx(get(&v, Signal::WheelSpeedMps), 25.0 / 3.6, 1e-12);
    let v = decode(PGN_CCVS1, &[0xFF, 0xFF, 0xFF, 0, 0, 0, 0, 0]);
    assert_eq!(get(&v, Signal::WheelSpeedMps), SpnValue::NotAvailable);
    let v = decode(PGN_CCVS1, &[0xFF, 0x00, 0xFE, 0, 0, 0, 0, 0]);
    assert_eq!(get(&v, Signal::WheelSpeedMps), SpnValue::Error);
}

#[test]
fn eec1() {
    // 140 -> 15 %, 150 -> 25 %, 0x1A40 = 6720 * 0.125 = 840 rpm.
    let v = decode(PGN_EEC1, &[0xF1, 0x8C, 0x96, 0x40, 0x1A, 0xFF, 0xFF, 0xFF]);
    approx(get(&v, Signal::DriverDemandTorquePct), 15.0, 0.0);
    approx(get(&v, Signal::EngineTorquePct), 25.0, 0.0);
    approx(get(&v, Signal::EngineSpeedRpm), 840.0, 0.0);
    // Real frame from the CSS log: driver demand n/a, 0 % torque, 0 rpm.
    let v = decode(PGN_EEC1, &[0xF0, 0xFF, 0x7D, 0x00, 0x00, 0xFF, 0xFF, 0xFF]);
    assert_eq!(get(&v, Signal::DriverDemandTorquePct), SpnValue::NotAvailable);
    approx(get(&v, Signal::EngineTorquePct), 0.0, 0.0);
    approx(get(&v, Signal::EngineSpeedRpm), 0.0, 0.0);
    // Offset -125: raw 0 is -125 %.
    let v = decode(PGN_EEC1, &[0, 0, 0, 0, 0, 0, 0, 0]);
    approx(get(&v, Signal::EngineTorquePct), -125.0, 0.0);
}

#[test]
fn short_payload_skips_missing_parameters() {
    let v = decode(PGN_EEC1, &[0xF1, 0x8C, 0x96, 0x40]);
    assert_eq!(v.len(), 2);
    assert!(v.iter().all(|(s, _)| *s != Signal::EngineSpeedRpm));
    assert!(decode(PGN_VP, &[]).is_empty());
}

#[test]
fn lfe1_amb() {
    let v = decode(PGN_LFE1, &[0x64, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF]);
    approx(get(&v, Signal::FuelRateLph), 5.0, 1e-12);
    // Real AMB frame: 0xC3 = 195 -> 97.5 kPa; 0x24A0 = 9376 -> 9376/32 - 273 = 20.0 C.
    let v = decode(PGN_AMB, &[0xC3, 0xFF, 0xFF, 0xA0, 0x24, 0xFF, 0xFF, 0xFF]);
    approx(get(&v, Signal::BarometricPressureKpa), 97.5, 0.0);
    approx(get(&v, Signal::AmbientTempC), 20.0, 1e-12);
}

#[test]
fn vp_vdhr_cvw() {
    // 57.7 deg -> (57.7 + 210) / 1e-7 = 2_677_000_000 = 0x9F8FC740; 11.97 -> 0x844DEF20.
    let v = decode(PGN_VP, &[0x40, 0xC7, 0x8F, 0x9F, 0x20, 0xEF, 0x4D, 0x84]);
    approx(get(&v, Signal::LatitudeDeg), 57.7, 1e-9);
    approx(get(&v, Signal::LongitudeDeg), 11.97, 1e-9);
    // Real VDHR frame: 0x1D4C = 7500 * 5 m.
    let v = decode(PGN_VDHR, &[0x4C, 0x1D, 0x00, 0x00, 0x4C, 0x1D, 0x00, 0x00]);
    approx(get(&v, Signal::TotalDistanceM), 37_500.0, 0.0);
    // Bytes 3-4 = 0x0FA0 = 4000 * 10 kg.
    let v = decode(PGN_CVW, &[0x34, 0x12, 0xA0, 0x0F, 0xFF, 0xFF, 0xFF, 0xFF]);
    approx(get(&v, Signal::CombinationWeightKg), 40_000.0, 0.0);
}

#[test]
fn etc2_gears() {
    let gear = |b4: u8| get(&decode(PGN_ETC2, &[0xFF, 0xFF, 0xFF, b4, 0xFF, 0xFF, 0xFF, 0xFF]), Signal::CurrentGear);
    approx(gear(0x80), 3.0, 0.0);
    approx(gear(0x7A), -3.0, 0.0);
    approx(gear(0x7D), 0.0, 0.0);
    approx(gear(GEAR_PARK_RAW), 0.0, 0.0);
    assert_eq!(gear(0xFC), SpnValue::Error);
    assert_eq!(gear(0xFE), SpnValue::Error);
    assert_eq!(gear(0xFF), SpnValue::NotAvailable);
}

#[test]
fn vdc2_yaw_rate() {
    // Bytes 4-5 = 0x8000 = 32768 / 8192 - 3.92 = 0.08 rad/s.
    let v = decode(PGN_VDC2, &[0xFF, 0xFF, 0xFF, 0x00, 0x80, 0xFF, 0xFF, 0xFF]);
    approx(get(&v, Signal::YawRateRadps), 0.08, 1e-12);
}

#[test]
fn unknown_pgn() {
    let mut out = Vec::new();
    assert!(!decode_standard(65262, &[0; 8], &mut out));
    assert!(out.is_empty());
}

#[test]
fn decode_frame_checks_extended_and_len() {
    let mut out = Vec::new();
    let mut f = CanFrame { t_ns: 0, id: 0x0CF0_0400, extended: true, len: 8, data: encode_eec1(Some(600.0), None, None) };
    let id = decode_frame(&f, &mut out).expect("EEC1 is known");
    assert_eq!(id.pgn, PGN_EEC1);
    approx(get(&out, Signal::EngineSpeedRpm), 600.0, 0.0);
    out.clear();
    f.len = 3;
    assert!(decode_frame(&f, &mut out).is_some());
    assert_eq!(out.len(), 2);
    out.clear();
    f.extended = false;
    assert!(decode_frame(&f, &mut out).is_none());
    assert!(out.is_empty());
}

#[test]
fn encode_round_trips() {
    let cases: Vec<(u32, [u8; 8], Signal, f64, f64)> = vec![
        (PGN_CCVS1, encode_ccvs1(Some(22.2)), Signal::WheelSpeedMps, 22.2, 0.5 / 256.0 / 3.6),
        (PGN_EEC1, encode_eec1(Some(1234.4), Some(-17.0), Some(42.0)), Signal::EngineSpeedRpm, 1234.4, 0.0625),
        (PGN_EEC1, encode_eec1(Some(1234.4), Some(-17.0), Some(42.0)), Signal::EngineTorquePct, -17.0, 0.0),
        (PGN_EEC1, encode_eec1(Some(1234.4), Some(-17.0), Some(42.0)), Signal::DriverDemandTorquePct, 42.0, 0.0),
        (PGN_LFE1, encode_lfe1(Some(31.27)), Signal::FuelRateLph, 31.27, 0.025),
        (PGN_AMB, encode_amb(Some(101.3), Some(-12.34)), Signal::BarometricPressureKpa, 101.3, 0.25),
        (PGN_AMB, encode_amb(Some(101.3), Some(-12.34)), Signal::AmbientTempC, -12.34, 0.015625),
        (PGN_VP, encode_vp(Some(57.705), Some(-11.9746)), Signal::LatitudeDeg, 57.705, 5e-8),
        (PGN_VP, encode_vp(Some(57.705), Some(-11.9746)), Signal::LongitudeDeg, -11.9746, 5e-8),
        (PGN_VDHR, encode_vdhr(Some(1_234_567.0)), Signal::TotalDistanceM, 1_234_567.0, 2.5),
        (PGN_CVW, encode_cvw(Some(38_765.0)), Signal::CombinationWeightKg, 38_765.0, 5.0),
        (PGN_ETC2, encode_etc2(Some(-2.0)), Signal::CurrentGear, -2.0, 0.0),
        (PGN_ETC2, encode_etc2(Some(12.0)), Signal::CurrentGear, 12.0, 0.0),
        (PGN_VDC2, encode_vdc2(Some(-0.31)), Signal::YawRateRadps, -0.31, 0.5 / 8192.0),
    ];
    for (pgn, frame, sig, want, tol) in cases {
        approx(get(&decode(pgn, &frame), sig), want, tol + 1e-9);
    }
}

#[test]
fn encode_special_values() {
    assert_eq!(encode_ccvs1(None), [0xFF; 8]);
    let f = encode_ccvs1(Some(f64::NAN));
    assert_eq!(get(&decode(PGN_CCVS1, &f), Signal::WheelSpeedMps), SpnValue::Error);
    // Clamped into the valid range.
    let f = encode_ccvs1(Some(1e9));
    approx(get(&decode(PGN_CCVS1, &f), Signal::WheelSpeedMps), 64255.0 / 256.0 / 3.6, 1e-12);
    let f = encode_ccvs1(Some(-5.0));
    approx(get(&decode(PGN_CCVS1, &f), Signal::WheelSpeedMps), 0.0, 0.0);
    let f = encode_vp(None, Some(f64::INFINITY));
    let v = decode(PGN_VP, &f);
    assert_eq!(get(&v, Signal::LatitudeDeg), SpnValue::NotAvailable);
    assert_eq!(get(&v, Signal::LongitudeDeg), SpnValue::Error);
    assert_eq!(&f[..4], &[0xFF; 4]);
    assert_eq!(&f[4..], &[0xFF, 0xFF, 0xFF, 0xFE]);
    // Unused bytes stay 0xFF.
    let f = encode_cvw(Some(1000.0));
    assert_eq!([f[0], f[1], f[4], f[5], f[6], f[7]], [0xFF; 6]);
}

#[test]
fn names_and_sources() {
    assert_eq!(pgn_name(61444), Some("Electronic Engine Controller 1"));
    assert_eq!(pgn_acronym(65265), Some("CCVS1"));
    assert_eq!(pgn_acronym(0), Some("TSC1"));
    assert_eq!(pgn_name(65300), Some("Proprietary B"));
    assert_eq!(pgn_name(12345), None);
    assert!(KNOWN_PGNS.windows(2).all(|w| w[0].pgn < w[1].pgn), "table must stay sorted");
    for s in Signal::ALL {
        if let Some(src) = signal_source(s) {
            assert!(pgn_info(src.pgn).is_some(), "{s:?} PGN {} has no name", src.pgn);
            // Each source PGN decodes to the signal (from an all-zero payload, which is valid everywhere).
            assert!(decode(src.pgn, &[0; 8]).iter().any(|(x, _)| *x == s), "{s:?}");
        }
    }
}
