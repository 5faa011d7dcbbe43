//! `opcycle estimate weather`: station records (CSV or MCAP topics) become the weather part W_s
//! of the sOC (thesis Sect. 2.3.3, eq. 2.27-2.36, Table 2.1), written as editable JSON and as
//! MCAP for Rerun. The estimators are [`crate::models::weather`]; this module reads, cleans,
//! bins onto the hourly grid, reports gaps and writes.

pub mod view;

use super::bootstrap;
pub use super::config::{WeatherColumns, WeatherStageConfig};
pub use super::doc::{WEATHER_FORMAT, WeatherSocFile};

use std::path::{Path, PathBuf};

use crate::estimate::StageError;
use crate::estimate::records::csv::iso_utc;
use crate::estimate::records::grid::{gap_report, hourly};
use crate::estimate::records::series::{RawVar, VarReport, read_csv, read_mcap};
use crate::estimate::records::units::{Quantity, magnus_rh_pct};
use crate::models::fit::Fit;
use crate::models::weather::{WeatherRecord, fit_weather_soc};

/// Arguments of `opcycle estimate weather`.
#[derive(clap::Args, Debug)]
pub struct WeatherArgs {
    /// Station records: .csv files (mapped by [estimate.weather.csv]) or .mcap files ([estimate.weather.mcap]).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder: <NAME>.json (the sOC) and <NAME>.mcap (for Rerun) per input.
    #[arg(long)]
    pub out: PathBuf,
    /// Pipeline TOML with the [estimate.weather] table.
    #[arg(long)]
    pub pipeline: PathBuf,
    /// Output name (one input only; default <input stem>.weather.soc).
    #[arg(long)]
    pub name: Option<String>,
    /// Parameter uncertainty: fit this many block-bootstrap replicates of every sOC and write
    /// <NAME>.bootstrap.json beside it (overrides [estimate.weather.bootstrap] replicates).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=10_000))]
    pub bootstrap: Option<u16>,
}

/// The hourly record assembled from an input, before fitting.
pub struct HourlyRecord {
    /// Hour starts, Unix s.
    pub t_s: Vec<i64>,
    /// Columns in the order temperature, humidity, pressure, precipitation, wind speed, direction (NaN when absent).
    pub cols: [Vec<f64>; 6],
    /// Whether each column was mapped.
    pub mapped: [bool; 6],
    /// Per mapped variable, what was read.
    pub reports: Vec<VarReport>,
    /// Warnings.
    pub warnings: Vec<String>,
}

const NAMES: [&str; 6] = ["temperature", "humidity", "pressure", "precipitation", "wind_speed", "wind_direction"];

/// Reads one input and bins it onto the hourly grid.
pub fn read_hourly(path: &Path, cfg: &WeatherStageConfig) -> Result<HourlyRecord, StageError> {
    let is_mcap = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let (vars, mut warnings): (Vec<RawVar>, Vec<String>) = if is_mcap {
        let m = cfg.mcap.as_ref().ok_or_else(|| StageError::NoMapping { path: path.to_path_buf(), table: "estimate.weather.mcap".into() })?;
        read_mcap(path, &m.specs())?
    } else {
        let c = cfg.csv.as_ref().ok_or_else(|| StageError::NoMapping { path: path.to_path_buf(), table: "estimate.weather.csv".into() })?;
        read_csv(path, c, &c.columns.specs())?
    };
    let grid = hourly(&vars).map_err(|detail| StageError::Unusable { path: path.to_path_buf(), detail })?;
    if grid.t0_s < 0 {
        return Err(StageError::Unusable {
            path: path.to_path_buf(),
            detail: format!("the record starts before 1970 ({})", iso_utc(grid.t0_s as f64)),
        });
    }
    let mut cols: [Vec<f64>; 6] = std::array::from_fn(|_| vec![f64::NAN; grid.hours]);
    let mut mapped = [false; 6];
    let mut reports = Vec::new();
    let gaps_of = |name: &str, col: &[f64], warnings: &mut Vec<String>| {
        let gaps = gap_report(col, grid.t0_s as f64, 3600.0);
        if gaps.gaps_over_one_day > 0 {
            let g = &gaps.longest[0];
            warnings.push(format!(
                "{name}: {} gap(s) of a day or more, the longest {} h from {}; not interpolated: the models use the data on either side separately",
                gaps.gaps_over_one_day, g.steps, g.start_utc
            ));
        }
        gaps
    };
    let mut dew_point = None;
    for (v, col) in vars.into_iter().zip(grid.values) {
        let mut rep = v.report;
        rep.gaps = Some(gaps_of(v.name, &col, &mut warnings));
        let Some(idx) = NAMES.iter().position(|n| *n == v.name) else {
            // The dew point: only an input of the derived humidity.
            dew_point = Some((col, rep.source.clone()));
            reports.push(rep);
            continue;
        };
        reports.push(rep);
        cols[idx] = col;
        mapped[idx] = true;
    }
    if let Some((dew, dew_source)) = dew_point {
        let temp_source = reports.iter().find(|r| r.variable == NAMES[0]).map(|r| r.source.clone()).unwrap_or_default();
        let (rh, rep) = humidity_from_dew_point(&cols[0], &dew, &temp_source, &dew_source, &mut warnings);
        let mut rep = rep;
        rep.gaps = Some(gaps_of(NAMES[1], &rh, &mut warnings));
        reports.push(rep);
        cols[1] = rh;
        mapped[1] = true;
    }
    let t_s = (0..grid.hours as i64).map(|h| grid.t0_s + 3600 * h).collect();
    Ok(HourlyRecord { t_s, cols, mapped, reports, warnings })
}

/// The hourly relative humidity from the hourly temperature and dew point (Magnus formula,
/// [`magnus_rh_pct`]), with its input report. A dew point above the temperature by up to 1 deg C
/// (sensor tolerance, fog) is saturation (100 %); by more, the hour is dropped as implausible.
fn humidity_from_dew_point(temp: &[f64], dew: &[f64], temp_source: &str, dew_source: &str, warnings: &mut Vec<String>) -> (Vec<f64>, VarReport) {
    let (mut saturated, mut dropped, mut missing) = (0usize, 0usize, 0usize);
    let rh: Vec<f64> = temp
        .iter()
        .zip(dew)
        .map(|(&t, &d)| {
            if !(t.is_finite() && d.is_finite()) {
                missing += 1;
                f64::NAN
            } else if d > t + 1.0 {
                dropped += 1;
                f64::NAN
            } else if d >= t {
                saturated += 1;
                100.0
            } else {
                magnus_rh_pct(t, d)
            }
        })
        .collect();
    if saturated + dropped > 0 {
        warnings.push(format!(
            "humidity (derived): {saturated} hour(s) with the dew point at or up to 1 degC above the temperature set to 100 %, {dropped} hour(s) with it more than 1 degC above dropped"
        ));
    }
    let rep = VarReport {
        variable: NAMES[1].into(),
        source: format!(
            "derived per hour from temperature ({temp_source}) and dew_point ({dew_source}) by the Magnus formula, Alduchov and Eskridge (1996) constants b = 17.625, c = 243.04 degC"
        ),
        unit: Quantity::RelativeHumidity.canonical().into(),
        samples: rh.len(),
        missing,
        unparseable: 0,
        implausible: dropped,
        valid_range: [0.0, 100.0],
        gaps: None,
    };
    (rh, rep)
}

fn absent<T>(fit: &mut Fit<T>, what: &str) {
    *fit = Fit::NotFitted { reason: format!("absent: no input mapped to {what}") };
}

/// Fits the weather sOC of an hourly record, with the parameters' asymptotic standard errors.
pub fn fit_record(path: &Path, rec: &HourlyRecord, cfg: &WeatherStageConfig) -> Result<WeatherSocFile, StageError> {
    fit_record_inner(path, rec, cfg, true)
}

fn fit_record_inner(path: &Path, rec: &HourlyRecord, cfg: &WeatherStageConfig, with_se: bool) -> Result<WeatherSocFile, StageError> {
    let c = &rec.cols;
    let r = WeatherRecord {
        t_s: &rec.t_s,
        utc_offset_s: (cfg.local_utc_offset_h * 3600.0).round() as i64,
        temp_c: &c[0],
        rh_pct: &c[1],
        pressure_hpa: &c[2],
        precip_mm: &c[3],
        wind_speed_mps: &c[4],
        wind_dir_deg: rec.mapped[5].then_some(&c[5][..]),
    };
    let mut soc = fit_weather_soc(&r, &cfg.model).map_err(|source| StageError::Estimate { path: path.to_path_buf(), source })?;
    if !rec.mapped[0] {
        absent(&mut soc.temperature, "temperature");
    }
    if !rec.mapped[1] {
        absent(&mut soc.humidity, "humidity");
    }
    if !rec.mapped[2] {
        absent(&mut soc.pressure, "pressure");
    }
    for s in crate::models::season::Season::ALL {
        if !rec.mapped[3] {
            absent(soc.precipitation.get_mut(s), "precipitation");
        }
        if !rec.mapped[4] && rec.mapped[5] {
            absent(soc.wind.get_mut(s), "wind_speed");
        }
    }
    let standard_errors = if with_se { crate::models::uncertainty::weather_standard_errors(&r, &soc) } else { Vec::new() };
    let (mut fitted, not_fitted) = view::summarise(&soc);
    if rec.reports.iter().any(|r| r.variable == NAMES[1] && r.source.starts_with("derived")) {
        for line in fitted.iter_mut().filter(|l| l.starts_with("humidity")) {
            line.push_str(" [relative humidity derived from temperature and dew point, Magnus formula: see inputs]");
        }
    }
    Ok(WeatherSocFile {
        format: WEATHER_FORMAT.into(),
        input: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        first_hour_utc: iso_utc(rec.t_s.first().copied().unwrap_or(0) as f64),
        hours: rec.t_s.len(),
        local_utc_offset_h: cfg.local_utc_offset_h,
        inputs: rec.reports.clone(),
        fitted,
        not_fitted,
        warnings: rec.warnings.clone(),
        soc,
        standard_errors,
    })
}

/// One input done: its output paths and the sOC.
pub struct WeatherDone {
    /// The input.
    pub input: PathBuf,
    /// JSON written.
    pub json: PathBuf,
    /// MCAP written.
    pub mcap: PathBuf,
    /// The file written.
    pub soc: WeatherSocFile,
    /// The bootstrap document written, when asked for.
    pub bootstrap: Option<PathBuf>,
}

/// Reads, fits and writes one input: `<out>/<name>.json` and `<out>/<name>.mcap`.
pub fn run_one(path: &Path, cfg: &WeatherStageConfig, out: &Path, name: &str) -> Result<WeatherDone, StageError> {
    let rec = read_hourly(path, cfg)?;
    let soc = fit_record(path, &rec, cfg)?;
    let json = out.join(format!("{name}.json"));
    crate::estimate::write_json_atomic(&json, &soc)?;
    let mcap = out.join(format!("{name}.mcap"));
    crate::mcapio::soc::write_soc(&mcap, &view::mcap_contents(&rec, &soc, cfg))?;
    let bootstrap = if cfg.bootstrap.is_off() {
        None
    } else {
        let b = bootstrap_document(path, &rec, &soc, cfg);
        let p = out.join(format!("{name}.bootstrap.json"));
        crate::estimate::write_json_atomic(&p, &b)?;
        Some(p)
    };
    Ok(WeatherDone { input: path.to_path_buf(), json, mcap, soc, bootstrap })
}

/// The block bootstrap of `soc` (fitted from `rec`, see [`bootstrap`]): replicates fitted in parallel
/// (rayon), each from its own stream and kept in order, so the document does not depend on the thread
/// count. The replicates' pressure is left out (not mapped), see [`bootstrap::NOT_RESAMPLED`].
pub fn bootstrap_document(path: &Path, rec: &HourlyRecord, soc: &WeatherSocFile, cfg: &WeatherStageConfig) -> bootstrap::WeatherBootstrap {
    use rayon::prelude::*;
    let b = cfg.bootstrap;
    let offset_s = (cfg.local_utc_offset_h * 3600.0).round() as i64;
    let plan = bootstrap::plan(&rec.t_s, offset_s, b.block_h, b.window_days);
    // Temperature and humidity move their anomalies from the point estimate's sinusoids (eq. 2.27, on
    // the local hours the estimator uses), see the bootstrap module.
    let t_h: Vec<f64> = rec.t_s.iter().map(|&t| (t + offset_s) as f64 / 3600.0).collect();
    let anchor = |f: &crate::models::fit::Fit<crate::models::weather::SinusoidAr1>| {
        f.params().map(|m| t_h.iter().map(|&t| m.deterministic.eval(t)).collect::<Vec<f64>>())
    };
    let anchors = [anchor(&soc.soc.temperature), anchor(&soc.soc.humidity), None, None, None, None];
    let fits: Vec<Result<bootstrap::WeatherReplicate, String>> = (0..b.replicates as u64)
        .into_par_iter()
        .map(|r| {
            let cols = bootstrap::resample(&plan, &rec.cols, &anchors, b.seed, r);
            let mut mapped = rec.mapped;
            mapped[2] = false;
            let mut cols: [Vec<f64>; 6] = cols.try_into().map_err(|_| format!("replicate {r}: columns"))?;
            cols[2] = vec![f64::NAN; rec.t_s.len()];
            let one = HourlyRecord { t_s: rec.t_s.clone(), cols, mapped, reports: Vec::new(), warnings: Vec::new() };
            replicate_soc(path, &one, cfg).map(|soc| bootstrap::WeatherReplicate { index: r, soc }).map_err(|e| format!("replicate {r}: {e}"))
        })
        .collect();
    let (mut reps, mut failed) = (Vec::new(), Vec::new());
    for f in fits {
        match f {
            Ok(r) => reps.push(r),
            Err(e) => failed.push(e),
        }
    }
    bootstrap::WeatherBootstrap {
        format: bootstrap::FORMAT.to_string(),
        input: soc.input.clone(),
        block_h: b.block_h,
        window_days: b.window_days,
        n_blocks: plan.len(),
        replicates: b.replicates,
        seed: b.seed,
        not_resampled: vec![bootstrap::NOT_RESAMPLED.to_string()],
        failed,
        parameters: bootstrap::summarize(&soc.soc, &reps),
        replicate_socs: reps,
    }
}

/// The sOC of one replicate: fitted as the record's, without the standard errors.
fn replicate_soc(path: &Path, rec: &HourlyRecord, cfg: &WeatherStageConfig) -> Result<crate::models::weather::WeatherSoc, StageError> {
    fit_record_inner(path, rec, cfg, false).map(|f| f.soc)
}
