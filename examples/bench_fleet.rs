//! Benchmark of the fleet run (`opcycle run`), run with `cargo run --release --example bench_fleet`
//! after `cargo build --release` (it drives the release binary beside it):
//! 1. `pipelines/demo.toml` end to end into a fresh folder (cold), then again (nothing changed);
//! 2. a generated fleet of `--missions` (default 1000) mission OC files (synthesised from the
//!    demo's completed reference sOCs, over 4 customers and a spread of distances) through
//!    classify, estimate, synth (`--docs`, default 200 per reference mission) and sim with the two
//!    trucks of the case study, with 1 and with 2 threads: wall time per stage (the run's own
//!    stage lines) and the 2-thread speed-up.
//!
//! Baselines are measured in the same run: the cold demo against its re-run, 1 thread against 2.
//! Writes under `target/bench-fleet/` (several GB for 1000 missions x 200 dOCs).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use opcycle::estimate::road::doc::RoadSocDocument;

fn arg(name: &str, default: usize) -> usize {
    let a: Vec<String> = std::env::args().collect();
    a.iter().position(|x| x == name).and_then(|i| a.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn bin() -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    exe.parent().and_then(Path::parent).map(|d| d.join("opcycle")).expect("target/release/opcycle")
}

fn run(args: &[&str], threads: Option<usize>) -> (f64, String) {
    let mut c = Command::new(bin());
    c.args(args);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t.to_string());
    }
    let t0 = Instant::now();
    let o = c.output().expect("run opcycle (cargo build --release first)");
    let dt = t0.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "opcycle {args:?} failed:\n{text}\n{}", String::from_utf8_lossy(&o.stderr));
    (dt, text)
}

fn stage_lines(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| ["ingest:", "plan:", "synth:", "sim:", "simulate:", "ok   weather:", "ok   traffic:"].iter().any(|p| l.starts_with(p)))
        .map(str::to_string)
        .collect()
}

fn main() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let n_missions = arg("--missions", 1000);
    let n_docs = arg("--docs", 200);
    let root = repo.join("target/bench-fleet");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let demo = repo.join("pipelines/demo.toml");
    let demo_out = root.join("demo");
    let (cold, text) = run(&["run", demo.to_str().unwrap(), "--out", demo_out.to_str().unwrap()], None);
    println!("demo cold: {cold:.2} s");
    for l in stage_lines(&text) {
        println!("  {l}");
    }
    let (warm, _) = run(&["run", demo.to_str().unwrap(), "--out", demo_out.to_str().unwrap()], None);
    println!("demo re-run (nothing changed): {warm:.3} s = {:.4} x the cold run", warm / cold);

    // The generated fleet: dOCs of the demo's completed reference sOCs, as mission OC files.
    let mut socs: Vec<PathBuf> = Vec::new();
    let mut stack = vec![demo_out.join("estimate")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(".synth.soc.json") {
                socs.push(p);
            }
        }
    }
    socs.sort();
    let docs: Vec<RoadSocDocument> = socs.iter().map(|p| serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()).collect();
    assert!(!docs.is_empty(), "the demo wrote no completed sOC");
    let missions = root.join("missions");
    let t0 = Instant::now();
    let made: Vec<usize> = {
        use rayon::prelude::*;
        (0..n_missions)
            .into_par_iter()
            .map(|j| {
                let doc = &docs[j % docs.len()];
                let mut cfg = opcycle::synth::config::SynthConfig { seed: 1000 + j as u64, ..Default::default() };
                cfg.distance_km = Some(5.0 + ((j * 37) % 120) as f64);
                let customer = format!("fleet-{}", j % 4);
                let vehicle = format!("T{:02}", (j / 4) % 12);
                let set = cfg.settings(&customer, &vehicle, &format!("log{j:04}"));
                let inp = opcycle::synth::core::SynthInputs { road: &doc.road, mission: &doc.mission, weather: None, traffic: None, reference: None };
                let Ok(ds) = opcycle::synth::core::synthesize(&inp, &set, 0, false) else { return 0 };
                let dir = missions.join(&customer).join(&vehicle);
                ds.iter().filter(|d| opcycle::synth::run::write_one(d, &dir, false, &BTreeMap::new()).is_ok()).count()
            })
            .collect()
    };
    let n_made: usize = made.iter().sum();
    println!("generated {n_made} mission OC files in {:.1} s", t0.elapsed().as_secs_f64());
    let fleet = root.join("fleet.toml");
    std::fs::write(
        &fleet,
        format!(
            "[run]\nmissions = [{m:?}]\nvehicles = [{v0:?}, {v1:?}]\n\n[run.weather]\nsoc = {w:?}\n\n[run.traffic]\nsoc = {t:?}\n\n\
             [synth]\nn = {n_docs}\nseed = 1\n\n[sim]\nwrite_run_mcap = false\n",
            m = missions.display().to_string(),
            v0 = repo.join("pipelines/vehicles/pair_large_engine_3550nm.toml").display().to_string(),
            v1 = repo.join("pipelines/vehicles/pair_small_engine_2600nm.toml").display().to_string(),
            w = repo.join("examples/soc/weather_jokioinen.json").display().to_string(),
            t = repo.join("examples/soc/traffic_adot_mainline.json").display().to_string(),
        ),
    )
    .unwrap();
    let mut wall = Vec::new();
    for threads in [1usize, 2] {
        let out = root.join(format!("fleet-{threads}"));
        let (dt, text) = run(&["run", fleet.to_str().unwrap(), "--out", out.to_str().unwrap()], Some(threads));
        println!("fleet of {n_made} missions, {n_docs} dOCs per reference, 2 vehicles, {threads} thread(s): {dt:.1} s");
        for l in stage_lines(&text) {
            println!("  {l}");
        }
        let sets = text.lines().filter(|l| l.starts_with("  set ")).count();
        println!("  {sets} synthetic set(s)");
        wall.push(dt);
        if threads == 1 {
            let _ = std::fs::remove_dir_all(&out);
        }
    }
    println!("2 threads vs 1: {:.2}x", wall[0] / wall[1]);
}
