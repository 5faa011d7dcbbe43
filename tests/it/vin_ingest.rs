//! The VIN a truck sends by J1939 transport protocol (BAM of PGN 65260) reaches the mission summary, and only
//! then appears in the mission's metadata; the real CSS Electronics log carries one.

use crate::support::logs as common;

use std::collections::BTreeMap;
use std::path::Path;

use opcycle::convert::{Identity, convert};
use opcycle::formats::can::cantext;
use opcycle::formats::can::j1939::{self, PGN_VI, VehicleIdentification, encode_bam};
use opcycle::ingest::{IngestConfig, ingest_file};
use opcycle::mcapio::contract::{MISSION_METADATA, read_mission};
use opcycle::mcapio::read::{Item, for_each};
use opcycle::oc::CanFrame;

const T0_NS: u64 = 1_436_509_052_000_000_000;
const VIN: &str = "YV2A4C2A9RA123456";

fn line(f: &CanFrame) -> String {
    let hex: String = f.data[..usize::from(f.len)].iter().map(|b| format!("{b:02X}")).collect();
    format!("({}.{:06}) can0 {:08X}#{hex}\n", f.t_ns / 1_000_000_000, f.t_ns % 1_000_000_000 / 1000, f.id)
}

/// 60 s of CCVS1 at 36 km/h (10 Hz); with `vin`, a VIN BAM every 5 s, the third one with a lost packet and
/// the fifth with its packets reversed.
fn log_text(vin: bool) -> String {
    let mut frames = Vec::new();
    let ccvs = j1939::J1939Id { priority: 6, pgn: j1939::PGN_CCVS1, source: 0, destination: None }.to_raw();
    for i in 0..600u64 {
        frames.push(CanFrame { t_ns: T0_NS + i * 100_000_000, id: ccvs, extended: true, len: 8, data: j1939::encode_ccvs1(Some(10.0)) });
    }
    if vin {
        for k in 0..12u64 {
            let mut b = encode_bam(PGN_VI, 0, format!("{VIN}*").as_bytes(), T0_NS + k * 5_000_000_000 + 1_000_000, 50_000_000);
            if k == 2 {
                b.remove(2);
            }
            if k == 4 {
                let times: Vec<u64> = b.iter().map(|f| f.t_ns).collect();
                b[1..].reverse();
                for (f, t) in b.iter_mut().zip(times) {
                    f.t_ns = t;
                }
            }
            frames.extend(b);
        }
    }
    frames.sort_by_key(|f| f.t_ns);
    frames.iter().map(line).collect()
}

fn mission_metadata(path: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for_each(path, |item| -> Result<(), ()> {
        if let Item::Metadata { name, map } = item
            && name == MISSION_METADATA
        {
            out = map.clone();
        }
        Ok(())
    })
    .unwrap();
    out
}

fn ingest(dir: &Path, name: &str, text: &str) -> opcycle::oc::MissionOc {
    let log = dir.join(format!("{name}.log"));
    std::fs::write(&log, text).unwrap();
    let mcap = dir.join(format!("{name}.mcap"));
    let ident = Identity { customer: "c".into(), vehicle: "v".into(), log_id: name.into() };
    convert(&log, None, None, &ident, &mcap).unwrap();
    let rep = ingest_file(&mcap, None, &IngestConfig::default(), &[], &dir.join("out")).unwrap();
    assert_eq!(rep.missions.len(), 1, "{name}");
    let m = read_mission(&rep.missions[0].output).unwrap();
    let meta = mission_metadata(&rep.missions[0].output);
    assert_eq!(meta.get("vin"), m.summary.vin.as_ref(), "{name}: metadata and summary agree");
    m
}

#[test]
fn vin_reaches_the_summary_only_when_sent() {
    let dir = common::tmpdir("vin-ingest");
    let with = ingest(&dir, "with", &log_text(true));
    assert_eq!(with.summary.vin.as_deref(), Some(VIN));
    let without = ingest(&dir, "without", &log_text(false));
    assert_eq!(without.summary.vin, None);
    assert!(!mission_metadata(&dir.join("out/c/v/without.m0.oc.mcap")).contains_key("vin"));
    assert!(!without.summary.warnings.iter().any(|w| w.contains("VIN")));
}

#[test]
fn real_css_log_carries_a_vin() {
    let css = crate::support::data().join("can/css");
    let read = |name: &str| {
        let text = std::fs::read_to_string(css.join(name)).unwrap();
        let mut v = VehicleIdentification::default();
        for f in cantext::css_csv_frames(&text, 0) {
            v.push(&f.unwrap());
        }
        v
    };
    // LOG_FCBF0606_00003482 sends PGN 65260 three times by BAM from source 0x00: 17 ISO 3779 characters, then
    // 10 binary bytes, then `*`.
    let v = read("LOG_FCBF0606_00003482_00000001-60B621D9.csv");
    assert_eq!(v.vin(), Some("1L06130RELP969468"));
    assert_eq!(v.vins().len(), 1);
    // 3 VIN + 13 PGN 65251 (engine configuration) transfers, none lost.
    assert_eq!(v.tp_stats().completed, 16, "{:?}", v.tp_stats());
    assert_eq!((v.tp_stats().dropped, v.tp_stats().orphan_packets), (0, 0));
    // The other two logs transfer other PGNs (65226, 65251, 65249 in LOG_TP; nothing in asammdf): no VIN.
    let tp = read("LOG_TP_FCBF0606_00002058_00000001-5FAB8E54.csv");
    assert_eq!(tp.vin(), None);
    assert_eq!(tp.tp_stats().completed, 14 + 13 + 13, "{:?}", tp.tp_stats());
    assert_eq!(read("other_asammdf-basics_input_00000001.csv").vin(), None);
}

/// A log without `opcycle.identity` metadata under `<root>/<customer>/<vehicle>/`: the VIN names the vehicle
/// before the folder does; without a VIN the folder name stays.
#[test]
fn vin_names_the_vehicle_before_the_folder() {
    use opcycle::mcapio::ros2;
    use opcycle::mcapio::write::{OutMcap, OutOptions};
    let dir = common::tmpdir("vin-folders");
    for (name, with_vin) in [("a", true), ("b", false)] {
        let root = dir.join(name);
        let path = root.join("fleet").join("truck7").join("log1.mcap");
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let mut out = OutMcap::create(&path, OutOptions::default()).unwrap();
        let ch = out.ros2_channel("/can0/frames", ros2::CAN_FRAME).unwrap();
        for l in log_text(with_vin).lines() {
            let f = opcycle::formats::can::cantext::parse_candump_line(l, 1).unwrap().unwrap();
            out.write(ch, f.t_ns, &ros2::encode_can_frame(&f)).unwrap();
        }
        out.finish().unwrap();
        let rep = ingest_file(&path, Some(&root), &IngestConfig::default(), &[], &dir.join(format!("out-{name}"))).unwrap();
        assert_eq!(rep.customer, "fleet");
        if with_vin {
            assert_eq!((rep.vehicle.as_str(), rep.identity_source.as_str()), (VIN, "folders+vin"));
        } else {
            assert_eq!((rep.vehicle.as_str(), rep.identity_source.as_str()), ("truck7", "folders"));
        }
    }
}
