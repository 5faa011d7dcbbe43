//! DBC files through the parser, then every parsed signal decoded from a few payloads.
#![no_main]

use libfuzzer_sys::fuzz_target;
use opcycle::formats::can::dbc::Dbc;

fuzz_target!(|data: &[u8]| {
    let Ok(dbc) = Dbc::parse_bytes(data) else { return };
    let tail: [u8; 8] = data.last_chunk::<8>().copied().unwrap_or([0x5A; 8]);
    for m in &dbc.messages {
        let _ = m.pgn();
        let _ = dbc.messages_for_pgn(m.id & 0x3_FFFF).count();
        assert!(dbc.message(&m.name).is_some());
        for s in &m.signals {
            for payload in [&[0u8; 8][..], &[0xFF; 8][..], &tail[..], &tail[..3], &[][..]] {
                let _ = s.raw_bits(payload);
                if let Some(v) = s.decode(payload) {
                    // Finite factor and offset never give NaN (raw values are integers).
                    assert!(!v.is_nan() || !(s.factor.is_finite() && s.offset.is_finite()), "{s:?} gave NaN");
                }
            }
        }
    }
});
