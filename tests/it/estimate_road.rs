//! `opcycle estimate road` end to end on the sample fleet: ingest the sample logs, estimate per mission and
//! pooled, read the JSON back, check the MCAP in Rerun, and feed it bad inputs.

use crate::support::json::{PARSE_ULP, assert_same};
use crate::support::viewer;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use opcycle::estimate::road::{EstimateRoadConfig, RoadReport, RoadSocDocument, discover, run};
use opcycle::ingest::{IngestConfig, discover as ingest_discover, ingest_all};
use opcycle::mcapio::contract::read_mission;
use opcycle::models::road::Fit;
use opcycle::models::road::topography::{TopographyMethod, fit_topography_altitude};
use opcycle::oc::{EventKind, GridSignal};
use serde_json::Value;

/// The sample fleet ingested once per test binary: (mission OC folder, estimate output folder, report).
fn fleet() -> &'static (PathBuf, PathBuf, RoadReport) {
    static F: OnceLock<(PathBuf, PathBuf, RoadReport)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = crate::support::tmpdir("estimate_road_fleet");
        let oc = dir.join("oc");
        let files = ingest_discover(&[PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs"))]).unwrap();
        let rep = ingest_all(&files, &IngestConfig::default(), &[], &oc);
        assert!(rep.failed.is_empty(), "{:?}", rep.failed);
        let est = dir.join("est");
        let rep = run(&discover(std::slice::from_ref(&oc)).unwrap(), &est, Some("fleet"), &EstimateRoadConfig::default()).unwrap();
        (oc, est, rep)
    })
}

fn read_doc(p: &Path) -> (RoadSocDocument, Value) {
    let bytes = std::fs::read(p).unwrap();
    (serde_json::from_slice(&bytes).unwrap(), serde_json::from_slice(&bytes).unwrap())
}

fn status<'a>(doc: &'a RoadSocDocument, model: &str) -> &'a opcycle::estimate::road::doc::ModelStatus {
    doc.models.iter().find(|m| m.model == model).unwrap_or_else(|| panic!("no model {model} in {:?}", doc.models))
}

#[test]
fn sample_fleet_per_mission_and_pooled() {
    let (oc, _, rep) = fleet();
    assert!(rep.all_ok(), "{rep:?}");
    assert_eq!(rep.files.len(), 8);
    let mut grades: Vec<Vec<f64>> = Vec::new();
    // (start time, grade, altitude) of the missions with GNSS altitude, for the pooled check.
    let mut with_alt: Vec<(u64, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut mission_stops = 0;
    let mut n_topo = 0;
    for f in &rep.files {
        let (doc, raw) = read_doc(&f.outputs[0]);
        assert!(f.outputs[1].exists());
        // JSON round trip: what a person reads back is what was written.
        assert_same(&raw, &serde_json::to_value(&doc).unwrap(), PARSE_ULP, 0.0, &f.input);
        assert_eq!(doc.grid.spacing_m, 10.0);
        let m = read_mission(Path::new(&doc.sources[0].path)).unwrap();
        assert_eq!(doc.grid.n_cells, m.grid.len());
        let n_stops = m.events.iter().filter(|e| e.kind == EventKind::MissionStop).count();
        assert_eq!(doc.mission.stops.durations_s.len(), n_stops);
        mission_stops += n_stops;
        match m.grid.get(GridSignal::GradePct) {
            Some(g) => {
                // Fitted, or (a short mission dominated by one climb) not stationary: said so, not defaulted.
                match &doc.road.topography {
                    Fit::Fitted { params: t, .. } => {
                        assert_eq!(t.spacing_m, 10.0);
                        assert!(t.phi > 0.5 && t.phi < 1.0 && t.variance_pct2 > 0.0, "{t:?}");
                        n_topo += 1;
                    }
                    // The altitude state-space fit of a short mission may not identify the grade's correlation.
                    Fit::NotFitted { reason } => {
                        assert!(reason.contains("not stationary") || reason.contains("not identified"), "{}: {reason}", f.input)
                    }
                }
                grades.push(g.to_vec());
                let h = m.grid.get(GridSignal::AltitudeM).expect("a GNSS grade comes with the altitude");
                with_alt.push((m.summary.start_ns, g.to_vec(), h.to_vec()));
            }
            None => {
                // BF-R12's receiver gives no altitude: no grade, topography not fitted, with the reason.
                let s = status(&doc, "road.topography");
                assert!(!s.fitted && s.reason.as_deref().unwrap().contains("no grade_pct signal"), "{s:?}");
            }
        }
        // Mass is logged (CVW): the cargo profile is fitted; PTO is not logged.
        assert!(doc.mission.cargo.is_fitted());
        assert!(status(&doc, "mission.pto").reason.as_deref().unwrap().contains("not logged"));
        // Every sub-model is either fitted with a count or not fitted with a reason.
        for s in &doc.models {
            assert_eq!(s.fitted, s.n_used.is_some() && s.reason.is_none(), "{s:?}");
        }
    }
    assert_eq!(grades.len(), 6);
    assert!(n_topo >= 4, "{n_topo}");
    let pooled = rep.pooled.as_ref().unwrap();
    assert_eq!(pooled.missions, 8);
    let (doc, raw) = read_doc(&pooled.outputs[0]);
    assert_same(&raw, &serde_json::to_value(&doc).unwrap(), PARSE_ULP, 0.0, "pooled doc");
    assert!(doc.pooled && doc.sources.len() == 8);
    assert_eq!(doc.grid.n_cells, doc.sources.iter().map(|s| s.n_cells).sum::<usize>() + 7);
    // Pooling joins no altitude across missions (each mission's altitude restarts the state-space filter):
    // identical to fitting the missions' segments, in the pool's order (start time), so bit-identical.
    assert_eq!(with_alt.len(), 6);
    with_alt.sort_by_key(|w| w.0);
    let gsegs: Vec<&[f64]> = with_alt.iter().map(|w| w.1.as_slice()).collect();
    let hsegs: Vec<&[f64]> = with_alt.iter().map(|w| w.2.as_slice()).collect();
    let Fit::Fitted { params: want, n_used: want_n, .. } = fit_topography_altitude(&hsegs, &gsegs, 10.0, 300.0, 300.0, 50).unwrap() else { panic!() };
    let Fit::Fitted { params: got, n_used, .. } = &doc.road.topography else { panic!("{:?}", doc.road.topography) };
    assert_eq!(got.method, TopographyMethod::AltitudeKalman);
    assert_eq!((*n_used, got.n_segments), (want_n, want.n_segments));
    assert_eq!(got, &want);
    println!(
        "pooled topography (altitude fit): phi {:.5} (se {:.5}) var {:.4} (se {:.4}) L_h {:.0} m (se {:.0}), noise {:?}",
        got.phi, got.phi_se, got.variance_pct2, got.variance_se_pct2, got.hill_length_m, got.hill_length_se_m, got.altitude
    );
    assert_eq!(doc.mission.stops.durations_s.len(), mission_stops);
    assert!(doc.road.speed_signs.is_fitted() && doc.road.road_type.is_fitted());
    assert!(doc.models.iter().filter(|m| m.fitted).count() > 15);
    let _ = oc;
}

#[test]
fn outputs_open_in_rerun() {
    let (_, est, rep) = fleet();
    let ng = rep.files.iter().find(|f| f.input.contains("ng-t01-20240506.m0")).unwrap();
    viewer::check_viewer(
        &ng.outputs[1],
        &[
            ("/road/grade/observed_pct", "Scalars:scalars"),
            ("/road/grade/ar1_one_step_pct", "Scalars:scalars"),
            ("/road/grade/draw_0_pct", "Scalars:scalars"),
            ("/road/speed_limit/observed_kmh", "Scalars:scalars"),
            ("/road/speed_limit/draw_0_kmh", "Scalars:scalars"),
            ("/road/curvature/detected_curves_1pm", "Scalars:scalars"),
            ("/mission/mass/cargo_legs_kg", "Scalars:scalars"),
            ("/soc/log", "TextLog:text"),
            ("/road/curves", "TextLog:text"),
        ],
    );
    let out = viewer::check_viewer(
        &est.join("fleet.road.soc.mcap"),
        &[("/road/grade/draw_2_pct", "Scalars:scalars"), ("/road/curvature/draw_0_1pm", "Scalars:scalars"), ("/soc/log", "TextLog:text")],
    );
    assert!(out.contains("/road/distance_m"), "{out}");
}

#[test]
fn bad_inputs_are_reported_and_skipped_missing_data_is_not_fitted() {
    let (oc, _, _) = fleet();
    let dir = crate::support::tmpdir("estimate_road_bad");
    let garbage = dir.join("garbage.oc.mcap");
    std::fs::write(&garbage, b"not an mcap file at all").unwrap();
    let raw_log = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs/nordic-gravel/NG-R02/ng-r02-20240506.mcap"));
    let no_grade = oc.join("baltic-freight/BF-R12/bf-r12-20240507.m0.oc.mcap");
    let files = vec![garbage.clone(), raw_log.clone(), no_grade.clone(), dir.join("missing.oc.mcap")];
    let rep = run(&files, &dir.join("est"), Some("mixed"), &EstimateRoadConfig::default()).unwrap();
    assert!(!rep.all_ok());
    let err = |i: usize| rep.files[i].error.clone().unwrap_or_default();
    assert!(err(0).contains("not an MCAP file"), "{}", err(0));
    assert!(err(1).contains("not an opcycle mission file"), "{}", err(1));
    assert!(rep.files[2].error.is_none(), "{:?}", rep.files[2]);
    assert!(err(3).contains("cannot read"), "{}", err(3));
    // The good file was fitted, alone and as a pool of one, with clear reasons for what was not fitted.
    let p = rep.pooled.as_ref().unwrap();
    assert!(p.error.is_none() && p.missions == 1);
    let (doc, _) = read_doc(&rep.files[2].outputs[0]);
    let s = status(&doc, "road.topography");
    assert_eq!(s.reason.as_deref(), Some("no grade_pct signal on the grid"));
    let s = status(&doc, "road.stop_signs");
    assert!(!s.fitted && s.reason.as_deref().unwrap().contains("need at least 2"), "{s:?}");
    let s = status(&doc, "road.speed_bumps");
    assert!(!s.fitted && s.reason.as_deref().unwrap().starts_with("0 events"), "{s:?}");
    // A bad configuration stops the command before any file is read: the pipeline is validated once, when
    // it is loaded (`run` takes a validated table).
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[estimate.road]\ncharacteristic_speeds_kmh = [80.0, 50.0]\n").unwrap();
    let e = format!("{:#}", opcycle::pipeline::load_pipeline(Some(bad.as_path())).unwrap_err());
    assert!(e.contains("characteristic_speeds_kmh"), "{e}");
    let est2 = dir.join("est2");
    let args = ["opcycle", "estimate", "road", files[0].to_str().unwrap(), "--out", est2.to_str().unwrap(), "--pipeline", bad.to_str().unwrap()];
    use clap::Parser;
    assert!(opcycle::cli::run(opcycle::cli::Cli::try_parse_from(args).unwrap()).is_err());
    assert!(!dir.join("est2").exists());
    let e = run(&files, &dir.join("est3"), Some("../x"), &EstimateRoadConfig::default()).unwrap_err().to_string();
    assert!(e.contains("--pooled \"../x\""), "{e}");
    assert!(!dir.join("est3").exists() && !dir.join("x.road.soc.json").exists());
}

#[test]
fn command_line_and_pipeline_table() {
    use clap::Parser;
    use opcycle::cli::{Cli, run as cli_run};
    use opcycle::io::report::Outcome;
    use opcycle::pipeline::Pipeline;
    let (oc, _, _) = fleet();
    let dir = crate::support::tmpdir("estimate_road_cli");
    let pipe = dir.join("p.toml");
    std::fs::write(&pipe, "[estimate.road]\ndraws = 1\ncharacteristic_speeds_kmh = [60.0, 85.0]\n[estimate.road.curves]\nmin_curves = 5\n").unwrap();
    let out = dir.join("est");
    let ng = oc.join("nordic-gravel");
    let args = ["opcycle", "estimate", "road", ng.to_str().unwrap(), "--out", out.to_str().unwrap(), "--pipeline", pipe.to_str().unwrap()];
    let r = cli_run(Cli::try_parse_from(args).unwrap()).unwrap();
    assert!(matches!(r, Outcome::Success));
    let rep: Value = serde_json::from_slice(&std::fs::read(out.join("estimate-road-report.json")).unwrap()).unwrap();
    assert_eq!(rep["files"].as_array().unwrap().len(), 4);
    let first = PathBuf::from(rep["files"][0]["outputs"][0].as_str().unwrap());
    let (doc, _) = read_doc(&first);
    assert_eq!(doc.config.characteristic_speeds_kmh, vec![60.0, 85.0]);
    assert_eq!(doc.config.curves.min_curves, 5);
    // Unknown keys in [estimate.road] are rejected.
    assert!(toml::from_str::<Pipeline>("[estimate.road]\nmax_radius = 3.0\n").is_err());
    assert!(toml::from_str::<Pipeline>("[estimate.weather_typo]\n").is_err());
    // A folder without mission files is a usage error.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let args = ["opcycle", "estimate", "road", empty.to_str().unwrap(), "--out", out.to_str().unwrap()];
    assert!(cli_run(Cli::try_parse_from(args).unwrap()).is_err());
}

#[test]
fn commented_pipeline_example_is_the_defaults() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/estimate-road.toml")).unwrap();
    let p: opcycle::pipeline::Pipeline = toml::from_str(&text).unwrap();
    p.estimate.road.validate().unwrap();
    assert_eq!(p.estimate.road, EstimateRoadConfig::default());
}
