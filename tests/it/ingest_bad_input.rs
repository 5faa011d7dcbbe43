//! Bad input: each case gives a clear error naming the file (and topic/time), or a documented
//! recovery with a warning; never a panic, never a half-written output.

use crate::support::logs as common;

use std::path::Path;

use common::*;
use opcycle::ingest::config::DecodedMapping;
use opcycle::ingest::{IngestConfig, IngestError, discover, ingest_all, ingest_file};
use opcycle::mcapio::ros2;
use opcycle::mcapio::write::{OutMcap, OutOptions};
use opcycle::oc::{EventKind, GnssFix};

fn good_log(dir: &Path, opts: OutOptions) -> std::path::PathBuf {
    log_with(dir, opts, &Script::default(), "in/log-1.mcap")
}

/// Writes the script's log with the given MCAP options (no identity metadata).
fn log_with(dir: &Path, opts: OutOptions, s: &Script, rel: &str) -> std::path::PathBuf {
    let recs = records(s);
    let p = dir.join(rel);
    let mut out = OutMcap::create(&p, opts).unwrap();
    let can = out.ros2_channel("/can0/frames", ros2::CAN_FRAME).unwrap();
    let gnss = out.ros2_channel("/gnss/fix", ros2::NAV_SAT_FIX).unwrap();
    for r in &recs {
        match r {
            Rec::Can(f) => out.write(can, f.t_ns, &ros2::encode_can_frame(f)).unwrap(),
            Rec::Fix(f) => out.write(gnss, f.t_ns, &ros2::encode_nav_sat_fix(f, "gnss")).unwrap(),
        }
    }
    out.finish().unwrap();
    p
}

fn no_temp_files(dir: &Path) {
    for e in walk(dir) {
        assert!(!e.file_name().unwrap().to_string_lossy().contains(".tmp-"), "temp file left: {}", e.display());
    }
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() { v.extend(walk(&p)) } else { v.push(p) }
        }
    }
    v
}

fn cfg() -> IngestConfig {
    IngestConfig::default()
}

#[test]
fn truncated_file_recovers_with_a_warning() {
    let dir = tmpdir("trunc");
    let p = good_log(&dir, OutOptions::default());
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let rep = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap();
    assert!(rep.warnings.iter().any(|w| w.contains("file ends inside a record") && w.contains("log-1.mcap")), "{:?}", rep.warnings);
    assert!(!rep.missions.is_empty());
    no_temp_files(&dir);
}

#[test]
fn file_cut_before_any_message_is_an_error_naming_the_file() {
    let dir = tmpdir("trunc0");
    let p = good_log(&dir, OutOptions::default());
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..40]).unwrap();
    let err = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap_err();
    assert!(err.to_string().contains("log-1.mcap"), "{err}");
    assert!(matches!(err, IngestError::NoData { .. }), "{err:?}");
    std::fs::write(&p, b"not an mcap").unwrap();
    let err = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap_err();
    assert!(err.to_string().contains("not an MCAP file"), "{err}");
}

#[test]
fn logger_that_died_without_summary_is_read_to_its_last_chunk() {
    let dir = tmpdir("nosummary");
    let p = good_log(&dir, OutOptions::default());
    let bytes = std::fs::read(&p).unwrap();
    // Footer: opcode(1) len(8) summary_start(8) summary_offset_start(8) crc(4), then magic(8).
    let footer = &bytes[bytes.len() - 8 - 29..bytes.len() - 8];
    let summary_start = u64::from_le_bytes(footer[9..17].try_into().unwrap()) as usize;
    // Cut the DataEnd record (13 bytes) and everything after it.
    std::fs::write(&p, &bytes[..summary_start - 13]).unwrap();
    let rep = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap();
    assert!(rep.warnings.iter().any(|w| w.contains("no summary")), "{:?}", rep.warnings);
    assert_eq!(rep.missions.len(), 2, "all chunks were complete: both missions survive");
}

#[test]
fn flipped_bit_is_caught_by_the_crc_compressed_or_not() {
    for zstd in [true, false] {
        let dir = tmpdir(&format!("flip{zstd}"));
        let p = good_log(&dir, OutOptions { zstd, message_indexes: true, zstd_level: 3 });
        let mut bytes = std::fs::read(&p).unwrap();
        let k = bytes.len() / 3;
        bytes[k] ^= 0x10;
        std::fs::write(&p, &bytes).unwrap();
        let err = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, IngestError::Mcap(_)), "{err:?}");
        assert!(msg.contains("log-1.mcap") && msg.contains("corrupt"), "{msg}");
        assert!(walk(&dir.join("out")).is_empty(), "no output for a corrupt file");
    }
}

#[test]
fn unknown_schemas_are_ignored_and_listed_missing_topics_are_an_error() {
    let dir = tmpdir("unknown");
    let p = dir.join("in/odd.mcap");
    let mut out = OutMcap::create(&p, OutOptions::default()).unwrap();
    let ch = out.json_channel("/weird", "acme.Weird", "{}").unwrap();
    for i in 0..10 {
        out.write(ch, T0_NS + i * 1_000_000_000, br#"{"x": 1}"#).unwrap();
    }
    out.finish().unwrap();
    let err = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, IngestError::NoData { .. }));
    assert!(msg.contains("odd.mcap") && msg.contains("/weird (acme.Weird)") && msg.contains("CCVS1"), "{msg}");
}

#[test]
fn nan_and_out_of_range_values_are_skipped_with_a_warning() {
    let dir = tmpdir("nan");
    let p = dir.join("in/decoded.mcap");
    let mut out = OutMcap::create(&p, OutOptions::default()).unwrap();
    let ch = out.json_channel("/vehicle/state", "acme.State", "{}").unwrap();
    let gnss = out.ros2_channel("/gnss/fix", ros2::NAV_SAT_FIX).unwrap();
    for i in 0..600u64 {
        let t = T0_NS + i * 1_000_000_000;
        let v = match i {
            100 => "NaN".to_string(), // not JSON: undecodable
            200 => "null".to_string(),
            300 => "900".to_string(), // 900 km/h: out of range
            _ => "72".to_string(),
        };
        out.write(ch, t, format!(r#"{{"speed": {{"kmh": {v}}}}}"#).as_bytes()).unwrap();
        let fix = GnssFix {
            t_ns: t,
            lat_deg: if i == 400 { f64::NAN } else { LAT0 + 20.0 * i as f64 / 111_195.0 },
            lon_deg: LON0,
            alt_m: 50.0,
            valid: true,
            horiz_std_m: 2.0,
        };
        out.write(gnss, t, &ros2::encode_nav_sat_fix(&fix, "gnss")).unwrap();
    }
    out.finish().unwrap();
    let mut c = cfg();
    c.decoded.push(DecodedMapping {
        topic: "/vehicle/state".into(),
        field: "speed.kmh".into(),
        signal: "wheel_speed_mps".into(),
        unit: "km/h".into(),
        scale: 1.0,
    });
    c.validate().unwrap();
    let rep = ingest_file(&p, Some(&dir.join("in")), &c, &[], &dir.join("out")).unwrap();
    let st = &rep.topics["/vehicle/state"];
    assert_eq!((st.undecodable, st.not_available, st.out_of_range), (1, 1, 1), "{st:?}");
    assert_eq!(rep.topics["/gnss/fix"].out_of_range, 1);
    assert!(rep.warnings.iter().any(|w| w.contains("/vehicle/state") && w.contains("log time 1700000100.000 s")), "{:?}", rep.warnings);
    // 599 s at 20 m/s (bins with a dropped sample still integrate across the 1 s gap limit).
    let d: f64 = rep.missions.iter().map(|m| m.distance_m).sum();
    assert!((d - 11_980.0).abs() < 60.0, "{d}");
}

#[test]
fn time_going_backwards_is_dropped_and_named() {
    let dir = tmpdir("backwards");
    let s = Script::default();
    let mut recs = records(&s);
    // A block of CAN frames re-sent with times 100 s in the past (a logger clock glitch).
    let glitch: Vec<Rec> = recs[20_000..20_500]
        .iter()
        .filter_map(|r| match r {
            Rec::Can(f) => Some(Rec::Can(opcycle::oc::CanFrame { t_ns: f.t_ns - 100_000_000_000, ..*f })),
            Rec::Fix(_) => None,
        })
        .collect();
    // The count is of decoded samples (one per signal a frame carries), each older than its signal's newest.
    let mut decoded = Vec::new();
    let n_glitch: u64 = glitch
        .iter()
        .map(|r| {
            let Rec::Can(f) = r else { return 0 };
            decoded.clear();
            opcycle::formats::can::j1939::decode_frame(f, &mut decoded);
            decoded.iter().filter(|(_, v)| matches!(v, opcycle::formats::can::j1939::SpnValue::Value(_))).count() as u64
        })
        .sum();
    let tail = recs.split_off(20_500);
    recs.extend(glitch);
    recs.extend(tail);
    let p = dir.join("in/log-1.mcap");
    write_log(&p, &s, &recs);
    let rep = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap();
    let st = &rep.topics["/can0/frames"];
    // Every sample of the re-sent frames is 100 s older than its signal's newest: exactly those are dropped.
    assert!(n_glitch > 100, "{n_glitch}");
    assert_eq!(st.backwards, n_glitch, "{st:?}");
    assert!(rep.warnings.iter().any(|w| w.contains("/can0/frames") && w.contains("time-going-backwards")), "{:?}", rep.warnings);
    let a = opcycle::mcapio::contract::read_mission(&rep.missions[0].output).unwrap();
    assert!((a.summary.distance_m - 12_000.0).abs() < 30.0, "distance unaffected: {}", a.summary.distance_m);
}

#[test]
fn gnss_jumps_are_rejected_and_reported() {
    let dir = tmpdir("jump");
    let s = Script::default();
    let mut recs = records(&s);
    let mut n = 0;
    for r in recs.iter_mut() {
        if let Rec::Fix(f) = r {
            n += 1;
            if n == 200 || n == 201 {
                f.lon_deg += 400.0 / (111_195.0 * LAT0.to_radians().cos());
            }
        }
    }
    let p = dir.join("in/log-1.mcap");
    write_log(&p, &s, &recs);
    let rep = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap();
    assert!(rep.warnings.iter().any(|w| w.contains("2 fixes rejected as jumps")), "{:?}", rep.warnings);
    let a = opcycle::mcapio::contract::read_mission(&rep.missions[0].output).unwrap();
    assert_eq!(a.events.iter().filter(|e| e.kind == EventKind::GnssJump).count(), 2);
    assert!((a.summary.distance_gnss_m - 12_000.0).abs() < 120.0, "jumps not in the track length: {}", a.summary.distance_gnss_m);
}

#[test]
fn a_fleet_run_reports_the_bad_file_and_carries_on() {
    let dir = tmpdir("fleet");
    let good = good_log(&dir, OutOptions::default());
    let bad = dir.join("in/broken.mcap");
    std::fs::write(&bad, b"\x89MCAP0\r\ngarbage garbage garbage").unwrap();
    let files = discover(&[dir.join("in")]).unwrap();
    assert_eq!(files.len(), 2);
    let rep = ingest_all(&files, &cfg(), &[], &dir.join("out"));
    assert_eq!(rep.ingested.len(), 1);
    assert_eq!(rep.ingested[0].input, good);
    assert_eq!(rep.failed.len(), 1);
    assert!(rep.failed[0].1.contains("broken.mcap"), "{}", rep.failed[0].1);
}

#[test]
fn unwritable_output_is_an_error_and_leaves_nothing_behind() {
    let dir = tmpdir("unwritable");
    let p = good_log(&dir, OutOptions::default());
    let out = dir.join("out");
    std::fs::write(&out, b"a file where the output folder should be").unwrap();
    let err = ingest_file(&p, None, &cfg(), &[], &out).unwrap_err();
    assert!(matches!(err, IngestError::Output { .. }), "{err:?}");
    assert!(err.to_string().contains("log-1.mcap"));
    no_temp_files(&dir);
}

#[test]
fn identity_falls_back_to_folders() {
    let dir = tmpdir("ident");
    let s = Script { identity: None, ..Default::default() };
    let p = dir.join("fleet/acme/truck-9/2024/log-1.mcap");
    write_log(&p, &s, &records(&s));
    let rep = ingest_file(&p, Some(&dir.join("fleet")), &cfg(), &[], &dir.join("out")).unwrap();
    assert_eq!((rep.customer.as_str(), rep.vehicle.as_str(), rep.identity_source.as_str()), ("acme", "truck-9", "folders"));
    assert!(rep.missions[0].output.starts_with(dir.join("out/acme/truck-9")));
}

#[test]
fn a_clock_jump_spanning_weeks_is_an_error_not_an_allocation() {
    let dir = tmpdir("clock");
    let s = Script::default();
    let mut recs = records(&s);
    if let Some(Rec::Can(f)) = recs.get_mut(10) {
        f.t_ns -= 40 * 86_400 * 1_000_000_000; // one frame 40 days early
    }
    let p = dir.join("in/log-1.mcap");
    write_log(&p, &s, &recs);
    let err = ingest_file(&p, None, &cfg(), &[], &dir.join("out")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, IngestError::TimeSpan { .. }) && msg.contains("log-1.mcap") && msg.contains("clock jump"), "{msg}");
}

#[test]
fn no_flipped_byte_or_cut_anywhere_makes_ingest_panic() {
    // A short log (one mission) with uncompressed chunks, so flips land in record headers,
    // lengths, schemas and payloads alike; and cuts at many offsets.
    let dir = tmpdir("fuzz");
    let s = Script { legs: vec![Leg::Stand { s: 5.0 }, Leg::DriveTo { until_m: 2000.0, v_mps: 20.0 }, Leg::Stand { s: 5.0 }], ..Default::default() };
    let p = log_with(&dir, OutOptions { zstd: false, message_indexes: true, zstd_level: 0 }, &s, "in/log-1.mcap");
    let good = std::fs::read(&p).unwrap();
    let bad = dir.join("in/bad.mcap");
    let (mut errors, mut recovered) = (0, 0);
    let n = good.len();
    let positions: Vec<usize> = (0..64).map(|i| i * 7).chain((0..200).map(|i| i * (n / 200))).chain(n - 300..n).collect();
    for (k, &pos) in positions.iter().enumerate() {
        let mut b = good.clone();
        if k % 2 == 0 {
            b[pos.min(n - 1)] ^= 0xFF;
        } else {
            b.truncate(pos);
        }
        std::fs::write(&bad, &b).unwrap();
        let r = std::panic::catch_unwind(|| ingest_file(&bad, None, &cfg(), &[], &dir.join("out")));
        match r.unwrap_or_else(|_| panic!("ingest panicked with byte {pos} {}", if k % 2 == 0 { "flipped" } else { "cut" })) {
            Ok(_) => recovered += 1,
            Err(e) => {
                assert!(e.to_string().contains("bad.mcap"), "{e}");
                errors += 1;
            }
        }
    }
    eprintln!("{} damaged files: {errors} clear errors, {recovered} recovered", positions.len());
    assert!(errors > 0 && recovered > 0);
    no_temp_files(&dir);
}
