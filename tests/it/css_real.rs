//! Real J1939 traffic: the three CSS Electronics CANedge CSV exports and their J1939 demo DBC.
//!
//! Data: CSS-Electronics/api-examples, `examples/data-processing/LOG*/` (MIT, see
//! `data/can/css/LICENSE`). The trucks were parked or idling. Reads the bundled `data/` (or `$OPCYCLE_DATA`) outside
//! the main repository.

use std::collections::BTreeMap;
use std::path::PathBuf;

use opcycle::formats::can::cantext::css_csv_frames;
use opcycle::formats::can::dbc::Dbc;
use opcycle::formats::can::j1939::{J1939Id, PGN_AMB, PGN_CCVS1, PGN_EEC1, PGN_ETC2, PGN_LFE1, PGN_VDHR, SpnValue, decode_frame, pgn_acronym};
use opcycle::oc::{CanFrame, Signal};

fn css_dir() -> PathBuf {
    crate::support::data().join("can/css")
}

const FILES: [&str; 3] =
    ["LOG_FCBF0606_00003482_00000001-60B621D9.csv", "LOG_TP_FCBF0606_00002058_00000001-5FAB8E54.csv", "other_asammdf-basics_input_00000001.csv"];

/// Per-signal tallies of one file.
#[derive(Default, Debug)]
struct Tally {
    values: Vec<f64>,
    not_available: usize,
    error: usize,
}

impl Tally {
    fn add(&mut self, v: SpnValue) {
        match v {
            SpnValue::Value(x) => self.values.push(x),
            SpnValue::NotAvailable => self.not_available += 1,
            SpnValue::Error => self.error += 1,
        }
    }
    fn min(&self) -> f64 {
        self.values.iter().copied().fold(f64::INFINITY, f64::min)
    }
    fn max(&self) -> f64 {
        self.values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
    /// Number of valid values equal to `v` (within 1e-9).
    fn count(&self, v: f64) -> usize {
        self.values.iter().filter(|x| (**x - v).abs() < 1e-9).count()
    }
    /// (valid, not available, error) counts.
    fn counts(&self) -> (usize, usize, usize) {
        (self.values.len(), self.not_available, self.error)
    }
}

struct FileResult {
    frames: Vec<CanFrame>,
    tallies: BTreeMap<(u32, Signal), Tally>,
    /// Frames per known PGN.
    known: BTreeMap<u32, usize>,
}

fn load(name: &str) -> FileResult {
    let path = css_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e} (set OPCYCLE_DATA)", path.display()));
    let frames: Vec<CanFrame> = css_csv_frames(&text, 0).collect::<Result<_, _>>().unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(frames.len(), text.lines().count() - 1, "{name}: every line but the header is a frame");
    let mut tallies: BTreeMap<(u32, Signal), Tally> = BTreeMap::new();
    let mut known: BTreeMap<u32, usize> = BTreeMap::new();
    let mut out = Vec::new();
    for f in &frames {
        out.clear();
        if let Some(id) = decode_frame(f, &mut out) {
            *known.entry(id.pgn).or_default() += 1;
            for (s, v) in &out {
                tallies.entry((id.pgn, *s)).or_default().add(*v);
            }
        }
    }
    FileResult { frames, tallies, known }
}

fn tally(r: &FileResult, pgn: u32, s: Signal) -> &Tally {
    r.tallies.get(&(pgn, s)).unwrap_or_else(|| panic!("no {s:?} from PGN {pgn}"))
}

fn report(name: &str, r: &FileResult) {
    println!("== {name}: {} frames", r.frames.len());
    for (pgn, n) in &r.known {
        println!("  PGN {pgn} {}: {n} frames", pgn_acronym(*pgn).unwrap_or("?"));
    }
    for ((pgn, s), t) in &r.tallies {
        println!("  {pgn} {:<24} valid {:>5} [{:.4} .. {:.4}]  n/a {}  err {}", s.name(), t.values.len(), t.min(), t.max(), t.not_available, t.error);
    }
}

#[test]
fn decodes_all_frames_with_plausible_values() {
    let results: Vec<FileResult> = FILES.iter().map(|f| load(f)).collect();
    for (name, r) in FILES.iter().zip(&results) {
        report(name, r);
    }
    let [a, tp, other] = results.as_slice() else { panic!("three files") };

    // Frame counts (header excluded).
    assert_eq!((a.frames.len(), tp.frames.len(), other.frames.len()), (1815, 17674, 150411));
    // 11-bit frames only in the asammdf file.
    assert!(a.frames.iter().chain(&tp.frames).all(|f| f.extended));
    assert_eq!(other.frames.iter().filter(|f| !f.extended).count(), 11275);

    // Known-PGN frame counts.
    assert_eq!(a.known.get(&PGN_EEC1), Some(&577));
    assert_eq!(tp.known.get(&PGN_EEC1), Some(&6176));
    assert_eq!(tp.known.get(&PGN_AMB), Some(&62));
    assert_eq!(other.known.get(&PGN_CCVS1), Some(&3993));

    // Engines were off in all three logs (ignition on): SPN 190 is exactly 0 rpm in every EEC1 frame.
    for r in [a, tp, other] {
        let t = tally(r, PGN_EEC1, Signal::EngineSpeedRpm);
        assert_eq!(t.counts(), (r.known[&PGN_EEC1], 0, 0));
        assert_eq!((t.min(), t.max()), (0.0, 0.0));
    }

    // File 1: EEC1, CCVS1 (SA 0x47), LFE1; all zero, driver demand not available.
    assert_eq!(tally(a, PGN_EEC1, Signal::EngineTorquePct).count(0.0), 577);
    assert_eq!(tally(a, PGN_EEC1, Signal::DriverDemandTorquePct).counts(), (0, 577, 0));
    let ws = tally(a, PGN_CCVS1, Signal::WheelSpeedMps);
    assert_eq!((ws.counts(), ws.max()), ((184, 0, 0), 0.0));
    assert_eq!(tally(a, PGN_LFE1, Signal::FuelRateLph).count(0.0), 58);

    // File 2 (LOG_TP): CCVS1 sends the error indicator 0xFEFF for SPN 84 in every frame; AMB is plausible.
    assert_eq!(tally(tp, PGN_CCVS1, Signal::WheelSpeedMps).counts(), (0, 0, 617));
    assert_eq!(tally(tp, PGN_LFE1, Signal::FuelRateLph).count(0.0), 618);
    assert_eq!(tally(tp, PGN_EEC1, Signal::EngineTorquePct).count(0.0), 6176);
    let baro = tally(tp, PGN_AMB, Signal::BarometricPressureKpa);
    assert_eq!((baro.counts(), baro.count(97.5)), ((62, 0, 0), 62));
    let temp = tally(tp, PGN_AMB, Signal::AmbientTempC);
    assert_eq!(temp.counts(), (14, 48, 0));
    assert!(temp.min() >= 19.9 && temp.max() <= 20.1, "ambient {} .. {}", temp.min(), temp.max());

    // File 3 (asammdf): parked, wheel speed exactly 0; gear neutral except 8 all-zero frames (raw 0 = -125) and
    // one all-zero EEC1 frame (torque -125 %) around t = 389.5..390.2 s, when modules restarted.
    let ws = tally(other, PGN_CCVS1, Signal::WheelSpeedMps);
    assert_eq!((ws.counts(), ws.min(), ws.max()), ((3993, 0, 0), 0.0, 0.0));
    let gear = tally(other, PGN_ETC2, Signal::CurrentGear);
    assert_eq!((gear.counts(), gear.count(0.0), gear.count(-125.0)), ((3993, 0, 0), 3985, 8));
    let torque = tally(other, PGN_EEC1, Signal::EngineTorquePct);
    assert_eq!((torque.count(0.0), torque.count(-125.0)), (3992, 1));
    // AMB from SA 0x47 is a zero-filled placeholder: 0 kPa and 0.00 C in all 396 frames (not plausible
    // physically; a consumer must not trust AMB from this source).
    assert_eq!(tally(other, PGN_AMB, Signal::BarometricPressureKpa).count(0.0), 396);
    assert_eq!(tally(other, PGN_AMB, Signal::AmbientTempC).count(0.0), 396);
    // VDHR SPN 917: 37.5 km (SA 0x17) until t = 376.7 s, 3 zero frames, then 158 910.6 km (SA 0x17 and 0xEE).
    let dist = tally(other, PGN_VDHR, Signal::TotalDistanceM);
    assert_eq!(dist.counts(), (417, 0, 0));
    assert_eq!((dist.count(37_500.0), dist.count(0.0), dist.count(158_910_600.0)), (374, 3, 40));
}

/// The native decoder and the CSS DBC agree on SPN 190 and SPN 84 for every frame of EEC1 and CCVS1.
#[test]
fn native_and_dbc_decoders_agree() {
    let path = css_dir().join("CSS-Electronics-SAE-J1939-DEMO.dbc");
    let text = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let dbc = Dbc::parse_bytes(&text).unwrap_or_else(|e| panic!("{e}"));
    let eec1 = dbc.messages_for_pgn(PGN_EEC1).next().expect("EEC1 in DBC");
    let ccvs1 = dbc.messages_for_pgn(PGN_CCVS1).next().expect("CCVS1 in DBC");
    let speed = eec1.signal("EngineSpeed").expect("EngineSpeed");
    let wheel = ccvs1.signal("WheelBasedVehicleSpeed").expect("WheelBasedVehicleSpeed");
    assert_eq!((speed.spn, wheel.spn), (Some(190), Some(84)));

    let mut out = Vec::new();
    for name in FILES {
        let r = load(name);
        let mut checked = [0usize; 2];
        for f in &r.frames {
            out.clear();
            let Some(id) = decode_frame(f, &mut out) else {
                continue;
            };
            let (sig, dbc_sig, to_native, slot, raw_step) = match id.pgn {
                PGN_EEC1 => (Signal::EngineSpeedRpm, speed, 1.0, 0, 0.125),
                PGN_CCVS1 => (Signal::WheelSpeedMps, wheel, 1.0 / 3.6, 1, 1.0 / 256.0),
                _ => continue,
            };
            let native = out.iter().find(|(s, _)| *s == sig).map(|(_, v)| *v).expect("decoded");
            let data = &f.data[..usize::from(f.len)];
            let via_dbc = dbc_sig.decode(data).expect("fits") * to_native;
            match native {
                SpnValue::Value(v) => assert!(
                    (v - via_dbc).abs() <= 1e-12 * v.abs().max(1.0),
                    "{name} t={} {:?}: native {v} dbc {via_dbc}",
                    f.t_ns,
                    J1939Id::from_raw(f.id)
                ),
                // The DBC knows no n/a or error codes: it decodes the raw all-ones / 0xFE.. values.
                SpnValue::NotAvailable => {
                    assert!(via_dbc >= 0xFF00 as f64 * raw_step * to_native - 1e-9)
                }
                SpnValue::Error => assert!(via_dbc >= 0xFB00 as f64 * raw_step * to_native - 1e-9),
            }
            checked[slot] += 1;
        }
        println!("{name}: compared {} EEC1 and {} CCVS1 frames", checked[0], checked[1]);
        assert!(checked[0] > 500 && checked[1] > 150, "{name}: {checked:?}");
    }
}

/// The logged values are all 0 rpm / 0 km/h (or error codes), so also sweep every raw 16-bit value through both
/// decoders, using a real frame of each PGN as the template for the other bytes.
#[test]
fn native_and_dbc_decoders_agree_on_every_raw_value() {
    let path = css_dir().join("CSS-Electronics-SAE-J1939-DEMO.dbc");
    let text = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let dbc = Dbc::parse_bytes(&text).unwrap_or_else(|e| panic!("{e}"));
    let r = load(FILES[2]);
    let mut out = Vec::new();
    // (pgn, DBC signal name, native signal, first byte index of the 16-bit field, native per DBC unit)
    let cases = [
        (PGN_EEC1, "EngineSpeed", Signal::EngineSpeedRpm, 3usize, 1.0),
        (PGN_CCVS1, "WheelBasedVehicleSpeed", Signal::WheelSpeedMps, 1usize, 1.0 / 3.6),
    ];
    for (pgn, sig_name, sig, at, scale) in cases {
        let dbc_sig = dbc.messages_for_pgn(pgn).next().and_then(|m| m.signal(sig_name)).expect("in DBC");
        let template = r.frames.iter().find(|f| f.extended && J1939Id::from_raw(f.id).pgn == pgn).expect("frame");
        let mut valid = 0usize;
        for raw in 0..=u16::MAX {
            let mut f = *template;
            let [lo, hi] = raw.to_le_bytes();
            f.data[at] = lo;
            f.data[at + 1] = hi;
            out.clear();
            decode_frame(&f, &mut out).expect("known PGN");
            let native = out.iter().find(|(s, _)| *s == sig).map(|(_, v)| *v).expect("decoded");
            let via_dbc = dbc_sig.decode(&f.data).expect("fits") * scale;
            match native {
                SpnValue::Value(v) => {
                    assert!((v - via_dbc).abs() <= 1e-12 * v.abs().max(1.0), "{sig_name} raw {raw:#06x}: {v} vs {via_dbc}");
                    valid += 1;
                }
                _ => assert!(raw >= 0xFB00, "{sig_name} raw {raw:#06x} should be valid"),
            }
        }
        assert_eq!(valid, 0xFB00, "{sig_name}");
    }
}
