//! Bench: `opcycle synth` throughput on this machine, every figure beside a baseline measured in the same
//! run.
//!
//! 1. Sampling alone (road + mission + route + weather + traffic, in memory) of 100 km dOCs from the
//!    known-truth road sOC (`opcycle::synth::truth`) with the NYC weather and ADOT traffic sOCs of
//!    `examples/soc`: km of synthetic road per second on one core.
//! 2. The whole stage (sampling + the mission OC MCAP written through `mcapio::synth::write_doc`) against a
//!    bare write of the same messages (pre-encoded, the same zstd writer, no sampling, no encoding): the
//!    physical limit of a format with one message per grid point.
//! 3. Wall time of N dOCs x 100 km (default N = 200, `BENCH_SYNTH_N`) with 1 and with 2 rayon threads.
//!
//! Run: `cargo run --release --example bench_synth`

use std::time::Instant;

use opcycle::mcapio::contract::event_text;
use opcycle::mcapio::ros2::{self, LogLevel};
use opcycle::mcapio::synth::{Series, write_doc};
use opcycle::mcapio::write::{OutMcap, OutOptions};
use opcycle::synth::core::{SynthDoc, SynthInputs, SynthSettings, synthesize};
use opcycle::synth::route::RouteOrigin;
use opcycle::synth::weather::WeatherSettings;
use rayon::prelude::*;

fn settings() -> SynthSettings {
    SynthSettings {
        seed: 1,
        distance_m: Some(100_000.0),
        days: None,
        start_s: 1_704_096_000,
        origin: RouteOrigin { lat_deg: 57.7, lon_deg: 12.0, heading_deg: 0.0 },
        start_altitude_m: 0.0,
        default_speed_kmh: 80.0,
        weather: WeatherSettings::default(),
        track_every: 10,
        traffic_road_types: Default::default(),
        customer: "bench".into(),
        vehicle: "synth".into(),
        log: "bench-synth".into(),
    }
}

fn write_stage(doc: &SynthDoc, dir: &std::path::Path) -> usize {
    let series: Vec<Series<'_>> = doc.series.iter().map(|s| Series { topic: &s.topic, t_ns: &s.t_ns, values: &s.values }).collect();
    let dest = dir.join(format!("{}.oc.mcap", doc.oc.summary.id.stem()));
    write_doc(&dest, &doc.oc, &doc.grid_extra, &series, doc.traffic.as_ref(), Default::default()).expect("write");
    std::fs::metadata(&dest).map(|m| m.len() as usize).unwrap_or(0)
}

/// Every message of a dOC file, pre-encoded: (topic index, log time, bytes), and the topic names.
/// Topics (name, schema) and messages (topic index, log time, bytes).
type Encoded = (Vec<(String, &'static str)>, Vec<(usize, u64, Vec<u8>)>);

fn messages(doc: &SynthDoc) -> Encoded {
    let oc = &doc.oc;
    let mut topics: Vec<(String, &'static str)> = Vec::new();
    let mut msgs = Vec::new();
    let t = &oc.grid.t_ns;
    for (g, v) in &oc.grid.signals {
        topics.push((format!("/grid/{}", g.name()), ros2::FLOAT64_MULTI_ARRAY));
        let c = topics.len() - 1;
        msgs.extend(v.iter().enumerate().map(|(k, x)| (c, t[k], ros2::encode_f64_array(&[*x]))));
    }
    topics.push(("/grid/distance_m".into(), ros2::FLOAT64_MULTI_ARRAY));
    let c = topics.len() - 1;
    msgs.extend((0..oc.grid.len()).map(|k| (c, t[k], ros2::encode_f64_array(&[oc.grid.dist_m(k)]))));
    topics.push(("/gnss/track".into(), ros2::NAV_SAT_FIX));
    let c = topics.len() - 1;
    msgs.extend(oc.track.iter().map(|f| (c, f.t_ns, ros2::encode_nav_sat_fix(f, "gnss"))));
    topics.push(("/events".into(), ros2::LOG));
    let c = topics.len() - 1;
    msgs.extend(oc.events.iter().map(|e| (c, e.start_ns, ros2::encode_log(e.start_ns, LogLevel::Info, e.kind.name(), &event_text(e)))));
    for (name, v) in &doc.grid_extra {
        topics.push((format!("/synth/grid/{name}"), ros2::FLOAT64_MULTI_ARRAY));
        let c = topics.len() - 1;
        msgs.extend(v.iter().enumerate().map(|(k, x)| (c, t[k], ros2::encode_f64_array(&[*x]))));
    }
    for s in &doc.series {
        topics.push((s.topic.clone(), ros2::FLOAT64_MULTI_ARRAY));
        let c = topics.len() - 1;
        msgs.extend(s.t_ns.iter().zip(&s.values).map(|(tk, x)| (c, *tk, ros2::encode_f64_array(&[*x]))));
    }
    msgs.sort_by_key(|m| m.1);
    (topics, msgs)
}

fn bare_write(topics: &[(String, &'static str)], msgs: &[(usize, u64, Vec<u8>)], dest: &std::path::Path) {
    let mut out = OutMcap::create(dest, OutOptions::default()).expect("create");
    let ch: Vec<u16> = topics.iter().map(|(t, s)| out.ros2_channel(t, s).expect("channel")).collect();
    for (c, t, b) in msgs {
        out.write(ch[*c], *t, b).expect("write");
    }
    out.finish().expect("finish");
}

fn main() {
    let (road, mission) = opcycle::synth::truth::truth();
    let root = env!("CARGO_MANIFEST_DIR");
    let w: opcycle::estimate::weather::run::WeatherSocFile =
        serde_json::from_str(&std::fs::read_to_string(format!("{root}/examples/soc/weather_nyc_ewr.json")).unwrap()).unwrap();
    let tr: opcycle::estimate::traffic::run::TrafficSocFile =
        serde_json::from_str(&std::fs::read_to_string(format!("{root}/examples/soc/traffic_adot_mainline.json")).unwrap()).unwrap();
    let inp = SynthInputs {
        road: &road,
        mission: &mission,
        weather: Some((&w.soc, (w.local_utc_offset_h * 3600.0) as i64)),
        traffic: Some((&tr.soc, (tr.local_utc_offset_h * 3600.0) as i64)),
        reference: None,
    };
    let set = settings();
    let km = 100.0;

    // 1. Sampling alone, one core.
    let k = 20u64;
    let t0 = Instant::now();
    let mut cells = 0usize;
    for i in 0..k {
        let d = synthesize(&inp, &set, i, false).expect("sample");
        cells += d[0].oc.grid.len();
        std::hint::black_box(&d);
    }
    let s = t0.elapsed().as_secs_f64();
    println!("sampling: {k} dOCs x {km} km ({cells} cells) in {s:.3} s: {:.0} km/s on one core", k as f64 * km / s);

    // 2. Whole stage vs bare write of the same messages, one core.
    let dir = std::env::temp_dir().join(format!("opcycle-bench-synth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let docs: Vec<SynthDoc> = (0..k).map(|i| synthesize(&inp, &set, i, false).unwrap().remove(0)).collect();
    let enc: Vec<_> = docs.iter().map(messages).collect();
    let n_msgs: usize = enc.iter().map(|e| e.1.len()).sum();
    let t0 = Instant::now();
    for (i, (topics, m)) in enc.iter().enumerate() {
        bare_write(topics, m, &dir.join(format!("bare{i}.mcap")));
    }
    let bare = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let mut bytes = 0;
    for i in 0..k {
        let d = synthesize(&inp, &set, i, false).unwrap().remove(0);
        bytes += write_stage(&d, &dir);
    }
    let stage = t0.elapsed().as_secs_f64();
    println!(
        "whole stage: {k} dOCs in {stage:.3} s ({:.0} km/s, {:.1} MB); bare write of the same {n_msgs} messages ({:.0} per km): {bare:.3} s ({:.2} M msg/s); stage / bare = {:.2}",
        k as f64 * km / stage,
        bytes as f64 / 1e6,
        n_msgs as f64 / (k as f64 * km),
        n_msgs as f64 / bare / 1e6,
        stage / bare
    );

    // 3. N dOCs with 1 and 2 threads.
    let n: u64 = std::env::var("BENCH_SYNTH_N").ok().and_then(|v| v.parse().ok()).unwrap_or(200);
    let mut walls = Vec::new();
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let sub = dir.join(format!("t{threads}"));
        std::fs::create_dir_all(&sub).unwrap();
        let t0 = Instant::now();
        let total: usize = pool.install(|| (0..n).into_par_iter().map(|i| write_stage(&synthesize(&inp, &set, i, false).unwrap()[0], &sub)).sum());
        let wall = t0.elapsed().as_secs_f64();
        walls.push(wall);
        println!("{n} dOCs x {km} km with {threads} thread(s): {wall:.2} s wall, {:.0} km/s, {:.0} MB", n as f64 * km / wall, total as f64 / 1e6);
        let _ = std::fs::remove_dir_all(&sub);
    }
    println!("speed-up 1 -> 2 threads: {:.2}x", walls[0] / walls[1]);
    let _ = std::fs::remove_dir_all(&dir);
}
