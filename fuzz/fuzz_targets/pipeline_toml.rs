//! The pipeline TOML (`--pipeline`) through parsing and every stage's `validate()`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match opcycle::pipeline::parse_pipeline(text) {
        Ok(p) => {
            // A valid pipeline re-validates.
            p.ingest.validate().expect("validated once");
        }
        Err(e) => {
            let _ = format!("{e:#}");
        }
    }
});
