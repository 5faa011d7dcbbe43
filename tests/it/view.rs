//! `opcycle view` in the real Rerun tools: the whole chain on sample logs (ingest, classify,
//! estimate road, synth, sim) viewed as one recording that `rerun rrd verify` of the version
//! matching the crate (0.36.3, `OPCYCLE_VIEW_RERUN`, set by scripts/test.sh) accepts and whose
//! `rrd print` shows the distance timeline, the bar charts and the blueprint; and screenshots of the
//! real viewer (Xvfb + Mesa's software Vulkan) of a mission, a road sOC and a customer's matrix that
//! must show the plotted data in its colours (not a blank or uniform window).
//!
//! Without the cargo feature `view` only the refusal (exit 2, how to rebuild) is tested.
#![cfg_attr(not(feature = "view"), allow(dead_code))]

use std::path::{Path, PathBuf};
use std::process::Command;

fn opcycle() -> Command {
    Command::new(env!("CARGO_BIN_EXE_opcycle"))
}

#[cfg(not(feature = "view"))]
#[test]
fn view_without_the_feature_says_how_to_rebuild() {
    let out = opcycle().args(["view", "nothing.mcap"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features view"), "{err}");
}

/// Runs `opcycle <args>` and returns stdout, failing with its output otherwise.
fn run_ok(args: &[&str]) -> String {
    let out = opcycle().args(args).env("CI", "1").output().unwrap();
    assert!(out.status.success(), "opcycle {args:?}: {}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The sample chain for one customer: `<dir>/{oc,bev,soc,doc,sim}`.
fn sample_chain(dir: &Path) {
    let logs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample_logs/nordic-gravel");
    let s = |p: &str| dir.join(p).display().to_string();
    run_ok(&["ingest", &logs.display().to_string(), "--out", &s("oc")]);
    run_ok(&["classify", &s("oc"), "--out", &s("bev")]);
    run_ok(&["estimate", "road", &s("oc"), "--out", &s("soc"), "--pooled", "fleet"]);
    let reference = std::fs::read_dir(dir.join("oc/nordic-gravel/NG-R02"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with(".oc.mcap"))
        .unwrap();
    run_ok(&[
        "synth",
        "--road",
        &s("soc/fleet.road.soc.json"),
        "--reference",
        &reference.display().to_string(),
        "-n",
        "2",
        "--seed",
        "1",
        "--out",
        &s("doc"),
    ]);
    let veh = |n: &str| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/vehicles").join(n).display().to_string();
    run_ok(&[
        "sim",
        &s("doc"),
        "--vehicle",
        &veh("pair_large_engine_3550nm.toml"),
        "--vehicle",
        &veh("pair_small_engine_2600nm.toml"),
        "--out",
        &s("sim"),
    ]);
}

#[cfg(feature = "view")]
fn view_rerun() -> PathBuf {
    PathBuf::from(std::env::var("OPCYCLE_VIEW_RERUN").unwrap_or_else(|_| {
        let home = std::env::var("HOME").unwrap_or_default();
        format!("{home}/.cache/opcycle-rerun-venv/bin/rerun")
    }))
}

#[cfg(feature = "view")]
fn rerun_cli(args: &[&str]) -> String {
    let r = view_rerun();
    let out = Command::new(&r).args(args).env("CI", "1").output().unwrap_or_else(|e| {
        panic!(
            "cannot run {} ({e}): run the tests through scripts/test.sh, which installs rerun-sdk==0.36.3 (tests/python/requirements-view.txt)",
            r.display()
        )
    });
    assert!(out.status.success(), "rerun {args:?} failed:\n{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let v = Command::new(&r).arg("--version").env("CI", "1").output().unwrap();
    assert!(String::from_utf8_lossy(&v.stdout).contains("0.36.3"), "{} is not rerun 0.36.3, the crate's version", r.display());
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[cfg(feature = "view")]
#[test]
fn the_whole_chain_views_as_one_recording_that_rerun_accepts() {
    let dir = crate::support::tmpdir("view-chain");
    sample_chain(&dir);
    // The MCAP outputs encode no index or parameter as a log time (the 1970 axis in Rerun): every
    // message of the matrix and of the fuel distributions is at a real time (after 1990), the matrix
    // at its "as of" time, each run at its dOC's start.
    let y1990_ns = 631_152_000u64 * 1_000_000_000;
    for (f, min_msgs) in [(dir.join("bev/nordic-gravel/mission-matrix.mcap"), 8), (dir.join("sim/fuel-distribution.mcap"), 4)] {
        let d = opcycle::mcapio::dump::read_all(&f).unwrap();
        let times: Vec<u64> = d.series.values().flatten().map(|m| m.0).chain(d.logs.values().flatten().map(|l| l.t_ns)).collect();
        assert!(times.len() >= min_msgs, "{}: {} messages", f.display(), times.len());
        assert!(times.iter().all(|&t| t > y1990_ns), "{}: a log time before 1990: {:?}", f.display(), times.iter().min());
    }
    let m = opcycle::mcapio::dump::read_all(&dir.join("bev/nordic-gravel/mission-matrix.mcap")).unwrap();
    let as_of: u64 = m.metadata["opcycle.matrix"]["as_of_ns"].parse().unwrap();
    let counts = &m.series["/matrix/count/p_flat"];
    assert_eq!(counts.len(), 1, "one message holding every cell");
    assert_eq!(counts[0].0, as_of);
    let nd = m.metadata["opcycle.matrix"]["distance_labels"].split('|').count();
    let nt = m.metadata["opcycle.matrix"]["duration_labels"].split('|').count();
    assert_eq!(counts[0].1.len(), nd * nt);
    let total: f64 = ["flat", "p_flat", "hilly", "v_hilly"].iter().map(|c| m.series[&format!("/matrix/count/{c}")][0].1.iter().sum::<f64>()).sum();
    assert_eq!(total.to_string(), m.metadata["opcycle.matrix"]["classified"]);
    assert!(!m.metadata["opcycle.matrix"]["mode_cells"].is_empty() && !m.metadata["opcycle.matrix"]["references"].is_empty());

    let rrd = dir.join("all.rrd");
    let out = run_ok(&["view", &dir.display().to_string(), "--save", &rrd.display().to_string()]);
    // Every kind of file was recognised, nothing failed.
    for kind in ["mission OC (ingest)", "bird's-eye view", "mission matrix", "road sOC", "mission OC (synth)", "sim run", "fuel distribution"] {
        assert!(out.contains(kind), "no {kind} in:\n{out}");
    }
    assert!(!out.contains("FAIL"), "{out}");
    rerun_cli(&["rrd", "verify", &rrd.display().to_string()]);
    let printed = rerun_cli(&["rrd", "print", "-vv", &rrd.display().to_string()]);
    for want in [
        "index_name: distance",
        "index_name: time",
        "BarChart",
        "GeoLineStrings",
        "GeoPoints",
        "SeriesLines",
        "TextDocument",
        "ContainerBlueprint",
        "ViewBlueprint",
        "TimePanelBlueprint",
    ] {
        assert!(printed.contains(want), "rrd print shows no {want}:\n{}", &printed[..printed.len().min(4000)]);
    }
    // --stage keeps only that stage's files; a raw log named directly is refused (exit 1 with files,
    // 2 when nothing is left).
    let only = run_ok(&["view", &dir.display().to_string(), "--stage", "classify", "--save", &dir.join("c.rrd").display().to_string()]);
    assert!(only.contains("mission matrix") && !only.contains("road sOC"), "{only}");
    let raw = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample_logs/nordic-gravel/NG-R02/ng-r02-20240506.mcap");
    let o = opcycle().args(["view", &raw.display().to_string(), "--save", &dir.join("r.rrd").display().to_string()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("raw truck logs need `opcycle ingest` first"));
    assert!(!dir.join("r.rrd").exists());
}

/// Pixel statistics of a PNG: (distinct colours, share of the most common colour, pixels near each
/// of `colours` within 12 per channel), by pillow in the view venv.
#[cfg(feature = "view")]
fn png_stats(png: &Path, colours: &[[u8; 3]]) -> (usize, f64, Vec<usize>) {
    let py = view_rerun().with_file_name("python");
    let script = r#"
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB")
px = list(im.getdata())
from collections import Counter
c = Counter(px)
want = [tuple(int(x) for x in w.split(",")) for w in sys.argv[2:]]
near = [sum(n for p, n in c.items() if all(abs(p[i] - w[i]) <= 12 for i in range(3))) for w in want]
print(len(c), c.most_common(1)[0][1] / len(px), " ".join(str(n) for n in near))
"#;
    let mut cmd = Command::new(&py);
    cmd.arg("-c").arg(script).arg(png);
    for c in colours {
        cmd.arg(format!("{},{},{}", c[0], c[1], c[2]));
    }
    let out = cmd.output().unwrap_or_else(|e| panic!("{}: {e}", py.display()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = String::from_utf8_lossy(&out.stdout);
    let f: Vec<&str> = s.split_whitespace().collect();
    assert_eq!(f.len(), 2 + colours.len(), "{s}");
    (f[0].parse().unwrap(), f[1].parse().unwrap(), f[2..].iter().map(|x| x.parse().unwrap()).collect())
}

#[cfg(feature = "view")]
#[test]
fn the_viewer_renders_a_mission_a_road_soc_and_a_matrix() {
    use std::time::{Duration, Instant};
    let Some(xvfb) = ["/usr/bin/Xvfb", "/usr/local/bin/Xvfb"].iter().map(PathBuf::from).find(|p| p.exists()) else {
        eprintln!(
            "SKIP the_viewer_renders_a_mission_a_road_soc_and_a_matrix: no Xvfb (apt-get install xvfb mesa-vulkan-drivers; scripts/test.sh does it as root)"
        );
        return;
    };
    let dir = crate::support::tmpdir("view-shots");
    sample_chain(&dir);
    let find = |sub: &str, suffix: &str| -> PathBuf {
        let mut stack = vec![dir.join(sub)];
        while let Some(d) = stack.pop() {
            let mut es: Vec<PathBuf> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().path()).collect();
            es.sort();
            for p in es {
                if p.is_dir() {
                    stack.push(p);
                } else if p.to_string_lossy().ends_with(suffix) {
                    return p;
                }
            }
        }
        panic!("no {suffix} under {sub}")
    };
    // Lines in the colours of view::scene::colour: blue observed, orange limit, red fit, green
    // draws. The viewer fills bars at 3/4 of their colour: the matrix's mode cells (yellow) and the
    // per-class bars of the classes the nordic-gravel missions have (FLAT green, P-FLAT blue).
    let (blue, orange, red, green) = ([31, 119, 180], [255, 127, 14], [214, 39, 40], [44, 160, 44]);
    let bar = |c: [u8; 3]| c.map(|x| (f64::from(x) * 0.75).round() as u8);
    let cases: [(&str, PathBuf, Vec<[u8; 3]>); 3] = [
        ("mission", find("oc", ".oc.mcap"), vec![blue, orange]),
        ("road-soc", find("soc", ".m0.road.soc.mcap"), vec![blue, red, green]),
        ("matrix", find("bev", "mission-matrix.mcap"), vec![bar([250, 210, 0]), bar(green), bar(blue)]),
    ];
    // A display of our own (the tests run in parallel with other sessions' tests).
    let display = format!(":{}", 200 + std::process::id() % 500);
    let mut x = Command::new(&xvfb).args([display.as_str(), "-screen", "0", "1600x1000x24", "-nolisten", "tcp"]).spawn().unwrap();
    let sock = PathBuf::from(format!("/tmp/.X11-unix/X{}", &display[1..]));
    let t0 = Instant::now();
    while !sock.exists() && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(100));
    }
    let shots = std::env::var("OPCYCLE_VIEW_SHOTS").ok().map(PathBuf::from);
    let mut failures = Vec::new();
    for (name, file, colours) in &cases {
        let rrd = dir.join(format!("{name}.rrd"));
        run_ok(&["view", &file.display().to_string(), "--save", &rrd.display().to_string()]);
        let png = dir.join(format!("view-{name}.png"));
        let home = dir.join(format!("home-{name}"));
        std::fs::create_dir_all(&home).unwrap();
        let out = Command::new(view_rerun())
            .args(["--bind", "127.0.0.1", "--port", "auto", "--window-size", "1600x1000", "--screenshot-to"])
            .arg(&png)
            .arg(&rrd)
            .env("DISPLAY", &display)
            // Warnings (software rasteriser, "inside a Docker container") become toasts over the
            // views: errors only.
            .env("RUST_LOG", "error")
            .env("CI", "1")
            .env("HOME", &home)
            .env("XDG_DATA_HOME", home.join(".local/share"))
            .env("XDG_CONFIG_HOME", home.join(".config"))
            .output()
            .unwrap();
        if !png.exists() {
            failures.push(format!("{name}: no screenshot ({})\n{}", out.status, String::from_utf8_lossy(&out.stderr)));
            continue;
        }
        let (distinct, top, near) = png_stats(&png, colours);
        eprintln!("{name}: {} distinct colours, most common {:.1} %, series pixels {near:?}: {}", distinct, top * 100.0, png.display());
        // A blank, black or uniform window has a handful of colours and one that covers it; a
        // rendered layout with plots has hundreds to thousands (antialiased lines, text) and each
        // expected series colour on at least 1000 pixels (the 3200x2000 screenshot of a 1600x1000
        // window: a plotted line is thousands, a bar tens of thousands; the legend's colour dots and
        // the viewer's notification icons are a few hundred at most, so they alone do not pass).
        if distinct < 500 || top > 0.9 || near.iter().any(|&n| n < 1000) {
            failures.push(format!("{name}: looks blank: {distinct} colours, top {top:.3}, series pixels {near:?} ({})", png.display()));
        }
        if let Some(d) = &shots {
            std::fs::copy(&png, d.join(format!("view-{name}.png"))).unwrap();
        }
    }
    let _ = x.kill();
    let _ = x.wait();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
