//! Real J1939 traffic (CSS Electronics CANedge exports, MIT, see data/can/css/LICENSE):
//! `convert` makes MCAP of the three CSV files and of a candump log, `ingest` reads them back, and
//! the values agree with the DBC shipped with the data (parked trucks: zero distance, so
//! `min_mission_m = 0` keeps the standstill as a mission to inspect).

use crate::support::logs as common;

use opcycle::convert::{CanTextFormat, Identity, convert, parse_start};
use opcycle::ingest::config::DbcMapping;
use opcycle::ingest::{IngestConfig, ingest_file, load_dbc};
use opcycle::mcapio::contract::read_mission;
use opcycle::oc::Signal;

const FILES: [&str; 3] =
    ["LOG_FCBF0606_00003482_00000001-60B621D9.csv", "LOG_TP_FCBF0606_00002058_00000001-5FAB8E54.csv", "other_asammdf-basics_input_00000001.csv"];

fn ident() -> Identity {
    Identity { customer: "css".into(), vehicle: "demo".into(), log_id: "x".into() }
}

#[test]
fn css_exports_convert_ingest_and_agree_with_the_dbc() {
    let css = crate::support::data().join("can/css");
    let dir = common::tmpdir("css");
    let cfg = IngestConfig { min_mission_m: 0.0, ..Default::default() };
    let mut dbc_cfg = cfg.clone();
    dbc_cfg.dbc = vec![
        DbcMapping {
            file: "CSS-Electronics-SAE-J1939-DEMO.dbc".into(),
            signal: "EngineSpeed".into(),
            canonical: "engine_speed_rpm".into(),
            scale: 1.0,
        },
        DbcMapping {
            file: "CSS-Electronics-SAE-J1939-DEMO.dbc".into(),
            signal: "WheelBasedVehicleSpeed".into(),
            canonical: "wheel_speed_mps".into(),
            scale: 1.0 / 3.6,
        },
    ];
    dbc_cfg.validate().unwrap();
    let dbc = load_dbc(&dbc_cfg, &css).unwrap();
    assert_eq!(dbc.len(), 2);
    for name in FILES {
        // The hex suffix of the CANedge file name is the log's start time (Unix seconds).
        let start = name.rsplit('-').next().and_then(|h| h.strip_suffix(".csv")).and_then(|h| u64::from_str_radix(h, 16).ok());
        let start_ns = start.map(|s| s * 1_000_000_000).unwrap_or(parse_start("2021-01-01T00:00:00Z").unwrap());
        let mcap = dir.join(format!("{name}.mcap"));
        let n = convert(&css.join(name), None, Some(start_ns), &ident(), &mcap).unwrap();
        let lines = std::fs::read_to_string(css.join(name)).unwrap().lines().count() as u64 - 1;
        assert_eq!(n, lines, "{name}: every frame converted");
        let native = match ingest_file(&mcap, None, &cfg, &[], &dir.join("native")) {
            Ok(r) => r,
            Err(e) => {
                // LOG_TP's CCVS1 carries the J1939 error code in every frame and it has no VDHR
                // or GNSS: a clear error, naming the file and what is needed.
                assert!(name.starts_with("LOG_TP"), "{name}: {e}");
                let msg = e.to_string();
                assert!(msg.contains(name) && msg.contains("CCVS1"), "{msg}");
                continue;
            }
        };
        let with_dbc = ingest_file(&mcap, None, &dbc_cfg, &dbc, &dir.join("dbc")).unwrap();
        assert_eq!(native.customer, "css");
        if native.missions.is_empty() {
            // asammdf's CCVS1 is all 0 and LOG_TP's is the error code: still no mission of its own.
            eprintln!("{name}: no mission ({:?})", native.warnings);
            continue;
        }
        let a = read_mission(&native.missions[0].output).unwrap();
        let b = read_mission(&with_dbc.missions[0].output).unwrap();
        assert_eq!(a.summary.distance_m, 0.0, "{name}: parked");
        for sig in [Signal::EngineSpeedRpm, Signal::WheelSpeedMps] {
            let (x, y) = (a.time.get(sig), b.time.get(sig));
            assert_eq!(x.is_some(), y.is_some(), "{name} {sig:?}");
            if let (Some(x), Some(y)) = (x, y) {
                assert_eq!(x.len(), y.len(), "{name} {sig:?}");
                for (u, v) in x.iter().zip(y) {
                    assert!(u.is_nan() && v.is_nan() || (u - v).abs() < 1e-9, "{name} {sig:?}: native {u} vs DBC {v}");
                }
            }
        }
        // Engines were off in these logs: 0 rpm throughout (checked frame by frame in css_real.rs).
        if let Some(e) = a.time.get(Signal::EngineSpeedRpm) {
            let finite = e.iter().filter(|v| v.is_finite()).count();
            assert!(finite > 0, "{name}: EEC1 is sent at 100 Hz, so some bins have an engine speed");
            assert!(e.iter().filter(|v| v.is_finite()).all(|v| *v == 0.0), "{name}");
        }
    }
}

#[test]
fn candump_logs_convert_and_bad_lines_are_named() {
    let dir = common::tmpdir("candump");
    let mut text = String::new();
    // 60 s at 10 Hz of CCVS1 at 36 km/h from a real-looking bus: 600 m.
    for i in 0..600u64 {
        let t = 1_436_509_052.0 + i as f64 * 0.1;
        let f = opcycle::formats::can::j1939::encode_ccvs1(Some(10.0));
        let hex: String = f.iter().map(|b| format!("{b:02X}")).collect();
        text.push_str(&format!("({t:.6}) can0 18FEF100#{hex}\n"));
    }
    let log = dir.join("bus.log");
    std::fs::write(&log, &text).unwrap();
    assert_eq!(CanTextFormat::sniff(&text), Some(CanTextFormat::Candump));
    let mcap = dir.join("bus.mcap");
    assert_eq!(convert(&log, None, None, &ident(), &mcap).unwrap(), 600);
    let rep = ingest_file(&mcap, None, &IngestConfig::default(), &[], &dir.join("out")).unwrap();
    assert_eq!(rep.missions.len(), 1);
    assert!((rep.missions[0].distance_m - 599.0).abs() < 2.0, "{}", rep.missions[0].distance_m);
    // A malformed line names its number; time going backwards is refused; nothing is left behind.
    std::fs::write(&log, format!("{text}(1436509200.000000) can0 18FEF100#ZZ\n")).unwrap();
    let err = convert(&log, None, None, &ident(), &dir.join("bad.mcap")).unwrap_err().to_string();
    assert!(err.contains("bus.log") && err.contains("601"), "{err}");
    std::fs::write(&log, format!("{text}(1436509000.000000) can0 18FEF100#0000000000000000\n")).unwrap();
    let err = convert(&log, None, None, &ident(), &dir.join("bad.mcap")).unwrap_err().to_string();
    assert!(err.contains("time goes backwards") && err.contains("line 601"), "{err}");
    assert!(!dir.join("bad.mcap").exists());
    assert!(std::fs::read_dir(&dir).unwrap().flatten().all(|e| !e.file_name().to_string_lossy().contains(".tmp-")));
}
