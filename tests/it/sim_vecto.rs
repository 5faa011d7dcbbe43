//! Simulation on the real VECTO data (`data/vecto/`, VECTO by the European Commission,
//! EUPL-1.1; cycles via TUMFTM/TruckBatteryDesign, vehicles via CLIMA-VECTO/vecto-sim).

use opcycle::formats::vecto::parse_vdri;
use opcycle::sim::driver::DriveOptions;
use opcycle::sim::{AccelLimits, DrivingCycle, TruckParams, VectoTruckTexts, parse_truck, simulate_cycle};

use crate::support::vecto::{grade_variance, text as read};

fn truck(name: &str) -> TruckParams {
    let f = |ext: &str| read(&format!("vehicles/{name}/{name}.{ext}"));
    let (a, b, c, d, e) = (f("vveh"), f("vgbx"), f("veng"), f("vmap"), f("vfld"));
    parse_truck(&VectoTruckTexts { vveh: &a, vgbx: &b, veng: &c, vmap: &d, vfld: &e }).unwrap()
}

#[test]
fn parses_all_cycles() {
    // Lengths and stop counts as the files have them (rows with a standstill time; first to last <s>).
    for (c, len_m, stops) in [("LongHaul", 100_185.0, 5), ("RegionalDelivery", 100_000.0, 12), ("UrbanDelivery", 99_999.0, 105)] {
        let p = parse_vdri(&read(&format!("cycles/{c}.vdri"))).unwrap();
        let len = p.last().unwrap().s_m - p[0].s_m;
        assert_eq!(len, len_m, "{c}: length");
        let n_stops = p.iter().filter(|x| x.stop_s > 0.0).count();
        assert_eq!(n_stops, stops, "{c}: stops");
        // Distance-weighted grade variance as in SOURCES.md and the notes (2.36 / 3.06 / 5.03 %^2).
        grade_variance(c);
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

/// Fuel of one truck on one segment of a cycle: (L/100 km, the summary, the highest engine speed).
fn fuel(name: &str, cycle: &str, from: f64, to: f64, payload: f64) -> (f64, f64, f64) {
    let acc = AccelLimits::parse(&read("vehicles/Truck.vacc")).unwrap();
    let t = truck(name);
    let pts = parse_vdri(&read(&format!("cycles/{cycle}.vdri"))).unwrap();
    let c = DrivingCycle::from_vecto(&pts, from, to, &[]).unwrap();
    let opts = DriveOptions { dt_s: 0.02, air_density_kgpm3: 1.2, payload_kg: payload, max_time_s: 20_000.0 };
    let mut max_rpm: f64 = 0.0;
    let sum = simulate_cycle(&t, &acc, &c, &opts, &mut |s| max_rpm = max_rpm.max(s.out.engine_speed_rpm)).unwrap();
    let l100 = sum.fuel_g / 836.0 / (sum.distance_m / 100_000.0);
    eprintln!("{name} on {cycle} {from}-{to}: {:.0} s, {:.2} km, {l100:.9} L/100 km, max {max_rpm:.0} rpm", sum.duration_s, sum.distance_m / 1000.0);
    assert!((sum.distance_m - (to - from)).abs() < 0.5, "{name}: {} m driven", sum.distance_m);
    assert!(max_rpm <= t.max_rpm, "{name}: {max_rpm} rpm");
    (l100, sum.distance_m, max_rpm)
}

/// Reference: VECTO's own declaration-mode result for this truck on LongHaul at the 19.3 t reference load,
/// 37.02 l/100 km (CLIMA-VECTO/vecto-sim, VectoCoreTest/TestData/Integration/DeclarationMode/40t Truck/
/// 40t_Long_Haul_Truck.vsum; docs/sim.md). This simple model (no WHTC factor, no crosswind correction, first
/// 30 km only) must be within 10 % of it: [33.3, 40.7].
#[test]
fn fuel_of_the_40t_truck_is_within_10_percent_of_vecto() {
    let (l100, _, _) = fuel("40t_Long_Haul_Truck", "LongHaul", 0.0, 30_000.0, 19_300.0);
    assert!((l100 - 37.02).abs() < 0.1 * 37.02, "{l100} L/100km vs VECTO's 37.02");
}

/// REGRESSION test, not a check of correctness: the fuel of both trucks as this model computed it when the
/// values were written (no published reference exists for the 12 t segment; the 40 t one is checked against
/// VECTO above). The simulation draws no random numbers, so it is the same to the last bits on one machine;
/// 1e-9 relative absorbs another CPU's libm. A change of the model must update these figures on purpose
/// (and regenerate sample_logs, which this model drives).
#[test]
fn regression_fuel_of_both_trucks() {
    for (name, cycle, from, to, payload, when_written) in [
        ("40t_Long_Haul_Truck", "LongHaul", 0.0, 30_000.0, 19_300.0, REGRESSION_40T),
        ("12t_Delivery_Truck", "UrbanDelivery", 10_000.0, 25_000.0, 2_000.0, REGRESSION_12T),
    ] {
        let (l100, _, _) = fuel(name, cycle, from, to, payload);
        assert!((l100 - when_written).abs() < 1e-9 * when_written, "{name}: {l100} L/100km, {when_written} when written");
    }
}

/// L/100 km of the two segments of [`regression_fuel_of_both_trucks`] when written.
const REGRESSION_40T: f64 = 35.923607196182076;
const REGRESSION_12T: f64 = 32.03779511671145;
