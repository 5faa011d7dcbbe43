//! A small scripted truck-log builder for ingest tests: exact known truth, real J1939 encodings.
#![allow(dead_code)]

use std::path::Path;

use opcycle::formats::can::j1939::{self, J1939Id};
use opcycle::mcapio::ros2;
use opcycle::mcapio::write::{OutMcap, OutOptions};
use opcycle::oc::{CanFrame, GnssFix};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// One step of the script.
#[derive(Clone, Copy, Debug)]
pub enum Leg {
    /// Drive (cruise at `v_mps`) and stop exactly at `until_m` of the log's distance.
    DriveTo { until_m: f64, v_mps: f64 },
    /// Stand still with the engine idling.
    Stand { s: f64 },
    /// Key off: nothing on the bus.
    KeyOff { s: f64 },
}

/// Altitude profile: flat, then `grade_pct` between `from_m` and `to_m`, flat after.
pub fn altitude(d: f64, from_m: f64, to_m: f64, grade_pct: f64) -> f64 {
    100.0 + grade_pct / 100.0 * (d.clamp(from_m, to_m) - from_m)
}

pub const T0_NS: u64 = 1_700_000_000_000_000_000;
pub const LAT0: f64 = 57.7;
pub const LON0: f64 = 12.0;

/// What the builder writes; mutate before `write` for bad-input tests.
pub struct Script {
    pub legs: Vec<Leg>,
    pub hill: (f64, f64, f64),
    pub alt_noise_m: f64,
    pub identity: Option<(String, String, String)>,
    pub seed: u64,
    pub gnss: bool,
    /// Drive on a left-turning circle of this radius instead of straight north.
    pub circle_radius_m: Option<f64>,
    /// Send VDC2 yaw rate.
    pub yaw: bool,
}

impl Default for Script {
    fn default() -> Self {
        Script {
            legs: vec![
                Leg::Stand { s: 30.0 },
                Leg::DriveTo { until_m: 6000.0, v_mps: 20.0 },
                Leg::Stand { s: 30.0 },
                Leg::DriveTo { until_m: 9000.0, v_mps: 20.0 },
                Leg::Stand { s: 400.0 },
                Leg::DriveTo { until_m: 12000.0, v_mps: 20.0 },
                Leg::Stand { s: 10.0 },
                Leg::KeyOff { s: 300.0 },
                Leg::Stand { s: 20.0 },
                Leg::DriveTo { until_m: 17000.0, v_mps: 15.0 },
                Leg::Stand { s: 5.0 },
            ],
            hill: (2000.0, 4000.0, 3.0),
            alt_noise_m: 1.5,
            identity: Some(("acme".into(), "truck-7".into(), "log-1".into())),
            seed: 1,
            gnss: true,
            circle_radius_m: None,
            yaw: true,
        }
    }
}

/// A logged item.
pub enum Rec {
    Can(CanFrame),
    Fix(GnssFix),
}

fn frame(t_ns: u64, pgn: u32, sa: u8, data: [u8; 8]) -> CanFrame {
    let id = J1939Id { priority: 6, pgn, source: sa, destination: None }.to_raw();
    CanFrame { t_ns, id, extended: true, len: 8, data }
}

/// Simulates the script at 10 ms and returns the records in time order.
pub fn records(s: &Script) -> Vec<Rec> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(s.seed);
    let noise = Normal::new(0.0, s.alt_noise_m.max(1e-9)).unwrap();
    let mut out = Vec::new();
    let dt = 0.01;
    let (mut t, mut d, mut v) = (0.0f64, 0.0f64, 0.0f64);
    let mut tick: u64 = 0;
    for leg in &s.legs {
        let (mut left, on) = match *leg {
            Leg::DriveTo { until_m, .. } => (until_m, true),
            Leg::Stand { s } => (s, true),
            Leg::KeyOff { s } => (s, false),
        };
        loop {
            match *leg {
                Leg::DriveTo { until_m, v_mps } => {
                    let rem = until_m - d;
                    if rem <= 0.05 {
                        v = 0.0;
                        break;
                    }
                    let brake = v * v / (2.0 * rem.max(0.01));
                    let a = if brake >= 0.9 {
                        -brake.min(3.0)
                    } else if v < v_mps {
                        1.0
                    } else {
                        0.0
                    };
                    v = (v + a * dt).clamp(0.0, v_mps.max(v));
                    d += v * dt;
                }
                _ => {
                    if left <= 0.0 {
                        break;
                    }
                    left -= dt;
                    v = 0.0;
                }
            }
            t += dt;
            tick += 1;
            let t_ns = T0_NS + (t * 1e9).round() as u64;
            if on {
                if tick.is_multiple_of(2) {
                    out.push(Rec::Can(frame(t_ns, j1939::PGN_EEC1, 0x00, j1939::encode_eec1(Some(600.0 + 60.0 * v), Some(20.0), Some(20.0)))));
                }
                if tick.is_multiple_of(10) {
                    out.push(Rec::Can(frame(t_ns, j1939::PGN_CCVS1, 0x00, j1939::encode_ccvs1(Some(v)))));
                    out.push(Rec::Can(frame(t_ns, j1939::PGN_LFE1, 0x00, j1939::encode_lfe1(Some(2.0 + v)))));
                    if s.yaw {
                        let yaw = s.circle_radius_m.map(|r| v / r).unwrap_or(0.0);
                        out.push(Rec::Can(frame(t_ns, j1939::PGN_VDC2, 0x0B, j1939::encode_vdc2(Some(yaw)))));
                    }
                }
                if tick.is_multiple_of(100) {
                    out.push(Rec::Can(frame(t_ns, j1939::PGN_VDHR, 0xEE, j1939::encode_vdhr(Some(1_000_000.0 + d)))));
                    out.push(Rec::Can(frame(t_ns, j1939::PGN_AMB, 0x00, j1939::encode_amb(Some(100.0), Some(5.0)))));
                    if s.gnss {
                        let alt = altitude(d, s.hill.0, s.hill.1, s.hill.2) + noise.sample(&mut rng);
                        let (east, north) = match s.circle_radius_m {
                            Some(r) => (-r * (1.0 - (d / r).cos()), r * (d / r).sin()),
                            None => (0.0, d),
                        };
                        out.push(Rec::Fix(GnssFix {
                            t_ns,
                            lat_deg: LAT0 + north / 111_195.0,
                            lon_deg: LON0 + east / (111_195.0 * LAT0.to_radians().cos()),
                            alt_m: alt,
                            valid: true,
                            horiz_std_m: 2.0,
                        }));
                    }
                }
            }
        }
    }
    out
}

/// Writes records as a raw log MCAP (CAN on /can0/frames, GNSS on /gnss/fix).
pub fn write_log(path: &Path, s: &Script, recs: &[Rec]) {
    let mut out = OutMcap::create(path, OutOptions::default()).unwrap();
    if let Some((c, v, l)) = &s.identity {
        let mut m = std::collections::BTreeMap::new();
        m.insert("customer".to_string(), c.clone());
        m.insert("vehicle".to_string(), v.clone());
        m.insert("log_id".to_string(), l.clone());
        out.metadata(opcycle::mcapio::IDENTITY_METADATA, m).unwrap();
    }
    let can = out.ros2_channel("/can0/frames", ros2::CAN_FRAME).unwrap();
    let gnss = out.ros2_channel("/gnss/fix", ros2::NAV_SAT_FIX).unwrap();
    for r in recs {
        match r {
            Rec::Can(f) => out.write(can, f.t_ns, &ros2::encode_can_frame(f)).unwrap(),
            Rec::Fix(f) => out.write(gnss, f.t_ns, &ros2::encode_nav_sat_fix(f, "gnss")).unwrap(),
        }
    }
    out.finish().unwrap();
}

#[allow(unused_imports)]
pub use super::tmpdir;
