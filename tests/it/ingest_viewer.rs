//! The ingest outputs of the sample fleet open in Rerun with no set-up: signals as Scalars, the
//! route as GeoPoints, the events as TextLog; CRCs valid for the Python `mcap` reader.

use crate::support::logs as common;
use crate::support::viewer;

use opcycle::ingest::{IngestConfig, discover, ingest_all};

#[test]
fn sample_fleet_outputs_open_in_rerun() {
    let dir = common::tmpdir("viewer");
    let root = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs"));
    let files = discover(&[root]).unwrap();
    assert_eq!(files.len(), 4);
    let rep = ingest_all(&files, &IngestConfig::default(), &[], &dir);
    assert!(rep.failed.is_empty(), "{:?}", rep.failed);
    let outputs: Vec<_> = rep.ingested.iter().flat_map(|f| f.missions.iter().map(|m| m.output.clone())).collect();
    assert_eq!(outputs.len(), 8);
    for out in &outputs {
        let got = viewer::check_viewer(
            out,
            &[
                ("/grid/speed_mps", "Scalars:scalars"),
                ("/grid/curvature_1pm", "Scalars:scalars"),
                ("/time/wheel_speed_mps", "Scalars:scalars"),
                ("/time/fuel_rate_lph", "Scalars:scalars"),
                ("/gnss/track", "GeoPoints:positions"),
                ("/events", "TextLog:text"),
            ],
        );
        eprintln!("{got}");
    }
    // Altitude and grade wherever the GNSS gives altitude (BF-R12's receiver does not).
    for out in outputs.iter().filter(|p| !p.to_string_lossy().contains("bf-r12")) {
        viewer::check_viewer(out, &[("/grid/grade_pct", "Scalars:scalars"), ("/grid/altitude_m", "Scalars:scalars")]);
    }
}
