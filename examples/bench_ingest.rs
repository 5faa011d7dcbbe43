//! Ingest benchmark: throughput relative to a bare `mcap::MessageStream` pass over the same file,
//! measured in the same run, and peak memory for a log and a ten-times-longer log.
//!
//! `cargo run --release --example bench_ingest -- [HOURS] [FACTOR]` (defaults 1 and 10). The
//! first log is generated with `opcycle gen-bench` settings (3.3 M CAN frames per hour) into a
//! temp dir; the long one replays it FACTOR times back to back, each copy shifted in time (the
//! truck is keyed off for 10 minutes between copies, so each copy is its own mission(s)).
//! Peak memory is the child process's VmHWM (peak resident set) after ingesting one file.
//!
//! A third argument FLEET (default 4) adds the several-logs case of issue 12: FLEET copies of the
//! first log, byte for byte except the log id in their identity metadata (patched in place, same
//! length, with the data-section CRC recomputed, so that they are distinct logs of one fleet),
//! ingested together by `ingest_all` (rayon over the files, all threads); the ratio is their
//! messages per second against a single-core bare `MessageStream` pass over one of them.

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

fn ingest_fleet(paths: &[PathBuf], out: &Path) -> f64 {
    let files: Vec<(PathBuf, Option<PathBuf>)> = paths.iter().map(|p| (p.clone(), None)).collect();
    let t = Instant::now();
    let rep = opcycle::ingest::ingest_all(&files, &opcycle::ingest::IngestConfig::default(), &[], out);
    let secs = t.elapsed().as_secs_f64();
    assert!(rep.failed.is_empty(), "{:?}", rep.failed);
    assert_eq!(rep.ingested.len(), paths.len());
    secs
}

/// CRC-32 (IEEE, as MCAP uses), bitwise: run once per copy, speed does not matter.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 };
        }
    }
    !c
}

/// A copy of `src` whose identity metadata's log id ends in `tag` instead of its last character
/// (same length, so every offset and index stays valid), with the data-section CRC of the
/// DataEnd record recomputed.
fn copy_with_log_id(src: &Path, tag: u8, dest: &Path) {
    if dest.exists() {
        return;
    }
    let mut b = std::fs::read(src).unwrap();
    let map = unsafe { memmap2::Mmap::map(&std::fs::File::open(src).unwrap()) }.unwrap();
    let summary = mcap::Summary::read(&map).unwrap().unwrap();
    let idx = summary.metadata_indexes.iter().find(|m| m.name == opcycle::mcapio::IDENTITY_METADATA).expect("an identity record");
    let rec = mcap::read::metadata(&map, idx).unwrap();
    let log_id = rec.metadata.get("log_id").expect("a log_id").clone();
    let (start, end) = (idx.offset as usize, (idx.offset + idx.length) as usize);
    let pos = b[start..end].windows(log_id.len()).position(|w| w == log_id.as_bytes()).expect("the log id in its record") + start;
    b[pos + log_id.len() - 1] = tag;
    // Footer: opcode, length, summary_start, summary_offset_start, summary_crc; then the magic.
    let footer = b.len() - 8 - 29;
    let summary_start = u64::from_le_bytes(b[footer + 9..footer + 17].try_into().unwrap()) as usize;
    let data_end = if summary_start == 0 { footer } else { summary_start } - 13;
    assert_eq!(b[data_end], mcap::records::op::DATA_END, "DataEnd record expected at {data_end}");
    let crc = crc32(&b[..data_end]);
    b[data_end + 9..data_end + 13].copy_from_slice(&crc.to_le_bytes());
    let tmp = dest.with_extension("tmp");
    std::fs::write(&tmp, &b).unwrap();
    std::fs::rename(tmp, dest).unwrap();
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
    if args.get(1).map(String::as_str) == Some("--fleet-child") {
        let paths: Vec<PathBuf> = args[3..].iter().map(PathBuf::from).collect();
        println!("{} {}", ingest_fleet(&paths, Path::new(&args[2])), peak_rss_kib());
        return;
    }
    let hours: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1.0);
    let factor: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let fleet: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(4);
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
    for (h, p) in [(hours, short.clone()), (hours * factor, long)] {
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
    if fleet > 0 {
        let copies: Vec<PathBuf> = (0..fleet)
            .map(|k| {
                let p = dir.join(format!("bench-{hours}h-fleet{k}.mcap"));
                copy_with_log_id(&short, b'a' + k as u8, &p);
                p
            })
            .collect();
        bare_pass(&copies[0]);
        let mut best_bare = f64::MAX;
        let mut best_fleet = f64::MAX;
        let mut n = 0;
        let mut rss = 0;
        for _ in 0..3 {
            let (k, tb) = bare_pass(&copies[0]);
            n = k;
            best_bare = best_bare.min(tb);
            let _ = std::fs::remove_dir_all(dir.join("out-fleet"));
            let out = std::process::Command::new(&args[0]).arg("--fleet-child").arg(dir.join("out-fleet")).args(&copies).output().unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let s = String::from_utf8_lossy(&out.stdout);
            let mut it = s.split_whitespace();
            best_fleet = best_fleet.min(it.next().unwrap().parse().unwrap());
            rss = rss.max(it.next().unwrap().parse::<u64>().unwrap());
        }
        println!(
            "fleet of {fleet} x {hours:.1} h logs ({} messages): ingest_all {:.3} s; one log's bare MessageStream pass {:.3} s (single core); throughput ratio fleet ingest / single-core bare {:.2}; peak RSS {:.1} MiB",
            fleet as u64 * n,
            best_fleet,
            best_bare,
            fleet as f64 * best_bare / best_fleet,
            rss as f64 / 1024.0
        );
    }
    println!(
        "peak memory ratio {:.1} h / {:.1} h: {:.2} (the log is {factor:.0} times longer)",
        rows[1].0,
        rows[0].0,
        rows[1].1 as f64 / rows[0].1 as f64
    );
}
