//! `opcycle sim` on real data: the shipped vehicle TOMLs (built from VECTO and FASTSim files), the
//! VECTO LongHaul and RegionalDelivery cycles (`data/vecto/`), and the runner end to end.

use crate::support::logs as common;

use opcycle::formats::vecto::{VectoPoint, parse_vdri};
use opcycle::import_vecto::{SpeedLimitRule, VectoImport, vecto_mission};
use opcycle::oc::{MissionId, MissionOc};
use opcycle::sim::config::SimConfig;
use opcycle::sim::docsim::{SimOptions, Truck, simulate};
use opcycle::sim::route::SimRoute;
use opcycle::sim::run::{SimArgs, load_vehicle, run};
use std::path::{Path, PathBuf};

fn vehicle(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/vehicles")).join(format!("{name}.toml"))
}

fn cycle_oc(name: &str) -> MissionOc {
    let p = crate::support::data().join(format!("vecto/cycles/{name}.vdri"));
    let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e} (set OPCYCLE_DATA)", p.display()))).into_owned();
    let pts = parse_vdri(&text).unwrap();
    oc_of(&pts, name)
}

fn oc_of(pts: &[VectoPoint], name: &str) -> MissionOc {
    let imp = VectoImport {
        id: MissionId { customer: "vecto".into(), vehicle: "cycle".into(), log: name.into(), index: 0 },
        start_ns: 1_704_067_200_000_000_000,
        spacing_m: 10.0,
        start_alt_m: 0.0,
        mission_stop_min_s: 180.0,
        // The VECTO comparison drives VECTO's own target speeds.
        speed_limits: SpeedLimitRule::Target,
    };
    vecto_mission(pts, &imp).unwrap()
}

fn drive(t: &Truck, oc: &MissionOc, payload: f64, dt: f64) -> opcycle::sim::docsim::SimSummary {
    let r = SimRoute::from_mission(oc, t.spec.mass.empty_kg()).unwrap();
    simulate(t, &r, &SimOptions { dt_s: dt, payload_kg: Some(payload), profile_step_m: 2.0 }).unwrap().summary
}

#[test]
fn every_shipped_vehicle_loads() {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/vehicles"));
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let t = load_vehicle(&p).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(p.file_stem().unwrap().to_string_lossy(), t.spec.name);
            n += 1;
        }
    }
    assert_eq!(n, 6);
    let t = load_vehicle(&vehicle("vecto_40t_long_haul")).unwrap();
    assert_eq!(t.spec.gearbox.gears.len(), 12);
    assert_eq!(t.spec.mass.empty_kg(), 14_600.0);
    assert!((t.spec.cd_a_m2 - 0.663 * 9.5).abs() < 1e-9);
    // VECTO's generic loss maps are linear: the fit reproduces them (5.06 Nm + 5.06 Nm/krpm + 2 %).
    let g = &t.spec.gearbox.gears[0];
    assert!((g.loss_const_nm - 5.06).abs() < 1e-6 && (g.loss_per_krpm_nm - 5.06).abs() < 1e-6 && (g.loss_frac - 0.02).abs() < 1e-9, "{g:?}");
}

#[test]
fn bad_vehicle_files_name_the_file_and_the_point() {
    let dir = common::tmpdir("sim-badveh");
    let good = std::fs::read_to_string(vehicle("vecto_40t_long_haul")).unwrap();
    let case = |name: &str, text: String| -> String {
        let p = dir.join(format!("{name}.toml"));
        std::fs::write(&p, text).unwrap();
        let e = load_vehicle(&p).map(|_| ()).expect_err("must fail").to_string();
        assert!(e.contains(&p.display().to_string()), "{e}");
        e
    };
    let no_map: String = good.lines().filter(|l| !l.starts_with("fuel_map")).collect::<Vec<_>>().join("\n");
    let e = case("nomap", no_map);
    assert!(e.contains("engine.fuel_map") && e.contains("missing"), "{e}");
    let e = case("negmass", good.replace("body_kg = 7500.0", "body_kg = -7500.0"));
    assert!(e.contains("mass.body_kg"), "{e}");
    // Full load above the map: 2,300 Nm -> 2,600 Nm at 1,200 rpm (the map's 1,200 rpm line ends at 2,300).
    let e = case("fullload", good.replace("[1200.0, 2300.0, -179.0]", "[1200.0, 2600.0, -179.0]"));
    assert!(e.contains("engine.full_load[4]") && e.contains("2600"), "{e}");
    let e = case("unknown", good.replace("aux_power_w = 6000.0", "aux_power_w = 6000.0\nturbo = true"));
    assert!(e.contains("turbo"), "{e}");
}

/// The VECTO comparison: printed for the report (`--nocapture`); asserted only for plausibility
/// and for the load ordering, since VECTO's own figures for this vehicle were not found.
#[test]
fn vecto_40t_on_long_haul_and_regional_delivery() {
    let t = load_vehicle(&vehicle("vecto_40t_long_haul")).unwrap();
    let full = t.spec.mass.max_payload_kg();
    for (cyc, reference) in [("LongHaul", 19_300.0), ("RegionalDelivery", 12_900.0)] {
        let oc = cycle_oc(cyc);
        let mut last = 0.0;
        for (label, p) in [("empty", 0.0), ("reference", reference), ("full", full)] {
            let s = drive(&t, &oc, p, 0.5);
            println!(
                "VECTO 40t {cyc} {label} ({p:.0} kg): {:.2} l/100km, {:.1} kg CO2, {:.2} km in {:.0} s ({:.1} km/h), power-limited {:.1} % of distance, energy MJ: engine+ {:.0}, air {:.0}, roll {:.0}, grade {:.0}, driveline {:.0}, brakes {:.0}, aux {:.0}",
                s.l_per_100km,
                s.kg_co2,
                s.distance_m / 1000.0,
                s.trip_time_s,
                s.mean_speed_kmh,
                100.0 * s.share_power_limited,
                s.energy.engine_positive_j / 1e6,
                s.energy.air_j / 1e6,
                s.energy.roll_j / 1e6,
                s.energy.grade_j / 1e6,
                s.energy.driveline_loss_j / 1e6,
                (s.energy.service_brake_j + s.energy.retarder_j) / 1e6,
                s.energy.aux_j / 1e6
            );
            assert!(s.l_per_100km > 15.0 && s.l_per_100km < 50.0, "{cyc} {label}: {}", s.l_per_100km);
            assert!(s.l_per_100km > last, "{cyc}: fuel must rise with load");
            last = s.l_per_100km;
            assert!(s.energy.residual_j().abs() < 1e-6 * s.energy.engine_positive_j);
        }
    }
}

#[test]
fn step_size_has_converged_on_long_haul() {
    let t = load_vehicle(&vehicle("vecto_40t_long_haul")).unwrap();
    let oc = cycle_oc("LongHaul");
    let a = drive(&t, &oc, 19_300.0, 0.5);
    let b = drive(&t, &oc, 19_300.0, 0.125);
    let rel = (a.fuel_g - b.fuel_g) / b.fuel_g;
    println!("LongHaul reference load: dt 0.5 s {:.4} l/100km, dt 0.125 s {:.4} l/100km ({:+.3} %)", a.l_per_100km, b.l_per_100km, 100.0 * rel);
    assert!(rel.abs() < 0.005, "{rel}");
}

#[test]
fn engine_pair_and_fleet_run_end_to_end() {
    let dir = common::tmpdir("sim-e2e");
    let docs = dir.join("docs");
    std::fs::create_dir_all(&docs).unwrap();
    // Two real cycles and one the truck cannot climb: a stop on a 35 % ramp (the 40 t truck launches
    // at idle with 1,180 Nm, 93 kN at the wheel, against 130 kN of grade force).
    for c in ["LongHaul", "RegionalDelivery"] {
        opcycle::mcapio::contract::write_mission(&docs.join(format!("{c}.m0.oc.mcap")), &cycle_oc(c)).unwrap();
    }
    let steep = [
        VectoPoint { s_m: 0.0, v_kmh: 30.0, grade_pct: 0.0, stop_s: 0.0 },
        VectoPoint { s_m: 1000.0, v_kmh: 30.0, grade_pct: 35.0, stop_s: 0.0 },
        VectoPoint { s_m: 1100.0, v_kmh: 0.0, grade_pct: 35.0, stop_s: 20.0 },
        VectoPoint { s_m: 1101.0, v_kmh: 30.0, grade_pct: 35.0, stop_s: 0.0 },
        VectoPoint { s_m: 1300.0, v_kmh: 30.0, grade_pct: 0.0, stop_s: 0.0 },
        VectoPoint { s_m: 2000.0, v_kmh: 30.0, grade_pct: 0.0, stop_s: 0.0 },
    ];
    opcycle::mcapio::contract::write_mission(&docs.join("steep.m0.oc.mcap"), &oc_of(&steep, "steep")).unwrap();
    let run_with = |threads: usize, out: &Path| {
        let args = SimArgs {
            inputs: vec![docs.clone()],
            vehicle: vec![vehicle("pair_large_engine_3550nm"), vehicle("pair_small_engine_2600nm")],
            out: out.to_path_buf(),
            payload_kg: Some(25_000.0),
            pipeline: None,
        };
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| run(&args, &SimConfig::default()).unwrap())
    };
    let out1 = dir.join("out1");
    let out2 = dir.join("out2");
    let o1 = run_with(1, &out1);
    run_with(2, &out2);
    assert!(matches!(o1, opcycle::io::report::Outcome::Partial), "the steep dOC must fail");
    let rep: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out1.join("sim-report.json")).unwrap()).unwrap();
    let runs = rep["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    let failed: Vec<&serde_json::Value> = runs.iter().filter(|r| !r["error"].is_null()).collect();
    assert_eq!(failed.len(), 2, "{failed:?}");
    for f in &failed {
        let e = f["error"].as_str().unwrap();
        assert!(e.contains("steep") && e.contains("cannot climb"), "{e}");
    }
    let fuel = |veh: &str, doc: &str| {
        runs.iter().find(|r| r["vehicle"] == veh && r["doc"].as_str().unwrap().contains(doc)).unwrap()["l_per_100km"].as_f64().unwrap()
    };
    for doc in ["LongHaul", "RegionalDelivery"] {
        let (big, small) = (fuel("pair_large_engine_3550nm", doc), fuel("pair_small_engine_2600nm", doc));
        println!("{doc} at 25 t: large engine {big:.2} l/100km, small engine {small:.2} l/100km");
        assert!(big.is_finite() && small.is_finite());
        for k in ["kg_co2", "trip_time_s", "distance_km"] {
            assert!(runs.iter().all(|r| r["error"].is_null() == r[k].is_f64()), "{k}");
        }
    }
    // Shared bins: both vehicles' histograms cover the same edges and count their 2 good runs.
    let d = rep["distributions"].as_array().unwrap();
    assert_eq!(d.len(), 2);
    for x in d {
        assert_eq!(x["n"], 2);
        assert_eq!(x["histogram"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).sum::<u64>(), 2);
    }
    // Same bytes whatever the thread count.
    for f in ["sim-report.json", "fuel-summary.csv", "fuel-histogram.csv", "pair_small_engine_2600nm/LongHaul.m0.sim.mcap"] {
        let a = std::fs::read(out1.join(f)).unwrap();
        let b = std::fs::read(out2.join(f)).unwrap_or_default();
        let a_txt = String::from_utf8_lossy(&a).replace(out1.to_str().unwrap(), "OUT");
        let b_txt = String::from_utf8_lossy(&b).replace(out2.to_str().unwrap(), "OUT");
        assert!(a_txt == b_txt, "{f} differs between 1 and 2 threads");
    }
    assert!(
        std::fs::metadata(out1.join("fuel-summary.parquet")).unwrap().len() > 0
            && std::fs::read(out1.join("fuel-distribution.mcap")).unwrap() == std::fs::read(out2.join("fuel-distribution.mcap")).unwrap()
    );
}

/// VECTO's own result for this truck at a steady 80 km/h on a level road with 19,300 kg payload and
/// no auxiliaries: `VectoCoreTest/TestData/Integration/DriverStrategy/Vecto2.2/40t Truck/40t_Long_Haul_Truck.vsum`
/// (CLIMA-VECTO/vecto-sim, commit 9d6f8b7f5075e0d4668fe678e0dd2ee138c89248), row `Cycle_Drive_80_level.vdri`:
/// 44 s, 0.9778 km, Eair 0.501806 kWh, Eroll 0.533239 kWh, Etransm 0.112720 kWh, PwheelPos 84.6855 kW,
/// Ppos 93.908 kW, FC-Map 17,869.25 g/h. VECTO's air density is 1.188 kg/m^3 (41.06 kW of air drag
/// = rho C_d A v^3 / 2 with C_d A = 6.2985 m^2 gives rho = 1.188).
#[test]
fn steady_80_kmh_level_against_vecto() {
    let mut spec = load_vehicle(&vehicle("vecto_40t_long_haul")).unwrap().spec;
    spec.aux_power_w = 0.0;
    let t = Truck::new(&spec).unwrap();
    let v = 80.0 / 3.6;
    let env = opcycle::sim::docsim::StepEnv { grade_pct: 0.0, rho: 1.188, head_wind_mps: 0.0, roll_factor: 1.0, pto_w: 0.0 };
    let o = opcycle::sim::docsim::step_physics(&t, 14_600.0 + 19_300.0, v, 0.0, false, 12, 10.0, &env);
    let kw = |x: f64| x / 1000.0;
    let (air, roll) = (kw(o.f_air * v), kw(o.f_roll * v));
    let (air_v, roll_v, tr_v) = (0.501806 * 3600.0 / 44.0, 0.533239 * 3600.0 / 44.0, 0.112720 * 3600.0 / 44.0);
    println!(
        "steady 80 km/h, 33.9 t, no aux: ours air {air:.2} kW (VECTO {air_v:.2}), roll {roll:.2} kW (VECTO {roll_v:.2}), driveline {:.2} kW (VECTO {tr_v:.2}), engine {:.2} kW (VECTO 93.91), gear {} at {:.0} rpm, fuel {:.0} g/h (VECTO 17869)",
        kw(o.p_loss),
        kw(o.p_engine),
        o.gear,
        o.rpm,
        o.fuel_gph
    );
    // Air: same C_d A and density, so equal to rounding of VECTO's kWh to 6 decimals.
    assert!((air - air_v).abs() < 0.01 * air_v);
    // Roll: VECTO scales each axle's RRC with its load (ISO 28580 reference load FzISO); ours is
    // constant per axle: within 2 %.
    assert!((roll - roll_v).abs() < 0.02 * roll_v);
    // Driveline: gearbox, axle and retarder drag from VECTO's own (linear) loss maps.
    assert!((kw(o.p_loss) - tr_v).abs() < 0.03 * tr_v);
    assert!((kw(o.p_engine) - 93.908).abs() < 0.01 * 93.908);
    assert!((o.fuel_gph - 17_869.25).abs() < 0.02 * 17_869.25, "{}", o.fuel_gph);
}
