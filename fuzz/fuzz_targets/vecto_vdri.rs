//! VECTO distance-based cycles (`.vdri`) through the parser and, when they parse, the conversion to a mission
//! OC of `opcycle import-vecto` (with the CLI's default 10 m grid).
#![no_main]

use libfuzzer_sys::fuzz_target;
use opcycle::formats::vecto::parse_vdri;
use opcycle::import_vecto::{VectoImport, vecto_mission};
use opcycle::oc::MissionId;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(points) = parse_vdri(text) else { return };
    let imp = VectoImport {
        id: MissionId { customer: "c".into(), vehicle: "v".into(), log: "l".into(), index: 0 },
        start_ns: 1_700_000_000_000_000_000,
        spacing_m: 10.0,
        start_alt_m: 100.0,
        mission_stop_min_s: 180.0,
    };
    if let Ok(oc) = vecto_mission(&points, &imp) {
        assert!(oc.summary.distance_m.is_finite());
        assert_eq!(oc.time.t_ns.len(), oc.time.dist_m.len());
    }
});
