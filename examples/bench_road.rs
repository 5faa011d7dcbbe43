//! Bench: fit every road model for a synthetic 100 km mission on a 10 m grid, and time statsmodels AutoReg on the
//! same grade series in the same run. `OPCYCLE_PYTHON` (default python3) must have statsmodels.
//!
//! Also times the `estimate road` stage's fit of the whole document (road + mission models, model overview).
//!
//! Run: `OPCYCLE_PYTHON=/work/venv-main/bin/python cargo run --release --example bench_road`

#[path = "../tests/it/support/mod.rs"]
mod support;
use support::road as common;

use std::time::Instant;

use opcycle::estimate::road::inputs::{MissionPart, RoadInputs};
use opcycle::estimate::road::{EstimateRoadConfig, fit_document};
use opcycle::models::road::topography::fit_topography;
use opcycle::models::road::{RoadFitConfig, RoadGrid, fit_road_soc};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut rng = StdRng::seed_from_u64(1);
    let s = common::synthetic_mission(100_000.0, 10.0, &mut rng);
    let grid = RoadGrid {
        spacing_m: s.spacing_m,
        n_cells: s.grade_pct.len(),
        speed_limit_mps: Some(&s.speed_limit_mps),
        grade_pct: Some(&s.grade_pct),
        curvature_1pm: Some(&s.curvature_1pm),
        ..Default::default()
    };
    let cfg = RoadFitConfig::default();
    let reps = 50;
    let mut full = Vec::new();
    let mut topo = Vec::new();
    let mut stage = Vec::new();
    let inp = RoadInputs {
        name: "bench".into(),
        spacing_m: s.spacing_m,
        t_ns: (0..grid.n_cells as u64).collect(),
        speed_limit_mps: Some(s.speed_limit_mps.clone()),
        grade_pct: Some(s.grade_pct.clone()),
        curvature_1pm: Some(s.curvature_1pm.clone()),
        events: s.events.clone(),
        standstills: s.standstills.clone(),
        parts: vec![MissionPart { length_m: grid.length_m(), standstills: s.standstills.clone(), mass: Vec::new() }],
        ..Default::default()
    };
    let stage_cfg = EstimateRoadConfig::default();
    for _ in 0..reps {
        let t0 = Instant::now();
        let doc = fit_document(&inp, false, &stage_cfg).expect("stage fit");
        stage.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(&doc);
        let t0 = Instant::now();
        let soc = fit_road_soc(&grid, &s.events, &s.standstills, &cfg).expect("fit");
        full.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(&soc);
        let t0 = Instant::now();
        let t = fit_topography(&s.grade_pct, 10.0, 50).expect("topography");
        topo.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(&t);
    }
    let (full, topo, stage) = (median(full), median(topo), median(stage));
    println!("grid: {} cells ({} km at {} m), {} map events", grid.n_cells, grid.length_m() / 1000.0, grid.spacing_m, s.events.len());
    println!("fit_road_soc (all road models, global + per road type): {:.3} ms (median of {reps})", full * 1e3);
    println!("estimate-road stage fit (road + mission sOC document):  {:.3} ms", stage * 1e3);
    println!("fit_topography alone (pooled OLS AR(1)):                {:.3} ms", topo * 1e3);
    let dir = support::tmpdir("bench_road");
    let f = dir.join("grade.json");
    std::fs::write(&f, serde_json::to_vec(&s.grade_pct).expect("json")).expect("write");
    let out = support::python::run("time_autoreg.py", &[f.to_str().expect("path"), &reps.to_string()]);
    let py: f64 = out.trim().parse().expect("python timing");
    println!("statsmodels AutoReg(lags=1, trend='c').fit() same series: {:.3} ms (median of {reps})", py * 1e3);
    println!(
        "ratio AutoReg / fit_topography: {:.1}x; AutoReg / full road fit: {:.2}x; AutoReg / stage fit: {:.2}x",
        py / topo,
        py / full,
        py / stage
    );
    std::fs::remove_dir_all(&dir).ok();
}
