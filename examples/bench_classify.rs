//! Bench: classifying 1,000 missions. Generates 1,000 synthetic mission OC files (AR(1) grade of every GTA
//! class on a 10 m grid, 3-80 km, speed limit, road type and weight on the grid, three signals at 1 s) into a
//! temporary folder, then times, in the same run:
//! - baseline: reading the 1,000 files (`mcapio::contract::read_mission`, in parallel);
//! - the pure classification of the in-memory missions (`bev::classify_mission`, in parallel);
//! - the whole stage (`stages::classify::classify_files`: read, classify, matrices, tables, MCAP outputs).
//!
//! Run: `cargo run --release --example bench_classify [N]`

use std::time::Instant;

use opcycle::classify::{ClassifyConfig, classify_mission};
use opcycle::mcapio::contract::{read_mission, write_mission};
use opcycle::models::road::topography::{simulate_topography, topography_from_hill};
use opcycle::oc::{DistanceGrid, GridSignal, MissionId, MissionOc, MissionSummary, Signal, TimeSeries};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

fn synthetic(i: usize, rng: &mut StdRng) -> MissionOc {
    let var = [0.8, 3.0, 9.0, 20.0][i % 4] * rng.random_range(0.7..1.3);
    let km: f64 = rng.random_range(3.0..80.0);
    let n = (km * 100.0) as usize;
    let grade = simulate_topography(&topography_from_hill(rng.random_range(300.0..1500.0), var, 0.0, 10.0), n, rng);
    let speed_kmh = rng.random_range(30.0..85.0);
    let v = speed_kmh / 3.6;
    let start_ns = 1_714_975_200_000_000_000 + i as u64 * 3_600_000_000_000;
    let t_ns: Vec<u64> = (0..n).map(|k| start_ns + (k as f64 * 10.0 / v * 1e9) as u64).collect();
    let duration_s = n as f64 * 10.0 / v;
    let limit = vec![if speed_kmh < 50.0 { 50.0 / 3.6 } else { 80.0 / 3.6 }; n];
    let road = vec![if speed_kmh < 50.0 { 0.0 } else { 2.0 }; n];
    let mass = vec![rng.random_range(12_000.0..60_000.0); n];
    let nt = duration_s as usize;
    let time = TimeSeries {
        step_s: 1.0,
        t_ns: (0..nt).map(|k| start_ns + k as u64 * 1_000_000_000).collect(),
        dist_m: (0..nt).map(|k| k as f64 * v).collect(),
        signals: vec![(Signal::WheelSpeedMps, vec![v; nt]), (Signal::EngineSpeedRpm, vec![1200.0; nt]), (Signal::FuelRateLph, vec![30.0; nt])],
    };
    MissionOc {
        summary: MissionSummary {
            id: MissionId { customer: format!("customer-{}", i % 5), vehicle: format!("truck-{}", i % 37), log: format!("log-{i:04}"), index: 0 },
            start_ns,
            end_ns: start_ns + (duration_s * 1e9) as u64,
            distance_m: km * 1000.0,
            distance_wheel_m: km * 1000.0,
            distance_odometer_m: f64::NAN,
            distance_gnss_m: f64::NAN,
            distance_source: "wheel".into(),
            moving_s: duration_s,
            road_stops: rng.random_range(0..20),
            mission_stops: rng.random_range(0..3),
            grade_noise_var_pct2: 0.4,
            end_reason: "end_of_log".into(),
            warnings: vec![],
            vin: None,
        },
        grid: DistanceGrid {
            spacing_m: 10.0,
            t_ns,
            signals: vec![
                (GridSignal::GradePct, grade),
                (GridSignal::SpeedLimitMps, limit),
                (GridSignal::RoadTypeCode, road),
                (GridSignal::MassKg, mass),
            ],
        },
        time,
        events: vec![],
        track: vec![],
    }
}

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1000);
    let dir = std::env::temp_dir().join(format!("opcycle-bench-classify-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let t0 = Instant::now();
    let mut rng = StdRng::seed_from_u64(42);
    let missions: Vec<MissionOc> = (0..n).map(|i| synthetic(i, &mut rng)).collect();
    let files: Vec<_> = missions
        .par_iter()
        .map(|m| {
            let p = dir.join("in").join(&m.summary.id.customer).join(&m.summary.id.vehicle).join(format!("{}.oc.mcap", m.summary.id.stem()));
            write_mission(&p, m).expect("write");
            p
        })
        .collect();
    let bytes: u64 = files.iter().map(|p| std::fs::metadata(p).map_or(0, |m| m.len())).sum();
    let cells: usize = missions.iter().map(|m| m.grid.len()).sum();
    println!(
        "generated {n} mission files ({:.0} MB, {cells} grid cells, {:.0} km) in {:.1} s",
        bytes as f64 / 1e6,
        cells as f64 / 100.0,
        t0.elapsed().as_secs_f64()
    );
    let cfg = ClassifyConfig::default();

    let t = Instant::now();
    let read: Vec<MissionOc> = files.par_iter().map(|p| read_mission(p).expect("read")).collect();
    let read_s = t.elapsed().as_secs_f64();
    assert_eq!(read.len(), n);

    let t = Instant::now();
    let classes: Vec<_> = missions.par_iter().map(|m| classify_mission(m, &cfg)).collect();
    let pure_s = t.elapsed().as_secs_f64();
    let with_class = classes.iter().filter(|c| c.class().is_some()).count();

    let t = Instant::now();
    let rep = opcycle::classify::run::classify_files(&files, &cfg, &dir.join("out")).expect("classify");
    let stage_s = t.elapsed().as_secs_f64();
    assert_eq!(rep.classified.len(), n);

    println!("threads: {}", rayon::current_num_threads());
    println!("baseline read_mission:         {:>9.0} missions/s ({read_s:.2} s)", n as f64 / read_s);
    println!("pure classify_mission:         {:>9.0} missions/s ({pure_s:.3} s; {with_class} with a class)", n as f64 / pure_s);
    println!("stage classify_files (full):   {:>9.0} missions/s ({stage_s:.2} s; {} customers)", n as f64 / stage_s, rep.customers.len());
    println!("ratios to the read baseline: pure classify {:.3}, full stage {:.2}", pure_s / read_s, stage_s / read_s);
    let _ = std::fs::remove_dir_all(&dir);
}
