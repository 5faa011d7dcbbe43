//! The `opcycle view` runner: finds the outputs, reads each through `mcapio::dump` (in parallel),
//! builds the scene (pure) and hands it to the Rerun adapter (`run/rrd.rs`, cargo feature `view`),
//! which saves a `.rrd` (atomically: temporary file + rename) or streams to a spawned viewer.
//!
//! One report line per file; a file that cannot be read is a `FAIL` line and the others carry on
//! (exit 1); a file no opcycle stage wrote is skipped with a note when found in a folder, a `FAIL`
//! when named directly.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use super::input::{FileData, Kind, Line};
use crate::io::report::{Outcome, fail_line, ok_line};
use crate::mcapio::dump;

/// Arguments of `opcycle view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// Output files of any stage (`*.oc.mcap`, `*.bev.mcap`, `mission-matrix.mcap`, `*.soc.mcap`,
    /// weather/traffic sOC `.mcap`, `*.sim.mcap`, `fuel-distribution.mcap`) or folders searched
    /// recursively for them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Write the recording to this `.rrd` file instead of opening the viewer.
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Only the outputs of these stages (repeatable): ingest, classify, estimate, synth, sim.
    #[arg(long, value_parser = Kind::STAGES)]
    pub stage: Vec<String>,
}

/// Why `opcycle view` could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// Bad arguments or nothing to show.
    #[error("{0}")]
    Argument(String),
    /// Built without the viewer.
    #[error(
        "this opcycle was built without the `view` feature: rebuild with `cargo build --release --features view` (or `cargo install --path . --features view`)"
    )]
    NoFeature,
    /// The recording could not be written or streamed.
    #[error("{0}")]
    Output(String),
}

/// A file read: its contents and, when it ended early, where.
pub type ReadFile = Result<(FileData, Option<String>), String>;

/// Reads one file into the core's plain form; `label` is how it is named in the recording.
pub fn read_file(path: &Path, label: String) -> ReadFile {
    let d = dump::read_all(path).map_err(|e| e.to_string())?;
    let logs = d
        .logs
        .into_iter()
        .map(|(t, v)| (t, v.into_iter().map(|l| Line { t_ns: l.t_ns, level: l.level, name: l.name, text: l.text }).collect()))
        .collect();
    Ok((FileData { label, metadata: d.metadata, series: d.series, logs, fixes: d.fixes, events: d.events }, d.truncated))
}

fn label_of(path: &Path, base: Option<&PathBuf>) -> String {
    let rel = base.and_then(|b| path.strip_prefix(b).ok()).unwrap_or(path);
    let s = rel.to_string_lossy().replace('\\', "/");
    if base.is_some() {
        let b = base.and_then(|b| b.file_name()).map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if b.is_empty() { s } else { format!("{b}/{s}") }
    } else {
        path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or(s)
    }
}

/// Runs `opcycle view`.
pub fn run(args: &ViewArgs) -> Result<Outcome, ViewError> {
    if !cfg!(feature = "view") {
        return Err(ViewError::NoFeature);
    }
    let t0 = Instant::now();
    let found = crate::io::inputs::discover(&args.inputs, ".mcap").map_err(|e| ViewError::Argument(e.to_string()))?;
    let read: Vec<(PathBuf, bool, ReadFile)> =
        found.par_iter().map(|(p, base)| (p.clone(), base.is_none(), read_file(p, label_of(p, base.as_ref())))).collect();
    let mut files = Vec::new();
    let mut all_ok = true;
    let mut skipped = 0usize;
    for (path, named, r) in read {
        match r {
            Err(e) => {
                fail_line(path.display(), e);
                all_ok = false;
            }
            Ok((d, truncated)) => match Kind::of(&d) {
                None if named => {
                    fail_line(
                        path.display(),
                        "not an opcycle output (no opcycle.mission/bev/matrix/soc/sim metadata): raw truck logs need `opcycle ingest` first",
                    );
                    all_ok = false;
                }
                None => skipped += 1,
                Some(k) => {
                    let stage = k.stage_of(&d);
                    if !args.stage.is_empty() && !args.stage.iter().any(|s| s == stage) {
                        continue;
                    }
                    if let Some(t) = truncated {
                        eprintln!("warning: {}: {t}", path.display());
                    }
                    ok_line(format!("{}: {} ({stage})", path.display(), kind_name(k)));
                    files.push((d, k));
                }
            },
        }
    }
    if skipped > 0 {
        println!("skipped {skipped} .mcap file(s) that no opcycle stage wrote (raw logs?)");
    }
    if files.is_empty() {
        return Err(ViewError::Argument(format!(
            "nothing to show under {}: no opcycle outputs{}",
            args.inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
            if args.stage.is_empty() { String::new() } else { format!(" of stage(s) {}", args.stage.join(", ")) }
        )));
    }
    let t_read = t0.elapsed().as_secs_f64();
    let scene = super::build(&files);
    let t_build = t0.elapsed().as_secs_f64() - t_read;
    let logged = emit(&scene, args)?;
    println!(
        "{} {} file(s): {} entities, {} points (read {t_read:.2} s, build {t_build:.2} s, log {:.2} s)",
        args.save.as_ref().map_or("streamed".to_string(), |p| format!("wrote {}:", p.display())),
        files.len(),
        logged.0,
        logged.1,
        t0.elapsed().as_secs_f64() - t_read - t_build
    );
    Ok(Outcome::from_all_ok(all_ok))
}

/// The application id: the viewer keeps one layout per id, so the blueprint sent decides the view.
pub const APP_ID: &str = "opcycle";

#[cfg(feature = "view")]
pub mod rrd;

#[cfg(feature = "view")]
fn emit(scene: &super::scene::Scene, args: &ViewArgs) -> Result<(usize, usize), ViewError> {
    let logged = match &args.save {
        Some(dest) => {
            if let Some(dir) = dest.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| ViewError::Output(format!("{}: {e}", dir.display())))?;
            }
            let tmp = crate::io::atomic::temp_path(dest);
            match rrd::save(scene, APP_ID, &tmp) {
                Ok(l) => {
                    crate::io::atomic::commit_temp(&tmp, dest).map_err(|e| ViewError::Output(format!("{}: {e}", dest.display())))?;
                    l
                }
                Err(e) => {
                    crate::io::atomic::discard_temp(&tmp);
                    return Err(ViewError::Output(e));
                }
            }
        }
        None => rrd::spawn(scene, APP_ID).map_err(ViewError::Output)?,
    };
    Ok((logged.entities, logged.points))
}

#[cfg(not(feature = "view"))]
fn emit(_: &super::scene::Scene, _: &ViewArgs) -> Result<(usize, usize), ViewError> {
    Err(ViewError::NoFeature)
}

fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Mission => "mission OC",
        Kind::Bev => "bird's-eye view",
        Kind::Matrix => "mission matrix",
        Kind::RoadSoc => "road sOC",
        Kind::WeatherSoc => "weather sOC",
        Kind::TrafficSoc => "traffic sOC",
        Kind::SimRun => "sim run",
        Kind::FuelDistribution => "fuel distribution",
    }
}
