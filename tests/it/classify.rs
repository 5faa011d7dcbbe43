//! End-to-end checks of the bird's-eye view: VECTO cycles imported and classified, the sample fleet's
//! classes against the generator's true grade profiles, the tables read by pandas and polars, bad files
//! skipped. Reads the bundled VECTO data and `OPCYCLE_PYTHON` (pandas, pyarrow, polars).

use crate::support::logs as common;
use crate::support::vecto::{NOTES_GRADE_VARIANCE, grade_variance, profile_moments};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use opcycle::classify::run::{ClassifyReport, classify_files};
use opcycle::classify::{ClassifyConfig, GtaClass};
use opcycle::import_vecto::run::{ImportVectoArgs, run as import_vecto};
use opcycle::ingest::{IngestConfig, discover, ingest_all};

fn import_args(cycle: &str, out: PathBuf) -> ImportVectoArgs {
    ImportVectoArgs {
        input: crate::support::data().join("vecto/cycles").join(format!("{cycle}.vdri")),
        out,
        spacing_m: 10.0,
        customer: "vecto".into(),
        vehicle: "cycles".into(),
        log_id: None,
        start: Some("2024-03-01T08:00:00Z".into()),
        start_alt_m: 100.0,
        posted_limits_kmh: None,
        limit_tolerance_kmh: None,
        target_as_limit: false,
    }
}

/// The three VECTO cycles become mission files, classify P-FLAT, and their AR(1) sigma_Y^2 agrees with the
/// distance-weighted grade variance (notes sect. 6: 2.36, 3.06, 5.03 %^2) within 1.5 %: the AR(1) implied
/// variance of a long series equals its sample variance up to end effects, and the 10 m cells average out
/// only sub-10 m grade steps (measured differences in docs/classify.md).
#[test]
fn vecto_cycles_classify_p_flat() {
    let dir = common::tmpdir("classify-vecto");
    let cycles = NOTES_GRADE_VARIANCE;
    let mut files = Vec::new();
    for (c, _) in cycles {
        let out = dir.join("oc").join(format!("{c}.m0.oc.mcap"));
        import_vecto(&import_args(c, out.clone())).unwrap();
        files.push(out);
    }
    let rep = classify_files(&files, &ClassifyConfig::default(), &dir.join("bev")).unwrap();
    assert!(rep.skipped.is_empty(), "{:?}", rep.skipped);
    for (c, expect) in cycles {
        let m = rep.classified.iter().find(|x| x.mission.id.log == c).unwrap_or_else(|| panic!("{c} missing"));
        let t = m.mission.topography.as_ref().unwrap_or_else(|| panic!("{c}: {}", m.mission.topography_note));
        let raw = grade_variance(c);
        println!(
            "{c}: {} sigma_Y^2 {:.4} %^2 (Yule-Walker, 10 m), OLS {:.4}, distance-weighted {raw:.4} (notes {expect}), \
             phi {:.5}, L_h {:.0} m, {:.1} km, {:.2} h nominal, {:.2} stops/km",
            t.class,
            t.variance_raw_pct2,
            t.variance_ols_pct2,
            t.phi,
            t.hill_length_m,
            m.mission.distance_km,
            m.mission.duration_h,
            m.mission.stops_per_km
        );
        assert_eq!(t.class, GtaClass::PFlat, "{c}");
        assert_eq!(t.noise_var_pct2, 0.0);
        assert_eq!(t.variance_pct2, t.variance_raw_pct2);
        assert!((t.variance_raw_pct2 - raw).abs() / raw < 0.015, "{c}: sigma_Y^2 {} vs {raw} (notes {expect})", t.variance_raw_pct2);
        assert!((m.mission.distance_km - 100.0).abs() < 0.5, "{c}: {} km", m.mission.distance_km);
        assert!(m.output.exists());
    }
    let vecto = &rep.customers["vecto"];
    let p_flat: usize = vecto.matrix.cells.iter().filter(|c| c.class == GtaClass::PFlat).map(|c| c.count).sum();
    assert_eq!((p_flat, vecto.matrix.unclassified), (3, 0));
    // UrbanDelivery starts at 1 m: 99.999 km, the 50-100 km bin; the others 100 km and more.
    assert_eq!(vecto.matrix.count(GtaClass::PFlat, 3, 1), 2);
    assert_eq!(vecto.matrix.count(GtaClass::PFlat, 2, 2), 1);
}

/// The sample fleet ingested once for the tests below, then classified.
fn fleet() -> &'static (PathBuf, ClassifyReport) {
    static F: OnceLock<(PathBuf, ClassifyReport)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = common::tmpdir("classify-fleet");
        let files = discover(&[PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/sample_logs"))]).unwrap();
        let rep = ingest_all(&files, &IngestConfig::default(), &[], &dir.join("missions"));
        assert!(rep.failed.is_empty(), "{:?}", rep.failed);
        let inputs = opcycle::classify::run::discover(&[dir.join("missions")]).unwrap();
        assert_eq!(inputs.len(), 8);
        let rep = classify_files(&inputs, &ClassifyConfig::default(), &dir.join("missions")).unwrap();
        (dir, rep)
    })
}

/// The true grade variance of a mission: the distance-weighted variance of the generator's grade profile
/// (each grade held to the next point, the last to the mission's end), by the direct formula of the test
/// support, not by the classifier's AR(1) fit. The two agree on long profiles up to end effects and the 10 m
/// cell averaging (1.5 % on the VECTO cycles, `vecto_cycles_classify_p_flat`).
fn true_variance(profile: &[(f64, f64)], distance_m: f64) -> f64 {
    let mut s: Vec<f64> = profile.iter().map(|p| p.0).collect();
    let mut g: Vec<f64> = profile.iter().map(|p| p.1).collect();
    s.push(distance_m.max(s[s.len() - 1]));
    g.push(g[g.len() - 1]);
    profile_moments(&s, &g).1
}

/// Classes from the ingested (noisy GNSS) grade against the classes of the true profiles. A mission whose
/// class range (the GNSS noise band) is one class must have the true class; a mission whose range spans
/// two classes must have the true class inside it. BF-R12's receiver gives no altitude: no class, a note.
#[test]
fn sample_fleet_classes_match_the_true_profiles() {
    let (_, rep) = fleet();
    let lib = opcycle::samplegen::run::load_library(&crate::support::data()).unwrap();
    let (mut exact, mut ranged) = (0, 0);
    for spec in opcycle::samplegen::sample_fleet() {
        let truth = opcycle::samplegen::generate(&spec, &lib, &mut |_| {}).unwrap();
        for (k, mt) in truth.missions.iter().enumerate() {
            let c = rep
                .classified
                .iter()
                .find(|c| c.mission.id.log == spec.log_id && c.mission.id.index == k)
                .unwrap_or_else(|| panic!("{} m{k} not classified", spec.log_id));
            let v = true_variance(&mt.grade_profile, mt.distance_m);
            let want = GtaClass::from_variance(v).unwrap();
            let Some(t) = &c.mission.topography else {
                assert!(spec.gnss.altitude_missing, "{}: {}", spec.log_id, c.mission.topography_note);
                assert!(c.mission.topography_note.contains("no grade"), "{}", c.mission.topography_note);
                continue;
            };
            println!(
                "{} m{k}: true sigma_Y^2 {v:.3} {want} ({} {:.0}-{:.0} m, {} profile points, {:.0} m); ingested raw {:.3} {} (OLS {:.3}, coverage {:.2}), \
                 noise {:.3}, corrected {:.3} {}, range {}..{}",
                spec.log_id,
                mt.cycle,
                mt.from_m,
                mt.to_m,
                mt.grade_profile.len(),
                mt.distance_m,
                t.variance_raw_pct2,
                t.class_raw,
                t.variance_ols_pct2,
                t.coverage,
                t.noise_var_pct2,
                t.variance_corrected_pct2,
                t.class_corrected,
                t.class_low,
                t.class_high
            );
            assert!(t.class_low <= want && want <= t.class_high, "{} m{k}: true {want} outside {}..{}", spec.log_id, t.class_low, t.class_high);
            if t.class_low == t.class_high {
                assert_eq!(t.class, want, "{} m{k}", spec.log_id);
            }
            if t.class == want {
                exact += 1;
            } else {
                ranged += 1;
            }
        }
    }
    println!("{exact} of {} classes equal to the truth, {ranged} only inside the reported range", exact + ranged);
    assert_eq!(exact + ranged, 6);
    assert!(exact >= 4, "{exact} exact");
}

fn check_tables(base: &Path, rows: usize, sums: &[(&str, f64)]) -> String {
    let mut cmd = crate::support::python::command("check_tables.py");
    cmd.arg(base).arg(rows.to_string());
    for (c, s) in sums {
        cmd.arg(format!("{c}={s}"));
    }
    crate::support::python::output(cmd)
}

/// pandas and polars read the Parquet and CSV tables of both customers and agree with each other and with
/// the report (rows, counts, a numeric column's sum).
#[test]
fn tables_read_in_pandas_and_polars() {
    let (dir, rep) = fleet();
    for (name, c) in &rep.customers {
        let base = dir.join("missions").join(name);
        let ms: Vec<_> = rep.classified.iter().filter(|m| &m.mission.id.customer == name).collect();
        let km: f64 = ms.iter().map(|m| m.mission.distance_km).sum();
        println!("{}", check_tables(&base.join("missions"), ms.len(), &[("distance_km", km)]));
        let counted = c.matrix.cells.iter().map(|c| c.count).sum::<usize>();
        assert_eq!(counted + c.matrix.unclassified, ms.len());
        println!("{}", check_tables(&base.join("matrix"), 4 * 5 * 5, &[("count", counted as f64), ("overall_mode", 1.0)]));
        // One class reference per class present, plus one mode-cell reference.
        let classes: std::collections::BTreeSet<_> = ms.iter().filter_map(|m| m.mission.class()).collect();
        assert_eq!(c.matrix.references.len(), classes.len() + 1, "{name}");
    }
}

/// A corrupt file and a duplicate are skipped with the reason; the rest are classified.
#[test]
fn bad_files_are_skipped_with_a_reason() {
    let (dir, _) = fleet();
    let bad = common::tmpdir("classify-bad");
    let good: Vec<PathBuf> = opcycle::classify::run::discover(&[dir.join("missions/nordic-gravel")]).unwrap();
    std::fs::write(bad.join("broken.oc.mcap"), b"\x89MCAP0\r\nnot really").unwrap();
    std::fs::write(bad.join("empty.oc.mcap"), b"").unwrap();
    std::fs::copy(&good[0], bad.join("copy.oc.mcap")).unwrap();
    let mut inputs = good.clone();
    inputs.extend(opcycle::classify::run::discover(std::slice::from_ref(&bad)).unwrap());
    let rep = classify_files(&inputs, &ClassifyConfig::default(), &bad.join("out")).unwrap();
    assert_eq!(rep.classified.len(), good.len());
    assert_eq!(rep.skipped.len(), 3, "{:?}", rep.skipped);
    let why: Vec<&str> = rep.skipped.iter().map(|s| s.1.as_str()).collect();
    assert!(why.iter().any(|w| w.contains("duplicate mission")), "{why:?}");
    assert!(why.iter().filter(|w| w.contains("MCAP") || w.contains("mcap")).count() >= 2, "{why:?}");
}

/// The command line end to end: import-vecto, classify a folder with a broken file (exit 1, summary counts),
/// a pipeline with a bad [classify] table (exit 2).
#[test]
fn command_line() {
    let dir = common::tmpdir("classify-cli");
    let exe = env!("CARGO_BIN_EXE_opcycle");
    let vdri = crate::support::data().join("vecto/cycles/RegionalDelivery.vdri");
    let oc = dir.join("in/vecto/rd/RegionalDelivery.m0.oc.mcap");
    let st = Command::new(exe)
        .args(["import-vecto"])
        .arg(&vdri)
        .arg("--out")
        .arg(&oc)
        .args(["--customer", "vecto", "--vehicle", "rd", "--spacing-m", "10"])
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    std::fs::write(dir.join("in/vecto/rd/junk.oc.mcap"), b"junk").unwrap();
    let out = Command::new(exe).arg("classify").arg(dir.join("in")).arg("--out").arg(dir.join("out")).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("classified 1 of 2 file(s) (1 with a topography class), 1 skipped"), "{stdout}");
    assert!(stdout.contains("P-FLAT"), "{stdout}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("junk.oc.mcap"));
    assert!(dir.join("out/vecto/rd/RegionalDelivery.m0.bev.mcap").exists());
    assert!(dir.join("out/classify-report.json").exists());
    for f in ["missions.parquet", "missions.csv", "matrix.parquet", "matrix.csv", "mission-matrix.mcap"] {
        assert!(dir.join("out/vecto").join(f).exists(), "{f}");
    }
    let p = dir.join("p.toml");
    std::fs::write(&p, "[classify]\ndistance_bins_km = [50, 20]\n").unwrap();
    let out = Command::new(exe).arg("classify").arg(dir.join("in")).arg("--out").arg(dir.join("out2")).arg("--pipeline").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("distance_bins_km"), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The force-balance grade (`models::road::grade_fusion`, two constants K and b fitted by regression on the
/// GNSS grade, pooled over the vehicle's missions) against the generator's true profile: on the cells where
/// the engine drives it is closer to the truth than the GNSS grade on the same cells, for every graded
/// sample mission. The joint fusion (likelihood over K, b and the noise parameters, then the smoother) is
/// printed for the record but does not decide the class: its estimates are not identified on these
/// missions (module docs, "Status").
#[test]
fn force_grade_beats_gnss_where_the_engine_drives() {
    use opcycle::classify::mission::{fuse_mission, mission_force};
    use opcycle::models::road::grade_fusion::{FusionRules, MissionCells, VehiclePriors, fit_scale, slope_kernel};
    use opcycle::oc::GridSignal;
    let (_, rep) = fleet();
    let lib = opcycle::samplegen::run::load_library(&crate::support::data()).unwrap();
    let (p, r) = (VehiclePriors::default(), FusionRules::default());
    let mut checked = 0;
    for spec in opcycle::samplegen::sample_fleet() {
        let truth = opcycle::samplegen::generate(&spec, &lib, &mut |_| {}).unwrap();
        let ocs: Vec<_> = (0..truth.missions.len())
            .map(|k| {
                let c = rep.classified.iter().find(|c| c.mission.id.log == spec.log_id && c.mission.id.index == k).unwrap();
                opcycle::mcapio::contract::read_mission(&c.input).unwrap()
            })
            .collect();
        let forces: Vec<_> = ocs.iter().map(|o| mission_force(o, &p, &r).unwrap()).collect();
        if ocs[0].grid.get(GridSignal::GradePct).is_none() {
            assert!(spec.gnss.altitude_missing, "{}", spec.log_id);
            continue;
        }
        let kernel = slope_kernel(300.0, ocs[0].grid.spacing_m);
        let cells: Vec<_> =
            ocs.iter().zip(&forces).map(|(o, f)| MissionCells { gnss_grade_pct: o.grid.get(GridSignal::GradePct).unwrap(), force: f }).collect();
        let scale = fit_scale(&cells, &kernel, &r).unwrap();
        let truck = lib.truck(spec.truck).unwrap();
        let k_true = truck.driveline_efficiency * truck.full_load.max_torque_nm();
        println!(
            "{}: K {:.0} +- {:.0} Nm (eta T_ref of the generator's truck {k_true:.0}), b {:.3} %, {} cells",
            spec.log_id, scale.k_nm, scale.k_se_nm, scale.offset_pct, scale.cells
        );
        for (k, mt) in truth.missions.iter().enumerate() {
            let (oc, f) = (&ocs[k], &forces[k]);
            let g = oc.grid.get(GridSignal::GradePct).unwrap();
            let tg: Vec<f64> = (0..oc.grid.len())
                .map(|i| {
                    let x = (i as f64 + 0.5) * oc.grid.spacing_m;
                    mt.grade_profile.iter().take_while(|q| q.0 <= x).last().map_or(mt.grade_profile[0].1, |q| q.1)
                })
                .collect();
            let z = |i: usize| scale.k_nm * f.u[i] - f.w[i] - scale.offset_pct;
            let both: Vec<usize> = (0..tg.len()).filter(|&i| f.u[i].is_finite() && g[i].is_finite()).collect();
            // Error variance about the mean error (the mean grade is not what the class uses).
            let err = |a: &dyn Fn(usize) -> f64| {
                let n = both.len() as f64;
                let m = both.iter().map(|&i| a(i) - tg[i]).sum::<f64>() / n;
                both.iter().map(|&i| (a(i) - tg[i] - m).powi(2)).sum::<f64>() / n
            };
            let (ef, eg) = (err(&z), err(&|i| g[i]));
            let fused = fuse_mission(oc, f, &ocs.iter().zip(&forces).collect::<Vec<_>>(), 300.0, &r);
            println!(
                "  m{k}: {} of {} cells driving; error variance vs truth: force {ef:.4} %^2, GNSS {eg:.4} %^2; true sigma_Y^2 {:.3}, joint fusion {}",
                both.len(),
                tg.len(),
                true_variance(&mt.grade_profile, mt.distance_m),
                match fused {
                    Ok(fg) => format!(
                        "{:.3} (K {:.0}, force share {:.3}, force noise {:.4} %^2, GNSS white {:.4} m^2, bias var {:.1} m^2 phi {:.5})",
                        fg.variance_pct2,
                        fg.k_nm,
                        fg.force_share,
                        fg.force_noise_var_pct2,
                        fg.gnss_white_var_m2,
                        fg.gnss_bias_var_m2,
                        fg.gnss_bias_phi
                    ),
                    Err(e) => e,
                }
            );
            assert!(both.len() >= 200, "{} m{k}: {} driving cells", spec.log_id, both.len());
            assert!(ef < eg, "{} m{k}: force error {ef} vs GNSS {eg}", spec.log_id);
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
}

/// The fused grade (raw fixes + force balance, `models::road::fused_grade`) decides the class of the sample
/// missions with the CAN signals: on all six graded missions the class equals the class of the generator's
/// true profile (today's GNSS class is wrong on two: ng-t01 m1 HILLY for a true P-FLAT, bf-t11 m0 P-FLAT for
/// a true FLAT). The truth is used here only to check.
#[test]
fn fused_class_equals_the_truth_on_the_sample_fleet() {
    let (_, rep) = fleet();
    let lib = opcycle::samplegen::run::load_library(&crate::support::data()).unwrap();
    let (mut checked, mut decided) = (0, 0);
    for spec in opcycle::samplegen::sample_fleet() {
        let truth = opcycle::samplegen::generate(&spec, &lib, &mut |_| {}).unwrap();
        for (k, mt) in truth.missions.iter().enumerate() {
            let c = rep.classified.iter().find(|c| c.mission.id.log == spec.log_id && c.mission.id.index == k).unwrap();
            let Some(t) = &c.mission.topography else {
                assert!(spec.gnss.altitude_missing);
                continue;
            };
            let v = true_variance(&mt.grade_profile, mt.distance_m);
            let want = GtaClass::from_variance(v).unwrap();
            let f = t.fusion.as_ref().unwrap_or_else(|| panic!("{} m{k}: no fusion", spec.log_id));
            println!(
                "{} m{k}: true {v:.3} {want}; class {}; fused {:.3} +- {:.3} {} (decides {}), force share {:.2} ({:?}); \
                 GNSS-only state space {:.3} +- {:.3} {}; GNSS grade {:.3} {}; K {:.0} +- {:.0} Nm",
                spec.log_id,
                t.class,
                f.variance_pct2,
                f.variance_se_pct2,
                f.class,
                f.decides_class,
                f.force_share,
                f.dominant,
                f.gnss_only_variance_pct2,
                f.gnss_only_variance_se_pct2,
                f.gnss_only_class,
                t.variance_corrected_pct2,
                f.gnss_grade_class,
                f.k_nm,
                f.k_se_nm
            );
            assert_eq!(t.class, want, "{} m{k}", spec.log_id);
            assert_eq!(f.class, want, "{} m{k}: fused class", spec.log_id);
            decided += usize::from(f.decides_class);
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
    assert!(decided >= 5, "{decided} of 6 decided by the fusion");
}

/// A log without the CAN signals of the force balance (here: the engine torque removed) is classified
/// exactly as without the fusion: the same label, the same JSON.
#[test]
fn without_the_can_signals_the_class_is_todays() {
    use opcycle::classify::mission::classify_mission;
    use opcycle::oc::Signal;
    let (_, rep) = fleet();
    let c = rep.classified.iter().find(|c| c.mission.id.log == "ng-t01-20240506" && c.mission.id.index == 1).unwrap();
    let oc = opcycle::mcapio::contract::read_mission(&c.input).unwrap();
    let mut bare = oc.clone();
    bare.time.signals.retain(|(s, _)| *s != Signal::EngineTorquePct);
    let cfg = ClassifyConfig::default();
    let today = classify_mission(&oc, &ClassifyConfig { grade_fusion: false, ..cfg.clone() });
    let without = classify_mission(&bare, &cfg);
    assert!(without.topography.as_ref().unwrap().fusion.is_none());
    assert_eq!(serde_json::to_string(&without).unwrap(), serde_json::to_string(&today).unwrap());
    assert!(!serde_json::to_string(&without).unwrap().contains("fusion"));
    // With the signals the same mission is fused (its class changes: HILLY -> P-FLAT, the truth).
    let with = classify_mission(&oc, &cfg);
    assert!(with.topography.as_ref().unwrap().fusion.is_some());
}

/// The fused class against the truth on freshly generated fleets (other seeds, other stretches of the same
/// VECTO cycles; written to a temporary folder, not committed), beside today's GNSS class.
#[test]
fn fused_class_on_fresh_fleets() {
    use opcycle::classify::mission::classify_mission;
    let lib = opcycle::samplegen::run::load_library(&crate::support::data()).unwrap();
    let dir = common::tmpdir("fusion-fresh");
    let n_seeds: u64 = std::env::var("FUSION_SEEDS").ok().and_then(|v| v.parse().ok()).unwrap_or(3);
    let mut truths = std::collections::BTreeMap::new();
    for seed in 1..=n_seeds {
        let off = (4 * seed - 1) as f64 * 1000.0;
        for mut spec in opcycle::samplegen::sample_fleet().into_iter().filter(|l| !l.gnss.altitude_missing) {
            spec.seed += 10_000 * seed;
            spec.log_id = format!("{}-s{seed}", spec.log_id);
            for m in &mut spec.missions {
                let o = if m.cycle == "LongHaul" { off } else { -off };
                m.from_m += o;
                m.to_m += o;
            }
            let dest = dir.join("logs").join(format!("{}.mcap", spec.log_id));
            std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
            let enc = opcycle::samplegen::run::sample_gnss_encoding(&spec.customer);
            let t = opcycle::samplegen::run::write_generated(&spec, &lib, &dest, enc).unwrap();
            truths.insert(spec.log_id.clone(), t);
        }
    }
    let files = discover(&[dir.join("logs")]).unwrap();
    let rep = ingest_all(&files, &IngestConfig::default(), &[], &dir.join("missions"));
    assert!(rep.failed.is_empty(), "{:?}", rep.failed);
    let (mut n, mut fused, mut ok_fused, mut ok_today, mut ok_gnss_ssm, mut ok_class, mut decided, mut within2) = (0, 0, 0, 0, 0, 0, 0, 0);
    for path in opcycle::classify::run::discover(&[dir.join("missions")]).unwrap() {
        let oc = opcycle::mcapio::contract::read_mission(&path).unwrap();
        let id = &oc.summary.id;
        let mt = &truths[&id.log].missions[id.index];
        let v = true_variance(&mt.grade_profile, mt.distance_m);
        let want = GtaClass::from_variance(v).unwrap();
        let cfg = ClassifyConfig::default();
        let today = classify_mission(&oc, &ClassifyConfig { grade_fusion: false, ..cfg.clone() }).topography.map(|t| t.class);
        let label = classify_mission(&oc, &cfg).topography.unwrap();
        let class = label.class;
        n += 1;
        ok_today += usize::from(today == Some(want));
        ok_class += usize::from(class == want);
        let Some(fl) = label.fusion else {
            println!("{} m{}: true {v:.3} {want}; today {today:?}; class {class}; no fusion", id.log, id.index);
            continue;
        };
        let f = &fl.estimate;
        let (fc, gc) = (fl.class, fl.gnss_only_class);
        let z = (f.fused.variance_pct2 - v) / f.fused.variance_se_pct2;
        println!(
            "{} m{}: {} {:.1} km; true {v:.3} {want}; today {today:?}; class {class}; fused {:.3} +- {:.3} {fc} (z {z:.2}); gnss-ssm {:.3} {gc}; K {:.0} +- {:.0}; share {:.2}",
            id.log,
            id.index,
            mt.cycle,
            mt.distance_m / 1000.0,
            f.fused.variance_pct2,
            f.fused.variance_se_pct2,
            f.gnss_only.variance_pct2,
            f.scale.k_nm,
            f.scale.k_se_nm,
            f.force_share
        );
        ok_fused += usize::from(fc == want);
        ok_gnss_ssm += usize::from(gc == want);
        fused += 1;
        decided += usize::from(fl.decides_class);
        within2 += usize::from(z.abs() <= 2.0);
    }
    println!(
        "{n} missions: class = truth {ok_class}, today's GNSS class {ok_today}; fused {fused}, decided by the fusion {decided}; of the fused: \
         fused class = truth {ok_fused}, GNSS-only state space {ok_gnss_ssm}, |fused - true| <= 2 SE {within2}"
    );
    assert_eq!(n, 6 * n_seeds as usize);
    // Measured on 3 seeds (18 missions): the class 18 of 18, the fused class 18, today's 17.
    assert!(ok_class >= ok_today, "class {ok_class} vs today's {ok_today} of {n}");
}
