//! Simulation on the real VECTO data (`data/vecto/`, VECTO by the European Commission,
//! EUPL-1.1; cycles via TUMFTM/TruckBatteryDesign, vehicles via CLIMA-VECTO/vecto-sim).

use opcycle::formats::vecto::parse_vdri;
use opcycle::sim::driver::DriveOptions;
use opcycle::sim::{AccelLimits, DrivingCycle, TruckParams, VectoTruckTexts, parse_truck, simulate_cycle};

fn read(rel: &str) -> String {
    let p = crate::support::data().join("vecto").join(rel);
    // Truck.vacc has a Latin-1 byte in its header: read lossily.
    let b = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e} (set OPCYCLE_DATA)", p.display()));
    String::from_utf8_lossy(&b).into_owned()
}

fn truck(name: &str) -> TruckParams {
    let f = |ext: &str| read(&format!("vehicles/{name}/{name}.{ext}"));
    let (a, b, c, d, e) = (f("vveh"), f("vgbx"), f("veng"), f("vmap"), f("vfld"));
    parse_truck(&VectoTruckTexts { vveh: &a, vgbx: &b, veng: &c, vmap: &d, vfld: &e }).unwrap()
}

#[test]
fn parses_all_cycles() {
    for (c, km, stops) in [("LongHaul", 100.19, 5), ("RegionalDelivery", 100.0, 12), ("UrbanDelivery", 100.0, 105)] {
        let p = parse_vdri(&read(&format!("cycles/{c}.vdri"))).unwrap();
        let len = p.last().unwrap().s_m - p[0].s_m;
        assert!((len / 1000.0 - km).abs() < 0.02, "{c}: {len}");
        let n_stops = p.iter().filter(|x| x.stop_s > 0.0).count();
        assert!(n_stops.abs_diff(stops) <= 1, "{c}: {n_stops} stops");
        // Distance-weighted grade variance as in SOURCES.md (2.36 / 3.06 / 5.03 %^2).
        let (mut sw, mut m1, mut m2) = (0.0, 0.0, 0.0);
        for w in p.windows(2) {
            let ds = w[1].s_m - w[0].s_m;
            sw += ds;
            m1 += ds * w[0].grade_pct;
            m2 += ds * w[0].grade_pct * w[0].grade_pct;
        }
        let var = m2 / sw - (m1 / sw).powi(2);
        let want = match c {
            "LongHaul" => 2.36,
            "RegionalDelivery" => 3.06,
            _ => 5.03,
        };
        assert!((var - want).abs() < 0.02, "{c}: variance {var}");
    }
}

#[test]
fn trucks_from_vecto_files() {
    let t = truck("40t_Long_Haul_Truck");
    assert_eq!(t.gear_ratios.len(), 12);
    assert_eq!(t.axle_ratio, 2.59);
    assert!((t.cda_m2 - 0.663 * 9.5).abs() < 1e-9);
    assert!((t.wheel_radius_m - 0.4882675).abs() < 1e-9);
    assert_eq!(t.idle_rpm, 560.0);
    assert_eq!(t.full_load.max_torque_nm(), 2300.0);
    assert!((t.crr - (0.00555 + 0.00628) / 2.0).abs() < 1e-12);
    assert_eq!(t.mass_kg, 7100.0 + 7500.0);
    let r = truck("12t_Delivery_Truck");
    assert_eq!(r.gear_ratios, vec![6.75, 3.6, 2.13, 1.39, 1.0, 0.78]);
    assert_eq!(r.max_rpm, 2700.0);
    assert_eq!(r.max_mass_kg, 11_900.0);
}

#[test]
fn fuel_consumption_is_plausible_on_real_cycles() {
    let acc = AccelLimits::parse(&read("vehicles/Truck.vacc")).unwrap();
    for (name, cycle, from, to, payload, lo, hi) in [
        // Reference: VECTO's own declaration-mode result for this truck on LongHaul at the 19.3 t reference
        // load, 37.02 l/100 km (CLIMA-VECTO/vecto-sim, VectoCoreTest/TestData/Integration/DeclarationMode/
        // 40t Truck/40t_Long_Haul_Truck.vsum; docs/sim.md). This simple model (no WHTC factor, no
        // crosswind correction, first 30 km only) must be within 10 % of it: [33.3, 40.7].
        ("40t_Long_Haul_Truck", "LongHaul", 0.0, 30_000.0, 19_300.0, 33.3, 40.7),
        // No published reference for this segment: a regression value (32.0 l/100 km when written), +-3 %.
        // The sample logs are made with this model, so a change here also changes them.
        ("12t_Delivery_Truck", "UrbanDelivery", 10_000.0, 25_000.0, 2_000.0, 31.0, 33.0),
    ] {
        let t = truck(name);
        let pts = parse_vdri(&read(&format!("cycles/{cycle}.vdri"))).unwrap();
        let c = DrivingCycle::from_vecto(&pts, from, to, &[]).unwrap();
        let opts = DriveOptions { dt_s: 0.02, air_density_kgpm3: 1.2, payload_kg: payload, max_time_s: 20_000.0 };
        let mut max_rpm: f64 = 0.0;
        let sum = simulate_cycle(&t, &acc, &c, &opts, &mut |s| max_rpm = max_rpm.max(s.out.engine_speed_rpm)).unwrap();
        let l100 = sum.fuel_g / 836.0 / (sum.distance_m / 100_000.0);
        eprintln!(
            "{name} on {cycle} {from}-{to}: {:.0} s, {:.2} km, {l100:.1} L/100 km, max {max_rpm:.0} rpm",
            sum.duration_s,
            sum.distance_m / 1000.0
        );
        assert!(l100 > lo && l100 < hi, "{name}: {l100} L/100km");
        assert!((sum.distance_m - (to - from)).abs() < 0.5);
        assert!(max_rpm <= t.max_rpm);
    }
}
