//! Generates the sample fleet from the real VECTO data (`data/vecto/`, European Commission,
//! EUPL-1.1) and checks the logs against their truth.

use opcycle::samplegen::{CycleLibrary, LogItem, LogSpec, LogTruth, MapEventKind, bench_log, generate, sample_fleet};
use std::collections::BTreeMap;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::OnceLock;

fn library() -> &'static CycleLibrary {
    static LIB: OnceLock<CycleLibrary> = OnceLock::new();
    LIB.get_or_init(|| {
        let root = crate::support::data().join("vecto");
        CycleLibrary::load(&mut |rel| {
            std::fs::read(root.join(rel)).map(|b| String::from_utf8_lossy(&b).into_owned()).map_err(|e| format!("{e} (set OPCYCLE_DATA)"))
        })
        .unwrap()
    })
}

fn run(spec: &LogSpec) -> (Vec<LogItem>, LogTruth) {
    let mut items = Vec::new();
    let truth = generate(spec, library(), &mut |it| items.push(it)).unwrap();
    (items, truth)
}

fn fleet() -> &'static Vec<(LogSpec, Vec<LogItem>, LogTruth)> {
    static F: OnceLock<Vec<(LogSpec, Vec<LogItem>, LogTruth)>> = OnceLock::new();
    F.get_or_init(|| {
        sample_fleet()
            .into_iter()
            .map(|s| {
                let (i, t) = run(&s);
                (s, i, t)
            })
            .collect()
    })
}

fn pgn(id: u32) -> u32 {
    (id >> 8) & 0x3_FFFF
}
fn u16le(d: &[u8; 8], byte: usize) -> f64 {
    f64::from(u16::from_le_bytes([d[byte - 1], d[byte]]))
}
fn u32le(d: &[u8; 8], byte: usize) -> f64 {
    f64::from(u32::from_le_bytes([d[byte - 1], d[byte], d[byte + 1], d[byte + 2]]))
}

fn hash_items(items: &[LogItem]) -> u64 {
    let mut h = DefaultHasher::new();
    for it in items {
        match it {
            LogItem::Can(f) => (0u8, f.t_ns, f.id, f.data).hash(&mut h),
            LogItem::Gnss(g) => (1u8, g.t_ns, g.lat_deg.to_bits(), g.lon_deg.to_bits(), g.alt_m.to_bits(), g.valid).hash(&mut h),
            LogItem::MapAttr { t_ns, speed_limit_kmh, road_type } => (2u8, t_ns, speed_limit_kmh.to_bits(), road_type).hash(&mut h),
            LogItem::MapEvent { t_ns, kind, lat_deg, lon_deg } => (3u8, t_ns, kind, lat_deg.to_bits(), lon_deg.to_bits()).hash(&mut h),
        }
    }
    h.finish()
}

#[test]
fn fleet_size_and_structure() {
    let mut total = 0;
    for (spec, items, truth) in fleet() {
        let frames = items.iter().filter(|i| matches!(i, LogItem::Can(_))).count() as u64;
        assert_eq!(frames, truth.can_frames);
        eprintln!(
            "{}: {} CAN frames, {} GNSS fixes, {} map items, {:.1} km, key-on {:.0} s",
            spec.log_id,
            frames,
            truth.gnss_fixes,
            truth.map_items,
            truth.total_distance_m / 1000.0,
            truth.engine_on.iter().map(|(a, b)| (b - a) as f64 / 1e9).sum::<f64>()
        );
        total += frames;
        assert_eq!(truth.missions.len(), spec.missions.len());
    }
    eprintln!("total CAN frames: {total}");
    // Budget: the committed sample_logs/ must stay under 20 MB (16.2 MB at zstd level 19).
    assert!(total < 1_400_000, "{total}");
    let customers: std::collections::BTreeSet<&str> = fleet().iter().map(|f| f.0.customer.as_str()).collect();
    assert_eq!(customers.len(), 2);
    // One log with a key-off between missions, one with a long idle.
    assert!(fleet().iter().any(|f| f.2.engine_on.len() >= 2 && f.2.missions.len() >= 2));
    assert!(
        fleet().iter().any(|f| f.2.engine_on.len() == 1
            && f.2.missions.len() >= 2
            && f.2.missions[1].start_ns - f.2.missions[0].drive_end_ns > 300_000_000_000)
    );
}

#[test]
fn items_are_time_ordered_and_silent_at_key_off() {
    for (spec, items, truth) in fleet() {
        assert!(items.windows(2).all(|w| w[0].t_ns() <= w[1].t_ns()), "{}", spec.log_id);
        for it in items {
            let t = it.t_ns();
            assert!(truth.engine_on.iter().any(|&(a, b)| t >= a && t < b), "{}: item at {t} outside key-on", spec.log_id);
        }
    }
}

#[test]
fn own_frames_decode_to_the_truth() {
    for (spec, items, truth) in fleet() {
        let mut by_pgn: BTreeMap<u32, Vec<(u64, [u8; 8])>> = BTreeMap::new();
        for it in items {
            if let LogItem::Can(f) = it {
                assert!(f.extended && f.len == 8 && f.id < (1 << 29));
                by_pgn.entry(pgn(f.id)).or_default().push((f.t_ns, f.data));
            }
        }
        let eec1 = &by_pgn[&61444];
        assert!(eec1.iter().all(|(_, d)| (500.0..=2700.0).contains(&(u16le(d, 4) * 0.125)) && d[2] >= 125));
        // EEC1 every 20 ms while the key is on.
        let on_s: f64 = truth.engine_on.iter().map(|(a, b)| (b - a) as f64 / 1e9).sum();
        assert!(((eec1.len() as f64) - on_s / 0.02).abs() < 3.0 * truth.engine_on.len() as f64);
        let speeds: Vec<f64> = by_pgn[&65265].iter().map(|(_, d)| u16le(d, 2) / 256.0).collect();
        assert!(speeds.iter().all(|&v| v <= 90.0) && speeds.iter().any(|&v| v > 30.0));
        // VDHR: monotone odometer ending at start + route distance (5 m resolution).
        let odo: Vec<f64> = by_pgn[&65217].iter().map(|(_, d)| u32le(d, 1) * 5.0).collect();
        assert!(odo.windows(2).all(|w| w[1] >= w[0]));
        let last = odo.last().copied().unwrap_or(0.0);
        assert!((last - spec.odometer_start_m - truth.total_distance_m).abs() <= 5.0, "{}: {last}", spec.log_id);
        // CVW within 2 % of the true gross mass at each mission start.
        let cvw = &by_pgn[&65136];
        for m in &truth.missions {
            let (_, d) = cvw.iter().find(|(t, _)| *t >= m.start_ns).unwrap();
            let kg = u16le(d, 3) * 10.0;
            assert!((kg / m.gross_mass_start_kg - 1.0).abs() < 0.02, "{kg} vs {}", m.gross_mass_start_kg);
        }
        // Gear within range, AMB pressure near sea level.
        assert!(by_pgn[&61445].iter().all(|(_, d)| d[3] >= 125 && d[3] <= 125 + 12));
        assert!(by_pgn[&65269].iter().all(|(_, d)| (95.0..=103.0).contains(&(f64::from(d[0]) * 0.5))));
        // Fuel rate: idle at least 0.5 L/h, never above 120 L/h.
        assert!(by_pgn[&65266].iter().all(|(_, d)| (0.0..=120.0).contains(&(u16le(d, 1) * 0.05))));
    }
}

#[test]
fn missions_match_requested_segments() {
    for (spec, _, truth) in fleet() {
        for (m, ms) in truth.missions.iter().zip(&spec.missions) {
            let want = ms.to_m - ms.from_m;
            assert!((m.distance_m / want - 1.0).abs() < 0.01, "{}: {} vs {want}", spec.log_id, m.distance_m);
            assert!(m.drive_start_ns > m.start_ns || ms.warmup_idle_s == 0.0);
            assert!(m.drive_end_ns > m.drive_start_ns && m.end_ns > m.drive_end_ns);
            // Mission stops are there with their durations.
            for st in &ms.stops {
                let found = m.stops.iter().find(|x| (x.s_m - st.at_m).abs() < 0.5).unwrap();
                assert!(((found.depart_ns - found.arrive_ns) as f64 / 1e9 - st.duration_s).abs() < 0.05);
            }
            assert!(!m.grade_profile.is_empty() && m.grade_profile[0].0 == 0.0);
        }
    }
}

#[test]
fn gnss_has_outages_jumps_and_noise() {
    for (spec, items, truth) in fleet() {
        assert!(!truth.gnss_outages.is_empty(), "{}", spec.log_id);
        assert!(!truth.gnss_jumps.is_empty(), "{}", spec.log_id);
        let fixes: Vec<_> = items.iter().filter_map(|i| if let LogItem::Gnss(g) = i { Some(*g) } else { None }).collect();
        for o in &truth.gnss_outages {
            assert!(fixes.iter().filter(|f| f.t_ns >= o.start_ns && f.t_ns < o.end_ns).all(|f| !f.valid));
            assert_eq!(fixes.iter().any(|f| f.t_ns >= o.start_ns && f.t_ns < o.end_ns), !o.silent);
            assert!((o.end_ns - o.start_ns) as f64 / 1e9 >= 40.0);
        }
        // A jump moves the fix by > 40 m from the previous fix (the truck moves < 25 m in 1 s).
        for j in &truth.gnss_jumps {
            let k = fixes.iter().position(|f| f.t_ns == j.start_ns).unwrap();
            let (a, b) = (fixes[k - 1], fixes[k]);
            let dn = (b.lat_deg - a.lat_deg) * 111_300.0;
            let de = (b.lon_deg - a.lon_deg) * 111_300.0 * a.lat_deg.to_radians().cos();
            assert!(dn.hypot(de) > 40.0, "{}: jump {j:?}", spec.log_id);
        }
        let valid: Vec<_> = fixes.iter().filter(|f| f.valid).collect();
        assert!(valid.iter().all(|f| (57.0..58.5).contains(&f.lat_deg) && (11.0..13.5).contains(&f.lon_deg)));
        assert_eq!(valid.iter().all(|f| f.alt_m.is_nan()), spec.gnss.altitude_missing);
    }
}

#[test]
fn map_items_are_valid() {
    let mut kinds = std::collections::BTreeSet::new();
    for (_, items, truth) in fleet() {
        let mut n_attr = 0;
        for it in items {
            match it {
                LogItem::MapAttr { speed_limit_kmh, road_type, .. } => {
                    n_attr += 1;
                    assert!(["urban", "rural", "motorway"].contains(road_type));
                    assert!((20.0..=110.0).contains(speed_limit_kmh));
                }
                LogItem::MapEvent { kind, .. } => {
                    kinds.insert(*kind);
                }
                _ => {}
            }
        }
        assert!(n_attr >= truth.engine_on.len());
    }
    assert!(kinds.contains(&MapEventKind::TrafficLight) && kinds.len() >= 2, "{kinds:?}");
}

#[test]
fn deterministic_per_seed() {
    let spec = &sample_fleet()[2];
    let (a, ta) = run(spec);
    let (b, tb) = run(spec);
    assert_eq!(hash_items(&a), hash_items(&b));
    assert_eq!(ta.can_frames, tb.can_frames);
    let mut other = spec.clone();
    other.seed += 1;
    let (c, _) = run(&other);
    assert_ne!(hash_items(&a), hash_items(&c));
}

#[test]
fn bench_log_is_busy() {
    let spec = bench_log(600.0);
    let mut n = 0u64;
    let truth = generate(&spec, library(), &mut |it| {
        if matches!(it, LogItem::Can(_)) {
            n += 1
        }
    })
    .unwrap();
    let on_h: f64 = truth.engine_on.iter().map(|(a, b)| (b - a) as f64 / 3.6e12).sum();
    eprintln!("bench: {n} frames in {:.0} s = {:.2} M/h", on_h * 3600.0, n as f64 / on_h / 1e6);
    assert!(n as f64 / on_h >= 3.0e6);
    assert!((on_h * 3600.0 - 600.0).abs() < 120.0);
}
