//! `opcycle estimate weather`: station records (CSV or MCAP topics) become the weather part W_s
//! of the sOC (thesis Sect. 2.3.3, eq. 2.27-2.36, Table 2.1), written as editable JSON and as
//! MCAP for Rerun. The estimators are [`crate::models::weather`]; this module reads, cleans,
//! bins onto the hourly grid, reports gaps and writes.

pub mod view;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::estimate::StageError;
use crate::estimate::records::csv::iso_utc;
use crate::estimate::records::grid::{gap_report, hourly};
use crate::estimate::records::series::{
    CsvColumn, CsvSource, Mapping, RawVar, TopicField, VarReport, VarSpec, read_csv, read_mcap, validate_csv, validate_mapping,
};
use crate::estimate::records::units::Quantity;
use crate::models::fit::Fit;
use crate::models::weather::{WeatherConfig, WeatherRecord, WeatherSoc, fit_weather_soc};

/// The weather variables and where each comes from (`C`: a CSV column or an MCAP topic field).
/// An unmapped variable is reported as absent and its models are not fitted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeatherColumns<C> {
    /// Air temperature (units `degC`, `degF`, `K`).
    pub temperature: Option<C>,
    /// Relative humidity (`%`, `fraction`).
    pub humidity: Option<C>,
    /// Sea-level pressure (`hPa`, `mbar`, `kPa`, `Pa`, `inHg`).
    pub pressure: Option<C>,
    /// Precipitation amount per sample interval (`mm`, `cm`, `in`).
    pub precipitation: Option<C>,
    /// Wind speed (`m/s`, `km/h`, `mph`, `kn`).
    pub wind_speed: Option<C>,
    /// Wind direction, the direction the wind blows from (`deg`).
    pub wind_direction: Option<C>,
}

impl<C> WeatherColumns<C> {
    fn specs(&self) -> Vec<VarSpec<'_, C>> {
        let all = [
            ("temperature", Quantity::Temperature, &self.temperature),
            ("humidity", Quantity::RelativeHumidity, &self.humidity),
            ("pressure", Quantity::Pressure, &self.pressure),
            ("precipitation", Quantity::Precipitation, &self.precipitation),
            ("wind_speed", Quantity::WindSpeed, &self.wind_speed),
            ("wind_direction", Quantity::Direction, &self.wind_direction),
        ];
        all.into_iter().filter_map(|(name, quantity, m)| m.as_ref().map(|map| VarSpec { name, quantity, map })).collect()
    }
}

/// The `[estimate.weather]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeatherStageConfig {
    /// Local standard time of the station, h from UTC: the hour of day (eq. 2.28a) and the
    /// season (months) are local. Default 0.
    #[serde(default)]
    pub local_utc_offset_h: f64,
    /// Estimator options (`[estimate.weather.model]`): wet threshold, ARIMA and VAR orders.
    #[serde(default)]
    pub model: WeatherConfig,
    /// Mapping for `.csv` (and any non-`.mcap`) inputs.
    pub csv: Option<CsvSource<WeatherColumns<CsvColumn>>>,
    /// Mapping for `.mcap` inputs: topic fields.
    pub mcap: Option<WeatherColumns<TopicField>>,
}

impl WeatherStageConfig {
    /// Checks everything before any file is read.
    pub fn validate(&self) -> Result<(), StageError> {
        let cfg = |field: &str, problem: String| StageError::Config { table: "estimate.weather".into(), field: field.into(), problem };
        if !(self.local_utc_offset_h.abs() <= 14.0) {
            return Err(cfg("local_utc_offset_h", format!("{} h is not a UTC offset (-14..14)", self.local_utc_offset_h)));
        }
        let m = &self.model;
        if !(m.wet_threshold_mm.is_finite() && m.wet_threshold_mm > 0.0) {
            return Err(cfg("model.wet_threshold_mm", format!("{} must be > 0 mm", m.wet_threshold_mm)));
        }
        if m.arima_max_p > 3 || m.arima_max_q > 3 {
            return Err(cfg("model.arima_max_p", "the ARIMA grid supports p, q <= 3".into()));
        }
        if !(1..=48).contains(&m.var_maxlags) {
            return Err(cfg("model.var_maxlags", format!("{} must be in 1..=48 h", m.var_maxlags)));
        }
        if m.min_run_len < 2 {
            return Err(cfg("model.min_run_len", "must be at least 2 samples".into()));
        }
        if self.csv.is_none() && self.mcap.is_none() {
            return Err(cfg("csv", "give a [estimate.weather.csv] or [estimate.weather.mcap] mapping".into()));
        }
        if let Some(c) = &self.csv {
            validate_csv(c, "estimate.weather.csv")?;
            check_columns(&c.columns, "estimate.weather.csv.columns")?;
        }
        if let Some(c) = &self.mcap {
            check_columns(c, "estimate.weather.mcap")?;
        }
        Ok(())
    }
}

fn check_columns<C: Mapping>(c: &WeatherColumns<C>, table: &str) -> Result<(), StageError> {
    let specs = c.specs();
    if specs.is_empty() {
        return Err(StageError::Config { table: table.into(), field: "temperature".into(), problem: "map at least one variable".into() });
    }
    for s in &specs {
        validate_mapping(s.map, s.quantity, table, s.name)?;
    }
    Ok(())
}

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
}

/// The weather sOC file: what was read, what was (not) fitted and why, and the parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeatherSocFile {
    /// Format tag, `opcycle.soc.weather/3` (3: the pressure d from the ADF test in `unit_root`, the
    /// amount Gamma's truncation point `lower`, wind `Components` by default).
    pub format: String,
    /// Input file name.
    pub input: String,
    /// First hour of the grid, ISO 8601 UTC.
    pub first_hour_utc: String,
    /// Hours on the grid (first to last, gaps included).
    pub hours: usize,
    /// Local standard time used for hour of day and season, h from UTC.
    pub local_utc_offset_h: f64,
    /// What was read per variable, with its gaps on the hourly grid.
    pub inputs: Vec<VarReport>,
    /// One line per fitted model: how much data it used.
    pub fitted: Vec<String>,
    /// One line per model not fitted: why.
    pub not_fitted: Vec<String>,
    /// Data warnings (dropped values, gaps of a day or more, truncated files).
    pub warnings: Vec<String>,
    /// The parameters (thesis Table 2.1, weather).
    pub soc: WeatherSoc,
}

/// Format tag of [`WeatherSocFile`].
pub const WEATHER_FORMAT: &str = "opcycle.soc.weather/3";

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
    for (k, (v, col)) in vars.into_iter().zip(grid.values).enumerate() {
        let idx = NAMES.iter().position(|n| *n == v.name).unwrap_or(k);
        let mut rep = v.report;
        let gaps = gap_report(&col, grid.t0_s as f64, 3600.0);
        if gaps.gaps_over_one_day > 0 {
            let g = &gaps.longest[0];
            warnings.push(format!(
                "{}: {} gap(s) of a day or more, the longest {} h from {}; not interpolated: the models use the data on either side separately",
                v.name, gaps.gaps_over_one_day, g.steps, g.start_utc
            ));
        }
        rep.gaps = Some(gaps);
        reports.push(rep);
        cols[idx] = col;
        mapped[idx] = true;
    }
    let t_s = (0..grid.hours as i64).map(|h| grid.t0_s + 3600 * h).collect();
    Ok(HourlyRecord { t_s, cols, mapped, reports, warnings })
}

fn absent<T>(fit: &mut Fit<T>, what: &str) {
    *fit = Fit::NotFitted { reason: format!("absent: no input mapped to {what}") };
}

/// Fits the weather sOC of an hourly record.
pub fn fit_record(path: &Path, rec: &HourlyRecord, cfg: &WeatherStageConfig) -> Result<WeatherSocFile, StageError> {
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
    let (fitted, not_fitted) = view::summarise(&soc);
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
}

/// Reads, fits and writes one input: `<out>/<name>.json` and `<out>/<name>.mcap`.
pub fn run_one(path: &Path, cfg: &WeatherStageConfig, out: &Path, name: &str) -> Result<WeatherDone, StageError> {
    let rec = read_hourly(path, cfg)?;
    let soc = fit_record(path, &rec, cfg)?;
    let json = out.join(format!("{name}.json"));
    crate::estimate::write_json_atomic(&json, &soc)?;
    let mcap = out.join(format!("{name}.mcap"));
    crate::mcapio::soc::write_soc(&mcap, &view::mcap_contents(&rec, &soc, cfg))?;
    Ok(WeatherDone { input: path.to_path_buf(), json, mcap, soc })
}
