//! Ingest benchmark: throughput relative to a bare `mcap::MessageStream` pass over the same file,
//! measured in the same run, and peak memory for a log and a ten-times-longer log.
//!
//! `cargo run --release --example bench_ingest -- [HOURS] [FACTOR]` (defaults 1 and 10). The
//! first log is generated with `opcycle gen-bench` settings (3.3 M CAN frames per hour) into a
//! temp dir; the long one replays it FACTOR times back to back, each copy shifted in time (the
//! truck is keyed off for 10 minutes between copies, so each copy is its own mission(s)).
//! Peak memory is the child process's VmHWM (peak resident set) after ingesting one file.

use std::path::{Path, PathBuf};
use std::time::Instant;

fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse().ok()))
        .unwrap_or(0)
}

fn bare_pass(path: &Path) -> (u64, f64) {
    let t = Instant::now();
    let file = std::fs::File::open(path).unwrap();
    let map = unsafe { memmap2::Mmap::map(&file) }.unwrap();
    let mut n = 0u64;
    let mut bytes = 0u64;
    for m in mcap::MessageStream::new(&map).unwrap() {
        let m = m.unwrap();
        n += 1;
        bytes += m.data.len() as u64;
    }
    std::hint::black_box(bytes);
    (n, t.elapsed().as_secs_f64())
}

fn ingest(path: &Path, out: &Path) -> f64 {
    let t = Instant::now();
    let rep = opcycle::ingest::ingest_file(path, None, &opcycle::ingest::IngestConfig::default(), &[], out).unwrap();
    std::hint::black_box(rep.missions.len());
    t.elapsed().as_secs_f64()
}

fn generate(hours: f64, dir: &Path) -> PathBuf {
    let lib = opcycle::samplegen::run::load_library(&opcycle::io::data::data_dir()).unwrap();
    let path = dir.join(format!("bench-{hours}h.mcap"));
    if !path.exists() {
        let spec = opcycle::samplegen::bench_log(hours * 3600.0);
        opcycle::samplegen::run::write_generated(&spec, &lib, &path, opcycle::mcapio::rawlog::GnssEncoding::NavSatFix).unwrap();
    }
    path
}

fn repeat(src: &Path, factor: usize, dest: &Path) {
    if dest.exists() {
        return;
    }
    let file = std::fs::File::open(src).unwrap();
    let map = unsafe { memmap2::Mmap::map(&file) }.unwrap();
    let summary = mcap::Summary::read(&map).unwrap().unwrap();
    let span = summary.stats.as_ref().map(|s| s.message_end_time - s.message_start_time).unwrap() + 600_000_000_000;
    let tmp = dest.with_extension("tmp");
    let out = std::io::BufWriter::new(std::fs::File::create(&tmp).unwrap());
    let mut w = mcap::WriteOptions::new().emit_message_indexes(false).compression_threads(0).create(out).unwrap();
    if let Some(m) = mcap::read::LinearReader::new(&map).unwrap().find_map(|r| match r.ok()? {
        mcap::records::Record::Metadata(m) => Some(m),
        _ => None,
    }) {
        w.write_metadata(&m).unwrap();
    }
    for k in 0..factor as u64 {
        for m in mcap::MessageStream::new(&map).unwrap() {
            let mut m = m.unwrap();
            m.log_time += k * span;
            m.publish_time += k * span;
            w.write(&m).unwrap();
        }
    }
    w.finish().unwrap();
    drop(w);
    std::fs::rename(tmp, dest).unwrap();
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--child") {
        let path = PathBuf::from(&args[2]);
        let secs = ingest(&path, Path::new(&args[3]));
        println!("{secs} {}", peak_rss_kib());
        return;
    }
    let hours: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1.0);
    let factor: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let dir = std::env::temp_dir().join("opcycle-bench-ingest");
    std::fs::create_dir_all(&dir).unwrap();
    let child = |p: &Path| -> (f64, u64) {
        let out = std::process::Command::new(&args[0]).arg("--child").arg(p).arg(dir.join("out")).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let s = String::from_utf8_lossy(&out.stdout);
        let mut it = s.split_whitespace();
        (it.next().unwrap().parse().unwrap(), it.next().unwrap().parse().unwrap())
    };
    println!("ingest benchmark ({} threads available)", std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let mut rows = Vec::new();
    let short = generate(hours, &dir);
    let long = dir.join(format!("bench-{hours}h-x{factor}.mcap"));
    repeat(&short, factor as usize, &long);
    for (h, p) in [(hours, short), (hours * factor, long)] {
        let size = std::fs::metadata(&p).unwrap().len();
        // Warm the page cache, then alternate bare and ingest passes; report the best of three.
        bare_pass(&p);
        let mut best_bare = f64::MAX;
        let mut best_ing = f64::MAX;
        let mut n = 0;
        let mut rss = 0;
        for _ in 0..3 {
            let (k, tb) = bare_pass(&p);
            n = k;
            best_bare = best_bare.min(tb);
            let (ti, r) = child(&p);
            best_ing = best_ing.min(ti);
            rss = rss.max(r);
        }
        println!(
            "{h:>5.1} h: {:.1} MB, {n} messages; bare MessageStream {:.3} s ({:.2} M msg/s); ingest {:.3} s ({:.2} M msg/s); throughput ratio ingest/bare {:.2}; peak RSS {:.1} MiB",
            size as f64 / 1e6,
            best_bare,
            n as f64 / best_bare / 1e6,
            best_ing,
            n as f64 / best_ing / 1e6,
            best_bare / best_ing,
            rss as f64 / 1024.0
        );
        rows.push((h, rss));
    }
    println!(
        "peak memory ratio {:.1} h / {:.1} h: {:.2} (the log is {factor:.0} times longer)",
        rows[1].0,
        rows[0].0,
        rows[1].1 as f64 / rows[0].1 as f64
    );
}
