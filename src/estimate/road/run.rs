//! `opcycle estimate road`: mission OC files become road and mission sOCs (thesis Sect. 2.3.1-2.3.2,
//! Table 2.1), per mission and optionally pooled over all given missions, written as JSON (to read and
//! edit) and as MCAP (to see the fit in Rerun). See `docs/estimate-road.md`.
//!
//! A bad input file (unreadable, not a mission file, a grid the estimators reject) becomes one failure
//! line in the report; the others carry on. Missing signals and too few events are not failures: those
//! sub-models are `not_fitted` with the reason.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

pub mod view;

use super::bootstrap;
use super::config::EstimateRoadConfig;
use super::doc::fit_document_and_curves;
use super::inputs::RoadInputs;

use crate::mcapio::McapIoError;
use crate::mcapio::contract::{ContractError, read_mission};
use crate::mcapio::road_soc::write_soc;
use crate::models::road::RoadEstimateError;

/// Arguments of `opcycle estimate road`.
#[derive(clap::Args, Debug, Clone)]
pub struct RoadArgs {
    /// Mission OC files (.oc.mcap, written by `opcycle ingest`) or folders searched recursively for them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder: <out>/<customer>/<vehicle>/<log>.m<k>.road.soc.{json,mcap}, estimate-road-report.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Pipeline TOML (its [estimate.road] table); defaults apply without it.
    #[arg(long)]
    pub pipeline: Option<PathBuf>,
    /// Also fit one sOC pooled over all given missions, written as <out>/<NAME>.road.soc.{json,mcap}.
    #[arg(long, value_name = "NAME")]
    pub pooled: Option<String>,
    /// Parameter uncertainty: fit this many moving-block bootstrap replicates of every sOC and write
    /// <stem>.road.soc.bootstrap.json beside it (overrides [estimate.road.bootstrap] replicates).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=10_000))]
    pub bootstrap: Option<u16>,
}

/// Errors of the road estimate stage. Per-file variants name the file.
#[derive(Debug, thiserror::Error)]
pub enum RoadStageError {
    /// A configuration value is out of range.
    #[error("{field}: {detail}")]
    Config {
        /// The TOML key.
        field: String,
        /// What is wrong and what is allowed.
        detail: String,
    },
    /// A usage error (bad pool name, no inputs).
    #[error("{0}")]
    Usage(String),
    /// The input is not a readable mission OC file.
    #[error(transparent)]
    Read(#[from] ContractError),
    /// The estimators rejected the input (structurally invalid data).
    #[error("{path}: {source}")]
    Estimate {
        /// The input file (or pool name).
        path: String,
        /// The estimator's error.
        source: RoadEstimateError,
    },
    /// A mission cannot join the pool.
    #[error("{path}: {detail}")]
    Pool {
        /// The input file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
    /// Writing an output failed.
    #[error(transparent)]
    Mcap(#[from] McapIoError),
    /// Writing a JSON output failed.
    #[error("{path}: cannot write: {detail}")]
    Write {
        /// The destination.
        path: PathBuf,
        /// What failed.
        detail: String,
    },
}

/// The outcome of one input file (or of the pool).
#[derive(Clone, Debug, Serialize)]
pub struct FileOutcome {
    /// The input file, or the pool name.
    pub input: String,
    /// Mission stem (or pool name) when read.
    pub name: Option<String>,
    /// Missions the fit rests on (1, or the number pooled).
    pub missions: usize,
    /// Outputs written.
    pub outputs: Vec<PathBuf>,
    /// Sub-models fitted.
    pub fitted: usize,
    /// Sub-models not fitted.
    pub not_fitted: usize,
    /// The error, when the file failed.
    pub error: Option<String>,
}

/// What a run did.
#[derive(Clone, Debug, Serialize)]
pub struct RoadReport {
    /// Per input file.
    pub files: Vec<FileOutcome>,
    /// The pooled fit, when asked for.
    pub pooled: Option<FileOutcome>,
}

impl RoadReport {
    /// True when no file and no pool failed.
    pub fn all_ok(&self) -> bool {
        self.files.iter().chain(self.pooled.iter()).all(|f| f.error.is_none())
    }
}

/// Mission OC files under `inputs`: files as given, folders searched recursively for `*.oc.mcap`
/// (sorted, duplicates removed); a path that does not exist is an error.
pub fn discover(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, RoadStageError> {
    let found = crate::io::inputs::discover(inputs, ".oc.mcap").map_err(|e| RoadStageError::Usage(e.to_string()))?;
    Ok(found.into_iter().map(|(p, _)| p).collect())
}

/// Checks a pool name (it becomes a file name).
pub fn check_pool_name(name: &str) -> Result<(), RoadStageError> {
    crate::io::paths::check_file_name("--pooled", name).map_err(RoadStageError::Usage)
}

/// Writes JSON through a temporary file and a rename (see [`crate::io::atomic`]).
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), RoadStageError> {
    crate::io::atomic::write_json(path, value).map_err(|e| RoadStageError::Write { path: path.to_path_buf(), detail: e.to_string() })
}

/// Fits and writes one input (a mission or the pool) to `<base>.json` and `<base>.mcap`.
pub fn fit_and_write(inp: &RoadInputs, pooled: bool, base: &Path, label: &str, cfg: &EstimateRoadConfig) -> Result<FileOutcome, RoadStageError> {
    let (doc, curves) = fit_document_and_curves(inp, pooled, cfg).map_err(|source| RoadStageError::Estimate { path: label.to_string(), source })?;
    let stem = base.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let json = base.with_file_name(format!("{stem}.json"));
    let mcap = base.with_file_name(format!("{stem}.mcap"));
    let boot = if cfg.bootstrap.is_off() { None } else { Some(bootstrap_document(inp, &doc, cfg)) };
    write_json_atomic(&json, &doc)?;
    write_soc(&mcap, &view::build(&doc, inp, &curves, cfg.draws, cfg.seed))?;
    let mut outputs = vec![json, mcap];
    if let Some(b) = boot {
        let path = base.with_file_name(format!("{stem}.bootstrap.json"));
        write_json_atomic(&path, &b)?;
        outputs.push(path);
    }
    Ok(FileOutcome {
        input: label.to_string(),
        name: Some(doc.name.clone()),
        missions: doc.sources.len(),
        outputs,
        fitted: doc.models.iter().filter(|m| m.fitted).count(),
        not_fitted: doc.models.iter().filter(|m| !m.fitted).count(),
        error: None,
    })
}

/// The moving-block bootstrap of `doc` (fitted from `inp`): replicates fitted in parallel; the result
/// does not depend on the thread count (replicate `r` draws from its own stream, results kept in order).
pub fn bootstrap_document(inp: &RoadInputs, doc: &super::RoadSocDocument, cfg: &EstimateRoadConfig) -> bootstrap::RoadBootstrap {
    let b = cfg.bootstrap;
    let blocks = bootstrap::blocks(inp, b.block_m);
    let n = inp.n_cells();
    let fits: Vec<Result<bootstrap::Replicate, String>> = (0..b.replicates as u64)
        .into_par_iter()
        .map(|r| bootstrap::fit_replicate(&inp.name, &blocks, n, cfg, b.seed, r).map_err(|e| format!("replicate {r}: {e}")))
        .collect();
    let (mut reps, mut failed) = (Vec::new(), Vec::new());
    for f in fits {
        match f {
            Ok(r) => reps.push(r),
            Err(e) => failed.push(e),
        }
    }
    bootstrap::RoadBootstrap {
        format: bootstrap::FORMAT.to_string(),
        name: doc.name.clone(),
        block_m: b.block_m,
        n_blocks: blocks.len(),
        replicates: b.replicates,
        seed: b.seed,
        failed,
        parameters: bootstrap::summarize(doc, &reps),
        replicate_socs: reps,
    }
}

fn failed(input: String, name: Option<String>, e: &RoadStageError) -> FileOutcome {
    FileOutcome { input, name, missions: 0, outputs: Vec::new(), fitted: 0, not_fitted: 0, error: Some(e.to_string()) }
}

/// Runs the stage on `files` (see [`discover`]) into `out`; checks the pool name first. `cfg` must have
/// been validated ([`EstimateRoadConfig::validate`]; `pipeline::load_pipeline` does it once for every table).
pub fn run(files: &[PathBuf], out: &Path, pooled: Option<&str>, cfg: &EstimateRoadConfig) -> Result<RoadReport, RoadStageError> {
    if let Some(p) = pooled {
        check_pool_name(p)?;
    }
    // Phase 1: read and convert (in parallel).
    let read: Vec<Result<RoadInputs, RoadStageError>> = files
        .par_iter()
        .map(|p| {
            let oc = read_mission(p)?;
            Ok(super::inputs::from_mission(&oc, &p.display().to_string(), cfg))
        })
        .collect();
    // Destinations; a second file with the same mission identity is a failure, not an overwrite.
    let mut dest: BTreeMap<PathBuf, usize> = BTreeMap::new();
    let mut plan: Vec<Result<(RoadInputs, PathBuf), RoadStageError>> = Vec::new();
    for (i, r) in read.into_iter().enumerate() {
        plan.push(r.and_then(|inp| {
            let s = &inp.sources[0];
            let base =
                crate::io::paths::vehicle_dir(out, &s.customer, &s.vehicle).join(format!("{}.road.soc", crate::io::paths::component(&inp.name)));
            if let Some(&j) = dest.get(&base) {
                return Err(RoadStageError::Pool {
                    path: files[i].clone(),
                    detail: format!("same mission identity as {} (both would write {}); skipped", files[j].display(), base.display()),
                });
            }
            dest.insert(base.clone(), i);
            Ok((inp, base))
        }));
    }
    // Phase 2: fit and write each mission (in parallel).
    let files_out: Vec<FileOutcome> = plan
        .par_iter()
        .zip(files.par_iter())
        .map(|(p, f)| {
            let label = f.display().to_string();
            match p {
                Ok((inp, base)) => fit_and_write(inp, false, base, &label, cfg).unwrap_or_else(|e| failed(label, Some(inp.name.clone()), &e)),
                Err(e) => failed(label, None, e),
            }
        })
        .collect();
    let pooled_out = pooled.map(|name| {
        let mut members = Vec::new();
        for ((p, f), o) in plan.into_iter().zip(files).zip(&files_out) {
            if let (Ok((inp, _)), None) = (p, &o.error) {
                members.push((inp, f));
            }
        }
        pool_and_write(name, members, out, cfg)
    });
    Ok(RoadReport { files: files_out, pooled: pooled_out })
}

fn pool_and_write(name: &str, members: Vec<(RoadInputs, &PathBuf)>, out: &Path, cfg: &EstimateRoadConfig) -> FileOutcome {
    let Some(spacing) = members.first().map(|m| m.0.spacing_m) else {
        return failed(name.to_string(), Some(name.to_string()), &RoadStageError::Usage("no mission could be read for the pool".into()));
    };
    let mut notes = Vec::new();
    let mut parts = Vec::new();
    for (inp, f) in members {
        if (inp.spacing_m - spacing).abs() > 1e-9 * spacing {
            let e = RoadStageError::Pool {
                path: f.clone(),
                detail: format!("grid spacing {} m differs from the pool's {spacing} m; re-ingest with one grid_spacing_m", inp.spacing_m),
            };
            notes.push(format!("left out of the pool: {e}"));
        } else {
            parts.push(inp);
        }
    }
    let mut inp = super::inputs::pool(name, parts);
    inp.notes.splice(0..0, notes);
    let base = out.join(format!("{name}.road.soc"));
    fit_and_write(&inp, true, &base, name, cfg).unwrap_or_else(|e| failed(name.to_string(), Some(name.to_string()), &e))
}

/// Runs the command: discovers inputs, runs, prints one line per file and a summary, writes
/// `<out>/estimate-road-report.json`. Returns whether every file succeeded.
pub fn run_cli(args: &RoadArgs, cfg: &EstimateRoadConfig) -> Result<bool, RoadStageError> {
    // `cfg` was validated with the pipeline (`pipeline::load_pipeline`); `--bootstrap` is range-checked by clap.
    let files = discover(&args.inputs)?;
    if files.is_empty() {
        return Err(RoadStageError::Usage(format!(
            "no mission OC files (*.oc.mcap) under {}; run `opcycle ingest` first",
            args.inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        )));
    }
    let mut cfg = cfg.clone();
    if let Some(n) = args.bootstrap {
        cfg.bootstrap.replicates = usize::from(n);
    }
    let rep = run(&files, &args.out, args.pooled.as_deref(), &cfg)?;
    for f in rep.files.iter().chain(rep.pooled.iter()) {
        match &f.error {
            None => crate::io::report::ok_line(format_args!(
                "{}: {}: {} sub-model(s) fitted, {} not fitted -> {}",
                f.input,
                f.name.as_deref().unwrap_or("?"),
                f.fitted,
                f.not_fitted,
                f.outputs[0].display()
            )),
            Some(e) => crate::io::report::fail_line(&f.input, e),
        }
    }
    let ok = rep.files.iter().filter(|f| f.error.is_none()).count();
    println!(
        "fitted {ok} of {} mission file(s) under {}; {} failed{}",
        rep.files.len(),
        args.out.display(),
        rep.files.len() - ok,
        match &rep.pooled {
            Some(p) if p.error.is_none() => format!("; pooled sOC {} from {} mission(s)", p.input, p.missions),
            Some(p) => format!("; pooled sOC {} FAILED", p.input),
            None => String::new(),
        }
    );
    write_json_atomic(&args.out.join("estimate-road-report.json"), &rep)?;
    Ok(rep.all_ok())
}
