//! The ingest runner: discovers logs, reads each in one streaming pass through `mcapio`, calls the
//! pure core and writes each mission's OC file through `mcapio::contract`; one report line per file.

pub mod decode;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::config::IngestConfig;
use super::{accumulate, gnss, mission, timeline};

use crate::mcapio::read::{self, Item, ReadError};
use crate::mcapio::{McapIoError, contract};
use crate::oc::{MissionId, Signal};
use decode::{ChannelError, DbcExtra, Decoder};

/// Why a log could not be ingested. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The MCAP could not be read.
    #[error(transparent)]
    Mcap(#[from] McapIoError),
    /// A topic the pipeline maps cannot be decoded.
    #[error("{path}: topic {topic}: {detail}")]
    Channel {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// What is wrong.
        detail: String,
    },
    /// Nothing in the file gives speed, distance or position.
    #[error("{path}: no usable vehicle data: {detail}")]
    NoData {
        /// The file.
        path: PathBuf,
        /// What was found instead and what is needed.
        detail: String,
    },
    /// The log's samples span more time than one log can (a logger clock jump, or merged logs).
    #[error(
        "{path}: samples span {days:.1} days, from log time {first_s:.3} s to {last_s:.3} s (more than 7 days: a logger clock jump? split the log, or fix its timestamps)"
    )]
    TimeSpan {
        /// The file.
        path: PathBuf,
        /// First sample time, s since the epoch.
        first_s: f64,
        /// Last sample time, s since the epoch.
        last_s: f64,
        /// The span, days.
        days: f64,
    },
    /// A DBC file named in the pipeline could not be used.
    #[error("DBC {path}: {detail}")]
    Dbc {
        /// The DBC file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// Two or more inputs carry the same identity, so they would write the same mission files.
    #[error(
        "{path}: identity {identity} is also claimed by {others}; none of these files was ingested (two logs must not write the same missions): give each log its own log_id in its opcycle.identity metadata (or its own file name under <customer>/<vehicle>/)"
    )]
    DuplicateIdentity {
        /// The file.
        path: PathBuf,
        /// customer/vehicle/log.
        identity: String,
        /// The other inputs with that identity.
        others: String,
    },
    /// An output could not be written.
    #[error("{path}: {source}")]
    Output {
        /// The input file whose output failed.
        path: PathBuf,
        /// The writer's error.
        source: McapIoError,
    },
}

/// The longest time a single log may span: the dense per-bin timeline of a week at 1 s bins
/// holds about 0.6 M bins per signal (under 100 MB in all).
pub const MAX_SPAN_DAYS: f64 = 7.0;

/// One mission written.
#[derive(Clone, Debug, Serialize)]
pub struct MissionReport {
    /// Output file.
    pub output: PathBuf,
    /// Mission index in the log.
    pub index: usize,
    /// Distance, m.
    pub distance_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Why the mission ended.
    pub end_reason: String,
    /// Number of events.
    pub events: usize,
}

/// What ingesting one file did.
#[derive(Clone, Debug, Serialize)]
pub struct FileReport {
    /// Input file.
    pub input: PathBuf,
    /// Customer, vehicle and log identity used.
    pub customer: String,
    /// Vehicle identity.
    pub vehicle: String,
    /// Log identity.
    pub log: String,
    /// Where the identity came from: `metadata`, `folders`, `folders+vin` (customer from the folder,
    /// vehicle from the VIN on the bus) or `default`.
    pub identity_source: String,
    /// Missions written.
    pub missions: Vec<MissionReport>,
    /// Warnings (documented recoveries).
    pub warnings: Vec<String>,
    /// Per-topic statistics.
    pub topics: std::collections::BTreeMap<String, accumulate::TopicStats>,
    /// Messages read.
    pub messages: u64,
}

/// Loads the DBC signals named in the config (paths relative to `base`).
pub fn load_dbc(cfg: &IngestConfig, base: &Path) -> Result<Vec<DbcExtra>, IngestError> {
    let mut out = Vec::new();
    for m in &cfg.dbc {
        let path = base.join(&m.file);
        let bytes = std::fs::read(&path).map_err(|e| IngestError::Dbc { path: path.clone(), detail: e.to_string() })?;
        let dbc = crate::formats::can::dbc::Dbc::parse_bytes(&bytes).map_err(|e| IngestError::Dbc { path: path.clone(), detail: e.to_string() })?;
        let found = dbc.messages.iter().find_map(|msg| msg.signal(&m.signal).map(|s| (msg.id, s.clone())));
        let Some((message_id, signal)) = found else {
            return Err(IngestError::Dbc { path, detail: format!("no signal named {:?}", m.signal) });
        };
        let canonical = Signal::from_name(&m.canonical)
            .ok_or_else(|| IngestError::Dbc { path: path.clone(), detail: format!("unknown canonical signal {:?}", m.canonical) })?;
        out.push(DbcExtra { message_id, signal, canonical, scale: m.scale });
    }
    Ok(out)
}

/// Identity from the folder layout `<root>/<customer>/<vehicle>/.../<file>`.
fn folder_identity(path: &Path, root: Option<&Path>) -> Option<(String, String)> {
    let rel: Vec<String> = match root {
        Some(r) => path.strip_prefix(r).ok()?.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect(),
        None => {
            let parent = path.parent()?;
            let v = parent.file_name()?.to_string_lossy().into_owned();
            let c = parent.parent()?.file_name()?.to_string_lossy().into_owned();
            vec![c, v, String::new()]
        }
    };
    if rel.len() >= 3 { Some((rel[0].clone(), rel[1].clone())) } else { None }
}

/// Ingests one log: reads it in one pass, splits it into missions and writes each mission's OC
/// to `<out>/<customer>/<vehicle>/<log>.m<k>.oc.mcap`.
pub fn ingest_file(path: &Path, root: Option<&Path>, cfg: &IngestConfig, dbc: &[DbcExtra], out: &Path) -> Result<FileReport, IngestError> {
    let meta = read::metadata_named(path, crate::mcapio::IDENTITY_METADATA)?;
    ingest_with_identity(path, &resolve_identity(path, root, meta.as_ref()), cfg, dbc, out)
}

/// [`ingest_file`] with the identity already decided (see [`plan_identities`]).
pub fn ingest_with_identity(path: &Path, ident: &InputIdentity, cfg: &IngestConfig, dbc: &[DbcExtra], out: &Path) -> Result<FileReport, IngestError> {
    let mut dec = Decoder::new(cfg, dbc);
    let res = read::for_each(path, |item| -> Result<(), ChannelError> {
        match item {
            Item::Message(m) => dec.message(&m),
            Item::Metadata { name, map } => {
                dec.metadata(name, map);
                Ok(())
            }
        }
    });
    let stats = match res {
        Ok(s) => s,
        Err(ReadError::Mcap(e)) => return Err(e.into()),
        Err(ReadError::Callback(c)) => return Err(IngestError::Channel { path: path.to_path_buf(), topic: c.topic, detail: c.detail }),
    };
    let c = dec.out;
    let mut warnings = Vec::new();
    if let Some(t) = &stats.truncated {
        warnings.push(format!("{}: {t}", path.display()));
    }
    for (topic, st) in &c.topics {
        let skipped = st.undecodable + st.out_of_range + st.backwards;
        if skipped > 0 {
            warnings.push(format!(
                "topic {topic}: skipped {} undecodable, {} out-of-range or non-finite, {} time-going-backwards samples (first at log time {:.3} s)",
                st.undecodable,
                st.out_of_range,
                st.backwards,
                st.first_problem_ns.unwrap_or(0) as f64 * 1e-9
            ));
        }
    }
    let InputIdentity { customer, mut vehicle, log, source: mut identity_source, warning } = ident.clone();
    // The truck's own VIN (J1939 PGN 65260 over the transport protocol) names the vehicle before the
    // folder does; metadata still wins.
    if identity_source == "folders"
        && let Some(vin) = c.vehicle_id.vin()
    {
        vehicle = vin.to_string();
        identity_source = "folders+vin";
    }
    if let Some(w) = warning {
        warnings.push(w);
    }
    let has_motion =
        c.signals.contains_key(&Signal::WheelSpeedMps) || c.signals.contains_key(&Signal::TotalDistanceM) || c.fixes.iter().any(|f| f.valid);
    if !has_motion {
        let seen: Vec<String> =
            c.topics.iter().map(|(t, s)| format!("{t} ({})", if s.schema.is_empty() { "no schema" } else { &s.schema })).collect();
        return Err(IngestError::NoData {
            path: path.to_path_buf(),
            detail: format!(
                "no wheel speed (J1939 CCVS1), odometer (VDHR) or GNSS fix found; topics seen: [{}]; \
                 log raw CAN as can_msgs/msg/Frame, GNSS as sensor_msgs/msg/NavSatFix or foxglove.LocationFix, \
                 or map decoded topics in the pipeline TOML ([[ingest.decoded]])",
                seen.join(", ")
            ),
        });
    }
    if let Some((first, last)) = timeline::span_ns(&c) {
        let days = (last - first) as f64 / 86_400e9;
        if days > MAX_SPAN_DAYS {
            return Err(IngestError::TimeSpan { path: path.to_path_buf(), first_s: first as f64 * 1e-9, last_s: last as f64 * 1e-9, days });
        }
    }
    let Some(tl) = timeline::Timeline::build(&c, cfg) else {
        return Err(IngestError::NoData { path: path.to_path_buf(), detail: "no samples".into() });
    };
    warnings.extend(tl.warnings.iter().cloned());
    let track = gnss::clean_track(&c.fixes, cfg.gnss_jump_margin_m, |a, b| {
        let ka = tl.bin_of(a);
        let kb = tl.bin_of(b);
        if tl.distance_source == "gnss" { f64::NAN } else { tl.dist_inc[ka..=kb.max(ka)].iter().sum::<f64>() + 2.0 }
    });
    if !track.jumps.is_empty() {
        warnings.push(format!(
            "GNSS: {} fixes rejected as jumps (first at log time {:.3} s); see gnss_jump events",
            track.jumps.len(),
            track.jumps[0].t_ns as f64 * 1e-9
        ));
    }
    for t in &track.reanchored {
        warnings.push(format!("GNSS: track re-anchored at log time {:.3} s after consistent fixes disagreed with it", *t as f64 * 1e-9));
    }
    let mut report = FileReport {
        input: path.to_path_buf(),
        customer: customer.clone(),
        vehicle: vehicle.clone(),
        log: log.clone(),
        identity_source: identity_source.into(),
        missions: Vec::new(),
        warnings: Vec::new(),
        topics: c.topics.clone(),
        messages: stats.messages,
    };
    let mut index = 0;
    for (s, e, reason) in tl.missions(cfg) {
        let d: f64 = tl.dist_inc[s..e].iter().sum();
        if d < cfg.min_mission_m {
            if d > 0.0 {
                warnings.push(format!(
                    "stretch from log time {:.0} s to {:.0} s covers only {d:.0} m (< min_mission_m): not a mission",
                    tl.bin_start_ns(s) as f64 * 1e-9,
                    tl.bin_start_ns(e) as f64 * 1e-9
                ));
            }
            continue;
        }
        let id = MissionId { customer: customer.clone(), vehicle: vehicle.clone(), log: log.clone(), index };
        let oc = mission::build_mission(id, &tl, &c, &track, s, e, reason, cfg, &warnings);
        let dest = crate::io::paths::mission_file(out, &oc.summary.id, ".oc.mcap");
        contract::write_mission(&dest, &oc).map_err(|source| IngestError::Output { path: path.to_path_buf(), source })?;
        report.missions.push(MissionReport {
            output: dest,
            index,
            distance_m: oc.summary.distance_m,
            duration_s: oc.summary.duration_s(),
            end_reason: reason.into(),
            events: oc.events.len(),
        });
        index += 1;
    }
    if report.missions.is_empty() {
        warnings.push(format!("{}: no mission of at least {} m found", path.display(), cfg.min_mission_m));
    }
    report.warnings = warnings;
    Ok(report)
}

/// The `.mcap` files under each input (a file or a folder, searched recursively, sorted),
/// with the folder they were found under.
pub fn discover(inputs: &[PathBuf]) -> Result<Vec<(PathBuf, Option<PathBuf>)>, std::io::Error> {
    crate::io::inputs::discover(inputs, ".mcap")
}

/// Result of a fleet run: per-file reports and failures.
#[derive(Debug, Default, Serialize)]
pub struct FleetReport {
    /// Files ingested.
    pub ingested: Vec<FileReport>,
    /// Files that failed, with the reason.
    pub failed: Vec<(PathBuf, String)>,
}

/// The identity an input's missions are written under, decided before any output is written.
#[derive(Clone, Debug, PartialEq)]
pub struct InputIdentity {
    /// Customer.
    pub customer: String,
    /// Vehicle.
    pub vehicle: String,
    /// Log.
    pub log: String,
    /// `metadata`, `folders` or `default`.
    pub source: &'static str,
    /// Set when no identity was found (`unknown/unknown`).
    pub warning: Option<String>,
}

impl InputIdentity {
    /// The output folder and file-name stem this identity claims, as path components.
    fn key(&self) -> (String, String, String) {
        use crate::io::paths::component;
        (component(&self.customer), component(&self.vehicle), component(&self.log))
    }
}

/// The identity of one input: its `opcycle.identity` metadata (customer and vehicle both given;
/// log id defaulting to the file stem), else the folder layout `<customer>/<vehicle>/`, else
/// `unknown/unknown` with a warning.
pub fn resolve_identity(path: &Path, root: Option<&Path>, meta: Option<&std::collections::BTreeMap<String, String>>) -> InputIdentity {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "log".into());
    if let Some(m) = meta
        && let (Some(cu), Some(ve)) = (m.get("customer"), m.get("vehicle"))
    {
        let log = m.get("log_id").cloned().unwrap_or(stem);
        return InputIdentity { customer: cu.clone(), vehicle: ve.clone(), log, source: "metadata", warning: None };
    }
    if let Some((cu, ve)) = folder_identity(path, root) {
        return InputIdentity { customer: cu, vehicle: ve, log: stem, source: "folders", warning: None };
    }
    InputIdentity {
        customer: "unknown".into(),
        vehicle: "unknown".into(),
        log: stem,
        source: "default",
        warning: Some(format!(
            "{}: no {} metadata and no <customer>/<vehicle>/ folders: identity set to unknown/unknown",
            path.display(),
            crate::mcapio::IDENTITY_METADATA
        )),
    }
}

/// Reads every input's identity (from the summary's metadata index where the file has one) and
/// refuses inputs that would claim the same outputs: each of them fails, naming the others, and
/// nothing is written for them. The others carry on.
pub fn plan_identities(files: &[(PathBuf, Option<PathBuf>)]) -> Vec<Result<InputIdentity, IngestError>> {
    let mut idents: Vec<Result<InputIdentity, IngestError>> = files
        .par_iter()
        .map(|(p, root)| {
            let meta = read::metadata_named(p, crate::mcapio::IDENTITY_METADATA)?;
            Ok(resolve_identity(p, root.as_deref(), meta.as_ref()))
        })
        .collect();
    let mut by_key: std::collections::BTreeMap<(String, String, String), Vec<usize>> = std::collections::BTreeMap::new();
    for (i, r) in idents.iter().enumerate() {
        if let Ok(id) = r {
            by_key.entry(id.key()).or_default().push(i);
        }
    }
    for group in by_key.values().filter(|g| g.len() > 1) {
        for &i in group {
            let Ok(id) = &idents[i] else { continue };
            let others: Vec<PathBuf> = group.iter().filter(|&&j| j != i).map(|&j| files[j].0.clone()).collect();
            let err = IngestError::DuplicateIdentity {
                path: files[i].0.clone(),
                identity: format!("{}/{}/{}", id.customer, id.vehicle, id.log),
                others: others.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
            };
            idents[i] = Err(err);
        }
    }
    idents
}

/// Ingests many files in parallel; a failed file is reported and the others carry on. Inputs
/// that claim the same identity fail before anything is written ([`plan_identities`]).
pub fn ingest_all(files: &[(PathBuf, Option<PathBuf>)], cfg: &IngestConfig, dbc: &[DbcExtra], out: &Path) -> FleetReport {
    let idents = plan_identities(files);
    let results: Vec<_> = files
        .par_iter()
        .zip(idents.into_par_iter())
        .map(|((p, _), id)| (p.clone(), id.and_then(|id| ingest_with_identity(p, &id, cfg, dbc, out))))
        .collect();
    let mut rep = FleetReport::default();
    for (p, r) in results {
        match r {
            Ok(f) => rep.ingested.push(f),
            Err(e) => rep.failed.push((p, e.to_string())),
        }
    }
    rep
}

/// Runs `opcycle ingest`: discovers the logs, ingests them in parallel, prints one line per file and
/// a summary, and writes `<out>/ingest-report.json`.
pub fn run_cli(inputs: &[PathBuf], cfg: &IngestConfig, base: &Path, out: &Path) -> anyhow::Result<crate::io::report::Outcome> {
    use crate::io::report::{Outcome, write_json_atomic};
    use anyhow::bail;
    let dbc = load_dbc(cfg, base)?;
    let files = discover(inputs)?;
    if files.is_empty() {
        bail!("no .mcap files found under {}", inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let rep = ingest_all(&files, cfg, &dbc, out);
    for f in &rep.ingested {
        let km: f64 = f.missions.iter().map(|m| m.distance_m).sum::<f64>() / 1000.0;
        crate::io::report::ok_line(format_args!(
            "{}: {}/{}/{}: {} mission(s), {km:.1} km, {} messages",
            f.input.display(),
            f.customer,
            f.vehicle,
            f.log,
            f.missions.len(),
            f.messages
        ));
        for w in &f.warnings {
            println!("     warning: {w}");
        }
    }
    for (p, e) in &rep.failed {
        crate::io::report::fail_line(p.display(), e);
    }
    let missions: usize = rep.ingested.iter().map(|f| f.missions.len()).sum();
    println!(
        "ingested {} of {} file(s): {missions} mission(s) written under {}; {} failed",
        rep.ingested.len(),
        files.len(),
        out.display(),
        rep.failed.len()
    );
    write_json_atomic(&out.join("ingest-report.json"), &rep)?;
    Ok(if rep.failed.is_empty() { Outcome::Success } else { Outcome::Partial })
}
