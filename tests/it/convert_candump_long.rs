//! candump's console format (`-ta`, `-tA`, `-td`, `-tz`) converts to exactly the same MCAP bytes as the same
//! frames in `candump -L` form; relative forms need `--start`; hostile lines fail naming file and line.

use crate::support::logs as common;

use std::path::Path;

use opcycle::convert::{CanTextFormat, ConvertError, Identity, convert};
use opcycle::ingest::{IngestConfig, ingest_file};

/// 2015-07-10 06:17:32 UTC.
const T0_S: u64 = 1_436_509_052;

fn ident() -> Identity {
    Identity { customer: "c".into(), vehicle: "v".into(), log_id: "bus".into() }
}

/// 600 frames: CCVS1 at 36 km/h every 100 ms plus an 11-bit frame every 7th, at irregular microseconds.
/// Returns (time µs since T0, id text, data bytes).
fn frames() -> Vec<(u64, String, Vec<u8>)> {
    let mut out = Vec::new();
    for i in 0..600u64 {
        let us = i * 100_000 + (i * 7919) % 1000;
        let data = opcycle::formats::can::j1939::encode_ccvs1(Some(10.0)).to_vec();
        out.push((us, "18FEF100".to_string(), data));
        if i % 7 == 3 {
            out.push((us + 13, "123".to_string(), vec![0xA5, (i % 256) as u8]));
        }
    }
    out
}

fn hex_spaced(d: &[u8]) -> String {
    d.iter().map(|b| format!(" {b:02X}")).collect()
}

fn render(kind: &str) -> String {
    let mut s = String::new();
    let mut prev = 0u64;
    for (k, (us, id, data)) in frames().iter().enumerate() {
        let (sec, frac) = ((T0_S * 1_000_000 + us) / 1_000_000, (T0_S * 1_000_000 + us) % 1_000_000);
        let long = format!("  can0  {id:>8}   [{}] {}", data.len(), hex_spaced(data));
        let line = match kind {
            "L" => format!("({sec:010}.{frac:06}) can0 {id}#{}", data.iter().map(|b| format!("{b:02X}")).collect::<String>()),
            "ta" => format!("({sec:010}.{frac:06}){long}"),
            "tA" => {
                // Only the seconds within the first hour change in this log (60 s).
                let rel = sec - T0_S;
                format!("(2015-07-10 06:{:02}:{:02}.{frac:06}){long}", 17 + (32 + rel) / 60, (32 + rel) % 60)
            }
            "td" => {
                let d = us - prev;
                prev = *us;
                format!("({:03}.{:06}){long}", d / 1_000_000, d % 1_000_000)
            }
            "tz" => format!("({:03}.{:06}){long}", us / 1_000_000, us % 1_000_000),
            _ => unreachable!(),
        };
        s.push_str(&line);
        s.push('\n');
        // A remote and an error frame (with candump -e detail) in the middle: skipped, time still counted.
        if k == 100 {
            match kind {
                "L" => s.push_str(&format!("({sec:010}.{frac:06}) can0 123#R\n({sec:010}.{frac:06}) can0 20000004#0004000000000000\n")),
                "td" => s.push_str("(000.000000)  can0       123   [2]  remote request\n(000.000000)  can0  20000004   [8]  00 04 00 00 00 00 00 00   ERRORFRAME\n\tcontroller-problem{rx-error-warning}\n"),
                _ => {
                    let stamp = line.split(')').next().unwrap();
                    s.push_str(&format!("{stamp})  can0       123   [2]  remote request\n{stamp})  can0  20000004   [8]  00 04 00 00 00 00 00 00   ERRORFRAME\n\tcontroller-problem{{rx-error-warning}}\n"));
                }
            }
        }
    }
    s
}

fn write(dir: &Path, kind: &str, text: &str) -> std::path::PathBuf {
    let d = dir.join(kind);
    std::fs::create_dir_all(&d).unwrap();
    // Same file name in every folder: the `source` metadata is the file name, so the outputs can be compared.
    let p = d.join("bus.log");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn every_timestamp_variant_gives_the_same_mcap_as_candump_l() {
    let dir = common::tmpdir("candump-long");
    let n_frames = frames().len() as u64;
    let reference = write(&dir, "L", &render("L"));
    let ref_mcap = dir.join("L.mcap");
    assert_eq!(convert(&reference, None, None, &ident(), &ref_mcap).unwrap(), n_frames);
    let want = std::fs::read(&ref_mcap).unwrap();
    let start = Some(T0_S * 1_000_000_000);
    for (kind, fmt, start_ns) in [
        ("ta", None, None),
        ("ta", Some("candump-ta"), None),
        ("tA", None, None),
        ("td", Some("candump-td"), start),
        ("tz", Some("candump-tz"), start),
    ] {
        let input = write(&dir, kind, &render(kind));
        let out = dir.join(format!("{kind}.mcap"));
        let fmt = fmt.map(|f| CanTextFormat::from_name(f).unwrap());
        let n = convert(&input, fmt, start_ns, &ident(), &out).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_eq!(n, n_frames, "{kind}");
        assert!(std::fs::read(&out).unwrap() == want, "{kind}: MCAP differs from the candump -L conversion");
    }
    // And it is a log ingest reads: 60 s at 10 m/s.
    let rep = ingest_file(&ref_mcap, None, &IngestConfig::default(), &[], &dir.join("out")).unwrap();
    assert_eq!(rep.missions.len(), 1);
    assert!((rep.missions[0].distance_m - 599.0).abs() < 2.0, "{}", rep.missions[0].distance_m);
}

#[test]
fn relative_forms_need_start_and_an_explicit_format() {
    let dir = common::tmpdir("candump-long-rel");
    let td = write(&dir, "td", &render("td"));
    let out = dir.join("x.mcap");
    // Sniffing cannot tell -td from -tz.
    let e = convert(&td, None, Some(0), &ident(), &out).unwrap_err();
    assert!(matches!(e, ConvertError::CandumpRelativeAmbiguous { .. }), "{e}");
    assert!(e.to_string().contains("bus.log") && e.to_string().contains("candump-td"), "{e}");
    for f in ["candump-td", "candump-tz"] {
        let e = convert(&td, CanTextFormat::from_name(f), None, &ident(), &out).unwrap_err();
        assert!(matches!(e, ConvertError::NeedStartCandump { .. }), "{e}");
        assert!(e.to_string().contains("--start") && e.to_string().contains("bus.log"), "{e}");
    }
    // No timestamps at all: refused, naming the file.
    let plain = write(&dir, "plain", "  can0  18FEF100   [8]  FF FF 00 0A FF FF FF FF\n");
    let e = convert(&plain, None, None, &ident(), &out).unwrap_err();
    assert!(matches!(e, ConvertError::CandumpNoTimestamps { .. }), "{e}");
    // -tz with a stamp going backwards is refused like -L.
    let tz = write(&dir, "tz", &format!("{}(000.000001)  can0  123   [0] \n", render("tz")));
    let e = convert(&tz, CanTextFormat::from_name("candump-tz"), Some(0), &ident(), &out).unwrap_err();
    assert!(e.to_string().contains("time goes backwards"), "{e}");
    assert!(!out.exists());
}

#[test]
fn hostile_lines_fail_naming_file_and_line() {
    let dir = common::tmpdir("candump-long-bad");
    let good = render("ta");
    let n = good.lines().count() + 1;
    for bad in [
        "(1436509200.000000)  can0  18FEF100   [8]  FF FF 00 0A FF FF FF",
        "(1436509200.000000)  can0  18FEF100   [8]  FF FF 00 0A FF FF FF FG",
        "(1436509200.000000)  can0  18FEF100  [64]  FF FF 00 0A FF FF FF FF",
        "(1436509200.000000)  can0  18FEF100##1FFFF",
        "(1436509200.000000)  can0  18FEF1000   [8]  FF FF 00 0A FF FF FF FF",
        "(1436509200.000000)  can0",
        "(1436509200.0000x0)  can0  123   [0] ",
        "\u{0}\u{1}garbage",
    ] {
        let input = write(&dir, "ta", &format!("{good}{bad}\n"));
        let out = dir.join("bad.mcap");
        let e = convert(&input, None, None, &ident(), &out).unwrap_err().to_string();
        assert!(e.contains("bus.log") && e.contains(&format!("line {n}")), "{bad}: {e}");
        assert!(!out.exists());
    }
}
