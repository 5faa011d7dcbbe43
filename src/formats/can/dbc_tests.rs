use super::*;
use crate::formats::can::error::CanError;

fn sig(start_bit: u16, size: u16, little_endian: bool, signed: bool) -> DbcSignal {
    DbcSignal {
        name: "s".into(),
        start_bit,
        size,
        little_endian,
        signed,
        factor: 1.0,
        offset: 0.0,
        min: 0.0,
        max: 0.0,
        unit: String::new(),
        spn: None,
    }
}

const CSS_LIKE: &str = r#"VERSION ""

NS_ :
    CM_
    BA_DEF_
BS_:
BU_:

BO_ 2364540158 EEC1: 8 Vector__XXX
 SG_ EngineSpeed : 24|16@1+ (0.125,0) [0|8031.875] "rpm" Vector__XXX

BO_ 2566844926 CCVS1: 8 Vector__XXX
 SG_ WheelBasedVehicleSpeed : 8|16@1+ (0.00390625,0) [0|250.996] "km/h" Vector__XXX

BO_ 2566845438 VP: 8 Vector__XXX
 SG_ Latitude : 0|32@1+ (1E-007,-210) [-210|211.1008122] "deg" Vector__XXX
 SG_ Longitude : 32|32@1+ (1E-007,-210) [-210|211.1008122] "deg" Vector__XXX

BO_ 1234 Motorola11: 4 ECU
 SG_ Mux M : 7|8@0+ (1,0) [0|255] "" ECU
 SG_ A m0 : 15|8@0+ (1,0) [0|255] "" ECU
 SG_ B m1 : 15|8@0+ (1,0) [0|255] "" ECU
 SG_ Temp : 23|12@0- (0.5,-10) [-100|100] "degC" ECU,Other

BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX
 SG_ Orphan : 0|8@1+ (1,0) [0|0] "" Vector__XXX

CM_ BO_ 2364540158 "Electronic Engine Controller 1
BO_ 99 NotAMessage: 8 X
 SG_ NotASignal : 0|8@1+ (1,0) [0|0] "" X";
CM_ SG_ 2364540158 EngineSpeed "Actual engine speed; with \"quotes\"";
BA_DEF_ SG_  "SPN" INT 0 524287;
BA_ "SPN" SG_ 2364540158 EngineSpeed 190;
BA_ "SPN" SG_ 2566844926 WheelBasedVehicleSpeed 84;
VAL_ 1234 Mux 0 "zero" 1 "one" ;
SIG_VALTYPE_ 1234 Temp : 0;
"#;

#[test]
fn parses_messages_signals_and_spns() {
    let dbc = Dbc::parse(CSS_LIKE).expect("valid DBC");
    let names: Vec<&str> = dbc.messages.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["EEC1", "CCVS1", "VP", "Motorola11"]);
    let eec1 = dbc.message("EEC1").expect("EEC1");
    assert_eq!((eec1.id, eec1.extended, eec1.dlc), (0x0CF0_04FE, true, 8));
    assert_eq!(eec1.pgn(), Some(61444));
    let es = eec1.signal("EngineSpeed").expect("signal");
    assert_eq!((es.start_bit, es.size, es.little_endian, es.signed), (24, 16, true, false));
    assert_eq!((es.factor, es.offset, es.min, es.max), (0.125, 0.0, 0.0, 8031.875));
    assert_eq!((es.unit.as_str(), es.spn), ("rpm", Some(190)));
    let ccvs = dbc.message("CCVS1").expect("CCVS1");
    assert_eq!(ccvs.pgn(), Some(65265));
    assert_eq!(ccvs.signals[0].spn, Some(84));
    let vp = dbc.message("VP").expect("VP");
    assert_eq!(vp.signals[0].factor, 1e-7);
    assert_eq!(vp.signals[1].offset, -210.0);
    let m = dbc.message("Motorola11").expect("Motorola11");
    assert_eq!((m.id, m.extended, m.pgn()), (1234, false, None));
    let sig_names: Vec<&str> = m.signals.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(sig_names, ["Mux", "Temp"]);
    assert_eq!(m.multiplexed_skipped, 2);
    assert!(m.signals[1].signed && !m.signals[1].little_endian);
    assert_eq!(m.signals[1].unit, "degC");
}

#[test]
fn multiline_strings_do_not_leak_statements() {
    let dbc = Dbc::parse(CSS_LIKE).expect("valid DBC");
    assert!(dbc.message("NotAMessage").is_none());
    assert!(dbc.messages.iter().all(|m| m.signal("NotASignal").is_none() && m.signal("Orphan").is_none()));
}

#[test]
fn messages_for_pgn_ignores_priority_and_source() {
    let dbc = Dbc::parse(CSS_LIKE).expect("valid DBC");
    let found: Vec<&str> = dbc.messages_for_pgn(61444).map(|m| m.name.as_str()).collect();
    assert_eq!(found, ["EEC1"]);
    // Bus frame 0x0CF00400 (SA 0x00) has the same PGN as the DBC's 0x0CF004FE.
    assert_eq!(J1939Id::from_raw(0x0CF0_0400).pgn, 61444);
    assert_eq!(dbc.messages_for_pgn(65269).count(), 0);
}

#[test]
fn decodes_css_signals() {
    let dbc = Dbc::parse(CSS_LIKE).expect("valid DBC");
    let es = dbc.message("EEC1").and_then(|m| m.signal("EngineSpeed")).expect("signal");
    assert_eq!(es.decode(&[0xF1, 0x8C, 0x96, 0x40, 0x1A, 0xFF, 0xFF, 0xFF]), Some(840.0));
    let ws = dbc.message("CCVS1").and_then(|m| m.signal("WheelBasedVehicleSpeed")).expect("signal");
    assert_eq!(ws.decode(&[0xFF, 0x00, 0x19, 0xFF, 0, 0, 0, 0]), Some(25.0));
    let lat = dbc.message("VP").and_then(|m| m.signal("Latitude")).expect("signal");
    let v = lat.decode(&[0x40, 0xC7, 0x8F, 0x9F, 0, 0, 0, 0]).expect("fits");
    assert!((v - 57.7).abs() < 1e-9, "{v}");
    // Motorola 12-bit signed at start bit 23: byte 2 (all 8 bits) then the high nibble of byte 3.
    let t = dbc.message("Motorola11").and_then(|m| m.signal("Temp")).expect("signal");
    // raw 0xFFE = -2 -> -2 * 0.5 - 10 = -11.
    assert_eq!(t.decode(&[0, 0, 0xFF, 0xE0]), Some(-11.0));
    // raw 0x064 = 100 -> 40.
    assert_eq!(t.decode(&[0, 0, 0x06, 0x40]), Some(40.0));
    assert_eq!(t.decode(&[0, 0, 0x06]), None);
}

#[test]
fn intel_bit_layout() {
    // Bits 12..=18: byte 1 bits 4-7 (low 4 bits of the value), byte 2 bits 0-2 (high 3 bits).
    assert_eq!(sig(12, 7, true, false).raw_bits(&[0x00, 0xA0, 0x05]), Some(0b101_1010));
    assert_eq!(sig(0, 16, true, false).raw_bits(&[0x34, 0x12]), Some(0x1234));
    assert_eq!(sig(0, 64, true, false).raw_bits(&[1, 2, 3, 4, 5, 6, 7, 8]), Some(0x0807_0605_0403_0201));
    assert_eq!(sig(56, 16, true, false).raw_bits(&[0; 8]), None);
    assert_eq!(sig(60, 4, true, false).raw_bits(&[0, 0, 0, 0, 0, 0, 0, 0xC0]), Some(0xC));
}

#[test]
fn motorola_bit_layout() {
    // Start bit 7 = MSB of byte 0: big-endian 16-bit.
    assert_eq!(sig(7, 16, false, false).raw_bits(&[0x12, 0x34]), Some(0x1234));
    // Start bit 3: low nibble of byte 0 is the high part, then all of byte 1.
    assert_eq!(sig(3, 12, false, false).raw_bits(&[0xAB, 0xCD]), Some(0xBCD));
    // Start bit 13 = byte 1 bit 5: byte 1 bits 5..0, then byte 2 bits 7..4.
    assert_eq!(sig(13, 10, false, false).raw_bits(&[0, 0b0010_1101, 0b1001_0000]), Some(0b10_1101_1001));
    // Single bit and a bit that runs off the end.
    assert_eq!(sig(0, 1, false, false).raw_bits(&[0x01]), Some(1));
    assert_eq!(sig(63, 16, false, false).raw_bits(&[0; 8]), None);
    assert_eq!(sig(63, 8, false, false).raw_bits(&[0, 0, 0, 0, 0, 0, 0, 0x81]), Some(0x81));
    // The same two bytes read in the two orders give byte-swapped values.
    let data = [0xCD, 0xAB];
    assert_eq!(sig(0, 16, true, false).raw_bits(&data), Some(0xABCD));
    assert_eq!(sig(7, 16, false, false).raw_bits(&data), Some(0xCDAB));
}

#[test]
fn signed_values() {
    let mut s = sig(0, 8, true, true);
    assert_eq!(s.decode(&[0xFE]), Some(-2.0));
    assert_eq!(s.decode(&[0x7F]), Some(127.0));
    s.factor = 0.5;
    s.offset = 1.0;
    assert_eq!(s.decode(&[0xFE]), Some(0.0));
    assert_eq!(sig(7, 12, false, true).decode(&[0xFF, 0xF0]), Some(-1.0));
    assert_eq!(sig(0, 64, true, true).decode(&[0xFF; 8]), Some(-1.0));
}

#[test]
fn errors_carry_line_numbers() {
    let text = "VERSION \"\"\n\nBO_ 100 M: 8 X\n SG_ S : 0|8@2+ (1,0) [0|1] \"\" X\n";
    match Dbc::parse(text) {
        Err(CanError::DbcSyntax { line, what }) => {
            assert_eq!(line, 4);
            assert!(what.contains("byte order"), "{what}");
        }
        other => panic!("expected syntax error, got {other:?}"),
    }
    let text = "BO_ 100 M: 8 X\n SG_ S : 0|8@1+ (x,0) [0|1] \"\" X\n";
    assert!(matches!(Dbc::parse(text), Err(CanError::DbcSyntax { line: 2, .. })));
    let text = "BO_ 100 M: 8 X\n SG_ S : 0|0@1+ (1,0) [0|1] \"\" X\n";
    assert!(matches!(Dbc::parse(text), Err(CanError::DbcSyntax { line: 2, .. })));
    let text = "BO_ abc M: 8 X\n";
    assert!(matches!(Dbc::parse(text), Err(CanError::DbcSyntax { line: 1, .. })));
    let text = "BO_ 100 M: 8 X\n SG_ S : 0|8@1+ (1,0) [0|1] \"unterminated\n";
    assert!(matches!(Dbc::parse(text), Err(CanError::DbcSyntax { line: 2, .. })));
    let text = "BU_: X\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" X\n";
    match Dbc::parse(text) {
        Err(CanError::DbcSignalOutsideMessage { line, signal }) => {
            assert_eq!((line, signal.as_str()), (2, "S"))
        }
        other => panic!("expected outside-message error, got {other:?}"),
    }
    // The error message names the line.
    let e = Dbc::parse("BO_ 1 M 8 X\n").expect_err("no colon");
    assert!(e.to_string().contains("line 1"), "{e}");
}

#[test]
fn parse_bytes_accepts_latin1() {
    let mut bytes = b"BO_ 100 M: 8 X\n SG_ T : 0|8@1+ (1,-40) [-40|210] \"".to_vec();
    bytes.push(0xB0); // degree sign in Latin-1
    bytes.extend_from_slice(b"C\" X\n");
    let dbc = Dbc::parse_bytes(&bytes).expect("parses");
    assert_eq!(dbc.messages[0].signals[0].unit, "\u{b0}C");
}
