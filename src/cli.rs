//! Command-line interface: argument parsing, dispatch to the stages, the one place that maps
//! outcomes to exit codes (0 all good, 1 some inputs failed, 2 usage or configuration error).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};

use crate::ingest;
use crate::io::report::{ERROR_EXIT, Outcome};
use crate::pipeline::load_pipeline;
use crate::samplegen::run::{load_library, sample_gnss_encoding, write_generated};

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
    /// The fleet run: logs -> missions -> bird's-eye view -> reference missions -> sOCs -> synthetic
    /// dOCs -> simulation of the candidate vehicles -> fuel distributions, resumable and shardable.
    Run(crate::fleet::run::RunArgs),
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
    Classify(crate::classify::run::ClassifyArgs),
    /// Estimate a part of the stochastic operating cycle (sOC): road and mission from mission OC
    /// files, weather and traffic from station and detector records.
    Estimate {
        /// Which part.
        #[command(subcommand)]
        what: crate::estimate::EstimateWhat,
    },
    /// Sample synthetic dOCs from an sOC (road + mission, optional weather, traffic, reference mission).
    Synth(crate::synth::run::SynthArgs),
    /// Import a VECTO distance-based cycle (.vdri) as a mission OC file.
    ImportVecto(crate::import_vecto::run::ImportVectoArgs),
    /// Drive dOCs (mission OC files) with vehicle models: fuel and CO2 per run and per vehicle.
    Sim(crate::sim::run::SimArgs),
    /// Show any opcycle output in the Rerun viewer (or save it as .rrd): distance timeline, overlays,
    /// bar charts and a layout per kind of file (`docs/view.md`; needs the cargo feature `view`).
    View(crate::view::run::ViewArgs),
    /// Convert a CAN text export (candump -L or -ta/-tA/-td/-tz console output, or CSS CSV timestamp_s,can_id,dlc,data_hex) to MCAP.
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
        /// Start time for exports with relative times (CSS CSV, candump -td/-tz): Unix seconds or RFC 3339 UTC.
        #[arg(long)]
        start: Option<String>,
        /// Input format (default: guessed from the first line).
        #[arg(long, value_parser = crate::convert::CanTextFormat::NAMES)]
        format: Option<String>,
    },
    /// Regenerate the sample fleet logs (deterministic) from the VECTO cycles in the data folder.
    GenSamples {
        /// Output folder (logs go to <out>/<customer>/<vehicle>/<log_id>.mcap).
        #[arg(long, default_value = "sample_logs")]
        out: PathBuf,
        /// The data folder with the VECTO cycles and trucks (default: $OPCYCLE_DATA, else the
        /// repository's `data/`).
        #[arg(long)]
        data: Option<PathBuf>,
    },
    /// Generate one long benchmark log (about 3.3 million CAN frames per hour).
    GenBench {
        /// Output .mcap file.
        #[arg(long)]
        out: PathBuf,
        /// Duration of driving to simulate, s.
        #[arg(long, default_value_t = 3600.0)]
        duration_s: f64,
        /// The data folder with the VECTO cycles and trucks (default: $OPCYCLE_DATA, else the
        /// repository's `data/`).
        #[arg(long)]
        data: Option<PathBuf>,
    },
}

/// Entry point used by `main`.
pub fn main() -> ExitCode {
    if let Err(e) = crate::io::atomic::install_interrupt_cleanup() {
        eprintln!("warning: cannot install the Ctrl-C handler ({e}); an interrupted run may leave temporary files");
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(ERROR_EXIT) } else { ExitCode::SUCCESS };
        }
    };
    match run(cli) {
        Ok(o) => ExitCode::from(o.exit_code()),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(ERROR_EXIT)
        }
    }
}

/// Runs a parsed command.
pub fn run(cli: Cli) -> Result<Outcome> {
    match cli.command {
        Command::Run(a) => crate::fleet::run::run(&a),
        Command::Ingest { inputs, out, pipeline } => {
            let (p, base) = load_pipeline(pipeline.as_deref())?;
            ingest::run::run_cli(&inputs, &p.ingest, &base, &out)
        }
        Command::Convert { input, out, customer, vehicle, log_id, start, format } => {
            use crate::convert::{CanTextFormat, Identity, convert, parse_start};
            let start_ns = match start {
                Some(s) => Some(parse_start(&s).with_context(|| format!("--start {s:?}: use Unix seconds or RFC 3339 like 2021-06-01T12:02:33Z"))?),
                None => None,
            };
            let format = format.and_then(|f| CanTextFormat::from_name(&f));
            let log_id = log_id.unwrap_or_else(|| input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
            let n = convert(&input, format, start_ns, &Identity { customer, vehicle, log_id }, &out)?;
            println!("wrote {n} CAN frames to {}", out.display());
            Ok(Outcome::Success)
        }
        Command::GenSamples { out, data } => {
            let lib = load_library(&crate::io::data::data_dir_or(data))?;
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
        Command::Classify(a) => Ok(crate::classify::run::run(&a, &load_pipeline(a.pipeline.as_deref())?.0.classify)?),
        Command::View(a) => Ok(crate::view::run::run(&a)?),
        Command::ImportVecto(a) => Ok(crate::import_vecto::run::run(&a)?),
        Command::Sim(a) => Ok(crate::sim::run::run(&a, &load_pipeline(a.pipeline.as_deref())?.0.sim)?),
        Command::Synth(a) => Ok(Outcome::from_all_ok(crate::synth::run::run_cli(&a, &load_pipeline(a.pipeline.as_deref())?.0.synth)?)),
        Command::GenBench { out, duration_s, data } => {
            if !(duration_s.is_finite() && duration_s > 0.0) {
                bail!("--duration-s must be positive");
            }
            let lib = load_library(&crate::io::data::data_dir_or(data))?;
            let spec = crate::samplegen::bench_log(duration_s);
            let truth = write_generated(&spec, &lib, &out, crate::mcapio::rawlog::GnssEncoding::NavSatFix)?;
            println!("wrote {}: {} CAN frames, {:.1} km", out.display(), truth.can_frames, truth.total_distance_m / 1000.0);
            Ok(Outcome::Success)
        }
        Command::Estimate { what } => {
            let (p, _) = load_pipeline(what.pipeline())?;
            Ok(if crate::estimate::run(&what, &p.estimate)? { Outcome::Success } else { Outcome::Partial })
        }
    }
}
