//! Inputs the fuzz targets (`fuzz/`) found to crash, kept as regression tests: each must now give a clear
//! error (or a result) and never a panic, an abort or unbounded memory.

use opcycle::formats::vecto::parse_vdri;
use opcycle::import_vecto::{MAX_GRID_CELLS, VectoImport, VectoMissionError, vecto_mission};
use opcycle::oc::MissionId;

fn import() -> VectoImport {
    VectoImport {
        id: MissionId { customer: "c".into(), vehicle: "v".into(), log: "l".into(), index: 0 },
        start_ns: 1_700_000_000_000_000_000,
        spacing_m: 10.0,
        start_alt_m: 100.0,
        mission_stop_min_s: 180.0,
        speed_limits: Default::default(),
    }
}

/// fuzz target `vecto_vdri`, crash-d1623aee: a row at 5.9e115 m made `import-vecto` ask for a grid of
/// 5.9e114 cells (capacity overflow panic in `resample_piecewise_constant`).
#[test]
fn vdri_with_an_absurd_distance_is_refused() {
    let text = include_str!("fuzz_regressions/vecto_vdri-capacity-overflow.vdri");
    let pts = parse_vdri(text).expect("the rows themselves are valid");
    let e = vecto_mission(&pts, &import()).unwrap_err();
    assert!(matches!(e, VectoMissionError::TooLong { max: MAX_GRID_CELLS, .. }), "{e}");
    assert!(e.to_string().contains("<s>"), "{e}");
    // The limit itself: exactly MAX_GRID_CELLS cells is accepted in principle, one more cell is not.
    let edge = format!("<s>,<v>,<grad>,<stop>\n0,80,0,0\n{},80,0,0\n", (MAX_GRID_CELLS as f64 + 1.0) * 10.0);
    assert!(matches!(vecto_mission(&parse_vdri(&edge).unwrap(), &import()), Err(VectoMissionError::TooLong { .. })));
}

/// Found while fixing the above: a stop of 1e300 s overflowed `start_ns + t * 1e9` (a panic with overflow
/// checks, a wrapped time without).
#[test]
fn vdri_with_an_absurd_stop_is_refused() {
    let text = "<s>,<v>,<grad>,<stop>\n0,80,0,1e300\n1000,80,0,0\n";
    let e = vecto_mission(&parse_vdri(text).unwrap(), &import()).unwrap_err();
    assert!(matches!(e, VectoMissionError::TooLongInTime { .. }), "{e}");
    // A long but real cycle still converts.
    let ok = "<s>,<v>,<grad>,<stop>\n0,80,0,3600\n100000,80,0,0\n";
    let oc = vecto_mission(&parse_vdri(ok).unwrap(), &import()).unwrap();
    assert_eq!(oc.grid.len(), 10_000);
}

/// fuzz target `vecto_vdri`, crash-7e7556a4 (found by the binary built before the fix above): a nominal time
/// beyond the u64 ns time base overflowed `start_ns + t * 1e9` ("attempt to add with overflow").
#[test]
fn vdri_whose_time_overflows_is_refused() {
    let text = include_str!("fuzz_regressions/vecto_vdri-time-overflow.vdri");
    let pts = parse_vdri(text).expect("the rows themselves are valid");
    match vecto_mission(&pts, &import()) {
        Err(VectoMissionError::TooLongInTime { .. } | VectoMissionError::TooLong { .. }) => {}
        other => panic!("expected a clear refusal, got {other:?}"),
    }
}

/// fuzz target `mcap_bytes`, crash-1d686a63 (found by `scripts/fuzz.sh 20` after the merges): an
/// attachment record too short for its CRC made mcap 0.26's `parse_record` panic (slice index 37..35),
/// first in the identity pre-pass, and in the ingest pass as well. Attachments are now skipped unparsed.
#[test]
fn mcap_with_a_short_attachment_record_does_not_panic() {
    let dir = crate::support::tmpdir("fuzz-attachment");
    let p = dir.join("crash.mcap");
    std::fs::write(&p, include_bytes!("fuzz_regressions/mcap_bytes-short-attachment.mcap")).unwrap();
    let r = std::panic::catch_unwind(|| opcycle::ingest::ingest_file(&p, None, &opcycle::ingest::IngestConfig::default(), &[], &dir.join("out")));
    let r = r.expect("no panic");
    // Nothing usable in it: an error naming the file (what it says depends on the first bad record).
    let e = r.expect_err("not a usable log");
    assert!(e.to_string().contains("crash.mcap"), "{e}");
    assert!(!dir.join("out").exists() || std::fs::read_dir(dir.join("out")).unwrap().next().is_none());
}
