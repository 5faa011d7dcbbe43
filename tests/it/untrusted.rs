//! Untrusted fleet logs (issue 9): identities from a customer's metadata never lead outside
//! `--out`, two inputs never claim the same output, and an interrupted run leaves no temporary or
//! partial file. Each case runs the released binary as a user would.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::logs::{Script, records, write_log};
use crate::support::tmpdir;

fn opcycle() -> Command {
    Command::new(env!("CARGO_BIN_EXE_opcycle"))
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() { v.extend(walk(&p)) } else { v.push(p) }
        }
    }
    v.sort();
    v
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{cmd:?} failed:\n{text}");
    text
}

fn log_with_identity(path: &Path, customer: &str, vehicle: &str, log: &str) {
    let s = Script { identity: Some((customer.into(), vehicle.into(), log.into())), ..Default::default() };
    write_log(path, &s, &records(&s));
}

#[test]
fn hostile_identities_stay_inside_out_through_every_command() {
    let root = tmpdir("hostile");
    // Deep enough that "../../../../escaped" from <out>/<customer>/<vehicle> would still land in root.
    let base = root.join("a/b/c/d");
    let logs = base.join("logs");
    let cases = [("../../../../escaped", "..", "log-1"), ("/etc", "CON", "../../x"), ("nul\0c", ".", "a/b")];
    for (k, (c, v, l)) in cases.iter().enumerate() {
        log_with_identity(&logs.join(format!("in{k}.mcap")), c, v, l);
    }
    let (oc, bev, soc) = (base.join("oc"), base.join("bev"), base.join("soc"));
    run_ok(opcycle().arg("ingest").arg(&logs).arg("--out").arg(&oc));
    run_ok(opcycle().arg("classify").arg(&oc).arg("--out").arg(&bev));
    run_ok(opcycle().arg("estimate").arg("road").arg(&oc).arg("--out").arg(&soc).arg("--pooled").arg("fleet"));
    // synth names its dOCs after the sOC's mission name (here the hostile log id "a/b").
    let doc = base.join("doc");
    let soc_a = soc.join("nul%00c").join("%2E").join("a%2Fb.m0.road.soc.json");
    run_ok(opcycle().arg("synth").arg("--road").arg(&soc_a).arg("-n").arg("1").arg("--seed").arg("1").arg("--out").arg(&doc));
    let synth_files = walk(&doc);
    assert!(synth_files.iter().any(|f| f.to_string_lossy().ends_with(".oc.mcap")), "{synth_files:#?}");
    assert!(synth_files.iter().all(|f| opcycle::io::paths::is_within(&doc, f)), "{synth_files:#?}");
    let files: Vec<PathBuf> = walk(&root).into_iter().filter(|f| !f.starts_with(&doc)).collect();
    let mut per_out = [0usize; 3];
    for f in &files {
        let inside = [&oc, &bev, &soc].iter().position(|o| opcycle::io::paths::is_within(o, f));
        match inside {
            Some(i) => per_out[i] += 1,
            None => assert!(f.starts_with(&logs), "{} was written outside every --out", f.display()),
        }
    }
    // Each log has 2 missions (the default script splits at its key-off): 3 logs x 2 missions, a
    // .bev.mcap each plus the customer tables, a road sOC JSON + MCAP each plus the pool.
    assert!(per_out[0] == 7 && per_out[1] >= 6 && per_out[2] >= 12, "outputs per stage: {per_out:?}\n{files:#?}");
    // The escaped names are the documented ones, one folder level each.
    let c0 = oc.join("%2E.%2F..%2F..%2F..%2Fescaped").join("%2E%2E");
    assert!(c0.join("log-1.m0.oc.mcap").is_file(), "{files:#?}");
    assert!(oc.join("%2Fetc").join("%43ON").join("%2E.%2F..%2Fx.m0.oc.mcap").is_file(), "{files:#?}");
    assert!(bev.join("%2E.%2F..%2F..%2F..%2Fescaped").join("mission-matrix.mcap").is_file(), "{files:#?}");
    assert!(soc.join("nul%00c").join("%2E").join("a%2Fb.m0.road.soc.json").is_file(), "{files:#?}");
    assert!(!root.join("escaped").exists() && !root.join("a/escaped").exists());
}

#[test]
fn inputs_with_the_same_identity_fail_before_anything_is_written() {
    let dir = tmpdir("dup-identity");
    let logs = dir.join("logs");
    for k in 0..4 {
        log_with_identity(&logs.join(format!("copy{k}.mcap")), "acme", "truck-7", "log-1");
    }
    log_with_identity(&logs.join("other.mcap"), "acme", "truck-7", "log-2");
    // Identities that differ only in characters the old rule replaced must not collide either.
    log_with_identity(&logs.join("space.mcap"), "acme", "truck 8", "log-1");
    log_with_identity(&logs.join("underscore.mcap"), "acme", "truck_8", "log-1");
    let out = dir.join("out");
    let res = opcycle().arg("ingest").arg(&logs).arg("--out").arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(1), "some inputs failed: exit 1\n{stderr}");
    for k in 0..4 {
        let line = stderr.lines().find(|l| l.contains(&format!("copy{k}.mcap:"))).unwrap_or_else(|| panic!("no failure line for copy{k}:\n{stderr}"));
        assert!(line.starts_with("FAIL") && line.contains("acme/truck-7/log-1 is also claimed by"), "{line}");
        for j in (0..4).filter(|&j| j != k) {
            assert!(line.contains(&format!("copy{j}.mcap")), "copy{k}'s line names copy{j}: {line}");
        }
    }
    let written: Vec<String> = walk(&out).iter().map(|p| p.strip_prefix(&out).unwrap().display().to_string()).collect();
    let missions: Vec<&String> = written.iter().filter(|p| p.ends_with(".oc.mcap")).collect();
    assert_eq!(
        missions,
        [
            "acme/truck%208/log-1.m0.oc.mcap",
            "acme/truck%208/log-1.m1.oc.mcap",
            "acme/truck-7/log-2.m0.oc.mcap",
            "acme/truck-7/log-2.m1.oc.mcap",
            "acme/truck_8/log-1.m0.oc.mcap",
            "acme/truck_8/log-1.m1.oc.mcap",
        ],
        "{written:#?}"
    );
    assert!(written.iter().all(|p| !p.contains(".tmp-")), "{written:#?}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("ingest-report.json")).unwrap()).unwrap();
    assert_eq!(report["failed"].as_array().unwrap().len(), 4);
    assert_eq!(report["ingested"].as_array().unwrap().len(), 3);
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_temporary_or_partial_file() {
    let dir = tmpdir("interrupt");
    let dest = dir.join("out/long.mcap");
    // Ten hours of driving: about a minute of writing, so the signal arrives mid-file.
    let mut child = opcycle().arg("gen-bench").arg("--out").arg(&dest).arg("--duration-s").arg("36000").spawn().unwrap();
    let t0 = std::time::Instant::now();
    let tmp = loop {
        if let Some(t) = walk(&dir.join("out")).into_iter().find(|p| p.to_string_lossy().contains(".tmp-")) {
            break t;
        }
        assert!(t0.elapsed().as_secs() < 120, "no temporary file appeared in 120 s");
        assert!(child.try_wait().unwrap().is_none(), "gen-bench ended before it could be interrupted");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    // Let it write some of the file, then Ctrl-C.
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(std::fs::metadata(&tmp).map(|m| m.len() > 0).unwrap_or(false), "the temporary file is being written");
    let killed = Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "exit code after Ctrl-C: {status:?}");
    let left = walk(&dir);
    assert!(left.is_empty(), "files left after Ctrl-C: {left:#?}");
}
