//! `opcycle run PIPELINE`: the runner of the fleet run. Resolves and checks everything the
//! pipeline names before any work (a configuration error exits 2 having written nothing), then
//! runs the units of work stage by stage inside the output folder, skipping every unit the
//! manifest ([`manifest`]) records as finished with the same inputs, configuration and program:
//! - `ingest:<log>`: one log -> its mission OCs (`ingest/<customer>/<vehicle>/`);
//! - `plan:<customer>`: classify the customer's missions (`classify/<customer>/`), fit the road sOC
//!   of each reference mission and of the pools, and complete the references' sOCs from the pools
//!   (`estimate/<customer>/`, `plan/<customer>.json`);
//! - `weather:`, `traffic:`: the weather and traffic sOCs (`estimate/`);
//! - `synth:<set>/<i>`: dOC `i` of a reference mission's synthetic set (`synth/<customer>/...`);
//! - `sim:<dOC>@<vehicle>`: one simulation (`sim/<customer>/...`);
//!
//! Then the report (`report/<customer>.json`, `run-report.json`).
//!
//! Sharding (`--shard k/n --step ingest|simulate`) runs only the per-file units whose key hashes
//! to `k`; seeds derive from (seed, key), so shards plus `--aggregate` give the same files as one
//! run. Every path written is relative to the output folder (the process works inside it), so
//! two runs into different folders are identical file for file.

pub mod manifest;
mod report;
mod units;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use self::manifest::Manifest;
use super::Shard;
use super::config::RunConfig;
use crate::io::report::Outcome;
use crate::pipeline::Pipeline;
use crate::sim::docsim::Truck;

/// Which steps a process runs (a scheduler runs them as dependent jobs; see deploy/).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Step {
    /// Ingest only (shardable).
    Ingest,
    /// Ingest (resumed), then classify and estimate per customer.
    Plan,
    /// Everything before, then synth and sim (shardable), without the report.
    Simulate,
    /// Everything, with the report.
    All,
}

/// `opcycle run` arguments.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Pipeline TOML with a `[run]` table (e.g. pipelines/demo.toml).
    pub pipeline: PathBuf,
    /// Output folder (default: the pipeline's `[run] out`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the plan (inputs, units done and to do) and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Run shard K of N (0-based) of the per-file work of `--step ingest` or `--step simulate`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The last step to run.
    #[arg(long, value_enum, default_value = "all")]
    pub step: Step,
    /// After the shards: finish whatever is left and write the reports (same as a plain run).
    #[arg(long)]
    pub aggregate: bool,
}

/// A log of the run with its stable key (path relative to the pipeline's folder).
#[derive(Clone, Debug)]
pub struct LogInput {
    /// Absolute path.
    pub path: PathBuf,
    /// The folder it was found under (identity from the layout).
    pub root: Option<PathBuf>,
    /// Stable key.
    pub key: String,
}

/// A vehicle to compare.
#[derive(Clone, Debug)]
pub struct VehicleInput {
    /// Absolute path.
    pub path: PathBuf,
    /// The truck model.
    pub truck: Truck,
    /// Content hash of the TOML.
    pub hash: u64,
}

/// A weather or traffic source resolved.
#[derive(Clone, Debug)]
pub enum Source {
    /// Absent: the models stay absent in every dOC.
    None,
    /// Records to fit: (name, absolute path) (weather: one station; traffic: one per road type).
    Records(Vec<(String, PathBuf)>),
    /// An sOC JSON used as it is.
    Soc(PathBuf),
}

/// Everything resolved and checked before any work.
pub struct Setup {
    /// The pipeline.
    pub pipeline: Pipeline,
    /// The pipeline's folder (absolute).
    pub base: PathBuf,
    /// The pipeline file's key (for the report).
    pub pipeline_key: String,
    /// Output folder (absolute).
    pub out: PathBuf,
    /// Logs, sorted by key.
    pub logs: Vec<LogInput>,
    /// Mission OC files used in place (absolute path, key), sorted by key.
    pub missions: Vec<(PathBuf, String)>,
    /// Vehicles, in the pipeline's order.
    pub vehicles: Vec<VehicleInput>,
    /// Extra DBC signals of `[ingest]`.
    pub dbc: Vec<crate::ingest::run::decode::DbcExtra>,
    /// Hash of the DBC files.
    pub dbc_hash: u64,
    /// Weather source.
    pub weather: Source,
    /// Traffic source.
    pub traffic: Source,
    /// This process's shard.
    pub shard: Option<Shard>,
    /// The last step.
    pub step: Step,
}

impl Setup {
    /// The `[run]` table.
    pub fn run(&self) -> &RunConfig {
        &self.pipeline.run
    }

    /// True when this process runs the unit `key` (per-file units of a sharded step).
    pub fn owns(&self, key: &str) -> bool {
        self.shard.is_none_or(|s| s.owns(key))
    }
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("{}: cannot make the path absolute", p.display()))
}

/// The key of a path: as the pipeline names it relative to its folder (`../sample_logs/c/v/x.mcap`,
/// lexically, so it does not change when the tree moves or is mounted elsewhere), else relative to
/// `base` after resolving links, else absolute.
fn key_of(path: &Path, base: &Path) -> String {
    if let Ok(rel) = path.strip_prefix(base) {
        return rel.display().to_string();
    }
    let canon = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let cbase = std::fs::canonicalize(base).unwrap_or_else(|_| base.to_path_buf());
    match canon.strip_prefix(&cbase) {
        Ok(rel) => rel.display().to_string(),
        Err(_) => canon.display().to_string(),
    }
}

/// Reads the pipeline and resolves and checks every input it names (no output is written).
pub fn setup(args: &RunArgs) -> Result<Setup> {
    let (pipeline, base) = crate::pipeline::load_pipeline(Some(&args.pipeline))?;
    let base = absolute(if base.as_os_str().is_empty() { Path::new(".") } else { &base })?;
    let name = args.pipeline.display();
    let cfg = &pipeline.run;
    cfg.validate(true).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose().map_err(anyhow::Error::msg)?;
    if shard.is_some() && !matches!(args.step, Step::Ingest | Step::Simulate) {
        bail!("--shard needs --step ingest or --step simulate (the per-file steps); plan and the report run once");
    }
    if args.aggregate && (shard.is_some() || args.step != Step::All) {
        bail!("--aggregate is the final unsharded run: it takes neither --shard nor --step");
    }
    let out = match (&args.out, &cfg.out) {
        (Some(o), _) => absolute(o)?,
        (None, Some(o)) => base.join(o),
        (None, None) => bail!("{name}: no output folder: give --out DIR or set [run] out"),
    };
    if out.exists() && !out.is_dir() {
        bail!("{}: the output exists and is not a folder", out.display());
    }
    let log_inputs: Vec<PathBuf> = cfg.logs.iter().map(|p| base.join(p)).collect();
    let found = crate::ingest::run::discover(&log_inputs).with_context(|| format!("{name}: [run] logs"))?;
    let mission_inputs: Vec<PathBuf> = cfg.missions.iter().map(|p| base.join(p)).collect();
    let found_missions = crate::io::inputs::discover(&mission_inputs, ".oc.mcap").with_context(|| format!("{name}: [run] missions"))?;
    let mut missions: Vec<(PathBuf, String)> = found_missions.into_iter().map(|(p, _)| (key_of(&p, &base), p)).map(|(k, p)| (p, k)).collect();
    missions.sort_by(|a, b| a.1.cmp(&b.1));
    if !cfg.missions.is_empty() && missions.is_empty() {
        bail!(
            "{name}: [run] missions: no *.oc.mcap files under {}",
            mission_inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    if found.is_empty() && !cfg.logs.is_empty() {
        bail!("{name}: [run] logs: no .mcap files under {}", log_inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let mut logs: Vec<LogInput> = found
        .into_iter()
        .map(|(p, root)| {
            let key = key_of(&p, &base);
            LogInput { path: p, root, key }
        })
        .collect();
    logs.sort_by(|a, b| a.key.cmp(&b.key));
    let mut vehicles = Vec::new();
    for v in &cfg.vehicles {
        let path = base.join(v);
        let truck = crate::sim::run::load_vehicle(&path).with_context(|| format!("{name}: [run] vehicles"))?;
        let hash = crate::io::hash::file_hash(&path)?;
        if let Some(o) = vehicles.iter().find(|o: &&VehicleInput| o.truck.spec.name == truck.spec.name) {
            bail!("{name}: [run] vehicles: {} and {} are both named {:?}: names must differ", o.path.display(), path.display(), truck.spec.name);
        }
        vehicles.push(VehicleInput { path, truck, hash });
    }
    let dbc = crate::ingest::run::load_dbc(&pipeline.ingest, &base)?;
    let mut dbc_files: Vec<(String, u64)> = Vec::new();
    for d in &pipeline.ingest.dbc {
        let p = base.join(&d.file);
        dbc_files.push((d.file.clone(), crate::io::hash::file_hash(&p)?));
    }
    let dbc_hash = crate::io::hash::json_hash(&dbc_files);
    let weather = resolve_source("weather", &cfg.weather, &base, pipeline.estimate.weather.is_some(), &name.to_string())?;
    let traffic = resolve_source("traffic", &cfg.traffic, &base, pipeline.estimate.traffic.is_some(), &name.to_string())?;
    let pipeline_key = key_of(&args.pipeline, &base.join(".."));
    Ok(Setup { pipeline, base, pipeline_key, out, logs, missions, vehicles, dbc, dbc_hash, weather, traffic, shard, step: args.step })
}

fn resolve_source(what: &str, s: &super::config::SourceConfig, base: &Path, has_table: bool, name: &str) -> Result<Source> {
    if let Some(p) = &s.soc {
        let p = base.join(p);
        if !p.is_file() {
            bail!("{name}: [run.{what}] soc: {}: no such file", p.display());
        }
        return Ok(Source::Soc(p));
    }
    if s.records.is_empty() {
        return Ok(Source::None);
    }
    if !has_table {
        bail!("{name}: [run.{what}] records need an [estimate.{what}] table (the column mapping); see examples/soc/*.toml");
    }
    let mut out = Vec::new();
    for r in &s.records {
        let (road, file) = match r.split_once('=') {
            Some((road, f)) if what == "traffic" => (road.to_string(), f.to_string()),
            _ => ("all".to_string(), r.clone()),
        };
        let p = base.join(&file);
        if !p.is_file() {
            bail!("{name}: [run.{what}] records: {}: no such file", p.display());
        }
        out.push((road, p));
    }
    if what == "weather" && out.len() > 1 {
        bail!("{name}: [run.weather] records: give one station record (the sOC is fitted per station)");
    }
    Ok(Source::Records(out))
}

/// Progress of one stage: a counter on a terminal (stderr), nothing otherwise (the per-unit lines
/// on stdout are the record).
pub struct Progress {
    stage: &'static str,
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    tty: bool,
}

impl Progress {
    /// A stage of `total` units.
    pub fn new(stage: &'static str, total: usize) -> Progress {
        Progress { stage, total, done: 0.into(), tty: std::io::stderr().is_terminal() }
    }

    /// One unit finished.
    pub fn tick(&self) {
        let d = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if self.tty {
            let w = 30;
            let filled = (d * w).checked_div(self.total).unwrap_or(w);
            eprint!("\r{:>9} [{}{}] {d}/{}", self.stage, "#".repeat(filled), ".".repeat(w - filled), self.total);
            if d == self.total {
                eprintln!();
            }
        }
    }
}

/// Counts of one stage (console only: they differ between a first run and a resumed one).
#[derive(Default, Debug)]
pub struct StageCount {
    /// Units run now.
    pub ran: usize,
    /// Units skipped as finished.
    pub reused: usize,
    /// Units failed.
    pub failed: usize,
}

impl StageCount {
    fn line(&self, stage: &str, t0: std::time::Instant) {
        println!("{stage}: {} run, {} reused from the manifest, {} failed ({:.2} s)", self.ran, self.reused, self.failed, t0.elapsed().as_secs_f64());
    }
}

/// A failure carried into the report.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub struct Failure {
    /// Stage.
    pub stage: String,
    /// The input or unit.
    pub input: String,
    /// Why.
    pub reason: String,
}

fn program_hash() -> Result<String> {
    let exe = std::env::current_exe().context("cannot find the running program (for the manifest's program version)")?;
    let h = crate::io::hash::file_hash(&exe).with_context(|| format!("{}: cannot read the running program", exe.display()))?;
    Ok(format!("{}+{}", env!("CARGO_PKG_VERSION"), manifest::hex(h)))
}

/// Runs `opcycle run`.
pub fn run(args: &RunArgs) -> Result<Outcome> {
    let s = setup(args)?;
    if args.dry_run {
        units::print_plan(&s);
        return Ok(Outcome::Success);
    }
    let program = program_hash()?;
    std::fs::create_dir_all(&s.out).with_context(|| format!("{}: cannot create the output folder", s.out.display()))?;
    let mut s = s;
    s.out = std::fs::canonicalize(&s.out).unwrap_or(s.out);
    std::env::set_current_dir(&s.out).with_context(|| format!("{}: cannot enter the output folder", s.out.display()))?;
    if s.shard.is_none() {
        let n = manifest::sweep_temporaries(Path::new("."));
        if n > 0 {
            println!("removed {n} temporary file(s) an interrupted run left in {}", s.out.display());
        }
    }
    let m = Manifest::new(program);
    let shard = s.shard.map(|sh| format!(" (shard {}/{})", sh.k, sh.n)).unwrap_or_default();
    println!("opcycle run {}: {} log(s), {} vehicle(s) -> {}{shard}", s.pipeline_key, s.logs.len(), s.vehicles.len(), s.out.display());
    let mut failures = Vec::new();
    let ingested = units::ingest(&s, &m, &mut failures);
    if s.step == Step::Ingest {
        return Ok(finish(failures));
    }
    // The weather and traffic fits need nothing from the plan: side by side with it.
    let mut env_failures = Vec::new();
    let (plans, env) = rayon::join(|| units::plan(&s, &m, &ingested, &mut failures), || units::environment(&s, &m, &mut env_failures));
    failures.extend(env_failures);
    if s.step == Step::Plan {
        return Ok(finish(failures));
    }
    let runs = units::simulate(&s, &m, &plans, &env, &mut failures);
    if s.step == Step::Simulate {
        return Ok(finish(failures));
    }
    report::write(&s, &ingested, &plans, &env, &runs, &failures)?;
    Ok(finish(failures))
}

fn finish(failures: Vec<Failure>) -> Outcome {
    if failures.is_empty() {
        Outcome::Success
    } else {
        println!("{} failure(s):", failures.len());
        for f in &failures {
            crate::io::report::fail_line(format_args!("{}: {}", f.stage, f.input), &f.reason);
        }
        Outcome::Partial
    }
}
