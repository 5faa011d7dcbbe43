use super::*;
use crate::oc::CanFrame;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The VIN payload exactly as a real CSS Electronics log sends it (LOG_FCBF0606_00003482, 28 bytes by BAM).
const REAL_VIN: &[u8] = b"1L06130RELP969468>,\x05)]\x07\x01'\x01\x01*";

fn feed(r: &mut TpReassembler, frames: &[CanFrame]) -> Vec<TpMessage> {
    frames.iter().filter_map(|f| r.push(f)).collect()
}

fn frame(id: J1939Id, t_ns: u64, data: [u8; 8]) -> CanFrame {
    CanFrame { t_ns, id: id.to_raw(), extended: true, len: 8, data }
}

#[test]
fn bam_in_order_gives_the_exact_bytes() {
    let frames = encode_bam(PGN_VI, 0x00, REAL_VIN, 1_000, 50_000_000);
    assert_eq!(frames.len(), 1 + 4, "28 bytes = 4 packets");
    // The TP.CM as the real log has it: 1CECFF00 20 1C 00 04 FF EC FE 00.
    assert_eq!(frames[0].id, 0x1CEC_FF00);
    assert_eq!(frames[0].data, [0x20, 0x1C, 0x00, 0x04, 0xFF, 0xEC, 0xFE, 0x00]);
    assert_eq!(frames[1].id, 0x1CEB_FF00);
    let mut r = TpReassembler::new();
    let got = feed(&mut r, &frames);
    assert_eq!(got.len(), 1);
    assert_eq!((got[0].pgn, got[0].source, got[0].destination), (PGN_VI, 0, 0xFF));
    assert_eq!(got[0].data, REAL_VIN);
    assert_eq!(got[0].t_ns, 1_000 + 4 * 50_000_000);
    assert_eq!(r.stats, TpStats { completed: 1, ..Default::default() });
    assert_eq!(r.open_sessions(), 0);
    assert_eq!(parse_vin(&got[0].data).as_deref(), Some("1L06130RELP969468"));
}

#[test]
fn out_of_order_and_duplicate_packets() {
    let data: Vec<u8> = (0..100u8).collect(); // 15 packets, the last with 2 bytes + padding
    let f = encode_bam(65226, 0x29, &data, 0, 10_000_000);
    let mut order: Vec<CanFrame> = vec![f[0]];
    // Reverse order, with packets 3 and 9 repeated identically.
    for k in (1..f.len()).rev() {
        order.push(f[k]);
        if k == 3 || k == 9 {
            order.push(f[k]);
        }
    }
    let mut r = TpReassembler::new();
    let got = feed(&mut r, &order);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].data, data);
    assert_eq!(r.stats.completed, 1);
    assert_eq!(r.stats.dropped, 0);
}

#[test]
fn a_conflicting_repeat_drops_the_session() {
    let f = encode_bam(PGN_VI, 0, REAL_VIN, 0, 1_000);
    let mut bad = f[2];
    bad.data[3] ^= 0x40;
    let mut r = TpReassembler::new();
    assert!(feed(&mut r, &[f[0], f[1], f[2], bad, f[3], f[4]]).is_empty());
    assert_eq!(r.stats.dropped, 1);
    // f[3] and f[4] then fit no session.
    assert_eq!(r.stats.orphan_packets, 2);
}

#[test]
fn lost_packet_then_a_new_announcement() {
    let f = encode_bam(PGN_VI, 0, REAL_VIN, 0, 1_000);
    let g = encode_bam(PGN_VI, 0, b"YV2A4C2A9RA123456*", 10_000, 1_000);
    let mut r = TpReassembler::new();
    // Packet 2 of the first transfer is lost; the second BAM replaces it and completes.
    let mut frames = vec![f[0], f[1], f[3], f[4]];
    frames.extend_from_slice(&g);
    let got = feed(&mut r, &frames);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].data, b"YV2A4C2A9RA123456*");
    assert_eq!((r.stats.dropped, r.stats.completed), (1, 1));
}

#[test]
fn a_packet_after_the_timeout_is_not_merged() {
    let f = encode_bam(PGN_VI, 0, REAL_VIN, 0, 1_000);
    let mut late = f[4];
    late.t_ns = f[3].t_ns + TP_TIMEOUT_NS + 1;
    let mut r = TpReassembler::new();
    assert!(feed(&mut r, &[f[0], f[1], f[2], f[3], late]).is_empty());
    assert_eq!((r.stats.dropped, r.stats.orphan_packets, r.open_sessions()), (1, 1, 0));
    // Exactly at the timeout is still accepted.
    let mut edge = f[4];
    edge.t_ns = f[3].t_ns + TP_TIMEOUT_NS;
    assert_eq!(feed(&mut r, &[f[0], f[1], f[2], f[3], edge]).len(), 1);
}

#[test]
fn interleaved_senders_stay_apart() {
    let a = encode_bam(PGN_VI, 0x00, REAL_VIN, 0, 1_000);
    let b = encode_bam(PGN_CI, 0x17, b"VOLVO*FH16*SN-0042*U7*", 500, 1_000);
    let mut frames = Vec::new();
    for k in 0..a.len().max(b.len()) {
        frames.extend(a.get(k));
        frames.extend(b.get(k));
    }
    let mut r = TpReassembler::new();
    let got = feed(&mut r, &frames);
    assert_eq!(got.len(), 2);
    let vi = got.iter().find(|m| m.pgn == PGN_VI).expect("VIN");
    let ci = got.iter().find(|m| m.pgn == PGN_CI).expect("CI");
    assert_eq!((vi.source, vi.data.as_slice()), (0x00, REAL_VIN));
    assert_eq!((ci.source, ci.data.as_slice()), (0x17, &b"VOLVO*FH16*SN-0042*U7*"[..]));
}

#[test]
fn rts_cts_transfer_is_reassembled_passively() {
    // RTS from 0x00 to 0x29 (max 2 packets per CTS), CTS from 0x29, DT to 0x29, end-of-message ack.
    let cm = |src, dst| J1939Id { priority: 7, pgn: PGN_TP_CM, source: src, destination: Some(dst) };
    let dt = J1939Id { priority: 7, pgn: PGN_TP_DT, source: 0x00, destination: Some(0x29) };
    let msg: Vec<u8> = b"DAF*XF*0123456789*".to_vec(); // 18 bytes, 3 packets
    let mut frames =
        vec![frame(cm(0x00, 0x29), 0, [16, 18, 0, 3, 2, 0xEB, 0xFE, 0x00]), frame(cm(0x29, 0x00), 1, [17, 2, 1, 0xFF, 0xFF, 0xEB, 0xFE, 0x00])];
    for (k, c) in msg.chunks(7).enumerate() {
        let mut d = [0xFF; 8];
        d[0] = k as u8 + 1;
        d[1..=c.len()].copy_from_slice(c);
        frames.push(frame(dt, 2 + k as u64, d));
    }
    frames.push(frame(cm(0x29, 0x00), 9, [19, 18, 0, 3, 0xFF, 0xEB, 0xFE, 0x00]));
    let mut r = TpReassembler::new();
    let got = feed(&mut r, &frames);
    assert_eq!(got.len(), 1);
    assert_eq!((got[0].pgn, got[0].destination, got[0].data.clone()), (PGN_CI, 0x29, msg));
    // An abort from the receiver ends the transfer it names.
    let mut r = TpReassembler::new();
    feed(&mut r, &frames[..3]);
    assert_eq!(r.open_sessions(), 1);
    r.push(&frame(cm(0x29, 0x00), 5, [255, 1, 0xFF, 0xFF, 0xFF, 0xEB, 0xFE, 0x00]));
    assert_eq!((r.open_sessions(), r.stats.dropped), (0, 1));
}

#[test]
fn impossible_announcements_are_counted() {
    let cm = J1939Id { priority: 7, pgn: PGN_TP_CM, source: 3, destination: Some(0xFF) };
    let mut r = TpReassembler::new();
    for d in [
        [32, 0, 0, 0, 0xFF, 0xEC, 0xFE, 0],         // size 0
        [32, 0xFA, 0x06, 255, 0xFF, 0xEC, 0xFE, 0], // 1786 bytes
        [32, 28, 0, 5, 0xFF, 0xEC, 0xFE, 0],        // 28 bytes need 4 packets
    ] {
        r.push(&frame(cm, 0, d));
    }
    let mut short = frame(cm, 0, [32, 28, 0, 4, 0xFF, 0xEC, 0xFE, 0]);
    short.len = 5;
    r.push(&short);
    assert_eq!((r.stats.bad_announcements, r.open_sessions()), (4, 0));
    // The largest message is fine.
    let big: Vec<u8> = (0..TP_MAX_SIZE).map(|i| (i % 251) as u8).collect();
    let got = feed(&mut r, &encode_bam(65226, 9, &big, 0, 1));
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].data, big);
}

#[test]
fn sessions_are_bounded() {
    let mut r = TpReassembler::new();
    for k in 0..3000u64 {
        let cm = J1939Id { priority: 7, pgn: PGN_TP_CM, source: (k % 256) as u8, destination: Some((k / 256) as u8) };
        r.push(&frame(cm, k, [32, 0xF9, 0x06, 255, 0xFF, 0xEC, 0xFE, 0]));
        assert!(r.open_sessions() <= MAX_SESSIONS);
    }
    assert_eq!(r.open_sessions(), MAX_SESSIONS);
    assert_eq!(r.stats.dropped, 3000 - MAX_SESSIONS as u64);
}

#[test]
fn random_tp_traffic_never_panics() {
    // Seeded random TP.CM / TP.DT frames among few addresses, so that sessions really collide.
    let mut rng = StdRng::seed_from_u64(9);
    let mut r = TpReassembler::new();
    let mut id = VehicleIdentification::default();
    for k in 0..200_000u64 {
        let pgn = if rng.random::<bool>() { PGN_TP_CM } else { PGN_TP_DT };
        let jid = J1939Id { priority: 7, pgn, source: rng.random_range(0..3), destination: Some([0xFF, 1][rng.random_range(0..2)]) };
        let mut d: [u8; 8] = rng.random();
        if pgn == PGN_TP_CM {
            d[0] = [16, 32, 255, 17][rng.random_range(0..4)];
            let size = rng.random_range(0..40u16);
            d[1..3].copy_from_slice(&size.to_le_bytes());
            d[3] = if rng.random::<bool>() { size.div_ceil(7) as u8 } else { rng.random() };
            d[5..8].copy_from_slice(&[0xEC, 0xFE, 0]);
        } else {
            d[0] = rng.random_range(0..8);
        }
        let f = CanFrame { t_ns: k * 1_000_000, id: jid.to_raw(), extended: true, len: rng.random_range(0..=8), data: d };
        if let Some(m) = r.push(&f) {
            assert!(!m.data.is_empty() && m.data.len() < 40, "{m:?}");
        }
        id.push(&f);
        assert!(r.open_sessions() <= MAX_SESSIONS);
    }
    assert!(r.stats.completed > 0, "{:?}", r.stats);
    assert!(id.vins().len() <= MAX_VINS);
}

#[test]
fn vin_rule() {
    assert_eq!(parse_vin(REAL_VIN).as_deref(), Some("1L06130RELP969468"));
    assert_eq!(parse_vin(b"YV2A4C2A9RA123456*").as_deref(), Some("YV2A4C2A9RA123456"));
    assert_eq!(parse_vin(b"YV2A4C2A9RA123456").as_deref(), Some("YV2A4C2A9RA123456"));
    assert_eq!(parse_vin(b"  TRUCK42 \0\0*").as_deref(), Some("TRUCK42"));
    assert_eq!(parse_vin(b"T42*\xFF\xFF\xFF\xFF").as_deref(), Some("T42"));
    assert_eq!(parse_vin(b"00000000000000000*"), None, "placeholder");
    assert_eq!(parse_vin(b"*"), None);
    assert_eq!(parse_vin(b""), None);
    assert_eq!(parse_vin(b"AB\x05CD*"), None, "control byte inside");
    assert_eq!(parse_vin(b"../../etc*"), None);
    assert_eq!(parse_vin(b"YV2A4C2A 9RA123456*"), None, "space inside");
    assert_eq!(parse_vin(b"YV2A4C2AIRA12345*"), Some("YV2A4C2AIRA12345".into()), "16 chars: not ISO, still alphanumeric");
    assert_eq!(parse_vin(&[b'A'; 40]), None, "too long and one character");
    let long: Vec<u8> = (0..40).map(|i| b'A' + (i % 26) as u8).collect();
    assert_eq!(parse_vin(&long), None, "40 letters (with I and O): not ISO and too long");
}

#[test]
fn component_id_fields() {
    let c = parse_component_id(b"VOLVO*FH16*SN-0042*U7*").expect("fields");
    assert_eq!(c.make.as_deref(), Some("VOLVO"));
    assert_eq!(c.model.as_deref(), Some("FH16"));
    assert_eq!(c.serial.as_deref(), Some("SN-0042"));
    assert_eq!(c.unit.as_deref(), Some("U7"));
    let c = parse_component_id(b"SCANIA**\x01\x02*").expect("make only");
    assert_eq!((c.make.as_deref(), c.model, c.serial), (Some("SCANIA"), None, None));
    assert_eq!(parse_component_id(b"****"), None);
    assert_eq!(parse_component_id(b""), None);
}

#[test]
fn vehicle_identification_collects_from_frames() {
    let mut v = VehicleIdentification::default();
    let mut frames = encode_bam(PGN_VI, 0, b"YV2A4C2A9RA123456*", 0, 1_000);
    frames.extend(encode_bam(PGN_VI, 0x21, b"WDB9634031L738236*", 100_000, 1_000));
    frames.extend(encode_bam(PGN_VI, 0, b"YV2A4C2A9RA123456*", 200_000, 1_000));
    frames.extend(encode_bam(PGN_CI, 0x17, b"VOLVO*FH16*SN-0042*U7*", 300_000, 1_000));
    // A single-frame VIN (short, non-ISO) counts too.
    let single = J1939Id { priority: 6, pgn: PGN_VI, source: 0x33, destination: None };
    frames.push(frame(single, 400_000, *b"FLEET7*\xFF"));
    for f in &frames {
        v.push(f);
    }
    assert_eq!(v.vin(), Some("YV2A4C2A9RA123456"), "sent twice");
    assert_eq!(v.vins(), ["YV2A4C2A9RA123456", "WDB9634031L738236", "FLEET7"]);
    assert_eq!(v.components.get(&0x17).and_then(|c| c.model.as_deref()), Some("FH16"));
    assert_eq!(v.tp_stats().completed, 4);
    // Ties go to the first seen.
    let mut w = VehicleIdentification::default();
    for f in encode_bam(PGN_VI, 1, b"BBBB1*", 0, 1).iter().chain(&encode_bam(PGN_VI, 2, b"AAAA1*", 10, 1)) {
        w.push(f);
    }
    assert_eq!(w.vin(), Some("BBBB1"));
    // The table of distinct VINs is bounded.
    let mut z = VehicleIdentification::default();
    for k in 0..100u64 {
        for f in encode_bam(PGN_VI, 1, format!("VIN{k:05}X*").as_bytes(), k * 1_000, 1) {
            z.push(&f);
        }
    }
    assert_eq!(z.vins().len(), MAX_VINS);
}
