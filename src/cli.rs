//! Command-line interface: argument parsing, dispatch to the stages, the one place that maps
//! outcomes to exit codes (0 all good, 1 some inputs failed, 2 usage or configuration error).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use serde::Deserialize;

use crate::ingest::{self, IngestConfig};

/// opcycle: truck logs (MCAP) to operating cycles.
#[derive(Parser, Debug)]
#[command(name = "opcycle", version, about)]
pub struct Cli {
    /// Subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Extract mission OCs (road signals over distance and time, events, summary) from truck logs.
    Ingest {
        /// Log files (.mcap) or folders searched recursively (layout <customer>/<vehicle>/...).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output folder; missions go to <out>/<customer>/<vehicle>/<log>.m<k>.oc.mcap.
        #[arg(long)]
        out: PathBuf,
        /// Pipeline TOML (its [ingest] table); defaults apply without it.
        #[arg(long)]
        pipeline: Option<PathBuf>,
    },
    /// Bird's-eye view: GTA topography class and labels per mission, the mission matrix per customer.
    Classify(crate::stages::classify::ClassifyArgs),
    /// Estimate a part of the stochastic operating cycle (sOC): road and mission from mission OC
    /// files, weather and traffic from station and detector records.
    Estimate {
        /// Which part.
        #[command(subcommand)]
        what: crate::stages::estimate::EstimateWhat,
    },    /// Import a VECTO distance-based cycle (.vdri) as a mission OC file.
    ImportVecto(crate::stages::import_vecto::ImportVectoArgs),
    /// Drive dOCs (mission OC files) with vehicle models: fuel and CO2 per run and per vehicle.
    Sim(crate::sim::run::SimArgs),
    /// Convert a CAN text export (candump -L, or CSS CSV timestamp_s,can_id,dlc,data_hex) to MCAP.
    Convert {
        /// Input text file.
        input: PathBuf,
        /// Output .mcap file.
        #[arg(long, short)]
        out: PathBuf,
        /// Customer identity written into the file.
        #[arg(long)]
        customer: String,
        /// Vehicle identity written into the file.
        #[arg(long)]
        vehicle: String,
        /// Log identity (default: the input's file stem).
        #[arg(long)]
        log_id: Option<String>,
        /// Start time for CSV exports with relative times: Unix seconds or RFC 3339 UTC.
        #[arg(long)]
        start: Option<String>,
        /// Input format (default: guessed from the first line).
        #[arg(long, value_parser = ["candump", "css-csv"])]
        format: Option<String>,
    },
    /// Regenerate the sample fleet logs (deterministic) from the VECTO cycles in the shared data.
    GenSamples {
        /// Output folder (logs go to <out>/<customer>/<vehicle>/<log_id>.mcap).
        #[arg(long, default_value = "sample_logs")]
        out: PathBuf,
        /// The shared data folder (default: $OPCYCLE_SHARED or ../shared).
        #[arg(long)]
        shared: Option<PathBuf>,
    },
    /// Generate one long benchmark log (about 3.3 million CAN frames per hour).
    GenBench {
        /// Output .mcap file.
        #[arg(long)]
        out: PathBuf,
        /// Duration of driving to simulate, s.
        #[arg(long, default_value_t = 3600.0)]
        duration_s: f64,
        /// The shared data folder (default: $OPCYCLE_SHARED or ../shared).
        #[arg(long)]
        shared: Option<PathBuf>,
    },

}

/// The shared data folder: `--shared`, else `$OPCYCLE_SHARED`, else `../shared`.
pub fn shared_dir(arg: Option<PathBuf>) -> PathBuf {
    arg.or_else(|| std::env::var_os("OPCYCLE_SHARED").map(PathBuf::from)).unwrap_or_else(|| PathBuf::from("../shared"))
}

/// Loads the VECTO cycles and trucks the generator needs.
pub fn load_library(shared: &Path) -> Result<crate::samplegen::CycleLibrary> {
    let base = shared.join("data/vecto");
    let lib = crate::samplegen::CycleLibrary::load(&mut |rel| {
        std::fs::read(base.join(rel)).map(|b| String::from_utf8_lossy(&b).into_owned()).map_err(|e| format!("{}: {e}", base.join(rel).display()))
    })?;
    Ok(lib)
}

/// Generates one log spec into an MCAP file; returns the truth.
pub fn write_generated(
    spec: &crate::samplegen::LogSpec,
    lib: &crate::samplegen::CycleLibrary,
    dest: &Path,
    gnss: crate::mcapio::rawlog::GnssEncoding,
) -> Result<crate::samplegen::LogTruth> {
    let mut w = crate::mcapio::rawlog::RawLogWriter::create(dest, &spec.customer, &spec.vehicle, &spec.log_id, gnss)?;
    let mut err = None;
    let truth = crate::samplegen::generate(spec, lib, &mut |item| {
        if err.is_none()
            && let Err(e) = w.item(&item)
        {
            err = Some(e);
        }
    })?;
    if let Some(e) = err {
        return Err(e.into());
    }
    w.finish()?;
    Ok(truth)
}

/// GNSS encoding used per customer in the sample fleet: `baltic-freight`'s loggers write
/// protobuf `foxglove.LocationFix`, everyone else ROS 2 `NavSatFix`.
pub fn sample_gnss_encoding(customer: &str) -> crate::mcapio::rawlog::GnssEncoding {
    if customer == "baltic-freight" { crate::mcapio::rawlog::GnssEncoding::LocationFix } else { crate::mcapio::rawlog::GnssEncoding::NavSatFix }
}

/// The pipeline TOML: one table per stage.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pipeline {
    /// Ingest settings.
    #[serde(default)]
    pub ingest: IngestConfig,
    /// Estimate settings (`[estimate.weather]`, `[estimate.traffic]`, ...).
    #[serde(default)]
    pub estimate: crate::stages::estimate::EstimateConfig,
    /// Bird's-eye-view settings.
    #[serde(default)]
    pub classify: crate::bev::ClassifyConfig,
    /// Simulation settings.
    #[serde(default)]
    pub sim: crate::sim::config::SimConfig,
}

/// Reads and validates a pipeline TOML.
pub fn load_pipeline(path: Option<&Path>) -> Result<(Pipeline, PathBuf)> {
    let Some(path) = path else {
        return Ok((Pipeline::default(), PathBuf::from(".")));
    };
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the pipeline", path.display()))?;
    let p: Pipeline = toml::from_str(&text).with_context(|| format!("{}: invalid pipeline TOML", path.display()))?;
    p.ingest.validate().with_context(|| format!("{}", path.display()))?;
    p.estimate.validate().with_context(|| format!("{}", path.display()))?;
    p.classify.validate().with_context(|| format!("{}", path.display()))?;
    p.sim.validate().map_err(anyhow::Error::msg).with_context(|| format!("{}", path.display()))?;
    Ok((p, path.parent().map(Path::to_path_buf).unwrap_or_default()))
}

/// Outcome of a command, mapped to the exit code in one place.
pub enum Outcome {
    /// Everything succeeded.
    Success,
    /// Some inputs failed; the others were processed.
    Partial,
}

impl Outcome {
    /// `Success` when every input succeeded, else `Partial`.
    pub fn from_all_ok(all_ok: bool) -> Outcome {
        if all_ok { Outcome::Success } else { Outcome::Partial }
    }
}

/// Entry point used by `main`.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    match run(cli) {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::Partial) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs a parsed command.
pub fn run(cli: Cli) -> Result<Outcome> {
    match cli.command {
        Command::Ingest { inputs, out, pipeline } => {
            let (p, base) = load_pipeline(pipeline.as_deref())?;
            let dbc = ingest::load_dbc(&p.ingest, &base)?;
            let files = ingest::discover(&inputs)?;
            if files.is_empty() {
                bail!("no .mcap files found under {}", inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
            }
            let rep = ingest::ingest_all(&files, &p.ingest, &dbc, &out);
            for f in &rep.ingested {
                let km: f64 = f.missions.iter().map(|m| m.distance_m).sum::<f64>() / 1000.0;
                println!(
                    "ok   {}: {}/{}/{}: {} mission(s), {km:.1} km, {} messages",
                    f.input.display(),
                    f.customer,
                    f.vehicle,
                    f.log,
                    f.missions.len(),
                    f.messages
                );
                for w in &f.warnings {
                    println!("     warning: {w}");
                }
            }
            for (p, e) in &rep.failed {
                eprintln!("FAIL {}: {e}", p.display());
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
        Command::Convert { input, out, customer, vehicle, log_id, start, format } => {
            use crate::ingest::convert::{CanTextFormat, Identity, convert, parse_start};
            let start_ns = match start {
                Some(s) => Some(parse_start(&s).with_context(|| format!("--start {s:?}: use Unix seconds or RFC 3339 like 2021-06-01T12:02:33Z"))?),
                None => None,
            };
            let format = format.map(|f| if f == "candump" { CanTextFormat::Candump } else { CanTextFormat::CssCsv });
            let log_id = log_id.unwrap_or_else(|| input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
            let n = convert(&input, format, start_ns, &Identity { customer, vehicle, log_id }, &out)?;
            println!("wrote {n} CAN frames to {}", out.display());
            Ok(Outcome::Success)
        }
        Command::GenSamples { out, shared } => {
            let lib = load_library(&shared_dir(shared))?;
            for spec in crate::samplegen::sample_fleet() {
                let dest = out.join(&spec.customer).join(&spec.vehicle).join(format!("{}.mcap", spec.log_id));
                let truth = write_generated(&spec, &lib, &dest, sample_gnss_encoding(&spec.customer))?;
                println!(
                    "wrote {}: {} missions, {:.1} km, {} CAN frames, {} GNSS fixes",
                    dest.display(),
                    truth.missions.len(),
                    truth.total_distance_m / 1000.0,
                    truth.can_frames,
                    truth.gnss_fixes
                );
            }
            Ok(Outcome::Success)
        }
        Command::Classify(a) => Ok(crate::stages::classify::run(&a, &load_pipeline(a.pipeline.as_deref())?.0.classify)?),
        Command::ImportVecto(a) => Ok(crate::stages::import_vecto::run(&a)?),
        Command::Sim(a) => Ok(crate::sim::run::run(&a, &load_pipeline(a.pipeline.as_deref())?.0.sim)?),
        Command::GenBench { out, duration_s, shared } => {
            if !(duration_s.is_finite() && duration_s > 0.0) {
                bail!("--duration-s must be positive");
            }
            let lib = load_library(&shared_dir(shared))?;
            let spec = crate::samplegen::bench_log(duration_s);
            let truth = write_generated(&spec, &lib, &out, crate::mcapio::rawlog::GnssEncoding::NavSatFix)?;
            println!("wrote {}: {} CAN frames, {:.1} km", out.display(), truth.can_frames, truth.total_distance_m / 1000.0);
            Ok(Outcome::Success)
        }
        Command::Estimate { what } => {
            let (p, _) = load_pipeline(what.pipeline())?;
            Ok(if crate::stages::estimate::run(&what, &p.estimate)? { Outcome::Success } else { Outcome::Partial })
        }
    }
}

/// Writes JSON to `path` through a temporary file and a rename (see [`crate::atomic`]).
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::atomic::write_json(path, value).with_context(|| format!("{}: cannot write", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_commented_default_pipeline_is_the_defaults() {
        let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/default.toml"));
        let (p, base) = load_pipeline(Some(path)).unwrap();
        assert_eq!(p.ingest, IngestConfig::default());
        assert!(base.ends_with("pipelines"));
    }

    #[test]
    fn invalid_pipelines_name_the_file_and_field() {
        let dir = std::env::temp_dir().join(format!("opcycle-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.toml");
        std::fs::write(&p, "[ingest]\ngrid_spacing_m = -1\n").unwrap();
        let e = format!("{:#}", load_pipeline(Some(&p)).unwrap_err());
        assert!(e.contains("bad.toml") && e.contains("grid_spacing_m"), "{e}");
        std::fs::write(&p, "[ingest]\ngrid_spacing = 5\n").unwrap();
        let e = format!("{:#}", load_pipeline(Some(&p)).unwrap_err());
        assert!(e.contains("bad.toml") && e.contains("unknown field"), "{e}");
    }
}
