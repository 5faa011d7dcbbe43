//! The bird's-eye-view outputs open in Rerun with no set-up: per mission the class line as TextLog and the
//! metrics as Scalars, per customer the matrix counts as Scalars and the reference missions in the text log;
//! metadata readable, CRCs valid for the Python `mcap` reader.

use crate::support::logs as common;
use crate::support::viewer;

use opcycle::classify::ClassifyConfig;
use opcycle::classify::run::classify_files;
use opcycle::classify::run::view::{BEV_METADATA, MATRIX_METADATA, read_summary};
use opcycle::import_vecto::run::{ImportVectoArgs, run as import_vecto};

#[test]
fn classify_outputs_open_in_rerun() {
    let dir = common::tmpdir("classify-viewer");
    let mut files = Vec::new();
    for c in ["LongHaul", "UrbanDelivery"] {
        let out = dir.join(format!("oc/{c}.m0.oc.mcap"));
        let args = ImportVectoArgs {
            input: crate::support::data().join("vecto/cycles").join(format!("{c}.vdri")),
            out: out.clone(),
            spacing_m: 10.0,
            customer: "vecto".into(),
            vehicle: "cycles".into(),
            log_id: None,
            start: None,
            start_alt_m: 0.0,
            posted_limits_kmh: None,
            limit_tolerance_kmh: None,
            target_as_limit: false,
        };
        import_vecto(&args).unwrap();
        // The imported mission itself opens in Rerun like an ingested one.
        viewer::check_viewer(&out, &[("/grid/grade_pct", "Scalars:scalars"), ("/grid/altitude_m", "Scalars:scalars"), ("/events", "TextLog:text")]);
        files.push(out);
    }
    let rep = classify_files(&files, &ClassifyConfig::default(), &dir.join("bev")).unwrap();
    for c in &rep.classified {
        let got = viewer::check_viewer(
            &c.output,
            &[
                ("/bev/log", "TextLog:text"),
                ("/bev/topography_variance_pct2", "Scalars:scalars"),
                ("/bev/hill_length_m", "Scalars:scalars"),
                ("/bev/distance_km", "Scalars:scalars"),
                ("/bev/class_index", "Scalars:scalars"),
            ],
        );
        eprintln!("{got}");
        let (meta, lines) = read_summary(&c.output).unwrap();
        assert_eq!(meta[BEV_METADATA]["class"], "P-FLAT");
        assert_eq!(lines.len(), 1);
        assert!(lines[0].contains("P-FLAT (sigma_Y^2"), "{}", lines[0]);
    }
    let m = &rep.customers["vecto"].files.iter().find(|f| f.ends_with("mission-matrix.mcap")).unwrap().clone();
    viewer::check_viewer(
        m,
        &[("/matrix/count/p_flat", "Scalars:scalars"), ("/matrix/total/p_flat", "Scalars:scalars"), ("/matrix/log", "TextLog:text")],
    );
    let (meta, lines) = read_summary(m).unwrap();
    assert_eq!(meta[MATRIX_METADATA]["classified"], "2");
    assert!(lines.iter().any(|l| l.starts_with("reference (class P-FLAT)")), "{lines:?}");
    assert!(lines.iter().any(|l| l.starts_with("reference (mode cell)")), "{lines:?}");
}
