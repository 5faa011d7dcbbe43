use super::*;
use crate::formats::can::error::CanError;

const START: u64 = 1_622_548_953_000_000_000;

fn parse_all(stamps: CandumpTimestamps, text: &str) -> Result<Vec<CanFrame>, CanError> {
    let mut p = CandumpLongParser::new(stamps, START);
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if let Some(f) = p.parse_line(l, i + 1)? {
            out.push(f);
        }
    }
    Ok(out)
}

fn one(stamps: CandumpTimestamps, line: &str) -> Result<Option<CanFrame>, CanError> {
    CandumpLongParser::new(stamps, START).parse_line(line, 7)
}

#[test]
fn absolute_seconds() {
    let text = "(1436509052.249713)  can0  18FEDF00   [8]  8A A0 28 FF FF FF FF FF\n\
                (1436509052.250001)  can0  123   [2]  11 22\n\
                (1436509052.260000)  can1  7FF   [0] \n";
    let f = parse_all(CandumpTimestamps::Absolute, text).expect("valid");
    assert_eq!(f.len(), 3);
    assert_eq!(f[0].t_ns, 1_436_509_052_249_713_000);
    assert_eq!((f[0].id, f[0].extended, f[0].len), (0x18FE_DF00, true, 8));
    assert_eq!(f[0].data, [0x8A, 0xA0, 0x28, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF]);
    assert_eq!((f[1].t_ns, f[1].id, f[1].extended, f[1].len), (1_436_509_052_250_001_000, 0x123, false, 2));
    assert_eq!(f[1].data, [0x11, 0x22, 0, 0, 0, 0, 0, 0]);
    assert_eq!((f[2].id, f[2].len), (0x7FF, 0));
}

#[test]
fn absolute_date_is_read_as_utc() {
    // 2021-06-01T12:02:33Z is Unix 1622548953 (checked with `date -u -d @1622548953`).
    let f = one(CandumpTimestamps::AbsoluteDate, "(2021-06-01 12:02:33.500000)  can0  123   [1]  AB").expect("ok").expect("frame");
    assert_eq!(f.t_ns, 1_622_548_953_500_000_000);
    for bad in [
        "(2021-13-01 12:02:33.5)  can0  123   [1]  AB",
        "(2021-06-01 24:02:33.5)  can0  123   [1]  AB",
        "(2021-06-01T12:02:33.5)  can0  123   [1]  AB",
        "(1969-12-31 23:59:59.0)  can0  123   [1]  AB",
        "(2021-06-01 12:02:3x.5)  can0  123   [1]  AB",
    ] {
        assert!(matches!(one(CandumpTimestamps::AbsoluteDate, bad), Err(CanError::BadTimestamp { line: 7, .. })), "{bad}");
    }
}

#[test]
fn delta_accumulates_from_start_including_skipped_lines() {
    let text = "(000.000000)  can0  18FEDF00   [8]  8A A0 28 FF FF FF FF FF\n\
                (000.005001)  can0  123   [8]  remote request\n\
                (000.010000)  can0  20000004   [8]  00 00 00 00 00 00 00 00   ERRORFRAME\n\
                \tcontroller-problem{rx-error-warning}\n\
                (001.000000)  can0  123   [1]  01\n\
                (000.000000)  can0  124   [1]  02\n";
    let f = parse_all(CandumpTimestamps::Delta, text).expect("valid");
    assert_eq!(f.len(), 3);
    let t: Vec<u64> = f.iter().map(|f| f.t_ns - START).collect();
    // The remote and error frames' deltas still count: 0 + 0.005001 + 0.010000 + 1.0.
    assert_eq!(t, [0, 1_015_001_000, 1_015_001_000]);
    assert_eq!((f[1].id, f[2].id), (0x123, 0x124));
}

#[test]
fn zero_relative_from_start() {
    let text = "(000.000000)  can0  123   [1]  01\n\
                (012.345678)  can0  123   [1]  02\n\
                (1234.000001)  can0  123   [1]  03\n";
    let f = parse_all(CandumpTimestamps::Zero, text).expect("valid");
    let t: Vec<u64> = f.iter().map(|f| f.t_ns - START).collect();
    assert_eq!(t, [0, 12_345_678_000, 1_234_000_001_000]);
    assert_eq!(f.iter().map(|f| f.data[0]).collect::<Vec<_>>(), [1, 2, 3]);
}

#[test]
fn extra_columns_are_accepted() {
    // candump -x (direction, BRS, ESI) and -a (ASCII column, may contain spaces and quotes).
    let f = one(CandumpTimestamps::Absolute, "(1436509052.249713)  can0  RX - -  18FEDF00   [8]  8A A0 28 20 27 41 FF FF   '..( 'A..'")
        .expect("ok")
        .expect("frame");
    assert_eq!((f.id, f.len, f.data[3], f.data[4]), (0x18FE_DF00, 8, 0x20, 0x27));
    let f = one(CandumpTimestamps::Absolute, "(1436509052.249713)  vcan0  TX  123   [1]  41               'A'").expect("ok").expect("frame");
    assert_eq!((f.id, f.data[0]), (0x123, 0x41));
}

#[test]
fn hostile_lines_are_errors_naming_the_line() {
    use CandumpTimestamps::Absolute as A;
    type Check = fn(&CanError) -> bool;
    let cases: &[(&str, Check)] = &[
        ("(1436509052.249713)  can0  123   [2]  11 2G", |e| matches!(e, CanError::BadHex { line: 7, .. })),
        ("(1436509052.249713)  can0  123   [2]  11 G2", |e| matches!(e, CanError::BadHex { .. })),
        ("(1436509052.249713)  can0  123   [2]  112", |e| matches!(e, CanError::BadHex { .. })),
        ("(1436509052.249713)  can0  123   [8]  11 22 33", |e| matches!(e, CanError::DlcMismatch { dlc: 8, bytes: 3, .. })),
        ("(1436509052.249713)  can0  123   [1]  11 22", |e| matches!(e, CanError::DlcMismatch { dlc: 1, bytes: 2, .. })),
        ("(1436509052.249713)  can0  123   [2]  11 22 extra", |e| matches!(e, CanError::BadHex { .. })),
        ("(1436509052.249713)  can0  123   [9]  11", |e| matches!(e, CanError::BadLine { .. })),
        ("(1436509052.249713)  can0  123  [64]  11 22", |e| matches!(e, CanError::CanFdUnsupported { line: 7 })),
        ("(1436509052.249713)  can0  123  [08]  11 22 33 44 55 66 77 88", |e| matches!(e, CanError::CanFdUnsupported { .. })),
        ("(1436509052.249713)  can0  123##1112233", |e| matches!(e, CanError::BadId { .. })),
        ("(1436509052.249713)  can0  1234   [1]  11", |e| matches!(e, CanError::BadId { .. })),
        ("(1436509052.249713)  can0  800   [1]  11", |e| matches!(e, CanError::BadId { .. })),
        ("(1436509052.249713)  can0  4FFFFFFF   [1]  11", |e| matches!(e, CanError::BadId { .. })),
        ("(1436509052.249713)  can0  +12   [1]  11", |e| matches!(e, CanError::BadId { .. })),
        ("(1436509052.249713)  can0  123   [x]  11", |e| matches!(e, CanError::BadLine { .. })),
        ("(1436509052.249713)  can0  123   [1]", |e| matches!(e, CanError::DlcMismatch { dlc: 1, bytes: 0, .. })),
        ("(1436509052.249713)  can0  123", |e| matches!(e, CanError::BadLine { .. })),
        ("(1436509052.249713)", |e| matches!(e, CanError::BadLine { .. })),
        ("(1436509052.249713  can0  123   [1]  11", |e| matches!(e, CanError::BadLine { .. })),
        ("(-1.0)  can0  123   [1]  11", |e| matches!(e, CanError::BadTimestamp { .. })),
        ("(1e3)  can0  123   [1]  11", |e| matches!(e, CanError::BadTimestamp { .. })),
        ("(99999999999999999999.0)  can0  123   [1]  11", |e| matches!(e, CanError::BadTimestamp { .. })),
        ("  can0  123   [1]  11", |e| matches!(e, CanError::BadLine { .. })),
        ("\tcontroller-problem{rx-error-warning}", |e| matches!(e, CanError::BadLine { .. })),
        ("(1436509052.249713)  can0  20000004   [8]  00 00 00 00 00 00 00 00   junk", |e| matches!(e, CanError::BadLine { .. })),
        ("(1436509052.249713)  can0  123   [2]  11 22   'unterminated", |e| matches!(e, CanError::BadHex { .. })),
        ("(1436509052.249713)  can0  123   [1]  ü1", |e| matches!(e, CanError::BadHex { .. })),
    ];
    for (line, want) in cases {
        let e = one(A, line).expect_err(line);
        assert!(want(&e), "{line}: {e:?}");
        assert!(e.to_string().contains("line 7"), "{e}");
    }
}

#[test]
fn skipped_lines() {
    use CandumpTimestamps::Absolute as A;
    for line in [
        "",
        "  ",
        "# comment",
        "(1436509052.249713)  can0  123   [8]  remote request",
        "(1436509052.249713)  can0  18FEDF00   [0]  remote request",
        "(1436509052.249713)  can0  20000080   [8]  00 00 00 00 00 00 00 00   ERRORFRAME",
        "(1436509052.249713)  can0  20000080   [8]  00 00 00 00 00 00 00 00",
    ] {
        assert_eq!(one(A, line), Ok(None), "{line:?}");
    }
}

#[test]
fn relative_overflow_is_a_timestamp_error() {
    let mut p = CandumpLongParser::new(CandumpTimestamps::Delta, u64::MAX - 1);
    assert!(matches!(p.parse_line("(001.000000)  can0  123   [1]  11", 3), Err(CanError::BadTimestamp { line: 3, .. })));
    let mut p = CandumpLongParser::new(CandumpTimestamps::Delta, 0);
    let big = "(18000000000.000000)  can0  123   [1]  11";
    assert!(p.parse_line(big, 1).is_ok());
    assert!(matches!(p.parse_line(big, 2), Err(CanError::BadTimestamp { line: 2, .. })));
}

#[test]
fn sniffing() {
    use CandumpTimestamps::*;
    assert_eq!(sniff_long("(1436509052.249713)  can0  18FEDF00   [8]  8A"), Some(LongSniff::Known(Absolute)));
    assert_eq!(sniff_long("(2015-07-10 06:17:32.249713)  can0  123   [1]  8A"), Some(LongSniff::Known(AbsoluteDate)));
    assert_eq!(sniff_long("(000.005001)  can0  18FEDF00   [8]  8A"), Some(LongSniff::Relative));
    assert_eq!(sniff_long("(000.005001)  can0  RX - -  18FEDF00   [8]  8A"), Some(LongSniff::Relative));
    assert_eq!(sniff_long("  can0  18FEDF00   [8]  8A A0"), Some(LongSniff::NoTimestamp));
    assert_eq!(sniff_long("(1436509052.249713) can0 18FEF100#FFFF"), None);
    assert_eq!(sniff_long("timestamp_s,can_id,dlc,data_hex"), None);
    assert_eq!(sniff_long("(1.0"), None);
    assert_eq!(sniff_long(""), None);
}
