//! Helpers shared by the fuzz targets: a per-process scratch folder and the ingest invariants.
#![allow(dead_code)]

use std::path::{Component, Path, PathBuf};
use std::sync::OnceLock;

use opcycle::ingest::{IngestConfig, ingest_file};
use opcycle::mcapio::contract::read_mission;
use opcycle::oc::CanFrame;

/// A scratch folder unique to this process (removed by nothing: it lives under the system temp folder).
pub fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("opcycle-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(d.join("in/fleet/truck")).expect("scratch folder");
        d
    })
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() { files_under(&p, out) } else { out.push(p) }
        }
    }
}

/// Ingests `bytes` as the MCAP file `<scratch>/in/fleet/truck/log.mcap` and checks what ingest promises:
/// no panic, every output under `--out` (no `..`), no temporary file left, and every mission it wrote reads back.
pub fn ingest_bytes(bytes: &[u8]) {
    let dir = scratch();
    let input = dir.join("in/fleet/truck/log.mcap");
    std::fs::write(&input, bytes).expect("write the input");
    let out = dir.join("out");
    let _ = std::fs::remove_dir_all(&out);
    let cfg = IngestConfig::default();
    match ingest_file(&input, Some(&dir.join("in")), &cfg, &[], &out) {
        Ok(rep) => {
            for m in &rep.missions {
                assert!(m.output.starts_with(&out), "output {} outside {}", m.output.display(), out.display());
                let rel = m.output.strip_prefix(&out).expect("under out");
                assert!(rel.components().all(|c| matches!(c, Component::Normal(_))), "output {}", m.output.display());
                let oc = read_mission(&m.output).unwrap_or_else(|e| panic!("ingest wrote a mission it cannot read: {e}"));
                assert_eq!(oc.summary.id.index, m.index);
            }
            let _ = rep.warnings.join("\n");
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.is_empty());
        }
    }
    let mut files = Vec::new();
    files_under(&out, &mut files);
    for f in &files {
        let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        assert!(!name.contains(".tmp-"), "temporary file left behind: {}", f.display());
    }
}

/// The [`CanFrame`] contract: at most 8 bytes, zero beyond `len`, id within its width.
pub fn check_frame(f: &CanFrame) {
    assert!(f.len <= 8, "{f:?}");
    assert!(f.data[usize::from(f.len)..].iter().all(|&b| b == 0), "{f:?}");
    if f.extended {
        assert!(f.id <= 0x1FFF_FFFF, "{f:?}");
    } else {
        assert!(f.id <= 0x7FF, "{f:?}");
    }
}
