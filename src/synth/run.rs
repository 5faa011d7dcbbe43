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
use crate::estimate::road::bootstrap::{FORMAT as ROAD_BOOTSTRAP_FORMAT, RoadBootstrap};
use crate::estimate::traffic::doc::{TrafficSocFile, check_format};
use crate::estimate::weather::bootstrap::{FORMAT as WEATHER_BOOTSTRAP_FORMAT, WeatherBootstrap, WeatherReplicate};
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
    /// Draw each dOC's parameters from one replicate of a bootstrap instead of the point estimate, so the
    /// dOCs' spread includes the estimation's own uncertainty. Repeatable: at most one road bootstrap
    /// (`*.road.soc.bootstrap.json`, `opcycle estimate road --bootstrap N`: road and mission models) and
    /// one weather bootstrap (`*.weather.soc.bootstrap.json`, `opcycle estimate weather --bootstrap N`:
    /// weather models, needs `--weather`, pressure from the point estimate), told apart by their `format`;
    /// each kind is drawn from its own stream.
    #[arg(long, value_name = "BOOTSTRAP.json")]
    pub parameter_uncertainty: Vec<PathBuf>,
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
    /// The road bootstrap replicate the road and mission parameters came from (`--parameter-uncertainty`
    /// with a road bootstrap).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameter_replicate: Option<u64>,
    /// The weather bootstrap replicate the weather parameters came from (`--parameter-uncertainty` with a
    /// weather bootstrap).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weather_parameter_replicate: Option<u64>,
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
    /// The road bootstrap the road and mission parameters were drawn from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameter_uncertainty: Option<String>,
    /// The weather bootstrap the weather parameters were drawn from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weather_parameter_uncertainty: Option<String>,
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
    parse_json(path, &text)
}

fn parse_json<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, SynthStageError> {
    serde_json::from_str(text).map_err(|e| {
        let field = json_error_field(text, &e).map(|f| format!(" (field `{f}`)")).unwrap_or_default();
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
    /// Its file.
    pub parameters_path: Option<PathBuf>,
    /// Weather bootstrap replicates to draw weather parameters from, each completed for synth (see
    /// [`weather_replicates`]).
    pub weather_parameters: Option<Vec<WeatherReplicate>>,
    /// Its file.
    pub weather_parameters_path: Option<PathBuf>,
}

/// The kinds of bootstrap document `--parameter-uncertainty` takes, by their `format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BootstrapKind {
    Road,
    Weather,
}

impl BootstrapKind {
    fn name(self) -> &'static str {
        match self {
            BootstrapKind::Road => "road",
            BootstrapKind::Weather => "weather",
        }
    }
}

/// The kind of the bootstrap document `text` (of file `path`), from its `format` field.
fn bootstrap_kind(path: &Path, text: &str) -> Result<BootstrapKind, SynthStageError> {
    #[derive(serde::Deserialize)]
    struct Tag {
        format: Option<serde_json::Value>,
    }
    let tag: Tag = serde_json::from_str(text)
        .map_err(|e| SynthStageError::Read { path: path.to_path_buf(), detail: format!("not a JSON bootstrap document: {e}") })?;
    let expected = format!("a road bootstrap `{ROAD_BOOTSTRAP_FORMAT}` or a weather bootstrap `{WEATHER_BOOTSTRAP_FORMAT}`");
    let bad = |detail: String| SynthStageError::Invalid { path: path.to_path_buf(), field: "format".into(), detail };
    match tag.format {
        None => Err(bad(format!("missing; expected {expected}"))),
        Some(serde_json::Value::String(f)) if f == ROAD_BOOTSTRAP_FORMAT => Ok(BootstrapKind::Road),
        Some(serde_json::Value::String(f)) if f == WEATHER_BOOTSTRAP_FORMAT => Ok(BootstrapKind::Weather),
        Some(f) => Err(bad(format!("{f} is not a bootstrap format synth reads; expected {expected}"))),
    }
}

/// Prefixes the field of a replicate's validation error with `replicate_socs[k].`.
fn replicate_error(path: &Path, k: usize, e: super::SynthError) -> SynthStageError {
    match invalid(path, e) {
        SynthStageError::Invalid { path, field, detail } => SynthStageError::Invalid { path, field: format!("replicate_socs[{k}].{field}"), detail },
        other => other,
    }
}

/// The replicates of the weather bootstrap `b` (file `path`) of the weather sOC file `point` (file
/// `point_path`), each made complete for synth and validated like an sOC: a model the bootstrap does not
/// refit (pressure, [`crate::estimate::weather::bootstrap::NOT_RESAMPLED`]), not fitted in a replicate but
/// fitted in the point estimate, is the point estimate's. Refused naming the file and field: a bootstrap
/// of another input than the sOC's, one without replicates, a replicate no simulator should run on.
pub fn weather_replicates(
    path: &Path,
    b: WeatherBootstrap,
    point_path: &Path,
    point: &WeatherSocFile,
) -> Result<Vec<WeatherReplicate>, SynthStageError> {
    if b.input != point.input {
        return Err(SynthStageError::Invalid {
            path: path.to_path_buf(),
            field: "input".into(),
            detail: format!(
                "`{}` is not the input of the weather sOC {} (`{}`): a bootstrap draws from its own sOC's record",
                b.input,
                point_path.display(),
                point.input
            ),
        });
    }
    if b.replicate_socs.is_empty() {
        return Err(SynthStageError::Invalid {
            path: path.to_path_buf(),
            field: "replicate_socs".into(),
            detail: "no replicate to draw from".into(),
        });
    }
    let mut out = b.replicate_socs;
    for (k, r) in out.iter_mut().enumerate() {
        if !r.soc.pressure.is_fitted() && point.soc.pressure.is_fitted() {
            r.soc.pressure = point.soc.pressure.clone();
        }
        validate_weather(&r.soc).map_err(|e| replicate_error(path, k, e))?;
    }
    Ok(out)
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
    let (mut parameters, mut parameters_path, mut weather_parameters, mut weather_parameters_path) = (None, None, None, None);
    let mut first: [Option<&PathBuf>; 2] = [None, None];
    for p in &args.parameter_uncertainty {
        let text = std::fs::read_to_string(p).map_err(|e| SynthStageError::Read { path: p.clone(), detail: format!("cannot read: {e}") })?;
        let kind = bootstrap_kind(p, &text)?;
        let slot = &mut first[kind as usize];
        if let Some(f) = slot {
            return Err(SynthStageError::Invalid {
                path: p.clone(),
                field: "format".into(),
                detail: format!(
                    "a second {} bootstrap (the first: {}); --parameter-uncertainty takes at most one road and one weather bootstrap",
                    kind.name(),
                    f.display()
                ),
            });
        }
        *slot = Some(p);
        match kind {
            BootstrapKind::Road => {
                let b: RoadBootstrap = parse_json(p, &text)?;
                if b.replicate_socs.is_empty() {
                    return Err(SynthStageError::Invalid {
                        path: p.clone(),
                        field: "replicate_socs".into(),
                        detail: "no replicate to draw from".into(),
                    });
                }
                for (k, r) in b.replicate_socs.iter().enumerate() {
                    validate_road(&r.road).map_err(|e| replicate_error(p, k, e))?;
                    validate_mission(&r.mission).map_err(|e| replicate_error(p, k, e))?;
                }
                parameters = Some(b);
                parameters_path = Some(p.clone());
            }
            BootstrapKind::Weather => {
                let (Some(w), Some(wp)) = (&weather, &args.weather) else {
                    return Err(SynthStageError::Invalid {
                        path: p.clone(),
                        field: "format".into(),
                        detail: format!(
                            "a weather bootstrap (`{WEATHER_BOOTSTRAP_FORMAT}`) needs the weather sOC it was computed from: give it with --weather"
                        ),
                    });
                };
                let b: WeatherBootstrap = parse_json(p, &text)?;
                weather_parameters = Some(weather_replicates(p, b, wp, w)?);
                weather_parameters_path = Some(p.clone());
            }
        }
    }
    Ok(Loaded { road, weather, traffic, reference, parameters, parameters_path, weather_parameters, weather_parameters_path })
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
    if let Some(p) = &loaded.parameters_path {
        prov.insert("parameter_uncertainty".to_string(), p.display().to_string());
    }
    if let Some(p) = &loaded.weather_parameters_path {
        prov.insert("weather_parameter_uncertainty".to_string(), p.display().to_string());
    }
    prov.insert("streams".to_string(), "StdRng::seed_from_u64(splitmix64(splitmix64(splitmix64(seed) ^ index) ^ model tag))".into());
    std::fs::create_dir_all(&args.out).map_err(|e| SynthStageError::Write { path: args.out.clone(), detail: e.to_string() })?;
    let docs: Vec<Vec<DocOutcome>> = (0..cfg.n as u64)
        .into_par_iter()
        .map(|i| {
            let seed = super::rng::splitmix64(super::rng::splitmix64(cfg.seed) ^ i);
            let mut inp = SynthInputs { ..inp };
            let mut prov = std::borrow::Cow::Borrowed(&prov);
            // Each kind of bootstrap from its own stream (independent draws; either may be absent).
            let replicate = loaded.parameters.as_ref().map(|b| {
                let k = super::rng::stream_seed(cfg.seed, i, super::rng::Stream::Parameters) % b.replicate_socs.len() as u64;
                let r = &b.replicate_socs[k as usize];
                prov.to_mut().insert("parameter_replicate".to_string(), r.index.to_string());
                inp.road = &r.road;
                inp.mission = &r.mission;
                r.index
            });
            let weather_replicate = match (&loaded.weather_parameters, inp.weather) {
                (Some(reps), Some((_, offset))) => {
                    let k = super::rng::stream_seed(cfg.seed, i, super::rng::Stream::WeatherParameters) % reps.len() as u64;
                    let r = &reps[k as usize];
                    prov.to_mut().insert("weather_parameter_replicate".to_string(), r.index.to_string());
                    inp.weather = Some((&r.soc, offset));
                    Some(r.index)
                }
                _ => None,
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
                            weather_parameter_replicate: weather_replicate,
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
                    weather_parameter_replicate: weather_replicate,
                }],
            }
        })
        .collect();
    Ok(SynthReport {
        road_soc: args.road.display().to_string(),
        weather_soc: args.weather.as_ref().map(|p| p.display().to_string()),
        traffic_soc: args.traffic.as_ref().map(|p| p.display().to_string()),
        reference: args.reference.as_ref().map(|p| p.display().to_string()),
        parameter_uncertainty: loaded.parameters_path.as_ref().map(|p| p.display().to_string()),
        weather_parameter_uncertainty: loaded.weather_parameters_path.as_ref().map(|p| p.display().to_string()),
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
