//! `opcycle synth`: sample N dOCs from a road (+ mission) sOC document, optional weather and traffic
//! sOC files and an optional reference mission, in parallel (rayon), each written as one mission OC MCAP
//! (`crate::mcapio::synth`), optionally also as a VECTO cycle, plus `synth-report.json`.
//!
//! Every input is read and checked before anything is written: a malformed or out-of-range sOC is refused
//! naming the file and field. dOC `i` depends on (seed, i) only, so the files are byte-identical whatever
//! the thread count. A dOC that fails (a simulator refusing a parameter, a write error) is one report line;
//! the others carry on.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::config::{SynthConfig, SynthConfigError};
use super::core::{DocStats, SynthDoc, SynthInputs, synthesize};
use super::traffic::resolve_traffic_map;
use super::validate::{json_error_field, validate_mission, validate_road, validate_traffic, validate_weather};
use crate::estimate::road::RoadSocDocument;
use crate::estimate::road::bootstrap::RoadBootstrap;
use crate::estimate::traffic::doc::{TrafficSocFile, check_format};
use crate::estimate::weather::doc::WeatherSocFile;
use crate::mcapio::contract::read_mission;
use crate::mcapio::synth::{Series, write_doc};
use crate::oc::{GridSignal, MissionOc};

/// Arguments of `opcycle synth`.
#[derive(clap::Args, Debug, Clone)]
pub struct SynthArgs {
    /// Road and mission sOC (`*.road.soc.json` from `opcycle estimate road`).
    #[arg(long)]
    pub road: PathBuf,
    /// Weather sOC (`*.weather.soc.json` from `opcycle estimate weather`).
    #[arg(long)]
    pub weather: Option<PathBuf>,
    /// Traffic sOC (`*.traffic.soc.json` from `opcycle estimate traffic`).
    #[arg(long)]
    pub traffic: Option<PathBuf>,
    /// Reference mission (`.oc.mcap`): fixes distance, mission stops, cargo and start time.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Number of dOCs ([synth] n).
    #[arg(short = 'n', long = "count")]
    pub n: Option<usize>,
    /// Mission distance, km.
    #[arg(long)]
    pub distance_km: Option<f64>,
    /// Weather and traffic duration, days.
    #[arg(long)]
    pub days: Option<f64>,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Also write each dOC driven in reverse.
    #[arg(long)]
    pub mirror: bool,
    /// Also write each dOC as a VECTO distance-based cycle (`.vdri`).
    #[arg(long)]
    pub vdri: bool,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Pipeline TOML (its [synth] table).
    #[arg(long)]
    pub pipeline: Option<PathBuf>,
    /// Draw each dOC from one replicate of this road bootstrap (`*.road.soc.bootstrap.json` from
    /// `opcycle estimate road --bootstrap N`) instead of the point estimate, so the dOCs' spread includes the
    /// estimation's own uncertainty.
    #[arg(long, value_name = "BOOTSTRAP.json")]
    pub parameter_uncertainty: Option<PathBuf>,
}

impl SynthArgs {
    /// The `[synth]` table with the command-line options applied.
    pub fn apply(&self, base: &SynthConfig) -> SynthConfig {
        let mut c = base.clone();
        if let Some(n) = self.n {
            c.n = n;
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        if self.distance_km.is_some() {
            c.distance_km = self.distance_km;
        }
        if self.days.is_some() {
            c.days = self.days;
        }
        c.mirror |= self.mirror;
        c.vdri |= self.vdri;
        c
    }
}

/// Errors that stop the stage before any output is written.
#[derive(Debug, thiserror::Error)]
pub enum SynthStageError {
    /// A settings key is out of range.
    #[error(transparent)]
    Config(#[from] SynthConfigError),
    /// An input cannot be read or parsed.
    #[error("{path}: {detail}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What failed (names the field where known).
        detail: String,
    },
    /// An input parses but holds values no simulator should run on.
    #[error("{path}: {field}: {detail}; nothing was written")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field path.
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// Writing the report failed.
    #[error("{path}: cannot write: {detail}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What failed.
        detail: String,
    },
}

/// The outcome of one dOC.
#[derive(Clone, Debug, Serialize)]
pub struct DocOutcome {
    /// dOC index.
    pub index: u64,
    /// True for the mirrored twin.
    pub mirror: bool,
    /// The stream seed word (seed, index).
    pub seed: u64,
    /// Files written.
    pub outputs: Vec<PathBuf>,
    /// Figures.
    pub stats: Option<DocStats>,
    /// Absent models.
    pub absent: Vec<String>,
    /// The error, when it failed.
    pub error: Option<String>,
    /// The bootstrap replicate the road and mission parameters came from (`--parameter-uncertainty`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameter_replicate: Option<u64>,
}

/// `synth-report.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SynthReport {
    /// The road sOC file.
    pub road_soc: String,
    /// The weather sOC file.
    pub weather_soc: Option<String>,
    /// The traffic sOC file.
    pub traffic_soc: Option<String>,
    /// The reference mission.
    pub reference: Option<String>,
    /// The settings used.
    pub config: SynthConfig,
    /// Per dOC (and mirror), in index order.
    pub docs: Vec<DocOutcome>,
}

impl SynthReport {
    /// True when no dOC failed.
    pub fn all_ok(&self) -> bool {
        self.docs.iter().all(|d| d.error.is_none())
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, SynthStageError> {
    let text = std::fs::read_to_string(path).map_err(|e| SynthStageError::Read { path: path.to_path_buf(), detail: format!("cannot read: {e}") })?;
    serde_json::from_str(&text).map_err(|e| {
        let field = json_error_field(&text, &e).map(|f| format!(" (field `{f}`)")).unwrap_or_default();
        SynthStageError::Read { path: path.to_path_buf(), detail: format!("not a valid sOC document{field}: {e}") }
    })
}

fn invalid(path: &Path, e: super::SynthError) -> SynthStageError {
    match e {
        super::SynthError::Invalid { field, detail } => SynthStageError::Invalid { path: path.to_path_buf(), field, detail },
        other => SynthStageError::Read { path: path.to_path_buf(), detail: other.to_string() },
    }
}

/// The loaded and checked inputs.
pub struct Loaded {
    /// Road and mission sOC.
    pub road: RoadSocDocument,
    /// Weather sOC file.
    pub weather: Option<WeatherSocFile>,
    /// Traffic sOC file.
    pub traffic: Option<TrafficSocFile>,
    /// Reference mission.
    pub reference: Option<MissionOc>,
    /// Road bootstrap replicates to draw parameters from.
    pub parameters: Option<RoadBootstrap>,
}

/// Reads and checks every input (nothing is written).
pub fn load(args: &SynthArgs) -> Result<Loaded, SynthStageError> {
    let road: RoadSocDocument = read_json(&args.road)?;
    validate_road(&road.road).map_err(|e| invalid(&args.road, e))?;
    validate_mission(&road.mission).map_err(|e| invalid(&args.road, e))?;
    let weather = match &args.weather {
        Some(p) => {
            let w: WeatherSocFile = read_json(p)?;
            validate_weather(&w.soc).map_err(|e| invalid(p, e))?;
            if !w.local_utc_offset_h.is_finite() {
                return Err(SynthStageError::Invalid { path: p.clone(), field: "local_utc_offset_h".into(), detail: "not finite".into() });
            }
            Some(w)
        }
        None => None,
    };
    let traffic = match &args.traffic {
        Some(p) => {
            let t: TrafficSocFile = read_json(p)?;
            check_format(&t.format).map_err(|detail| SynthStageError::Invalid { path: p.clone(), field: "format".into(), detail })?;
            validate_traffic(&t.soc).map_err(|e| invalid(p, e))?;
            Some(t)
        }
        None => None,
    };
    let reference = match &args.reference {
        Some(p) => Some(read_mission(p).map_err(|e| SynthStageError::Read { path: p.clone(), detail: e.to_string() })?),
        None => None,
    };
    let parameters = match &args.parameter_uncertainty {
        Some(p) => {
            let b: RoadBootstrap = read_json(p)?;
            if b.replicate_socs.is_empty() {
                return Err(SynthStageError::Invalid { path: p.clone(), field: "replicate_socs".into(), detail: "no replicate to draw from".into() });
            }
            for (k, r) in b.replicate_socs.iter().enumerate() {
                let prefix = |e: super::SynthError| match invalid(p, e) {
                    SynthStageError::Invalid { path, field, detail } => {
                        SynthStageError::Invalid { path, field: format!("replicate_socs[{k}].{field}"), detail }
                    }
                    other => other,
                };
                validate_road(&r.road).map_err(prefix)?;
                validate_mission(&r.mission).map_err(prefix)?;
            }
            Some(b)
        }
        None => None,
    };
    Ok(Loaded { road, weather, traffic, reference, parameters })
}

/// The dOC as a VECTO distance-based cycle: one row per grid cell (`<s>` its start, `<v>` the target
/// speed in km/h, `<grad>` its grade, 0 where absent, `<stop>` the standstill time of the stops in it) and a
/// closing row at the grid's end, so `import-vecto` resamples it to the same cells.
pub fn vdri_text(oc: &MissionOc) -> String {
    let g = &oc.grid;
    let n = g.len();
    let v = g.get(GridSignal::SpeedMps);
    let grade = g.get(GridSignal::GradePct);
    let mut stop = vec![0.0; n];
    for e in &oc.events {
        if matches!(e.kind, crate::oc::EventKind::RoadStop | crate::oc::EventKind::MissionStop) && n > 0 {
            let k = ((e.dist_m / g.spacing_m).floor().max(0.0) as usize).min(n - 1);
            stop[k] += e.duration_s;
        }
    }
    let mut s = String::from("<s>,<v>,<grad>,<stop>\n");
    let mut last_v = 0.0;
    let mut last_g = 0.0;
    for k in 0..n {
        let vk = v.map_or(0.0, |v| v[k] * 3.6);
        let gk = grade.map_or(0.0, |x| x[k]);
        let gk = if gk.is_finite() { gk } else { 0.0 };
        let _ = writeln!(s, "{},{},{},{}", g.dist_m(k), vk, gk, stop[k]);
        last_v = vk;
        last_g = gk;
    }
    let _ = writeln!(s, "{},{},{},0", g.dist_m(n), last_v, last_g);
    s
}

/// Writes one dOC (and its `.vdri` when asked) into `out` with the provenance metadata `prov`.
pub fn write_one(doc: &SynthDoc, out: &Path, vdri: bool, prov: &BTreeMap<String, String>) -> Result<Vec<PathBuf>, String> {
    let stem = doc.oc.summary.id.stem();
    let dest = out.join(format!("{}.oc.mcap", crate::io::paths::component(&stem)));
    let series: Vec<Series<'_>> = doc.series.iter().map(|s| Series { topic: &s.topic, t_ns: &s.t_ns, values: &s.values }).collect();
    let mut p = prov.clone();
    p.insert("index".into(), doc.index.to_string());
    p.insert("mirror".into(), doc.mirror.to_string());
    p.insert("absent".into(), doc.absent.join("\n"));
    write_doc(&dest, &doc.oc, &doc.grid_extra, &series, doc.traffic.as_ref(), p).map_err(|e| e.to_string())?;
    let mut outs = vec![dest];
    if vdri {
        let v = out.join(format!("{}.vdri", crate::io::paths::component(&stem)));
        crate::io::atomic::write_atomic(&v, |mut f| {
            use std::io::Write as _;
            f.write_all(vdri_text(&doc.oc).as_bytes())?;
            f.sync_all()
        })
        .map_err(|e| format!("{}: {e}", v.display()))?;
        outs.push(v);
    }
    Ok(outs)
}

/// Generates and writes the dOCs (in parallel; the result is in index order).
pub fn run(args: &SynthArgs, cfg: &SynthConfig, loaded: &Loaded) -> Result<SynthReport, SynthStageError> {
    cfg.validate()?;
    let doc = &loaded.road;
    let customer = doc.sources.first().map_or("synth".to_string(), |s| s.customer.clone());
    let log = format!("{}-synth", crate::io::paths::component(&doc.name));
    let set = cfg.settings(&customer, "synth", &log);
    if let (Some(t), Some(p)) = (&loaded.traffic, &args.traffic) {
        // Checked once, before any dOC is drawn: the classes named must exist in both sOCs.
        resolve_traffic_map(&doc.road, &t.soc, &cfg.traffic_road_types).map_err(|e| invalid(p, e))?;
    }
    let inp = SynthInputs {
        road: &doc.road,
        mission: &doc.mission,
        weather: loaded.weather.as_ref().map(|w| (&w.soc, (w.local_utc_offset_h * 3600.0).round() as i64)),
        traffic: loaded.traffic.as_ref().map(|t| (&t.soc, (t.local_utc_offset_h * 3600.0).round() as i64)),
        reference: loaded.reference.as_ref(),
    };
    let mut prov = BTreeMap::new();
    prov.insert("road_soc".to_string(), args.road.display().to_string());
    prov.insert("weather_soc".to_string(), args.weather.as_ref().map(|p| p.display().to_string()).unwrap_or_default());
    prov.insert("traffic_soc".to_string(), args.traffic.as_ref().map(|p| p.display().to_string()).unwrap_or_default());
    prov.insert("reference".to_string(), args.reference.as_ref().map(|p| p.display().to_string()).unwrap_or_default());
    prov.insert("seed".to_string(), cfg.seed.to_string());
    if let Some(p) = &args.parameter_uncertainty {
        prov.insert("parameter_uncertainty".to_string(), p.display().to_string());
    }
    prov.insert("streams".to_string(), "StdRng::seed_from_u64(splitmix64(splitmix64(splitmix64(seed) ^ index) ^ model tag))".into());
    std::fs::create_dir_all(&args.out).map_err(|e| SynthStageError::Write { path: args.out.clone(), detail: e.to_string() })?;
    let docs: Vec<Vec<DocOutcome>> = (0..cfg.n as u64)
        .into_par_iter()
        .map(|i| {
            let seed = super::rng::splitmix64(super::rng::splitmix64(cfg.seed) ^ i);
            let (inp, replicate, prov) = match &loaded.parameters {
                Some(b) => {
                    let k = super::rng::stream_seed(cfg.seed, i, super::rng::Stream::Parameters) % b.replicate_socs.len() as u64;
                    let r = &b.replicate_socs[k as usize];
                    let mut prov = prov.clone();
                    prov.insert("parameter_replicate".to_string(), r.index.to_string());
                    (SynthInputs { road: &r.road, mission: &r.mission, ..inp }, Some(r.index), std::borrow::Cow::Owned(prov))
                }
                None => (SynthInputs { ..inp }, None, std::borrow::Cow::Borrowed(&prov)),
            };
            match synthesize(&inp, &set, i, cfg.mirror) {
                Ok(ds) => ds
                    .into_iter()
                    .map(|d| {
                        let r = write_one(&d, &args.out, cfg.vdri, &prov);
                        let (outputs, error) = match r {
                            Ok(o) => (o, None),
                            Err(e) => (Vec::new(), Some(e)),
                        };
                        DocOutcome {
                            index: i,
                            mirror: d.mirror,
                            seed,
                            outputs,
                            stats: Some(d.stats),
                            absent: d.absent,
                            error,
                            parameter_replicate: replicate,
                        }
                    })
                    .collect(),
                Err(e) => vec![DocOutcome {
                    index: i,
                    mirror: false,
                    seed,
                    outputs: Vec::new(),
                    stats: None,
                    absent: Vec::new(),
                    error: Some(e.to_string()),
                    parameter_replicate: replicate,
                }],
            }
        })
        .collect();
    Ok(SynthReport {
        road_soc: args.road.display().to_string(),
        weather_soc: args.weather.as_ref().map(|p| p.display().to_string()),
        traffic_soc: args.traffic.as_ref().map(|p| p.display().to_string()),
        reference: args.reference.as_ref().map(|p| p.display().to_string()),
        config: cfg.clone(),
        docs: docs.into_iter().flatten().collect(),
    })
}

/// Runs the command: loads and checks the inputs, generates, prints one line per dOC and a summary,
/// writes `<out>/synth-report.json`. Returns whether every dOC succeeded.
pub fn run_cli(args: &SynthArgs, base: &SynthConfig) -> Result<bool, SynthStageError> {
    let cfg = args.apply(base);
    cfg.validate()?;
    let loaded = load(args)?;
    let rep = run(args, &cfg, &loaded)?;
    for d in &rep.docs {
        match (&d.error, &d.stats) {
            (None, Some(s)) => println!(
                "ok   dOC {}{}: {:.1} km, {:.2} h, {} road stop(s), {} mission stop(s), {} curve(s), grade variance {} -> {}",
                d.index,
                if d.mirror { " (mirror)" } else { "" },
                s.length_m / 1000.0,
                s.duration_s / 3600.0,
                s.road_stops,
                s.mission_stops,
                s.curves,
                s.grade_variance_pct2.map_or("absent".to_string(), |v| format!("{v:.3} %^2")),
                d.outputs.first().map(|p| p.display().to_string()).unwrap_or_default()
            ),
            (Some(e), _) => eprintln!("FAIL dOC {}: {e}", d.index),
            _ => {}
        }
    }
    let ok = rep.docs.iter().filter(|d| d.error.is_none()).count();
    println!("synthesised {ok} of {} dOC file(s) under {}; {} failed", rep.docs.len(), args.out.display(), rep.docs.len() - ok);
    let path = args.out.join("synth-report.json");
    crate::io::atomic::write_json(&path, &rep).map_err(|e| SynthStageError::Write { path: path.clone(), detail: e.to_string() })?;
    Ok(rep.all_ok())
}
