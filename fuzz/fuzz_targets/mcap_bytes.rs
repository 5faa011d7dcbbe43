//! Arbitrary bytes as an MCAP log through the whole ingest path (reader, decoders, missions, writer).
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::ingest_bytes(data);
});
