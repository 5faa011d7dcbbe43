//! The moving-block bootstrap of the road sOC (`estimate road --bootstrap N`, issue 13 "uncertainty of
//! every parameter"): determinism across thread counts, agreement with the asymptotic standard errors
//! where the estimator has one, coverage of known truth, and synth's `--parameter-uncertainty`.

use std::collections::HashMap;

use opcycle::estimate::road::bootstrap::{RoadBootstrap, parameter_leaves};
use opcycle::estimate::road::config::BootstrapConfig;
use opcycle::estimate::road::{EstimateRoadConfig, RoadInputs, bootstrap_document, fit_document, inputs};
use opcycle::synth::core::{SynthInputs, SynthSettings, synthesize};
use opcycle::synth::truth::{truth, truth_settings};

fn settings(seed: u64, distance_m: f64) -> SynthSettings {
    truth_settings(seed, distance_m, "boot")
}

/// One known-truth dOC of `km` km (seed `seed`) as the road stage's inputs.
pub(crate) fn truth_inputs(seed: u64, km: f64, cfg: &EstimateRoadConfig) -> RoadInputs {
    let (road, mission) = truth();
    let inp = SynthInputs { road: &road, mission: &mission, weather: None, traffic: None, reference: None };
    let oc = synthesize(&inp, &settings(seed, km * 1000.0), 0, false).unwrap().remove(0).oc;
    inputs::from_mission(&oc, "truth", cfg)
}

pub(crate) fn cfg(replicates: usize) -> EstimateRoadConfig {
    EstimateRoadConfig { bootstrap: BootstrapConfig { replicates, block_m: 5000.0, seed: 7 }, ..Default::default() }
}

fn boot(inp: &RoadInputs, cfg: &EstimateRoadConfig) -> RoadBootstrap {
    let doc = fit_document(inp, false, cfg).unwrap();
    bootstrap_document(inp, &doc, cfg)
}

fn param<'a>(b: &'a RoadBootstrap, path: &str) -> &'a opcycle::estimate::road::bootstrap::ParameterUncertainty {
    b.parameters.iter().find(|p| p.path == path).unwrap_or_else(|| panic!("no parameter {path}"))
}

/// Same seed, same bytes with 1 and 2 threads; every replicate fits; the document lists the sOC's
/// parameters with finite SEs, and its blocks cover the grid.
#[test]
fn bootstrap_is_deterministic_and_complete() {
    let c = cfg(24);
    let inp = truth_inputs(3, 80.0, &c);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| boot(&inp, &c));
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| boot(&inp, &c));
    assert_eq!(serde_json::to_string(&one).unwrap(), serde_json::to_string(&two).unwrap());
    assert!(one.failed.is_empty(), "{:?}", one.failed);
    assert_eq!(one.replicate_socs.len(), 24);
    // 80 km in 5 km blocks.
    assert_eq!(one.n_blocks, 16);
    let p = param(&one, "road.stop_signs.params.intensity.intensity_per_km");
    assert_eq!(p.n, 24);
    assert!(p.se.is_finite() && p.se > 0.0 && p.ci95[0] < p.estimate && p.estimate < p.ci95[1], "{p:?}");
    // A different seed draws different replicates.
    let other = boot(&inp, &EstimateRoadConfig { bootstrap: BootstrapConfig { seed: 8, ..c.bootstrap }, ..c.clone() });
    assert_ne!(param(&other, &p.path).se, p.se);
}

/// Where the estimator has an asymptotic SE (Poisson intensity: sqrt(n) / exposure; AR(1) phi:
/// sqrt((1 - phi^2) / n)), the bootstrap SE agrees with it. 200 km of known-truth road, 200 replicates:
/// an SE estimated from B replicates has a relative sampling error of about 1 / sqrt(2 B) = 5 %, and the
/// asymptotic SE itself rests on n of 30-40 events (relative error ~ 1 / sqrt(n) of the plug-in
/// intensity, ~17 %); the bound 0.65-1.5 is about 2.5 of those combined errors either side.
#[test]
fn bootstrap_se_agrees_with_asymptotic_se() {
    let c = cfg(200);
    let inp = truth_inputs(5, 200.0, &c);
    let doc = fit_document(&inp, false, &c).unwrap();
    let b = bootstrap_document(&inp, &doc, &c);
    let point: HashMap<String, f64> = parameter_leaves(&doc.road, &doc.mission).into_iter().collect();
    let mut checked = 0;
    for (path, se_path) in [
        ("road.stop_signs.params.intensity.intensity_1pm", "road.stop_signs.params.intensity.intensity_se_1pm"),
        ("road.speed_bumps.params.intensity.intensity_1pm", "road.speed_bumps.params.intensity.intensity_se_1pm"),
        ("road.per_road_type.urban.topography.params.phi", "road.per_road_type.urban.topography.params.phi_se"),
        ("road.per_road_type.rural.topography.params.phi", "road.per_road_type.rural.topography.params.phi_se"),
        ("road.per_road_type.motorway.topography.params.phi", "road.per_road_type.motorway.topography.params.phi_se"),
    ] {
        let p = param(&b, path);
        let asym = point[se_path];
        let ratio = p.se / asym;
        println!("{path}: estimate {:.6}, bootstrap SE {:.3e}, asymptotic SE {asym:.3e}, ratio {ratio:.3}", p.estimate, p.se);
        assert!((0.65..=1.5).contains(&ratio), "{path}: bootstrap SE {} vs asymptotic {asym}", p.se);
        checked += 1;
    }
    assert_eq!(checked, 5);
}

/// Coverage of the known truth by the 95 % percentile intervals over independent known-truth roads, and
/// the bootstrap SE against the spread of the estimates over those roads (both printed).
/// Default: 40 roads of 120 km, 80 replicates each, 4 parameters: 160 intervals. The bound 0.80 is what an
/// interval a third too narrow would reach (its coverage would be about 83 % before sampling error; an SE
/// half the true spread gives about 67 %); the measured figure is printed, and `OPCYCLE_BOOT_ROADS=400`
/// (`OPCYCLE_BOOT_KM`, `OPCYCLE_BOOT_BLOCK_M`) runs the larger check whose figures are in the session note.
#[test]
fn percentile_intervals_cover_the_truth() {
    let roads: u64 = std::env::var("OPCYCLE_BOOT_ROADS").ok().and_then(|v| v.parse().ok()).unwrap_or(40);
    let km: f64 = std::env::var("OPCYCLE_BOOT_KM").ok().and_then(|v| v.parse().ok()).unwrap_or(120.0);
    let mut c = cfg(80);
    if let Some(b) = std::env::var("OPCYCLE_BOOT_BLOCK_M").ok().and_then(|v| v.parse().ok()) {
        c.bootstrap.block_m = b;
    }
    let (road, mission) = truth();
    let truth: HashMap<String, f64> = parameter_leaves(&road, &mission).into_iter().collect();
    let paths = [
        "road.stop_signs.params.intensity.intensity_per_km",
        "road.speed_bumps.params.intensity.intensity_per_km",
        "road.curviness.params.intensity_per_km",
        "road.per_road_type.rural.topography.params.variance_pct2",
        // Printed, not asserted (see the session note for their figures).
        "road.per_road_type.urban.topography.params.variance_pct2",
        "road.per_road_type.motorway.topography.params.variance_pct2",
        "road.per_road_type.rural.topography.params.phi",
        "road.per_road_type.motorway.topography.params.phi",
    ];
    let asserted = 4;
    // Per road and parameter: (covered, estimate, bootstrap SE); None where the sOC did not fit the
    // model (the printed-only urban topography needs 5 km of urban road).
    let rows: Vec<Vec<Option<(bool, f64, f64)>>> = (0..roads)
        .map(|r| {
            let inp = truth_inputs(1000 + r, km, &c);
            let b = boot(&inp, &c);
            paths
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let u = if k < asserted { Some(param(&b, p)) } else { b.parameters.iter().find(|u| u.path == *p) };
                    let t = truth[*p];
                    u.map(|u| (u.ci95[0] <= t && t <= u.ci95[1], u.estimate, u.se))
                })
                .chain(std::iter::once({
                    // The asymptotic interval of the rural variance from the sOC's own SE (AR(1) formula).
                    let doc = fit_document(&inp, false, &c).unwrap();
                    let point: HashMap<String, f64> = parameter_leaves(&doc.road, &doc.mission).into_iter().collect();
                    let (x, se) = (point[paths[3]], point["road.per_road_type.rural.topography.params.variance_se_pct2"]);
                    Some(((x - truth[paths[3]]).abs() <= 1.96 * se, x, se))
                }))
                .collect()
        })
        .collect();
    let mut all = 0;
    for (k, p) in paths.iter().enumerate() {
        let got: Vec<(bool, f64, f64)> = rows.iter().filter_map(|h| h[k]).collect();
        let m = got.len();
        let n = got.iter().filter(|h| h.0).count();
        if k < asserted {
            all += n;
        }
        let mean = got.iter().map(|h| h.1).sum::<f64>() / m.max(1) as f64;
        let sd = (got.iter().map(|h| (h.1 - mean).powi(2)).sum::<f64>() / (m.max(2) - 1) as f64).sqrt();
        let se = got.iter().map(|h| h.2).sum::<f64>() / m.max(1) as f64;
        println!(
            "{p}: truth {}, mean estimate {mean:.6} (bias {:+.1} % of truth), spread over roads {sd:.4e}, mean bootstrap SE {se:.4e}; \
             covered by {n} of {m} intervals ({:.1} %)",
            truth[*p],
            100.0 * (mean / truth[*p] - 1.0),
            100.0 * n as f64 / m.max(1) as f64
        );
    }
    let asym: Vec<(bool, f64, f64)> = rows.iter().filter_map(|h| h[paths.len()]).collect();
    println!(
        "{} with its asymptotic 95 % interval (estimate +- 1.96 variance_se_pct2): mean SE {:.4e}, covered by {} of {} ({:.1} %)",
        paths[3],
        asym.iter().map(|h| h.2).sum::<f64>() / asym.len() as f64,
        asym.iter().filter(|h| h.0).count(),
        asym.len(),
        100.0 * asym.iter().filter(|h| h.0).count() as f64 / asym.len() as f64
    );
    let share = all as f64 / (roads as usize * asserted) as f64;
    println!("the first {asserted}: {:.1} % of {} intervals", 100.0 * share, roads as usize * asserted);
    assert!(share >= 0.80, "coverage {share}");
}

/// `opcycle synth --parameter-uncertainty`: each dOC names the replicate it was drawn from (several
/// differ), and a hand-edited replicate that no simulator should run on is refused naming it, with
/// nothing written.
#[test]
fn synth_draws_docs_from_the_replicates() {
    use clap::Parser;
    use opcycle::cli::{Cli, run};
    let c = cfg(20);
    let inp = truth_inputs(9, 60.0, &c);
    let doc = fit_document(&inp, false, &c).unwrap();
    let b = bootstrap_document(&inp, &doc, &c);
    let dir = crate::support::tmpdir("bootstrap_synth");
    let (road, boot) = (dir.join("t.road.soc.json"), dir.join("t.road.soc.bootstrap.json"));
    std::fs::write(&road, serde_json::to_vec(&doc).unwrap()).unwrap();
    std::fs::write(&boot, serde_json::to_vec(&b).unwrap()).unwrap();
    let synth = |boot: &std::path::Path, out: &std::path::Path| {
        let args = ["opcycle", "synth", "--road", road.to_str().unwrap(), "-n", "6", "--distance-km", "5", "--seed", "3"];
        let mut args: Vec<&str> = args.to_vec();
        args.extend(["--parameter-uncertainty", boot.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        run(Cli::try_parse_from(args).unwrap())
    };
    let out = dir.join("out");
    synth(&boot, &out).unwrap();
    let rep: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("synth-report.json")).unwrap()).unwrap();
    let reps: Vec<u64> = rep["docs"].as_array().unwrap().iter().map(|d| d["parameter_replicate"].as_u64().expect("replicate named")).collect();
    assert_eq!(reps.len(), 6);
    assert!(reps.iter().all(|&r| r < 20));
    let distinct: std::collections::BTreeSet<u64> = reps.iter().copied().collect();
    // Six draws from 20 replicates all equal with probability 20^-5.
    assert!(distinct.len() >= 2, "{reps:?}");
    // A replicate edited to a non-stationary grade model is refused, naming it; nothing is written.
    let mut bad: serde_json::Value = serde_json::to_value(&b).unwrap();
    let pt = bad["replicate_socs"][3]["road"]["per_road_type"].as_array_mut().unwrap();
    let k = pt.iter().position(|p| p["topography"]["status"] == "fitted").unwrap();
    pt[k]["topography"]["params"]["phi"] = serde_json::json!(1.5);
    let bad_path = dir.join("bad.bootstrap.json");
    std::fs::write(&bad_path, serde_json::to_vec(&bad).unwrap()).unwrap();
    let out2 = dir.join("out2");
    let e = match synth(&bad_path, &out2) {
        Err(e) => format!("{e:#}"),
        Ok(_) => panic!("a bad replicate was accepted"),
    };
    assert!(e.contains("replicate_socs[3].") && e.contains("phi"), "{e}");
    assert!(!out2.exists(), "nothing may be written");
}
