//! The `import-vecto` stage: a VECTO distance-based cycle (`.vdri`) becomes a mission OC file that
//! `classify` (and the estimators) read like an ingested mission (rules: `ingest::vecto_mission`).

use std::path::PathBuf;

use crate::formats::vecto::{VectoError, parse_vdri};
use crate::import_vecto::{DEFAULT_LIMIT_TOLERANCE_KMH, DEFAULT_POSTED_LIMITS_KMH, SpeedLimitRule, VectoImport, VectoMissionError, vecto_mission};
use crate::io::report::Outcome;
use crate::mcapio::{McapIoError, contract};
use crate::oc::MissionId;

/// Arguments of `opcycle import-vecto`.
#[derive(clap::Args, Debug)]
pub struct ImportVectoArgs {
    /// The VECTO cycle (`.vdri`: `<s>,<v>,<grad>,<stop>`).
    pub input: PathBuf,
    /// Output mission OC file (name it `<log>.m0.oc.mcap` to sit in an ingest-like tree).
    #[arg(long)]
    pub out: PathBuf,
    /// Grid spacing L_s, m (the AR(1) topography phi refers to it).
    #[arg(long, default_value_t = 10.0)]
    pub spacing_m: f64,
    /// Customer written into the summary.
    #[arg(long, default_value = "vecto")]
    pub customer: String,
    /// Vehicle written into the summary.
    #[arg(long, default_value = "cycle")]
    pub vehicle: String,
    /// Log identity (default: the input's file stem).
    #[arg(long)]
    pub log_id: Option<String>,
    /// Start time: Unix seconds or RFC 3339 UTC (default 2024-01-01T00:00:00Z).
    #[arg(long)]
    pub start: Option<String>,
    /// Altitude at the cycle start, m.
    #[arg(long, default_value_t = 0.0)]
    pub start_alt_m: f64,
    /// The region's posted speed limits, km/h: a target speed becomes the smallest of them at or above
    /// `target - --limit-tolerance-kmh` (default 30,50,60,70,80,90,100,110).
    #[arg(long, value_delimiter = ',', value_name = "KMH,...")]
    pub posted_limits_kmh: Option<Vec<f64>>,
    /// How far a target speed may exceed a posted limit and still be read as it, km/h (default 5).
    #[arg(long)]
    pub limit_tolerance_kmh: Option<f64>,
    /// Keep the target speeds as the speed limit (the simulator then drives the cycle's own speeds; the
    /// speed-sign chain gets one state per distinct target).
    #[arg(long, conflicts_with_all = ["posted_limits_kmh", "limit_tolerance_kmh"])]
    pub target_as_limit: bool,
}

/// Errors of `import-vecto`.
#[derive(Debug, thiserror::Error)]
pub enum ImportVectoError {
    /// The cycle file cannot be read.
    #[error("{path}: cannot read: {detail}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        detail: String,
    },
    /// The cycle does not parse.
    #[error("{path}: {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's error (names the line).
        source: VectoError,
    },
    /// The cycle cannot become a mission.
    #[error("{path}: {source}")]
    Convert {
        /// The file.
        path: PathBuf,
        /// Why.
        source: VectoMissionError,
    },
    /// An argument is out of range.
    #[error("{0}")]
    Argument(String),
    /// The output cannot be written.
    #[error(transparent)]
    Write(#[from] McapIoError),
}

/// 2024-01-01T00:00:00Z, ns.
const DEFAULT_START_NS: u64 = 1_704_067_200_000_000_000;

/// Imports one cycle; prints what was written.
pub fn run(args: &ImportVectoArgs) -> Result<Outcome, ImportVectoError> {
    if !(args.spacing_m.is_finite() && args.spacing_m > 0.0) {
        return Err(ImportVectoError::Argument(format!("--spacing-m must be finite and > 0, got {}", args.spacing_m)));
    }
    if !args.start_alt_m.is_finite() {
        return Err(ImportVectoError::Argument("--start-alt-m must be finite".into()));
    }
    let start_ns = match &args.start {
        Some(s) => crate::formats::time::parse_start(s)
            .ok_or_else(|| ImportVectoError::Argument(format!("--start {s:?}: use Unix seconds or RFC 3339 like 2021-06-01T12:02:33Z")))?,
        None => DEFAULT_START_NS,
    };
    let speed_limits = if args.target_as_limit {
        SpeedLimitRule::Target
    } else {
        SpeedLimitRule::Posted {
            limits_kmh: args.posted_limits_kmh.clone().unwrap_or_else(|| DEFAULT_POSTED_LIMITS_KMH.to_vec()),
            tolerance_kmh: args.limit_tolerance_kmh.unwrap_or(DEFAULT_LIMIT_TOLERANCE_KMH),
        }
    };
    speed_limits.validate().map_err(|e| ImportVectoError::Argument(format!("--posted-limits-kmh / --limit-tolerance-kmh: {e}")))?;
    let path = args.input.clone();
    let bytes = std::fs::read(&path).map_err(|e| ImportVectoError::Read { path: path.clone(), detail: e.to_string() })?;
    let points = parse_vdri(&String::from_utf8_lossy(&bytes)).map_err(|source| ImportVectoError::Parse { path: path.clone(), source })?;
    let log = args.log_id.clone().unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
    let imp = VectoImport {
        id: MissionId { customer: args.customer.clone(), vehicle: args.vehicle.clone(), log, index: 0 },
        start_ns,
        spacing_m: args.spacing_m,
        start_alt_m: args.start_alt_m,
        mission_stop_min_s: crate::oc::DEFAULT_MISSION_STOP_MIN_S,
        speed_limits,
    };
    let oc = vecto_mission(&points, &imp).map_err(|source| ImportVectoError::Convert { path: path.clone(), source })?;
    contract::write_mission(&args.out, &oc)?;
    println!(
        "wrote {}: {:.2} km, {} grid points of {} m, {} road stops, {} mission stops, nominal duration {:.2} h",
        args.out.display(),
        oc.summary.distance_m / 1000.0,
        oc.grid.len(),
        args.spacing_m,
        oc.summary.road_stops,
        oc.summary.mission_stops,
        oc.summary.duration_s() / 3600.0
    );
    Ok(Outcome::Success)
}
