//! Bench of `opcycle sim` (figures are ratios and rates measured in this run; nothing is asserted):
//! - the simulation itself: the VECTO LongHaul cycle with the 40 t truck at its reference load on one
//!   thread, per-second trace kept in memory: simulated seconds per wall second, ns per step;
//! - convergence: fuel at the default step against a step four times smaller;
//! - 200 dOCs x 2 vehicles (the three VECTO cycles with grades scaled 0.8-1.2) with 1 and 2 threads;
//! - the run MCAP: writing one run's messages through `mcapio` against a bare `mcap::Writer` writing
//!   the same messages (same compression settings), without and with the fsync that `mcapio`'s
//!   atomic output does;
//! - NREL FASTSim 3.1 (`scripts/bench_fastsim.py`, when `OPCYCLE_PYTHON` has `fastsim`) on its class-8
//!   truck over HHDDT: ns per step and simulated s per wall s.
//!
//! Run: `cargo run --release --example bench_sim` (env `OPCYCLE_PYTHON`: a venv with `fastsim==3.1.0`).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use opcycle::formats::vecto::parse_vdri;
use opcycle::import_vecto::{VectoImport, vecto_mission};
use opcycle::mcapio::ros2;
use opcycle::mcapio::write::{OutMcap, OutOptions};
use opcycle::oc::MissionId;
use opcycle::sim::docsim::{SimOptions, Truck, simulate};
use opcycle::sim::route::SimRoute;
use opcycle::sim::run::load_vehicle;
use rayon::prelude::*;

fn data() -> PathBuf {
    opcycle::io::data::data_dir()
}

fn route(cycle: &str, truck: &Truck) -> SimRoute {
    let p = data().join(format!("vecto/cycles/{cycle}.vdri"));
    let pts = parse_vdri(&String::from_utf8_lossy(&std::fs::read(&p).expect("cycle"))).expect("parse");
    let imp = VectoImport {
        id: MissionId { customer: "vecto".into(), vehicle: "cycle".into(), log: cycle.into(), index: 0 },
        start_ns: 0,
        spacing_m: 10.0,
        start_alt_m: 0.0,
        mission_stop_min_s: 180.0,
        // VECTO's own target speeds, as VECTO drives the cycle.
        speed_limits: opcycle::import_vecto::SpeedLimitRule::Target,
    };
    SimRoute::from_mission(&vecto_mission(&pts, &imp).expect("mission"), truck.spec.mass.empty_kg()).expect("route")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let veh = |n: &str| {
        load_vehicle(&PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/vehicles")).join(format!("{n}.toml"))).expect("vehicle")
    };
    let t40 = veh("vecto_40t_long_haul");
    let lh = route("LongHaul", &t40);
    let opts = SimOptions { payload_kg: Some(19_300.0), ..Default::default() };

    // 1. The simulation itself, one thread.
    let mut walls = Vec::new();
    let mut res = None;
    for _ in 0..15 {
        let t = Instant::now();
        let r = simulate(&t40, &lh, &opts).expect("sim");
        walls.push(t.elapsed().as_secs_f64());
        res = Some(r);
    }
    let res = res.expect("ran");
    let w = median(walls);
    let mut pw = Vec::new();
    for _ in 0..15 {
        let t = Instant::now();
        let p = opcycle::sim::docsim::desired_profile(&t40, &lh, opts.profile_step_m);
        pw.push(t.elapsed().as_secs_f64());
        assert!(!p.desired().is_empty());
    }
    println!("  of which the desired-speed profile (tactical driver, {} m points): {:.3} ms", opts.profile_step_m, median(pw) * 1e3);
    let sim_s = res.summary.trip_time_s;
    let steps = sim_s / opts.dt_s;
    println!(
        "LongHaul, 40 t truck, 19.3 t payload, dt {} s: {:.0} simulated s ({} trace rows kept) in {:.3} ms (median of 15)",
        opts.dt_s,
        sim_s,
        res.trace.len(),
        w * 1e3
    );
    println!("  simulated s per wall s: {:.0}; ns per step: {:.0}; ns per simulated second: {:.0}", sim_s / w, w / steps * 1e9, w / sim_s * 1e9);

    // 2. Convergence.
    let fine = simulate(&t40, &lh, &SimOptions { dt_s: opts.dt_s / 4.0, ..opts }).expect("sim").summary;
    println!(
        "  convergence: {:.4} l/100km at dt {} s, {:.4} at dt {} s ({:+.3} %); trip time {:.0} s vs {:.0} s",
        res.summary.l_per_100km,
        opts.dt_s,
        fine.l_per_100km,
        opts.dt_s / 4.0,
        100.0 * (res.summary.fuel_g - fine.fuel_g) / fine.fuel_g,
        res.summary.trip_time_s,
        fine.trip_time_s
    );

    // 3. 200 dOCs x 2 vehicles, 1 and 2 threads.
    let big = veh("pair_large_engine_3550nm");
    let small = veh("pair_small_engine_2600nm");
    let base: Vec<SimRoute> = ["LongHaul", "RegionalDelivery", "UrbanDelivery"].iter().map(|c| route(c, &t40)).collect();
    let docs: Vec<SimRoute> = (0..200)
        .map(|k| {
            let mut r = base[k % 3].clone();
            let f = 0.8 + 0.4 * k as f64 / 199.0;
            r.grade_pct.iter_mut().for_each(|g| *g *= f);
            r
        })
        .collect();
    let jobs: Vec<(usize, usize)> = (0..docs.len()).flat_map(|d| [(d, 0), (d, 1)]).collect();
    let trucks = [&big, &small];
    let mut per_threads = Vec::new();
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        let t = Instant::now();
        let (ok, sim_total): (usize, f64) = pool.install(|| {
            jobs.par_iter()
                .map(|&(d, v)| {
                    simulate(trucks[v], &docs[d], &SimOptions { payload_kg: Some(20_000.0), ..Default::default() })
                        .map(|r| r.summary.trip_time_s)
                        .unwrap_or(0.0)
                })
                .fold(|| (0usize, 0.0f64), |a, x| (a.0 + usize::from(x > 0.0), a.1 + x))
                .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
        });
        let w = t.elapsed().as_secs_f64();
        per_threads.push(w);
        println!(
            "200 dOCs x 2 vehicles, {threads} thread(s): {ok} runs ok, {:.0} simulated h in {:.2} s wall ({:.0} simulated s per wall s)",
            sim_total / 3600.0,
            w,
            sim_total / w
        );
    }
    println!("  speed-up 2 threads / 1 thread: {:.2}", per_threads[0] / per_threads[1]);

    // 4. Run MCAP: mcapio (the stage's writer) vs a bare mcap::Writer, same messages.
    let dir = std::env::temp_dir().join(format!("opcycle-bench-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    // The stage's eight grouped topics (`sim::run::GROUPS`), encoded once for both writers.
    let groups = &opcycle::sim::run::GROUPS;
    let names: Vec<String> = groups.iter().map(|g| format!("/sim/{}", g.0)).collect();
    let msgs: Vec<(u64, Vec<Vec<u8>>)> =
        res.trace.iter().map(|r| ((r.t_s * 1e9) as u64, groups.iter().map(|g| ros2::encode_f64_array(&(g.2)(r))).collect())).collect();
    let mut t_ours = Vec::new();
    let mut t_bare = Vec::new();
    let mut t_bare_sync = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let mut out = OutMcap::create(&dir.join("ours.mcap"), OutOptions::default()).expect("create");
        let chans: Vec<u16> = names.iter().map(|n| out.ros2_channel(n, "std_msgs/msg/Float64MultiArray").expect("chan")).collect();
        for (t_ns, ms) in &msgs {
            for (c, m) in chans.iter().zip(ms) {
                out.write(*c, *t_ns, m).expect("write");
            }
        }
        out.metadata("opcycle.sim", BTreeMap::new()).expect("meta");
        out.finish().expect("finish");
        t_ours.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let f = std::io::BufWriter::new(std::fs::File::create(dir.join("bare.mcap")).expect("create"));
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            .compression_level(3)
            .emit_message_indexes(true)
            .create(f)
            .expect("writer");
        let schema = ros2::schema_text("std_msgs/msg/Float64MultiArray").expect("schema");
        let sid = w.add_schema("std_msgs/msg/Float64MultiArray", "ros2msg", schema.as_bytes()).expect("schema");
        let chans: Vec<u16> = names.iter().map(|n| w.add_channel(sid, n, "cdr", &BTreeMap::new()).expect("chan")).collect();
        let mut seq = 0u32;
        for (t_ns, ms) in &msgs {
            for (c, m) in chans.iter().zip(ms) {
                seq += 1;
                w.write_to_known_channel(&mcap::records::MessageHeader { channel_id: *c, sequence: seq, log_time: *t_ns, publish_time: *t_ns }, m)
                    .expect("write");
            }
        }
        w.finish().expect("finish");
        t_bare.push(t.elapsed().as_secs_f64());
        // The stage's writer also fsyncs and renames (atomic output): the same for the bare file.
        w.into_inner().into_inner().expect("flush").sync_all().expect("sync");
        t_bare_sync.push(t.elapsed().as_secs_f64());
    }
    let (o, b, bs) = (median(t_ours), median(t_bare), median(t_bare_sync));
    println!(
        "run MCAP, {} messages: mcapio (temp file, fsync, rename) {:.2} ms; bare mcap::Writer {:.2} ms (ratio {:.2}), bare + fsync {:.2} ms (ratio {:.2}); simulation alone {:.2} ms; whole run (sim + mcapio) / bare writer {:.2}, / bare + fsync {:.2}",
        msgs.len() * names.len(),
        o * 1e3,
        b * 1e3,
        o / b,
        bs * 1e3,
        o / bs,
        w * 1e3,
        (o + w) / b,
        (o + w) / bs
    );
    let _ = std::fs::remove_dir_all(&dir);

    // 5. FASTSim 3.1.
    let py = std::env::var("OPCYCLE_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/bench_fastsim.py"));
    match std::process::Command::new(&py).arg(&script).arg(data().join("fastsim")).arg("20").output() {
        Ok(o) if o.status.success() => {
            let line = String::from_utf8_lossy(&o.stdout);
            let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap_or_default();
            let ns = v["ns_per_step"].as_f64().unwrap_or(f64::NAN);
            let rate = v["sim_s_per_wall_s"].as_f64().unwrap_or(f64::NAN);
            println!(
                "FASTSim 3.1 class-8 line haul on HHDDT ({} steps of ~1 s, history kept): {ns:.0} ns per step, {rate:.0} simulated s per wall s",
                v["steps"]
            );
            let ours_ns_per_s = w / sim_s * 1e9;
            println!("  opcycle per simulated second {:.0} ns vs FASTSim per 1 s step {ns:.0} ns: {:.1}x faster", ours_ns_per_s, ns / ours_ns_per_s);
        }
        Ok(o) => println!("FASTSim not run: {}", String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("")),
        Err(e) => println!("FASTSim not run: {py}: {e}"),
    }
}
