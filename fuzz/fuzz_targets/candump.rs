//! candump text (`-L` log format and the `-ta/-tA/-td/-tz` console format) through the line parsers and the
//! format sniffing of `opcycle convert`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use opcycle::formats::can::candump_long::{CandumpLongParser, CandumpTimestamps, sniff_long};
use opcycle::formats::can::cantext;
use opcycle::convert::CanTextFormat;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = CanTextFormat::sniff(text);
    for f in cantext::candump_frames(text) {
        match f {
            Ok(f) => common::check_frame(&f),
            Err(e) => assert!(e.to_string().contains("line "), "{e}"),
        }
    }
    let start = 1_600_000_000_000_000_000;
    for ts in [CandumpTimestamps::Absolute, CandumpTimestamps::AbsoluteDate, CandumpTimestamps::Delta, CandumpTimestamps::Zero] {
        let mut p = CandumpLongParser::new(ts, start);
        for (i, l) in text.lines().enumerate() {
            let _ = sniff_long(l);
            match p.parse_line(l, i + 1) {
                Ok(Some(f)) => {
                    common::check_frame(&f);
                    if ts.is_relative() {
                        assert!(f.t_ns >= start);
                    }
                }
                Ok(None) => {}
                Err(e) => assert!(e.to_string().contains(&format!("line {}", i + 1)), "{e}"),
            }
        }
    }
});
