//! The committed sample fleet and the benchmark log.
//!
//! Two customers, two trucks each; missions are 6-24 km segments of the VECTO cycles so the whole set
//! stays near 1.1 million CAN frames (see the report of `tests/samplegen.rs` for counts per log).

use super::can_schedule::CanProfile;
use super::library::TruckChoice;
use super::types::{AfterMission, GnssOptions, LogSpec, MissionSpec, MissionStop};

/// 2024-05-06 06:00:00 UTC, ns.
const DAY1_NS: u64 = 1_714_975_200_000_000_000;
const DAY_NS: u64 = 86_400_000_000_000;

fn stop(at_m: f64, duration_s: f64, payload_change_kg: f64) -> MissionStop {
    MissionStop { at_m, duration_s, payload_change_kg }
}

fn mission(cycle: &str, from_m: f64, to_m: f64, payload_kg: f64, stops: Vec<MissionStop>, warmup_idle_s: f64, after: AfterMission) -> MissionSpec {
    MissionSpec { cycle: cycle.into(), from_m, to_m, payload_kg, stops, warmup_idle_s, after }
}

#[allow(clippy::too_many_arguments)]
fn log(
    customer: &str,
    vehicle: &str,
    log_id: &str,
    start_unix_ns: u64,
    truck: TruckChoice,
    seed: u64,
    start: (f64, f64, f64),
    odo_km: f64,
    missions: Vec<MissionSpec>,
) -> LogSpec {
    LogSpec {
        customer: customer.into(),
        vehicle: vehicle.into(),
        log_id: log_id.into(),
        start_unix_ns,
        truck,
        seed,
        missions,
        gnss: GnssOptions::default(),
        can_profile: CanProfile::Sample,
        start_lat_deg: start.0,
        start_lon_deg: start.1,
        start_alt_m: start.2,
        odometer_start_m: odo_km * 1000.0,
        ambient_temp_c: 12.0,
        sea_level_pressure_kpa: 101.3,
    }
}

/// The committed sample set: `nordic-gravel` (construction and regional) and `baltic-freight` (long
/// haul and regional), two trucks each.
///
/// - `ng-t01-20240506`: 40 t tractor, construction: loads 26 t, drives 9 km, tips, stands 15 min with the
///   engine idling, then a second mission picking up 24 t (two missions separated by a long idle).
/// - `ng-r02-20240506`: 12 t rigid, urban deliveries with unloading stops, key-off for 45 min, then a
///   regional mission (two missions separated by a key-off).
/// - `bf-t11-20240507`: 40 t tractor, long haul with 19.3 t, a 30 min key-off break, long haul again.
/// - `bf-r12-20240507`: 12 t rigid, regional and urban deliveries separated by a 15 min idle; its GNSS
///   gives no altitude.
pub fn sample_fleet() -> Vec<LogSpec> {
    let gbg = (57.7089, 11.9746, 12.0);
    let mut v = vec![
        log(
            "nordic-gravel",
            "NG-T01",
            "ng-t01-20240506",
            DAY1_NS,
            TruckChoice::Tractor40t,
            101,
            (57.7530, 12.0350, 35.0),
            412_345.0,
            vec![
                mission(
                    "RegionalDelivery",
                    14_000.0,
                    23_000.0,
                    0.0,
                    vec![stop(300.0, 240.0, 26_000.0), stop(8_800.0, 180.0, -26_000.0)],
                    120.0,
                    AfterMission::Idle { idle_s: 900.0 },
                ),
                mission("RegionalDelivery", 23_000.0, 29_000.0, 0.0, vec![stop(5_500.0, 240.0, 24_000.0)], 0.0, AfterMission::End { idle_s: 60.0 }),
            ],
        ),
        log(
            "nordic-gravel",
            "NG-R02",
            "ng-r02-20240506",
            DAY1_NS + 1_800_000_000_000,
            TruckChoice::Rigid12t,
            102,
            gbg,
            187_020.0,
            vec![
                mission(
                    "UrbanDelivery",
                    20_000.0,
                    27_000.0,
                    5_000.0,
                    vec![stop(2_500.0, 180.0, -1_500.0), stop(5_200.0, 150.0, -1_500.0)],
                    90.0,
                    AfterMission::KeyOff { idle_s: 30.0, off_s: 2_700.0 },
                ),
                mission(
                    "RegionalDelivery",
                    70_000.0,
                    79_000.0,
                    2_000.0,
                    vec![stop(5_000.0, 200.0, -2_000.0)],
                    60.0,
                    AfterMission::End { idle_s: 30.0 },
                ),
            ],
        ),
        log(
            "baltic-freight",
            "BF-T11",
            "bf-t11-20240507",
            DAY1_NS + DAY_NS,
            TruckChoice::Tractor40t,
            201,
            (57.6890, 11.9000, 8.0),
            905_110.0,
            vec![
                mission("LongHaul", 0.0, 24_000.0, 19_300.0, vec![], 180.0, AfterMission::KeyOff { idle_s: 60.0, off_s: 1_800.0 }),
                mission("LongHaul", 60_000.0, 72_000.0, 19_300.0, vec![], 60.0, AfterMission::End { idle_s: 60.0 }),
            ],
        ),
        log(
            "baltic-freight",
            "BF-R12",
            "bf-r12-20240507",
            DAY1_NS + DAY_NS + 3_600_000_000_000,
            TruckChoice::Rigid12t,
            202,
            (57.7200, 11.9400, 20.0),
            233_400.0,
            vec![
                mission("RegionalDelivery", 0.0, 12_000.0, 4_500.0, vec![stop(7_000.0, 240.0, -2_000.0)], 60.0, AfterMission::Idle { idle_s: 900.0 }),
                mission("UrbanDelivery", 50_000.0, 56_000.0, 2_500.0, vec![stop(3_000.0, 200.0, -2_500.0)], 0.0, AfterMission::End { idle_s: 30.0 }),
            ],
        ),
    ];
    if let Some(l) = v.last_mut() {
        l.gnss.altitude_missing = true;
    }
    v
}

/// A long benchmark log of about `duration_s` key-on time: the 40 t tractor on LongHaul (repeated
/// if needed, 60 s idle between laps) with the [`CanProfile::Bench`] message set (>= 3 M frames/h).
pub fn bench_log(duration_s: f64) -> LogSpec {
    let lap_m = 100_000.0;
    let mut left_m = ((duration_s - 120.0).max(60.0)) * 21.5;
    let mut missions = Vec::new();
    while left_m > 0.0 {
        let len = left_m.min(lap_m).max(500.0);
        left_m -= len;
        let after = if left_m > 0.0 { AfterMission::Idle { idle_s: 60.0 } } else { AfterMission::End { idle_s: 30.0 } };
        missions.push(mission("LongHaul", 0.0, len, 19_300.0, vec![], if missions.is_empty() { 60.0 } else { 0.0 }, after));
    }
    let mut l = log("bench", "BENCH-01", "bench-long-haul", DAY1_NS, TruckChoice::Tractor40t, 999, (57.7089, 11.9746, 12.0), 500_000.0, missions);
    l.can_profile = CanProfile::Bench;
    l
}
