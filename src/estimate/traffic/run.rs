//! `opcycle estimate traffic`: detector records (CSV or MCAP topics), one road type each, become
//! the traffic part T_s of the sOC (thesis Sect. 2.3.4, eq. 2.37-2.39): density per road type and
//! season (mean, daily sinusoid, AR(1) residual), per (road type, posted speed limit, season) when a
//! record carries more than one limit, and the fundamental diagrams per road type (Greenshields,
//! Greenberg, Underwood, triangular; `[estimate.traffic] diagram` picks the one the dOC uses).
//!
//! A CSV record without timestamps (`time` left out of `[estimate.traffic.csv]`: a speed-density
//! scatter, as fundamental-diagram studies publish them) gives the fundamental diagram alone; its
//! density time-series model is reported not fitted (issue 13), instead of the file being refused.

pub mod view;

pub use super::config::{TrafficColumns, TrafficStageConfig};
pub use super::doc::{RoadInput, TRAFFIC_FORMAT, TrafficSocFile};

use std::path::{Path, PathBuf};

use crate::estimate::StageError;
use crate::estimate::records::csv::iso_utc;
use crate::estimate::records::grid::common_times;
use crate::estimate::records::series::{RawVar, read_csv, read_mcap};
use crate::models::fit::{Fit, PerSeason, UsedUnit};
use crate::models::season::{Season, civil_from_unix_s};
use crate::models::traffic::{DiagramRule, RoadTypeTraffic, TrafficSoc, choose_diagram, fit_greenshields, fit_road_type, limit_key_kmph};

/// Why an untimed record has no density model.
pub const UNTIMED_DENSITY: &str = "the record has no timestamps (a speed-density scatter): the density time series (eq. 2.37-2.38) cannot be fitted";

/// Arguments of `opcycle estimate traffic`.
#[derive(clap::Args, Debug)]
pub struct TrafficArgs {
    /// Detector records, one road type each: `ROAD_TYPE=FILE` or `FILE` (road type = file stem).
    #[arg(required = true)]
    pub inputs: Vec<String>,
    /// Output folder: <NAME>.json (the sOC) and <NAME>.mcap (for Rerun).
    #[arg(long)]
    pub out: PathBuf,
    /// Pipeline TOML with the [estimate.traffic] table.
    #[arg(long)]
    pub pipeline: PathBuf,
    /// Output name (default traffic.soc).
    #[arg(long, default_value = "traffic.soc")]
    pub name: String,
}

/// Splits `ROAD_TYPE=FILE` (or `FILE`).
pub fn road_input(arg: &str) -> (String, PathBuf) {
    match arg.split_once('=') {
        Some((r, p)) if !r.is_empty() && !r.contains(['/', '\\']) => (r.to_string(), PathBuf::from(p)),
        _ => {
            let p = PathBuf::from(arg);
            (p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(), p)
        }
    }
}

/// One road type's record on its own time base (density, speed, flow in canonical units).
pub struct RoadRecord {
    /// Unix s (UTC).
    pub t_s: Vec<f64>,
    /// Density veh/km, speed km/h, flow veh/h.
    pub cols: [Vec<f64>; 3],
    /// Local hours since 1970 (the sinusoid time).
    pub t_h: Vec<f64>,
    /// Season per sample.
    pub seasons: Vec<Season>,
    /// Posted speed limit per sample, km/h (None: not known).
    pub speed_limit_kmph: Option<Vec<f64>>,
    /// What was read.
    pub input: RoadInput,
}

/// Reads one road type's input.
pub fn read_road(road: &str, path: &Path, cfg: &TrafficStageConfig) -> Result<RoadRecord, StageError> {
    let is_mcap = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let untimed = !is_mcap && cfg.csv.as_ref().is_some_and(|c| c.time.columns.is_empty());
    let (vars, mut warnings): (Vec<RawVar>, Vec<String>) = if is_mcap {
        let m = cfg.mcap.as_ref().ok_or_else(|| StageError::NoMapping { path: path.to_path_buf(), table: "estimate.traffic.mcap".into() })?;
        read_mcap(path, &m.specs())?
    } else {
        let c = cfg.csv.as_ref().ok_or_else(|| StageError::NoMapping { path: path.to_path_buf(), table: "estimate.traffic.csv".into() })?;
        read_csv(path, c, &c.columns.specs())?
    };
    // A posted limit per row: every row must carry a valid one (untrusted input: the error names the
    // file, the column and the line).
    if let Some(v) = vars.iter().find(|v| v.name == "speed_limit")
        && let Some(bad) = v.samples.iter().find(|s| !(s.v > 0.0))
    {
        return Err(StageError::BadLine {
            path: path.to_path_buf(),
            line: bad.at as usize,
            detail: format!(
                "speed_limit ({}): missing, not a number or outside the plausible range: every row needs a posted speed limit",
                v.report.source
            ),
        });
    }
    let (t_s, cols_in) = common_times(&vars);
    let n = t_s.len();
    let mut cols: [Vec<f64>; 3] = std::array::from_fn(|_| vec![f64::NAN; n]);
    let mut have = [false; 3];
    let mut limit_col = None;
    for (v, c) in vars.iter().zip(cols_in) {
        match ["density", "speed", "flow"].iter().position(|x| *x == v.name) {
            Some(k) => {
                cols[k] = c;
                have[k] = true;
            }
            None => limit_col = Some((c, v.report.source.clone())),
        }
    }
    let (speed_limit_kmph, speed_limit) = match (limit_col, cfg.speed_limits_kmph.get(road)) {
        (Some((c, src)), _) => (Some(c), Some(format!("{src} (per row)"))),
        (None, Some(&l)) => (Some(vec![l; n]), Some(format!("[estimate.traffic.speed_limits_kmph] {road} = {l} km/h"))),
        (None, None) => (None, None),
    };
    let derived = if !have[0] {
        cols[0] = cols[2].iter().zip(&cols[1]).map(|(q, v)| if *v > 0.0 { q / v } else { f64::NAN }).collect();
        Some("density = flow / speed".to_string())
    } else if !have[1] {
        cols[1] = cols[2].iter().zip(&cols[0]).map(|(q, k)| if *k > 0.0 { q / k } else { f64::NAN }).collect();
        Some("speed = flow / density".to_string())
    } else if !have[2] {
        cols[2] = cols[0].iter().zip(&cols[1]).map(|(k, v)| k * v).collect();
        Some("flow = density x speed".to_string())
    } else {
        None
    };
    if untimed {
        if n < 2 {
            return Err(StageError::Unusable { path: path.to_path_buf(), detail: "fewer than two samples".into() });
        }
        let input = RoadInput {
            road_type: road.to_string(),
            input: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
            samples: n,
            step_s: 0.0,
            first_utc: String::new(),
            last_utc: String::new(),
            time_jumps: 0,
            longest_jump_h: 0.0,
            derived,
            inputs: vars.into_iter().map(|v| v.report).collect(),
            warnings,
            untimed: true,
            speed_limit,
        };
        // Row numbers stand in for the times; no season or local time is derived from them.
        return Ok(RoadRecord { t_h: vec![f64::NAN; n], seasons: vec![Season::Djf; n], t_s, cols, speed_limit_kmph, input });
    }
    let d: Vec<f64> = t_s.windows(2).map(|w| w[1] - w[0]).collect();
    let samples: Vec<crate::estimate::records::series::Sample> =
        t_s.iter().map(|&t| crate::estimate::records::series::Sample { t_s: t, v: 0.0, at: 0 }).collect();
    let step_s = crate::estimate::records::grid::modal_step_s(&samples)
        .ok_or_else(|| StageError::Unusable { path: path.to_path_buf(), detail: "fewer than two samples".into() })?;
    let jumps: Vec<f64> = d.iter().copied().filter(|&x| x > 1.01 * step_s).collect();
    let off_s = cfg.local_utc_offset_h * 3600.0;
    let t_h: Vec<f64> = t_s.iter().map(|t| (t + off_s) / 3600.0).collect();
    let seasons: Vec<Season> =
        t_s.iter().map(|&t| Season::from_month(civil_from_unix_s((t + off_s).floor() as i64).1).unwrap_or(Season::Djf)).collect();
    if step_s > 3600.0 {
        warnings.push(format!("{road}: sampled every {step_s} s: the daily sinusoid of eq. 2.37 needs several samples per day"));
    }
    let input = RoadInput {
        road_type: road.to_string(),
        input: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        samples: n,
        step_s,
        first_utc: iso_utc(t_s[0]),
        last_utc: iso_utc(t_s[n - 1]),
        time_jumps: jumps.len(),
        longest_jump_h: jumps.iter().copied().fold(0.0, f64::max) / 3600.0,
        derived,
        inputs: vars.into_iter().map(|v| v.report).collect(),
        warnings,
        untimed: false,
        speed_limit,
    };
    Ok(RoadRecord { t_s, cols, t_h, seasons, speed_limit_kmph, input })
}

/// Fits one road type.
pub fn fit_road(path: &Path, rec: &RoadRecord, rule: DiagramRule) -> Result<RoadTypeTraffic, StageError> {
    if rec.input.untimed {
        let mut limits: Vec<f64> = rec.speed_limit_kmph.iter().flatten().map(|&v| limit_key_kmph(v)).collect();
        limits.sort_by(f64::total_cmp);
        limits.dedup();
        return Ok(RoadTypeTraffic {
            road_type: rec.input.road_type.clone(),
            fundamental: Fit::from_result(fit_greenshields(&rec.cols[0], &rec.cols[1]), UsedUnit::Samples, |g| g.n),
            diagrams: Some(choose_diagram(rule, &rec.cols[0], &rec.cols[1])),
            density: PerSeason::from_fn(|_| Fit::not_fitted(UNTIMED_DENSITY)),
            speed_limits_kmph: limits,
            per_speed_limit: Vec::new(),
        });
    }
    fit_road_type(
        &rec.input.road_type,
        &rec.t_h,
        &rec.seasons,
        &rec.cols[0],
        &rec.cols[1],
        rec.input.step_s / 3600.0,
        rule,
        rec.speed_limit_kmph.as_deref(),
    )
    .map_err(|source| StageError::Estimate { path: path.to_path_buf(), source })
}

/// The asymptotic SEs of one road type's fit (none for an untimed scatter's density, not fitted).
fn road_standard_errors(rec: &RoadRecord, fit: &RoadTypeTraffic) -> Vec<crate::models::uncertainty::StandardError> {
    crate::models::uncertainty::traffic_standard_errors(fit, &rec.t_h, &rec.seasons, &rec.cols[0], &rec.cols[1])
}

/// Result of a traffic run.
pub struct TrafficRun {
    /// Written files (JSON, MCAP) when at least one road type was fitted.
    pub written: Option<(PathBuf, PathBuf)>,
    /// Road types done (road, input).
    pub done: Vec<(String, PathBuf)>,
    /// Failed inputs.
    pub failed: Vec<(PathBuf, StageError)>,
    /// The file written.
    pub file: Option<TrafficSocFile>,
}

/// Reads every road type, fits, writes `<out>/<name>.json` and `.mcap`. Bad inputs are reported
/// and skipped.
pub fn run(inputs: &[(String, PathBuf)], cfg: &TrafficStageConfig, out: &Path, name: &str) -> Result<TrafficRun, StageError> {
    let mut recs = Vec::new();
    let mut run = TrafficRun { written: None, done: Vec::new(), failed: Vec::new(), file: None };
    for (road, path) in inputs {
        match read_road(road, path, cfg).and_then(|r| fit_road(path, &r, cfg.diagram).map(|f| (r, f))) {
            Ok((r, f)) => {
                run.done.push((road.clone(), path.clone()));
                recs.push((r, f));
            }
            Err(e) => run.failed.push((path.clone(), e)),
        }
    }
    if recs.is_empty() {
        return Ok(run);
    }
    let soc = TrafficSoc { road_types: recs.iter().map(|r| r.1.clone()).collect() };
    let (fitted, not_fitted) = view::summarise(&soc);
    let file = TrafficSocFile {
        format: TRAFFIC_FORMAT.into(),
        local_utc_offset_h: cfg.local_utc_offset_h,
        road_inputs: recs.iter().map(|r| r.0.input.clone()).collect(),
        fitted,
        not_fitted,
        soc,
        standard_errors: recs.iter().flat_map(|(r, f)| road_standard_errors(r, f)).collect(),
    };
    let json = out.join(format!("{name}.json"));
    crate::estimate::write_json_atomic(&json, &file)?;
    let mcap = out.join(format!("{name}.mcap"));
    let recs_only: Vec<&RoadRecord> = recs.iter().map(|r| &r.0).collect();
    crate::mcapio::soc::write_soc(&mcap, &view::mcap_contents(&recs_only, &file))?;
    run.written = Some((json, mcap));
    run.file = Some(file);
    Ok(run)
}
