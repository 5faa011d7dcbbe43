//! The CSS Electronics CSV export (`timestamp_s,can_id,dlc,data_hex`) through its line parser; the first
//! 8 bytes are the start time added to the relative times.
#![no_main]

use libfuzzer_sys::fuzz_target;
use opcycle::formats::can::cantext;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let (t0, rest) = match data.split_first_chunk::<8>() {
        Some((h, rest)) => (u64::from_le_bytes(*h), rest),
        None => (0, data),
    };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    for (i, f) in cantext::css_csv_frames(text, t0).enumerate() {
        match f {
            Ok(f) => {
                common::check_frame(&f);
                assert!(f.t_ns >= t0);
            }
            Err(e) => assert!(e.to_string().contains("line "), "{i}: {e}"),
        }
    }
});
