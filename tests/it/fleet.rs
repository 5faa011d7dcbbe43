//! `opcycle run`: the fleet run end to end on the sample fleet, resume from the manifest, a killed
//! and an interrupted run, sharding (3 shards + aggregate = one run, file for file), thread count,
//! a changed vehicle, bad inputs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::support::tmpdir;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn opcycle(args: &[&str], threads: Option<usize>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_opcycle"));
    c.args(args);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t.to_string());
    }
    c.output().expect("run opcycle")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A small pipeline over the sample fleet: `n` dOCs per reference, the shipped weather and traffic
/// sOCs, the two trucks of the case study (`vehicles` overrides their files).
fn small_pipeline(dir: &Path, n: usize, vehicles: Option<[&Path; 2]>) -> PathBuf {
    let r = repo();
    let v = vehicles
        .map(|v| [v[0].to_path_buf(), v[1].to_path_buf()])
        .unwrap_or_else(|| [r.join("pipelines/vehicles/pair_large_engine_3550nm.toml"), r.join("pipelines/vehicles/pair_small_engine_2600nm.toml")]);
    let p = dir.join("fleet.toml");
    let toml = format!(
        "[run]\nlogs = [{logs:?}]\nvehicles = [{v0:?}, {v1:?}]\n\n[run.weather]\nsoc = {w:?}\n\n[run.traffic]\nsoc = {t:?}\n\n[synth]\nn = {n}\nseed = 7\n\n[sim]\ndt_s = 1.0\n",
        logs = r.join("sample_logs").display().to_string(),
        v0 = v[0].display().to_string(),
        v1 = v[1].display().to_string(),
        w = r.join("examples/soc/weather_jokioinen.json").display().to_string(),
        t = r.join("examples/soc/traffic_adot_mainline.json").display().to_string(),
    );
    std::fs::write(&p, toml).unwrap();
    p
}

/// Every file under `dir` (relative path -> bytes), hidden ones included.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    walk(dir).into_iter().map(|p| (p.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&p).unwrap())).collect()
}

fn assert_same_tree(a: &Path, b: &Path) {
    let (ta, tb) = (tree(a), tree(b));
    let ka: Vec<&String> = ta.keys().collect();
    let kb: Vec<&String> = tb.keys().collect();
    let only_a: Vec<&&String> = ka.iter().filter(|k| !tb.contains_key(**k)).collect();
    let only_b: Vec<&&String> = kb.iter().filter(|k| !ta.contains_key(**k)).collect();
    assert!(only_a.is_empty() && only_b.is_empty(), "only in {}: {only_a:?}\nonly in {}: {only_b:?}", a.display(), b.display());
    let differ: Vec<&String> = ta.iter().filter(|(k, v)| tb[*k] != **v).map(|(k, _)| k).collect();
    assert!(differ.is_empty(), "files differ between {} and {}: {differ:?}", a.display(), b.display());
    assert!(ta.len() > 50, "a fleet run writes many files, got {}", ta.len());
}

fn report(out: &Path) -> serde_json::Value {
    let p = out.join("run-report.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

fn count_line(out: &str, stage: &str) -> (usize, usize, usize) {
    let l = out.lines().find(|l| l.starts_with(&format!("{stage}: "))).unwrap_or_else(|| panic!("no {stage} line in:\n{out}"));
    let nums: Vec<usize> = l.split(|c: char| !c.is_ascii_digit()).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
    (nums[0], nums[1], nums[2])
}

#[test]
fn the_demo_pipeline_runs_end_to_end_and_a_rerun_does_no_work() {
    let d = tmpdir("fleet-demo");
    let out = d.join("out");
    let demo = repo().join("pipelines/demo.toml");
    let o = opcycle(&["run", demo.to_str().unwrap(), "--out", out.to_str().unwrap()], None);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let rep = report(&out);
    let n = rep["docs_per_reference"].as_u64().unwrap();
    assert_eq!(n, 50);
    assert!(rep["environment"]["weather"].is_array() && rep["environment"]["traffic"].is_array(), "{}", rep["environment"]);
    let customers = rep["customers"].as_array().unwrap();
    assert_eq!(customers.len(), 2, "the sample fleet has two customers");
    for c in customers {
        let sets = c["sets"].as_array().unwrap();
        assert!(!sets.is_empty(), "{}: no reference mission", c["customer"]);
        for s in sets {
            let dists = s["fuel"]["distributions"].as_array().unwrap();
            assert_eq!(dists.len(), 2, "both vehicles");
            for dist in dists {
                assert_eq!(dist["n"].as_u64().unwrap(), n, "{}: every dOC simulated: {}", s["set"], dist);
                let mean = dist["mean_l_per_100km"].as_f64().unwrap();
                // A 40 t truck on short regional missions: 20-90 l/100 km.
                assert!((20.0..90.0).contains(&mean), "{}: mean {mean}", s["set"]);
                let hist: u64 = dist["histogram"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).sum();
                assert_eq!(hist, n, "the histogram holds every run");
            }
            let cmp = &s["fuel"]["comparison"];
            assert_eq!(cmp["pairs"].as_u64().unwrap(), n);
            assert!(cmp["by_l_per_100km"].as_f64().unwrap() >= 0.0);
            // Where each model came from is said, and models from pools name their pool.
            let sources: u64 = s["model_sources"].as_object().unwrap().values().map(|x| x.as_u64().unwrap()).sum();
            assert!(sources > 10, "{}", s["model_sources"]);
            for m in s["completed"].as_array().unwrap() {
                let src = m["source"].as_str().unwrap();
                assert!(src == "absent" || src.contains("pool"), "{m}");
                if src == "absent" {
                    assert!(!m["reasons"].as_array().unwrap().is_empty(), "an absent model says why: {m}");
                }
            }
            assert!(s["pools"].as_array().unwrap().iter().all(|p| !p[1].as_array().unwrap().is_empty()), "pools name their missions");
        }
    }
    assert!(rep["failures"].as_array().unwrap().is_empty(), "{}", rep["failures"]);
    // Per customer and stage, each stage's MCAP beside its tables.
    for sub in [
        "ingest/baltic-freight",
        "classify/baltic-freight",
        "estimate/baltic-freight",
        "synth/baltic-freight",
        "sim/baltic-freight",
        "plan",
        "report",
    ] {
        assert!(out.join(sub).is_dir(), "{sub} missing");
    }
    assert!(out.join("classify/baltic-freight/mission-matrix.mcap").is_file());
    assert!(out.join("estimate/weather.soc.json").is_file() && out.join("estimate/weather.soc.mcap").is_file());
    let before = tree(&out);
    let o = opcycle(&["run", demo.to_str().unwrap(), "--out", out.to_str().unwrap()], None);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for stage in ["ingest", "plan", "synth", "sim"] {
        let (ran, reused, failed) = count_line(&t, stage);
        assert_eq!((ran, failed), (0, 0), "{stage}: nothing changed, nothing reruns:\n{t}");
        assert!(reused > 0);
    }
    assert!(before == tree(&out), "a rerun with nothing changed rewrites nothing differently");
}

#[test]
fn three_shards_and_the_aggregate_equal_one_run_file_for_file_whatever_the_threads() {
    let d = tmpdir("fleet-shards");
    let p = small_pipeline(&d, 3, None);
    let p = p.to_str().unwrap();
    let a = d.join("a");
    let b = d.join("b");
    let c = d.join("c");
    let o = opcycle(&["run", p, "--out", a.to_str().unwrap()], Some(2));
    assert!(o.status.success(), "{}", text(&o));
    let bo = b.to_str().unwrap();
    let mut ran = 0;
    for k in 0..3 {
        let o = opcycle(&["run", p, "--out", bo, "--shard", &format!("{k}/3"), "--step", "ingest"], Some(1));
        assert!(o.status.success(), "{}", text(&o));
        ran += count_line(&text(&o), "ingest").0;
    }
    assert_eq!(ran, 4, "the three ingest shards together ingest each of the 4 logs once");
    let o = opcycle(&["run", p, "--out", bo, "--step", "plan"], Some(1));
    assert!(o.status.success() && count_line(&text(&o), "ingest").0 == 0, "{}", text(&o));
    let mut synth = 0;
    for k in 0..3 {
        let o = opcycle(&["run", p, "--out", bo, "--shard", &format!("{k}/3"), "--step", "simulate"], Some(1));
        assert!(o.status.success(), "{}", text(&o));
        let t = text(&o);
        synth += count_line(&t, "synth").0;
        assert!(!b.join("run-report.json").exists(), "a shard writes no report");
    }
    let o = opcycle(&["run", p, "--out", bo, "--aggregate"], Some(2));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert_eq!(count_line(&t, "synth").0, 0, "the aggregate finds every dOC done by the shards:\n{t}");
    assert_eq!(synth, count_line(&t, "synth").1, "each dOC synthesised by exactly one shard");
    assert_same_tree(&a, &b);
    let o = opcycle(&["run", p, "--out", c.to_str().unwrap()], Some(1));
    assert!(o.status.success(), "{}", text(&o));
    assert_same_tree(&a, &c);
}

#[test]
fn a_killed_and_an_interrupted_run_resume_to_the_same_files() {
    let d = tmpdir("fleet-kill");
    let p = small_pipeline(&d, 24, None);
    let p = p.to_str().unwrap();
    let a = d.join("a");
    let o = opcycle(&["run", p, "--out", a.to_str().unwrap()], None);
    assert!(o.status.success(), "{}", text(&o));
    let b = d.join("b");
    let done = b.join(".opcycle/done/synth");
    // Finished records only (a killed run may leave a hidden temporary record behind).
    let count =
        |dir: &Path| std::fs::read_dir(dir).map(|r| r.flatten().filter(|e| !e.file_name().to_string_lossy().starts_with('.')).count()).unwrap_or(0);
    for signal in ["KILL", "INT"] {
        let already = count(&done);
        let mut child = Command::new(env!("CARGO_BIN_EXE_opcycle"))
            .args(["run", p, "--out", b.to_str().unwrap()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while count(&done) < already + 5 && t0.elapsed().as_secs() < 120 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let st = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap();
        assert!(st.success());
        let status = child.wait().unwrap();
        assert!(!b.join("run-report.json").exists(), "the run must be stopped mid-way for this test to mean anything");
        if signal == "INT" {
            assert_eq!(status.code(), Some(130), "Ctrl-C exits 130");
            let left: Vec<String> = tree(&b).into_keys().filter(|k| k.contains(".tmp-")).collect();
            assert!(left.is_empty(), "Ctrl-C leaves no temporary file: {left:?}");
        }
    }
    let o = opcycle(&["run", p, "--out", b.to_str().unwrap()], None);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let (ran, reused, _) = count_line(&t, "synth");
    assert!(reused >= 10 && ran > 0, "the resumed run reuses the finished dOCs and does the rest: {ran} run, {reused} reused");
    assert_same_tree(&a, &b);
}

#[test]
fn changing_one_vehicle_reruns_only_its_simulations() {
    let d = tmpdir("fleet-vehicle");
    let r = repo();
    let v0 = d.join("large.toml");
    let v1 = d.join("small.toml");
    std::fs::copy(r.join("pipelines/vehicles/pair_large_engine_3550nm.toml"), &v0).unwrap();
    std::fs::copy(r.join("pipelines/vehicles/pair_small_engine_2600nm.toml"), &v1).unwrap();
    let p = small_pipeline(&d, 2, Some([&v0, &v1]));
    let out = d.join("out");
    let args = ["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let o = opcycle(&args, None);
    assert!(o.status.success(), "{}", text(&o));
    let first = report(&out);
    let sims_before = tree(&out.join("sim"));
    let (_, _, _) = count_line(&text(&o), "sim");
    let txt = std::fs::read_to_string(&v1).unwrap().replace("aux_power_w = 6000.0", "aux_power_w = 9000.0");
    assert!(txt.contains("aux_power_w = 9000.0"));
    std::fs::write(&v1, txt).unwrap();
    let o = opcycle(&args, None);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for stage in ["ingest", "plan", "synth"] {
        assert_eq!(count_line(&t, stage).0, 0, "{stage} must not rerun for a vehicle change:\n{t}");
    }
    let (ran, reused, _) = count_line(&t, "sim");
    assert_eq!(ran, reused, "only the changed vehicle's runs (half of them) rerun:\n{t}");
    let sims_after = tree(&out.join("sim"));
    for (k, v) in &sims_before {
        if k.contains("pair_large_engine") {
            assert_eq!(&sims_after[k], v, "{k}: the unchanged vehicle's run is untouched");
        }
    }
    let second = report(&out);
    let mean = |rep: &serde_json::Value, i: usize| rep["customers"][0]["fuel"]["distributions"][i]["mean_l_per_100km"].as_f64().unwrap();
    assert_eq!(mean(&first, 0), mean(&second, 0));
    // 3 kW more auxiliary power: more fuel for the small truck.
    assert!(mean(&second, 1) > mean(&first, 1) + 0.1, "{} -> {}", mean(&first, 1), mean(&second, 1));
}

#[test]
fn bad_pipelines_and_logs_are_reported_not_panicked_on() {
    let d = tmpdir("fleet-bad");
    // No logs: a configuration error (exit 2) before anything is written.
    let p = d.join("empty.toml");
    std::fs::write(&p, "[run]\nvehicles = [\"v.toml\"]\n").unwrap();
    let o = opcycle(&["run", p.to_str().unwrap(), "--out", d.join("o1").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("[run] logs"), "{}", text(&o));
    assert!(!d.join("o1").exists(), "nothing written on a configuration error");
    let good = small_pipeline(&d, 1, None);
    for (args, needle) in [
        (vec!["--shard", "0/3"], "--step"),
        (vec!["--shard", "3/3", "--step", "ingest"], "0 <= K < N"),
        (vec!["--aggregate", "--step", "plan"], "--aggregate"),
    ] {
        let mut a = vec!["run", good.to_str().unwrap(), "--out", "/nonexistent/never"];
        a.extend(args);
        let o = opcycle(&a, None);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", text(&o));
        assert!(text(&o).contains(needle), "{a:?}: {}", text(&o));
    }
    // A corrupt log among good ones: it fails with its name, the others carry on (exit 1).
    let logs = d.join("logs");
    let src = repo().join("sample_logs/nordic-gravel");
    for e in walk(&src) {
        let dest = logs.join("nordic-gravel").join(e.strip_prefix(&src).unwrap());
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(&e, &dest).unwrap();
    }
    let bad = logs.join("nordic-gravel/NG-X99/broken.mcap");
    std::fs::create_dir_all(bad.parent().unwrap()).unwrap();
    std::fs::write(&bad, b"\x89MCAP0\r\nthis is not a log").unwrap();
    let text_p = std::fs::read_to_string(&good).unwrap().replace(&repo().join("sample_logs").display().to_string(), &logs.display().to_string());
    let p = d.join("withbad.toml");
    std::fs::write(&p, text_p).unwrap();
    let out = d.join("o2");
    let o = opcycle(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()], None);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("FAIL ingest: NG-X99") || t.contains("broken.mcap"), "{t}");
    let rep = report(&out);
    let f = rep["failures"].as_array().unwrap();
    assert_eq!(f.len(), 1, "{f:?}");
    assert!(f[0]["input"].as_str().unwrap().contains("broken.mcap"), "{f:?}");
    assert_eq!(rep["customers"].as_array().unwrap().len(), 1, "the good logs carry on");
}

/// Issue 11's "a dOC the truck cannot climb ... a fleet run carries on": a truck whose engine gives 4 %
/// of the small engine's full-load torque (104 Nm, about 7 kN at the wheel in first gear: no launch on
/// a grade above about 1.5 % at 40 t) beside the small truck itself. Its runs on hilly dOCs fail, each
/// one failure line naming the dOC file and the point (grade and distance); the other truck's runs all
/// complete, and the run exits 1 (partial), not 2.
#[test]
fn a_doc_the_truck_cannot_climb_is_a_failure_line_and_the_fleet_run_carries_on() {
    let d = tmpdir("fleet-climb");
    let r = repo();
    let small = r.join("pipelines/vehicles/pair_small_engine_2600nm.toml");
    let text_v = std::fs::read_to_string(&small).unwrap();
    let mut weak = String::new();
    for line in text_v.lines() {
        if let Some(rest) = line.strip_prefix("full_load = ") {
            let pts: Vec<Vec<f64>> = serde_json::from_str(rest).unwrap();
            let scaled: Vec<Vec<f64>> = pts.iter().map(|p| vec![p[0], p[1] * 0.04, p[2]]).collect();
            weak.push_str(&format!("full_load = {}\n", serde_json::to_string(&scaled).unwrap()));
        } else if line.starts_with("name = ") {
            weak.push_str("name = \"weak_engine\"\n");
        } else {
            weak.push_str(line);
            weak.push('\n');
        }
    }
    let wp = d.join("weak_engine.toml");
    std::fs::write(&wp, weak).unwrap();
    opcycle::sim::run::load_vehicle(&wp).unwrap_or_else(|e| panic!("the weak truck must load: {e}"));
    let p = small_pipeline(&d, 1, Some([small.as_path(), wp.as_path()]));
    let out = d.join("out");
    let o = opcycle(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()], None);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "partial, not a configuration error: {t}");
    let rep = report(&out);
    let f = rep["failures"].as_array().unwrap();
    let sims: Vec<&serde_json::Value> = f.iter().filter(|x| x["stage"] == "sim").collect();
    assert!(!sims.is_empty(), "{f:?}");
    assert_eq!(sims.len(), f.len(), "only sim runs fail: {f:?}");
    for x in &sims {
        let (input, reason) = (x["input"].as_str().unwrap(), x["reason"].as_str().unwrap());
        assert!(input.ends_with("@ weak_engine"), "{x}");
        let doc = input.split(" @ ").next().unwrap();
        assert!(reason.contains(doc) && doc.ends_with(".oc.mcap"), "the reason names the dOC file: {x}");
        assert!(reason.contains("cannot climb the") && reason.contains(" % grade at ") && reason.contains(" m: "), "and the point: {x}");
    }
    println!("{} weak-engine run(s) failed, e.g. {}", sims.len(), sims[0]["reason"]);
    // The other truck: every dOC of every set simulated.
    for c in rep["customers"].as_array().unwrap() {
        for s in c["sets"].as_array().unwrap() {
            let dist = s["fuel"]["distributions"].as_array().unwrap().iter().find(|x| x["vehicle"] == "pair_small_engine_2600nm").unwrap();
            assert_eq!(dist["n"].as_u64().unwrap(), 1, "{}: {dist}", s["set"]);
        }
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}
