use super::*;
use crate::formats::can::error::CanError;

fn frame(line: &str) -> CanFrame {
    parse_candump_line(line, 1).expect("parses").expect("is a frame")
}

#[test]
fn candump_extended_frame() {
    let f = frame("(1436509052.249713) can0 18FEF100#FFFFA00000FFFFFF");
    assert_eq!(f.t_ns, 1_436_509_052_249_713_000);
    assert_eq!((f.id, f.extended, f.len), (0x18FE_F100, true, 8));
    assert_eq!(f.data, [0xFF, 0xFF, 0xA0, 0x00, 0x00, 0xFF, 0xFF, 0xFF]);
}

#[test]
fn candump_standard_short_and_dotted() {
    let f = frame("(0.000001) vcan0 123#DEAD");
    assert_eq!((f.t_ns, f.id, f.extended, f.len), (1_000, 0x123, false, 2));
    assert_eq!(f.data, [0xDE, 0xAD, 0, 0, 0, 0, 0, 0]);
    let f = frame("(5) can1 7FF#11.22.33");
    assert_eq!((f.t_ns, f.len, f.data[2]), (5_000_000_000, 3, 0x33));
    let f = frame("(1.5) can0 00000123#");
    assert_eq!((f.id, f.extended, f.len), (0x123, true, 0));
    // Trailing direction flag.
    assert_eq!(frame("(1.0) can0 123#01 R").len, 1);
}

#[test]
fn candump_skips() {
    for line in ["", "   ", "# comment", "(1.0) can0 123#R", "(1.0) can0 123#R8", "(1.0) can0 20000080#0000000000000000"] {
        assert_eq!(parse_candump_line(line, 1), Ok(None), "{line:?}");
    }
}

#[test]
fn candump_errors() {
    assert_eq!(parse_candump_line("(1.0) can0 123##1112233", 7), Err(CanError::CanFdUnsupported { line: 7 }));
    assert!(matches!(parse_candump_line("(1.0) can0 800#00", 2), Err(CanError::BadId { line: 2, .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 1234#00", 2), Err(CanError::BadId { line: 2, .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 4FFFFFFF#00", 2), Err(CanError::BadId { .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 12G#00", 2), Err(CanError::BadId { .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 123#0", 3), Err(CanError::BadHex { line: 3, .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 123#0G", 3), Err(CanError::BadHex { .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 123#001122334455667788", 3), Err(CanError::BadHex { .. })));
    assert!(matches!(parse_candump_line("(-1.0) can0 123#00", 4), Err(CanError::BadTimestamp { line: 4, .. })));
    assert!(matches!(parse_candump_line("(nan) can0 123#00", 4), Err(CanError::BadTimestamp { .. })));
    assert!(matches!(parse_candump_line("1.0 can0 123#00", 5), Err(CanError::BadLine { line: 5, .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 12300", 5), Err(CanError::BadLine { .. })));
    assert!(matches!(parse_candump_line("(1.0) can0", 5), Err(CanError::BadLine { .. })));
    assert!(matches!(parse_candump_line("(1.0) can0 123#00 extra stuff", 5), Err(CanError::BadLine { .. })));
    let e = parse_candump_line("(1.0) can0 123#0", 42).expect_err("bad hex");
    assert!(e.to_string().contains("line 42"), "{e}");
}

#[test]
fn css_csv_lines() {
    assert_eq!(parse_css_csv_line(CSS_CSV_HEADER, 1, 0), Ok(None));
    assert_eq!(parse_css_csv_line("", 2, 0), Ok(None));
    let f = parse_css_csv_line("1.084600,0CF00400,8,F0FF7D0000FFFFFF", 2, 0).expect("ok").expect("frame");
    assert_eq!((f.t_ns, f.id, f.extended, f.len), (1_084_600_000, 0x0CF0_0400, true, 8));
    assert_eq!(f.data, [0xF0, 0xFF, 0x7D, 0x00, 0x00, 0xFF, 0xFF, 0xFF]);
    let f = parse_css_csv_line("2.927500,065,1,00\r", 3, 1_000).expect("ok").expect("frame");
    assert_eq!((f.t_ns, f.id, f.extended, f.len), (2_927_501_000, 0x65, false, 1));
    let f = parse_css_csv_line("3,06F,0,", 4, 0).expect("ok").expect("frame");
    assert_eq!((f.t_ns, f.len), (3_000_000_000, 0));
}

#[test]
fn css_csv_errors() {
    let e = |l: &str| parse_css_csv_line(l, 9, 0).expect_err(l);
    assert_eq!(e("1.0,0CF00400,8,F0FF"), CanError::DlcMismatch { line: 9, dlc: 8, bytes: 2 });
    assert!(matches!(e("1.0,0CF00400,9,F0FF"), CanError::BadLine { line: 9, .. }));
    assert!(matches!(e("1.0,0CF00400,8"), CanError::BadLine { .. }));
    assert!(matches!(e("1.0,0CF00400,8,F0FF7D0000FFFFFF,extra"), CanError::BadLine { .. }));
    assert!(matches!(e("abc,0CF00400,2,F0FF"), CanError::BadTimestamp { .. }));
    assert!(matches!(e("inf,0CF00400,2,F0FF"), CanError::BadTimestamp { .. }));
    assert!(matches!(e("-0.1,0CF00400,2,F0FF"), CanError::BadTimestamp { .. }));
    assert!(matches!(e("1.0,0x0CF00400,2,F0FF"), CanError::BadId { .. }));
    assert!(matches!(e("1.0,FFFFFFFF,2,F0FF"), CanError::BadId { .. }));
    assert!(matches!(e("1.0,800,2,F0FF"), CanError::BadId { .. }));
    assert!(matches!(e("1.0,,2,F0FF"), CanError::BadId { .. }));
    assert!(matches!(e("1.0,123,2,F0F"), CanError::BadHex { .. }));
    assert!(matches!(e("1.0,123,2,F0FZ"), CanError::BadHex { .. }));
    // t0 overflow is a timestamp error, not a wrap.
    assert!(matches!(parse_css_csv_line("1.0,123,0,", 1, u64::MAX), Err(CanError::BadTimestamp { .. })));
}

#[test]
fn iterators_number_lines_and_skip() {
    let text = "timestamp_s,can_id,dlc,data_hex\n1.0,123,1,AA\n\n2.0,18FEF100,2,0019\n2.5,123,1,A\n";
    let got: Vec<_> = css_csv_frames(text, 0).collect();
    assert_eq!(got.len(), 3);
    assert_eq!(got[0].as_ref().map(|f| f.id), Ok(0x123));
    assert_eq!(got[1].as_ref().map(|f| f.t_ns), Ok(2_000_000_000));
    assert!(matches!(got[2], Err(CanError::BadHex { line: 5, .. })));
    let text = "(1.0) can0 123#01\n(0.5) can0 123#R\n(0.5) can0 124#02\n";
    let got: Vec<CanFrame> = candump_frames(text).collect::<Result<_, _>>().expect("valid");
    // Non-monotonic time is passed through as written.
    assert_eq!(got.iter().map(|f| f.t_ns).collect::<Vec<_>>(), [1_000_000_000, 500_000_000]);
}

#[test]
fn seconds_parsing() {
    assert_eq!(parse_seconds_ns("0"), Some(0));
    assert_eq!(parse_seconds_ns(".5"), Some(500_000_000));
    assert_eq!(parse_seconds_ns("1."), Some(1_000_000_000));
    assert_eq!(parse_seconds_ns("1.1234567899"), Some(1_123_456_789));
    assert_eq!(parse_seconds_ns("1e-3"), Some(1_000_000));
    assert_eq!(parse_seconds_ns("."), None);
    assert_eq!(parse_seconds_ns(""), None);
    assert_eq!(parse_seconds_ns("1.2.3"), None);
    assert_eq!(parse_seconds_ns("+1"), None);
    assert_eq!(parse_seconds_ns("1e400"), None);
    assert_eq!(parse_seconds_ns("99999999999999999999"), None);
}
