//! Tests of the synthesis core: determinism, known-truth round trips through the real estimators (the
//! `estimate road` document path), mirroring, refusal of bad sOCs, and the runner's byte identity across
//! thread counts.

use super::core::{SynthInputs, SynthSettings, synthesize};
use super::truth::{curviness_truth, truth};
use super::weather::WeatherSettings;
use crate::estimate::road::{EstimateRoadConfig, RoadSocDocument, fit_document, inputs};
use crate::models::mission::MissionSoc;
use crate::models::road::curviness::{CurveRules, detect_curves};
use crate::models::road::markov::MarkovChain;
use crate::models::road::{Fit, RoadSoc};
use crate::oc::{EventKind, GridSignal};

pub(crate) fn settings(seed: u64, distance_m: f64) -> SynthSettings {
    crate::synth::truth::truth_settings(seed, distance_m, "truth-synth")
}

fn inputs_of<'a>(road: &'a RoadSoc, mission: &'a MissionSoc) -> SynthInputs<'a> {
    SynthInputs { road, mission, weather: None, traffic: None, reference: None }
}

#[test]
fn same_seed_same_doc_whatever_the_order() {
    let (road, mission) = truth();
    let inp = inputs_of(&road, &mission);
    let set = settings(7, 30_000.0);
    let a: Vec<_> = (0..4u64).map(|i| synthesize(&inp, &set, i, true).unwrap()).collect();
    let b: Vec<_> = (0..4u64).rev().map(|i| synthesize(&inp, &set, i, true).unwrap()).collect();
    for i in 0..4 {
        let (x, y) = (&a[i], &b[3 - i]);
        assert_eq!(x.len(), 2);
        assert_eq!(x[0].oc.grid, y[0].oc.grid, "dOC {i}");
        assert_eq!(x[0].oc.events, y[0].oc.events);
        assert_eq!(x[1].oc.grid, y[1].oc.grid);
    }
    assert_ne!(a[0][0].oc.grid, a[1][0].oc.grid);
    let other = synthesize(&inp, &settings(8, 30_000.0), 0, false).unwrap();
    assert_ne!(other[0].oc.grid, a[0][0].oc.grid);
}

#[test]
fn mirror_reverses_the_road() {
    let (road, mission) = truth();
    let d = synthesize(&inputs_of(&road, &mission), &settings(3, 20_000.0), 0, true).unwrap();
    let (f, m) = (&d[0].oc, &d[1].oc);
    assert!(d[1].mirror && m.summary.id.log.ends_with("-mirror"));
    let gf = f.grid.get(GridSignal::GradePct).unwrap();
    let gm = m.grid.get(GridSignal::GradePct).unwrap();
    assert_eq!(gf.len(), gm.len());
    assert!(gf.len() == 2000);
    for k in 0..gf.len() {
        assert_eq!(gm[k], -gf[gf.len() - 1 - k]);
    }
    // Potential energy: the pair's total climb cancels (sum of grade x L_s).
    let climb: f64 = gf.iter().chain(gm).sum::<f64>();
    assert!(climb.abs() < 1e-9 * gf.iter().map(|x| x.abs()).sum::<f64>().max(1.0));
    let ev_f: Vec<f64> = f.events.iter().filter(|e| e.kind == EventKind::SpeedBump).map(|e| e.dist_m).collect();
    let mut ev_m: Vec<f64> = m.events.iter().filter(|e| e.kind == EventKind::SpeedBump).map(|e| 20_000.0 - e.dist_m).collect();
    ev_m.sort_by(f64::total_cmp);
    assert_eq!(ev_f.len(), ev_m.len());
    for (a, b) in ev_f.iter().zip(&ev_m) {
        assert!((a - b).abs() < 1e-6);
    }
}

/// Fit the `estimate road` document on synthetic dOCs (pooled, through the stage's own conversion).
fn refit(docs: &[crate::oc::MissionOc]) -> RoadSocDocument {
    let cfg = EstimateRoadConfig::default();
    let parts: Vec<_> = docs.iter().enumerate().map(|(i, oc)| inputs::from_mission(oc, &format!("doc{i}"), &cfg)).collect();
    let pooled = inputs::pool("pool", parts);
    fit_document(&pooled, true, &cfg).unwrap()
}

fn chain_ok<S: Copy + PartialEq + std::fmt::Debug>(what: &str, fit: &MarkovChain<S>, truth: &MarkovChain<S>) {
    assert_eq!(fit.states, truth.states, "{what}: states");
    for i in 0..truth.states.len() {
        let exits: u64 = fit.counts[i].iter().sum();
        assert!(exits >= 15, "{what}: state {i}: only {exits} exits");
        let l = truth.mean_length_m[i].unwrap();
        let se = l / (exits as f64).sqrt();
        let got = fit.mean_length_m[i].unwrap();
        // 4 s.e. of an exponential mean; cells shorter than L_s = 10 m vanish (bias < 10/L < 2 %, inside).
        assert!((got - l).abs() < 4.0 * se, "{what}: L_m[{i}] {got} vs {l} (se {se})");
        let (pt, pf) = (truth.probabilities[i].as_ref().unwrap(), fit.probabilities[i].as_ref().unwrap());
        for j in 0..pt.len() {
            let se = (pt[j] * (1.0 - pt[j]) / exits as f64).sqrt();
            assert!((pf[j] - pt[j]).abs() <= 4.0 * se + 1e-12, "{what}: p[{i}][{j}] {} vs {}", pf[j], pt[j]);
        }
    }
}

/// Round trip over 3 seeds, 5 dOCs x 200 km each: the road-type chain, the per-road-type speed signs and
/// topography, curviness, point events with marks, mission stops and cargo are recovered within 4 standard
/// errors (each tolerance states its s.e.; grid effects are bounded beside it).
#[test]
fn round_trip_recovers_the_truth() {
    let (road, mission) = truth();
    let inp = inputs_of(&road, &mission);
    for seed in [11u64, 12, 13] {
        let set = settings(seed, 200_000.0);
        let docs: Vec<crate::oc::MissionOc> = (0..5u64).map(|i| synthesize(&inp, &set, i, false).unwrap().remove(0).oc).collect();
        let fit = refit(&docs);
        let r = &fit.road;
        // Road type chain (eq. 2.18-2.21).
        let rt = r.road_type.params().expect("road type fitted");
        chain_ok("road_type", &rt.chain, &road.road_type.params().unwrap().chain);
        // Speed signs per road type (urban, rural): censored at road-type changes.
        for c in 0..2 {
            let got = r.per_road_type.iter().find(|p| p.class == c).and_then(|p| p.speed_signs.params()).expect("speed signs");
            chain_ok(&format!("speed_signs[{c}]"), got, road.per_road_type[c].speed_signs.params().unwrap());
        }
        // Topography per road type: phi within 4 sqrt((1-phi^2)/n), sigma_Y^2 within 4 s.e.
        for c in 0..3 {
            let t = road.per_road_type[c].topography.params().unwrap();
            let (got, n) = match &r.per_road_type.iter().find(|p| p.class == c).unwrap().topography {
                Fit::Fitted { params, n_used, .. } => (*params, *n_used as f64),
                _ => panic!("topography {c} not fitted"),
            };
            let p = t.phi;
            let se_phi = ((1.0 - p * p) / n).sqrt();
            assert!((got.phi - p).abs() < 4.0 * se_phi, "seed {seed} class {c}: phi {} vs {p} (se {se_phi})", got.phi);
            let se_v = (2.0 * (1.0 + p * p) / (n * (1.0 - p * p))).sqrt() * t.variance_pct2;
            assert!(
                (got.variance_pct2 - t.variance_pct2).abs() < 4.0 * se_v,
                "seed {seed} class {c}: var {} vs {}",
                got.variance_pct2,
                t.variance_pct2
            );
        }
        // Curviness (global): intensity 4 s.e. (sqrt(n)/straight) plus the ~1 % of curves merged across a
        // straight shorter than 20 m; mu_L, sigma_L 4 s.e. (sigma/sqrt(n), sigma/sqrt(2n)); left share 4 s.e.
        let cv = r.curviness.params().expect("curviness");
        let ct = curviness_truth();
        let n = cv.n_curves as f64;
        assert!((cv.intensity_1pm - ct.intensity_1pm).abs() < 4.0 * cv.intensity_se_1pm + 0.02 * ct.intensity_1pm, "seed {seed}: {cv:?}");
        assert!((cv.mu_l - ct.mu_l).abs() < 4.0 * ct.sigma_l / n.sqrt() + 0.01, "seed {seed}: mu_l {}", cv.mu_l);
        assert!((cv.sigma_l - ct.sigma_l).abs() < 4.0 * ct.sigma_l / (2.0 * n).sqrt() + 0.01, "seed {seed}: sigma_l {}", cv.sigma_l);
        let pl = ct.left_fraction;
        assert!((cv.left_fraction - pl).abs() < 4.0 * (pl * (1.0 - pl) / n).sqrt(), "seed {seed}: left {}", cv.left_fraction);
        // Radii placed as drawn: log(R - r_turn) of the detected curves has mean mu_C within 4 s.e.
        let mut lr = Vec::new();
        for d in &docs {
            let c = d.grid.get(GridSignal::CurvatureInvM).unwrap();
            lr.extend(detect_curves(c, 10.0, &CurveRules::default()).unwrap().iter().map(|c| (c.radius_m - ct.r_turn_m).ln()));
        }
        let m = lr.iter().sum::<f64>() / lr.len() as f64;
        assert!((m - ct.mu_c).abs() < 4.0 * ct.sigma_c / (lr.len() as f64).sqrt() + 0.01, "seed {seed}: mean log R' {m}");
        // Point events: intensities within 4 sqrt(n)/L; standstill bounds from the attached road stops and the
        // speed-bump passing speeds inside the truth's bounds and within 7 (b-a)/(n+1) of them.
        let tl = r.per_road_type.iter().find(|p| p.class == 0).unwrap().traffic_lights.params().expect("urban traffic lights");
        let i = tl.intensity;
        assert!((i.intensity_1pm - 1e-3).abs() < 4.0 * i.intensity_se_1pm, "seed {seed}: traffic lights {i:?}");
        // Zero-inflated wait: the pass probability (truth 0.4) within 4 binomial s.e., the stops' bounds from
        // the stopped lights only (a pass is a 0 s mark, not part of the uniform).
        let pp = tl.pass.params().expect("urban traffic light pass probability");
        let nm = (pp.n_passed + pp.n_stopped) as f64;
        assert!((pp.pass_probability - 0.4).abs() < 4.0 * (0.24 / nm).sqrt(), "seed {seed}: {pp:?}");
        let t = tl.standstill_s.params().unwrap();
        let n1 = (pp.n_stopped + 1) as f64;
        assert!(t.min >= 5.0 - 1e-9 && t.min - 5.0 < 7.0 * 35.0 / n1 && t.max <= 40.0 + 1e-9 && 40.0 - t.max < 7.0 * 35.0 / n1, "seed {seed}: {t:?}");
        let ss = r.stop_signs.params().expect("stop signs");
        assert!((ss.intensity.intensity_1pm - 0.2e-3).abs() < 4.0 * ss.intensity.intensity_se_1pm, "seed {seed}: stop signs");
        let sb = r.speed_bumps.params().expect("speed bumps");
        assert!((sb.intensity.intensity_1pm - 0.2e-3).abs() < 4.0 * sb.intensity.intensity_se_1pm, "seed {seed}: bumps");
        let v = sb.recommended_speed_mps.params().expect("bump speeds");
        let nb = match &sb.recommended_speed_mps {
            Fit::Fitted { n_used, .. } => (*n_used + 1) as f64,
            Fit::NotFitted { .. } => 1.0,
        };
        assert!(v.min >= 3.0 - 1e-9 && v.min - 3.0 < 7.0 * 5.0 / nb && v.max <= 8.0 + 1e-9 && 8.0 - v.max < 7.0 * 5.0 / nb, "seed {seed}: {v:?}");
        // Mission stops: intensity 4 sqrt(n)/L; log-normal mu 4 sigma/sqrt(n), sigma 4 sigma/sqrt(2n).
        let ms = &fit.mission.stops;
        let mi = ms.intensity.params().expect("mission stops");
        assert!((mi.intensity_1pm - 0.05e-3).abs() < 4.0 * mi.intensity_se_1pm, "seed {seed}: {mi:?}");
        let ln = ms.duration_lognormal.params().unwrap();
        let ns = ms.durations_s.len() as f64;
        assert!((ln.mu - 1200f64.ln()).abs() < 4.0 * 0.5 / ns.sqrt(), "seed {seed}: {ln:?}");
        assert!((ln.sigma - 0.5).abs() < 4.0 * 0.5 / (2.0 * ns).sqrt(), "seed {seed}: {ln:?}");
        // Cargo: leg masses from the truth's set; changes at a share p = 2/3 of the stops (4 s.e. binomial).
        let (mut changes, mut stops) = (0usize, 0usize);
        for d in &docs {
            let mass = d.grid.get(GridSignal::MassKg).unwrap();
            assert!(mass.iter().all(|m| [20_000.0, 30_000.0, 40_000.0].contains(m)), "seed {seed}: masses");
            assert_eq!(mass[0], 20_000.0);
            let cells: Vec<usize> =
                d.events.iter().filter(|e| e.kind == EventKind::MissionStop).map(|e| (e.dist_m / 10.0).floor() as usize).collect();
            for &k in &cells {
                if k > 0 && k + 1 < mass.len() {
                    stops += 1;
                    changes += usize::from(mass[k + 1] != mass[k]);
                }
            }
        }
        let p = 2.0 / 3.0;
        let share = changes as f64 / stops as f64;
        eprintln!(
            "seed {seed}: road-type L_m {:?}; urban topo phi {:.4}; curves {} (lambda {:.3}/km, mu_L {:.3}); urban traffic lights {} ({:.3}/km, T [{:.2}, {:.2}] s); bumps {} V [{:.2}, {:.2}]; mission stops {} (mu {:.3}, sigma {:.3}); cargo changes {changes}/{stops}",
            rt.chain.mean_length_m,
            r.per_road_type[0].topography.params().map_or(f64::NAN, |t| t.phi),
            cv.n_curves,
            cv.intensity_per_km,
            cv.mu_l,
            i.n_events,
            i.intensity_per_km,
            t.min,
            t.max,
            sb.intensity.n_events,
            v.min,
            v.max,
            ms.durations_s.len(),
            ln.mu,
            ln.sigma
        );
        assert!(stops >= 20 && (share - p).abs() < 4.0 * (p * (1.0 - p) / stops as f64).sqrt(), "seed {seed}: {changes} of {stops}");
    }
}

/// A road sOC document as `estimate road` writes it, fitted on two synthetic dOCs of the truth.
fn document() -> RoadSocDocument {
    let (road, mission) = truth();
    let inp = inputs_of(&road, &mission);
    let set = settings(5, 60_000.0);
    let docs: Vec<_> = (0..3u64).map(|i| synthesize(&inp, &set, i, false).unwrap().remove(0).oc).collect();
    refit(&docs)
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("opcycle-synth-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn args(road: &std::path::Path, out: &std::path::Path) -> super::run::SynthArgs {
    super::run::SynthArgs {
        road: road.to_path_buf(),
        weather: Some(std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/soc/weather_nyc_ewr.json"))),
        traffic: Some(std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/soc/traffic_adot_mainline.json"))),
        reference: None,
        n: Some(4),
        distance_km: Some(20.0),
        days: None,
        seed: Some(42),
        mirror: true,
        vdri: true,
        out: out.to_path_buf(),
        pipeline: None,
        parameter_uncertainty: Vec::new(),
    }
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap" || x == "vdri"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    v.sort();
    v
}

/// The runner on 1 and on 2 threads writes byte-identical files; they read back as mission files
/// (`classify`, `estimate road`), carry the weather and traffic topics, and the VECTO cycle imports back
/// to the same grade grid.
#[test]
fn runner_byte_identical_across_threads_and_readable() {
    let dir = tmp("run");
    let road = dir.join("truth.road.soc.json");
    crate::io::atomic::write_json(&road, &document()).unwrap();
    let mut cfg = super::config::SynthConfig::default();
    // The ADOT detector road type on the refit sOC's motorway class (the classes name it; an unknown
    // class is refused before anything is written).
    cfg.traffic_road_types.insert("mainline".into(), vec!["freeway".into()]);
    {
        let a = args(&road, &dir.join("refused"));
        let loaded = super::run::load(&a).unwrap();
        let e = match super::run::run(&a, &a.apply(&cfg), &loaded) {
            Ok(_) => panic!("an unknown class must be refused"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains("traffic_adot_mainline.json") && e.contains("\"freeway\"") && e.contains("urban, rural, motorway"), "{e}");
        assert!(!dir.join("refused").exists(), "nothing written");
    }
    cfg.traffic_road_types.insert("mainline".into(), vec!["motorway".into()]);
    let mut outs = Vec::new();
    for threads in [1usize, 2] {
        let out = dir.join(format!("out{threads}"));
        let a = args(&road, &out);
        let c = a.apply(&cfg);
        let loaded = super::run::load(&a).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let rep = pool.install(|| super::run::run(&a, &c, &loaded)).unwrap();
        assert!(rep.all_ok(), "{:?}", rep.docs.iter().filter_map(|d| d.error.clone()).collect::<Vec<_>>());
        assert_eq!(rep.docs.len(), 8);
        outs.push(files(&out));
    }
    assert_eq!(outs[0].len(), 16, "4 dOCs + 4 mirrors, mcap and vdri each");
    assert_eq!(outs[0], outs[1], "files differ between 1 and 2 threads");
    let first = dir.join("out1").join(&outs[0].iter().find(|(n, _)| n.ends_with(".m0.oc.mcap") && !n.contains("mirror")).unwrap().0);
    let oc = crate::mcapio::contract::read_mission(&first).unwrap();
    assert_eq!(oc.grid.len(), 2000);
    assert_eq!(oc.summary.distance_source, "synthetic");
    let class = crate::classify::classify_mission(&oc, &crate::classify::ClassifyConfig::default());
    assert!(class.topography.is_some(), "{}", class.topography_note);
    let mut topics = std::collections::BTreeSet::new();
    crate::mcapio::read::for_each(&first, |item| -> Result<(), String> {
        if let crate::mcapio::read::Item::Message(m) = item {
            topics.insert(m.topic.to_string());
        }
        Ok(())
    })
    .unwrap();
    for t in [
        "/weather/temperature_c",
        "/weather/pressure_hpa",
        "/weather/wind_east_mps",
        "/traffic/mainline/density_veh_per_km",
        "/synth/grid/head_wind_mps",
        "/gnss/track",
    ] {
        assert!(topics.contains(t), "missing {t}: {topics:?}");
    }
    // The traffic model the sim reads: the ADOT diagram on the motorway code.
    let ser = crate::mcapio::synth::read_series(&first).unwrap();
    let tr = ser.traffic.clone().expect("opcycle.traffic metadata");
    assert_eq!((tr.road_types[0].diagram.as_str(), tr.classes.len(), tr.road_types.len()), ("greenshields", 3, 1));
    assert_eq!((tr.road_types[0].name.as_str(), tr.road_types[0].road_type_codes.as_slice()), ("mainline", &[2u32][..]));
    assert!((tr.road_types[0].param("free_flow_speed_kmph").unwrap() - 128.36128697752915).abs() < 1e-12, "{tr:?}");
    assert!(ser.get("/traffic/mainline/density_veh_per_km").is_some_and(|(t, v)| !t.is_empty() && t.len() == v.len()));
    // The VECTO cycle imports back to the same grid.
    let vdri = std::fs::read_to_string(first.with_file_name(first.file_name().unwrap().to_string_lossy().replace(".oc.mcap", ".vdri"))).unwrap();
    let pts = crate::formats::vecto::parse_vdri(&vdri).unwrap();
    let imp = crate::import_vecto::VectoImport {
        id: oc.summary.id.clone(),
        start_ns: oc.summary.start_ns,
        spacing_m: 10.0,
        start_alt_m: 0.0,
        mission_stop_min_s: 180.0,
        speed_limits: crate::import_vecto::SpeedLimitRule::Target,
    };
    let back = crate::import_vecto::vecto_mission(&pts, &imp).unwrap();
    let (g0, g1) = (oc.grid.get(GridSignal::GradePct).unwrap(), back.grid.get(GridSignal::GradePct).unwrap());
    assert_eq!(g0.len(), g1.len());
    for k in 0..g0.len() {
        assert!((g0[k] - g1[k]).abs() < 1e-9, "cell {k}: {} vs {}", g0[k], g1[k]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Hand-edited sOCs are refused naming the field, and nothing is written.
#[test]
fn bad_soc_refused_naming_the_field() {
    let dir = tmp("bad");
    let doc = serde_json::to_value(document()).unwrap();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("road.topography.phi", Box::new(|v| v["road"]["topography"]["params"]["phi"] = 1.2.into())),
        (
            "road.per_road_type[1].topography.sigma2_e_pct2",
            Box::new(|v| v["road"]["per_road_type"][1]["topography"]["params"]["sigma2_e_pct2"] = (-1.0).into()),
        ),
        ("road.road_type.chain.probabilities[0]", Box::new(|v| v["road"]["road_type"]["params"]["chain"]["probabilities"][0][1] = 0.9.into())),
        ("mission.stops.duration_lognormal.sigma", Box::new(|v| v["mission"]["stops"]["duration_lognormal"]["params"]["sigma"] = (-0.5).into())),
        (
            "spacing_m",
            Box::new(|v| {
                v["road"].as_object_mut().unwrap().remove("spacing_m");
            }),
        ),
    ];
    for (field, edit) in cases {
        let mut v = doc.clone();
        edit(&mut v);
        let p = dir.join("edited.road.soc.json");
        std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let out = dir.join("out");
        let e = super::run::run_cli(&args(&p, &out), &super::config::SynthConfig::default()).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains("edited.road.soc.json"), "{field}: {e}");
        assert!(!out.exists(), "{field}: output written");
    }
    // NaN is not JSON: the parser's position names the key.
    let text = serde_json::to_string_pretty(&doc).unwrap();
    let i = text.find("\"phi\": ").unwrap() + 7;
    let j = i + text[i..].find([',', '\n']).unwrap();
    let p = dir.join("nan.road.soc.json");
    std::fs::write(&p, format!("{}NaN{}", &text[..i], &text[j..])).unwrap();
    let e = super::run::run_cli(&args(&p, &dir.join("out")), &super::config::SynthConfig::default()).unwrap_err().to_string();
    assert!(e.contains("field `phi`"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn nyc_weather() -> crate::estimate::weather::run::WeatherSocFile {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/soc/weather_nyc_ewr.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Weather round trip on 20 000 sampled hours of season JJA from the NYC sOC (plus a known wind truth):
/// each model's estimator recovers the parameters the series was drawn from.
#[test]
fn weather_round_trip() {
    use crate::models::season::Season;
    let mut file = nyc_weather();
    // Wind truth as in `estimate::wind`'s own test: VAR(1), speed mean 5 m/s (clipping at 0 negligible:
    // 4.2 standard deviations), relative direction s.d. 10 deg / sqrt(1 - 0.36) = 12.5 deg (no wrap).
    let truth_var = crate::models::var::Var {
        p: 1,
        c: vec![1.0, 0.0],
        phi: vec![vec![vec![0.8, 0.0], vec![0.0, 0.6]]],
        sigma_u: vec![vec![0.5, 0.0], vec![0.0, 100.0]],
        sigma_u_mle: vec![vec![0.5, 0.0], vec![0.0, 100.0]],
        m: 0,
        spectral_radius: 0.8,
        aic: 0.0,
    };
    file.soc.wind.jja = crate::models::fit::Fit::Fitted {
        params: crate::models::wind::WindModel {
            representation: crate::models::wind::WindRepresentation::SpeedRelativeDirection,
            mean_direction_deg: 350.0,
            mean_resultant_length: 0.0,
            var: truth_var,
            aic_by_order: vec![],
            n_used: 0,
        },
        n_used: 0,
        unit: crate::models::fit::UsedUnit::Samples,
    };
    let soc = &file.soc;
    let off = (file.local_utc_offset_h * 3600.0) as i64;
    let set = WeatherSettings::default();
    let n = 20_000usize;
    let w = super::weather::sample_weather(soc, Season::Jja, off, 1_372_680_000, n, &set, 3, 0).unwrap();
    assert!(w.absent.is_empty(), "{:?}", w.absent);
    assert_eq!(w.t_s.len(), n);
    let nf = n as f64;
    // Temperature: the residual about the fitted sinusoids is the season's AR(1): phi within
    // 4 sqrt((1 - phi^2) / n), sigma2_e within 4 sigma2_e sqrt(2 / n).
    let tm = soc.temperature.params().unwrap();
    let a = tm.residual.get(Season::Jja).params().unwrap();
    let t_h: Vec<f64> = w.t_s.iter().map(|&t| (t + off) as f64 / 3600.0).collect();
    let resid = tm.deterministic.residuals(&t_h, w.temp_c.as_ref().unwrap());
    let f = crate::models::ar1::fit_ols(&resid).unwrap();
    assert!((f.phi - a.phi).abs() < 4.0 * ((1.0 - a.phi * a.phi) / nf).sqrt(), "temperature phi {} vs {}", f.phi, a.phi);
    assert!((f.sigma2_e - a.sigma2_e).abs() < 4.0 * a.sigma2_e * (2.0 / nf).sqrt(), "temperature sigma2 {} vs {}", f.sigma2_e, a.sigma2_e);
    // Pressure ARIMA: likelihood-ratio test of the truth against the refit at the same order,
    // 2 (ll_fit - ll_truth) ~ chi^2(k) with k the free parameters (ar, ma, sigma2 and the mean for d = 0):
    // below the chi^2(k) 0.999 quantile.
    let b = &soc.pressure.params().unwrap().best;
    let y = w.pressure_hpa.as_ref().unwrap();
    let fit = crate::models::arima::fit_arima(y, b.p, b.d, b.q).unwrap();
    let ll_truth = crate::models::arima::loglike(y, b.d, b.mean.unwrap_or(0.0), &b.ar, &b.ma, b.sigma2_e).unwrap();
    let lr = 2.0 * (fit.loglike - ll_truth);
    let k = b.p + b.q + 1 + usize::from(b.d == 0);
    let chi2_999 = [10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12][k - 1];
    assert!((-1e-6..chi2_999).contains(&lr), "pressure LR {lr} (k {k}): fit {fit:?}");
    // Precipitation: the dry/wet chain at the sOC's wet threshold (every sampled wet hour is at least the
    // threshold: the amounts are sampled left-truncated there, as they were fitted) within 4 binomial s.e.;
    // the truncated Gamma refit: shape and rate within 4 asymptotic s.e. of the truncated MLE (observed
    // information at the truth, `GammaFit::observed_se`, of the exact amounts synth writes).
    let pr = soc.precipitation.get(Season::Jja).params().unwrap();
    let p = w.precip_mm.as_ref().unwrap();
    let g = pr.amount.params().unwrap();
    // Newark's amounts are recorded in 0.01 in steps: the Gamma was fitted to the censored amounts and is
    // truncated where the first wet step starts (0.127 mm, above the 0.1 mm threshold); synth samples the
    // true (unrounded) amount.
    let thr = pr.occurrence.wet_threshold_mm;
    assert!(g.resolution > 0.0 && g.lower == crate::models::gamma::rounded_lower(thr, g.resolution) && g.lower >= thr, "{g:?}");
    assert!(p.iter().all(|&x| x == 0.0 || x >= g.lower), "a sampled wet hour below the threshold");
    let ch = crate::models::markov2::fit_dry_wet_segments(&[p], thr).unwrap();
    let (p11, p22) = (pr.occurrence.p_h11, pr.occurrence.p_h22);
    let (n1, n2) = ((ch.f_h11 + ch.f_h12) as f64, (ch.f_h21 + ch.f_h22) as f64);
    assert!((ch.p_h11 - p11).abs() < 4.0 * (p11 * (1.0 - p11) / n1).sqrt(), "p11 {} vs {p11}", ch.p_h11);
    assert!((ch.p_h22 - p22).abs() < 4.0 * (p22 * (1.0 - p22) / n2).sqrt(), "p22 {} vs {p22}", ch.p_h22);
    let wet: Vec<f64> = p.iter().copied().filter(|x| *x > 0.0).collect();
    let gf = crate::models::gamma::fit_gamma_truncated(&wet, g.lower).unwrap();
    // The sampled amounts are exact: the information of the (uncensored) truncated likelihood at the truth.
    let exact = crate::models::gamma::GammaFit { resolution: 0.0, ..*g };
    let (se, se_rate) = exact.observed_se(&wet).unwrap();
    assert!((gf.shape - g.shape).abs() < 4.0 * se, "gamma shape {} vs {} (se {se})", gf.shape, g.shape);
    assert!((gf.rate - g.rate).abs() < 4.0 * se_rate, "gamma rate {} vs {} (se {se_rate})", gf.rate, g.rate);
    // Humidity: synth's series is the model's sampler (`SinusoidAr1::simulate`, round-tripped in
    // `models::weather::tests::sinusoid_ar1_sampler_round_trip`) on the same stream, clipped to [0, 100] %.
    let hm = soc.humidity.params().unwrap();
    let raw = hm.simulate(Season::Jja, &t_h, &mut super::rng::stream(3, 0, super::rng::Stream::Humidity)).unwrap();
    let rh = w.rh_pct.as_ref().unwrap();
    assert!(raw.iter().zip(rh).all(|(r, h)| r.clamp(0.0, 100.0) == *h));
    let clipped = raw.iter().filter(|r| !(0.0..=100.0).contains(*r)).count();
    eprintln!("humidity: {clipped} of {n} sampled hours clipped to [0, 100] %");
    // Wind: the station's 10 m series refits to the truth (mean direction within 1 deg, VAR diagonal
    // within 4 s.e. sqrt((1 - phi^2) / n)); the vehicle-height speed is the log-profile factor times it.
    let (v10, dir) = (w.wind_speed_10m_mps.as_ref().unwrap(), w.wind_dir_deg.as_ref().unwrap());
    let wf = crate::models::wind::fit_wind(
        v10,
        Some(dir),
        std::slice::from_ref(&(0..n)),
        crate::models::wind::WindRepresentation::SpeedRelativeDirection,
        2,
    )
    .unwrap();
    assert!(crate::models::wind::wrap_deg(wf.mean_direction_deg - 350.0).abs() < 1.0, "{wf:?}");
    assert!((wf.var.phi[0][0][0] - 0.8).abs() < 4.0 * (0.36 / nf).sqrt(), "{wf:?}");
    assert!((wf.var.phi[0][1][1] - 0.6).abs() < 4.0 * (0.64 / nf).sqrt(), "{wf:?}");
    let k = super::weather::log_profile_factor(2.0, 0.03);
    assert!((k - (2.0f64 / 0.03).ln() / (10.0f64 / 0.03).ln()).abs() < 1e-15 && (k - 0.72295).abs() < 1e-4);
    let (v, e, nn) = (w.wind_speed_mps.as_ref().unwrap(), w.wind_east_mps.as_ref().unwrap(), w.wind_north_mps.as_ref().unwrap());
    for i in 0..n {
        assert!((v[i] - k * v10[i]).abs() < 1e-12);
        assert!((e[i].hypot(nn[i]) - v[i]).abs() < 1e-9);
        if v[i] > 1.0 {
            // The air moves towards dir + 180: its velocity points away from where the wind comes from.
            let to = nn[i].atan2(e[i]);
            let from = (90.0 - dir[i]).to_radians();
            assert!(((to - from).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-6);
        }
    }
}

/// Traffic round trip on a known density truth (mean 30 veh/km, AR(1) s.d. 2.3: clipping at 0 never
/// happens): the refit's phi within 4 sqrt((1 - phi^2) / n) and the daily amplitude within 4 s.e. of a
/// harmonic amplitude, sqrt(2 sigma_Y^2 / n_eff) with n_eff = n (1 - phi) / (1 + phi) (0.43 veh/km here).
#[test]
fn traffic_round_trip() {
    use crate::models::season::Season;
    use crate::models::sinusoid::{Harmonic, Sinusoids};
    use crate::models::traffic::{DensityModel, RoadTypeTraffic, TrafficSoc, fit_density};
    let truth = DensityModel {
        deterministic: Sinusoids { mean: 30.0, daily: Harmonic { amplitude: 8.0, phase_rad: -1.5 }, annual: None, n: 0 },
        residual: crate::models::ar1::Ar1 { c: 0.0, phi: 0.9, sigma2_e: 1.0, n: 0 },
        step_h: 1.0 / 12.0,
    };
    let fitted = |m: &DensityModel| crate::models::fit::Fit::Fitted { params: m.clone(), n_used: 0, unit: crate::models::fit::UsedUnit::Samples };
    let soc = TrafficSoc {
        road_types: vec![RoadTypeTraffic {
            road_type: "mainline".into(),
            fundamental: crate::models::fit::Fit::NotFitted { reason: "truth".into() },
            diagrams: None,
            density: crate::models::fit::PerSeason::from_fn(|_| fitted(&truth)),
            speed_limits_kmph: Vec::new(),
            per_speed_limit: Vec::new(),
        }],
    };
    // A per-speed-limit model (Sect. 2.3.4) is sampled after the pooled one, from the same stream, and
    // its absent seasons are listed; the pooled series is unchanged by it.
    let mut with_limit = soc.clone();
    with_limit.road_types[0].speed_limits_kmph = vec![90.0, 110.0];
    with_limit.road_types[0].per_speed_limit = vec![crate::models::traffic::LimitDensity {
        speed_limit_kmph: 90.0,
        samples: 1,
        density: crate::models::fit::PerSeason::from_fn(|s| {
            if s == Season::Mam { fitted(&truth) } else { crate::models::fit::Fit::not_fitted("absent: none") }
        }),
    }];
    let (tl, al) = super::weather::sample_traffic(&with_limit, Season::Mam, 0, 1_700_000_000, 86_400.0, 9, 0);
    assert_eq!((tl.len(), tl[1].speed_limit_kmph, tl[0].speed_limit_kmph), (2, Some(90.0), None));
    assert!(al.is_empty());
    let (_, al) = super::weather::sample_traffic(&with_limit, Season::Djf, 0, 1_700_000_000, 86_400.0, 9, 0);
    assert!(al.iter().any(|a| a == "traffic.mainline at 90 km/h.density.djf: absent: none"), "{al:?}");
    let (ts, absent) = super::weather::sample_traffic(&soc, Season::Mam, 0, 1_700_000_000, 60.0 * 86_400.0, 9, 0);
    let (t1, _) = super::weather::sample_traffic(&soc, Season::Mam, 0, 1_700_000_000, 86_400.0, 9, 0);
    assert_eq!(t1[0].density_veh_per_km, tl[0].density_veh_per_km);
    assert!(absent.is_empty() && ts.len() == 1);
    let s = &ts[0];
    assert_eq!(s.t_s.len(), 60 * 288 + 1);
    assert!(s.density_veh_per_km.iter().all(|d| *d > 0.0));
    let t_h: Vec<f64> = s.t_s.iter().map(|t| t / 3600.0).collect();
    let f = fit_density(&t_h, &s.density_veh_per_km, 1.0 / 12.0).unwrap();
    let n = s.t_s.len() as f64;
    assert!((f.residual.phi - 0.9).abs() < 4.0 * (0.19 / n).sqrt(), "{f:?}");
    let n_eff = n * 0.1 / 1.9;
    let se_amp = (2.0 * (1.0 / (1.0 - 0.81)) / n_eff).sqrt();
    assert!((f.deterministic.daily.amplitude - 8.0).abs() < 4.0 * se_amp, "{f:?}");
}

use crate::models::special::ks_two_sample;

/// The VECTO RegionalDelivery cycle imported, fitted (`estimate road`) and re-synthesised 200 times: the
/// synthetic dOCs' GTA class matches the original's (P-FLAT, sigma_Y^2 3.06 %^2, 46 % above the FLAT
/// boundary) in at least 95 % of dOCs, and the stop count per dOC agrees with the original's within 4
/// Poisson standard errors of the mean of 200 (sqrt(n / 200)). The grade distribution (two-sample KS) and
/// the speed-limit shares are printed for the report.
#[test]
fn vecto_cycle_resynthesised_keeps_its_class() {
    let text =
        std::fs::read_to_string(crate::io::data::data_dir().join("vecto/cycles/RegionalDelivery.vdri")).expect("VECTO cycle (set OPCYCLE_DATA)");
    let pts = crate::formats::vecto::parse_vdri(&text).unwrap();
    let imp = crate::import_vecto::VectoImport {
        id: crate::oc::MissionId { customer: "vecto".into(), vehicle: "cycle".into(), log: "RegionalDelivery".into(), index: 0 },
        start_ns: 1_704_096_000_000_000_000,
        spacing_m: 10.0,
        start_alt_m: 0.0,
        mission_stop_min_s: 180.0,
        speed_limits: crate::import_vecto::SpeedLimitRule::default(),
    };
    let orig = crate::import_vecto::vecto_mission(&pts, &imp).unwrap();
    let cfg = EstimateRoadConfig::default();
    let doc = fit_document(&inputs::from_mission(&orig, "RegionalDelivery", &cfg), false, &cfg).unwrap();
    let show = |name: &str, t: &Fit<crate::models::road::topography::Topography>| match t.params() {
        Some(t) => eprintln!(
            "  topography {name}: sigma_Y^2 {:.3}, phi {:.5}, L_h {:.0} m, {} segments",
            t.variance_pct2, t.phi, t.hill_length_m, t.n_segments
        ),
        None => eprintln!("  topography {name}: {t:?}"),
    };
    show("global", &doc.road.topography);
    for p in &doc.road.per_road_type {
        eprintln!("  {}: {:.1} km", p.name, p.length_m / 1000.0);
        show(&p.name, &p.topography);
    }
    let ccfg = crate::classify::ClassifyConfig::default();
    let class0 = crate::classify::classify_mission(&orig, &ccfg).topography.unwrap();
    let inp = SynthInputs { road: &doc.road, mission: &doc.mission, weather: None, traffic: None, reference: Some(&orig) };
    let mut set = settings(2024, 0.0);
    set.distance_m = None;
    let n = 200u64;
    let (mut same, mut stops, mut grades, mut vars) = (0usize, 0usize, Vec::new(), Vec::new());
    let mut limits: std::collections::BTreeMap<i64, f64> = Default::default();
    for i in 0..n {
        let d = synthesize(&inp, &set, i, false).unwrap().remove(0).oc;
        assert_eq!(d.grid.len(), orig.grid.len());
        let c = crate::classify::classify_mission(&d, &ccfg).topography.unwrap();
        same += usize::from(c.class == class0.class);
        vars.push(c.variance_pct2);
        stops += d.summary.road_stops + d.summary.mission_stops;
        grades.extend_from_slice(d.grid.get(GridSignal::GradePct).unwrap());
        for v in d.grid.get(GridSignal::SpeedLimitMps).unwrap() {
            *limits.entry((v * 3.6).round() as i64).or_default() += 1.0 / (n as f64 * d.grid.len() as f64);
        }
    }
    let g0 = orig.grid.get(GridSignal::GradePct).unwrap();
    let (dks, p) = ks_two_sample(g0, &grades);
    let mut lim0: std::collections::BTreeMap<i64, f64> = Default::default();
    for v in orig.grid.get(GridSignal::SpeedLimitMps).unwrap() {
        *lim0.entry((v * 3.6).round() as i64).or_default() += 1.0 / orig.grid.len() as f64;
    }
    let n0 = orig.summary.road_stops + orig.summary.mission_stops;
    let mean = stops as f64 / n as f64;
    eprintln!(
        "RegionalDelivery: class {:?} (sigma_Y^2 {:.3}); synthetic same class {same}/{n}; stops {n0} vs mean {mean:.2}; grade KS D {dks:.4}, nominal p {p:.3e}; speed-limit shares original {lim0:?} synthetic {limits:?}",
        class0.class, class0.variance_pct2
    );
    vars.sort_by(f64::total_cmp);
    // The shape limit of a Gaussian AR(1): the record against the normal of its own mean and variance.
    let (m0, v0) = (g0.iter().sum::<f64>() / g0.len() as f64, class0.variance_raw_pct2);
    let mut sorted = g0.to_vec();
    sorted.sort_by(f64::total_cmp);
    let d_normal = sorted
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = crate::models::special::norm_cdf((x - m0) / v0.sqrt());
            (f - i as f64 / sorted.len() as f64).abs().max((f - (i + 1) as f64 / sorted.len() as f64).abs())
        })
        .fold(0.0, f64::max);
    eprintln!(
        "synthetic sigma_Y^2: 5 % {:.3}, median {:.3}, 95 % {:.3}; record vs its own normal: KS D {d_normal:.4}",
        vars[10], vars[100], vars[190]
    );
    assert!(same as f64 >= 0.95 * n as f64, "{same} of {n} dOCs in the original's class");
    assert!((mean - n0 as f64).abs() < 4.0 * (n0 as f64 / n as f64).sqrt(), "stops {n0} vs {mean}");
}

/// Roughness (Laplace AR(1)) and ground type (Markov chain) of the sampled road refit to the truth: phi
/// within 4 sqrt((1 - phi^2) / n), Laplace scale within 4 b / sqrt(n); ground-type mean lengths within 4
/// L / sqrt(exits). Topography's hill length (eq. 2.23) follows phi: checked by the delta method.
#[test]
fn roughness_ground_type_and_hill_length_round_trip() {
    let (road, _) = truth();
    let n = 200_000usize;
    let r = super::road::sample_road(&road, n, 21, 0).unwrap();
    let x = r.roughness.as_ref().unwrap();
    let Fit::Fitted { params: m, n_used, .. } = crate::models::road::roughness::fit_roughness(x, 10.0, 100).unwrap() else { panic!() };
    let nf = n_used as f64;
    assert!((m.phi - 0.8).abs() < 4.0 * (0.36 / nf).sqrt(), "{m:?}");
    assert!((m.laplace_scale - 0.5).abs() < 4.0 * 0.5 / nf.sqrt(), "{m:?}");
    let g = r.ground_type.as_ref().unwrap();
    let Fit::Fitted { params: c, .. } = crate::models::road::markov::fit_code_chain(g, 10.0, 1) else { panic!() };
    chain_ok("ground_type", &c, road.ground_type.params().unwrap());
    // Hill length of the global topography (no road type runs: one stretch).
    let mut flat = road.clone();
    flat.road_type = Fit::not_fitted("test: one run");
    flat.speed_signs = Fit::not_fitted("test");
    let r = super::road::sample_road(&flat, n, 22, 0).unwrap();
    let Fit::Fitted { params: t, n_used, .. } = crate::models::road::topography::fit_topography(r.grade_pct.as_ref().unwrap(), 10.0, 100).unwrap()
    else {
        panic!()
    };
    let tt = flat.topography.params().unwrap();
    let p = tt.phi;
    let se_phi = ((1.0 - p * p) / n_used as f64).sqrt();
    let dldphi = tt.hill_length_m * 2.0 / ((1.0 - p * p).sqrt() * (std::f64::consts::PI - 2.0 * p.asin()));
    assert!((t.hill_length_m - tt.hill_length_m).abs() < 4.0 * dldphi * se_phi, "L_h {} vs {}", t.hill_length_m, tt.hill_length_m);
    assert!(r.absent.iter().any(|a| a.starts_with("road.road_type")) && r.road_type.is_none() && r.speed_limit_mps.is_none());
}
