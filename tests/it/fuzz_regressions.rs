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
