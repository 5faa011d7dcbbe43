//! The `opcycle estimate` group: one subcommand per sOC part (thesis Table 2.1). Adding a part
//! means a variant in [`EstimateWhat`], a field in [`EstimateConfig`] and an arm in [`run`].

#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::result_large_err)] // errors carry file, line and times; they occur once per file.

pub mod error;
pub mod records;
pub mod road;
pub mod traffic;
pub mod weather;

pub use error::StageError;

/// Writes pretty JSON to `path` through a temporary file and a rename (see [`crate::io::atomic`]).
pub fn write_json_atomic<T: serde::Serialize>(path: &std::path::Path, value: &T) -> Result<(), StageError> {
    crate::io::atomic::write_json(path, value).map_err(|e| StageError::Write { path: path.to_path_buf(), detail: e.to_string() })
}

use std::path::{Path, PathBuf};

use serde::Deserialize;

use traffic::config::TrafficStageConfig;
use traffic::run::{TrafficArgs, road_input};
use weather::config::WeatherStageConfig;
use weather::run::WeatherArgs;

/// What to estimate.
#[derive(clap::Subcommand, Debug)]
pub enum EstimateWhat {
    /// Road and mission sOC (road type, speed signs, point events, topography, curviness; mission stops,
    /// cargo, PTO) per mission OC file, and pooled with --pooled NAME.
    Road(road::RoadArgs),
    /// Weather sOC (season, temperature, humidity, pressure, precipitation, wind) from station records.
    Weather(WeatherArgs),
    /// Traffic sOC (density per road type and season, Greenshields diagram) from detector records.
    Traffic(TrafficArgs),
}

impl EstimateWhat {
    /// The pipeline TOML named on the command line.
    pub fn pipeline(&self) -> Option<&Path> {
        match self {
            EstimateWhat::Road(a) => a.pipeline.as_deref(),
            EstimateWhat::Weather(a) => Some(&a.pipeline),
            EstimateWhat::Traffic(a) => Some(&a.pipeline),
        }
    }
}

/// The `[estimate]` table of a pipeline TOML: one sub-table per sOC part.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateConfig {
    /// `[estimate.road]` (every key has a default).
    #[serde(default)]
    pub road: road::EstimateRoadConfig,
    /// `[estimate.weather]`.
    pub weather: Option<WeatherStageConfig>,
    /// `[estimate.traffic]`.
    pub traffic: Option<TrafficStageConfig>,
}

impl EstimateConfig {
    /// Checks every present table.
    pub fn validate(&self) -> Result<(), StageError> {
        self.road.validate().map_err(|e| StageError::Config { table: "estimate.road".into(), field: String::new(), problem: e.to_string() })?;
        if let Some(w) = &self.weather {
            w.validate()?;
        }
        if let Some(t) = &self.traffic {
            t.validate()?;
        }
        Ok(())
    }
}

fn missing(table: &str) -> StageError {
    StageError::Config {
        table: table.into(),
        field: "(table)".into(),
        problem: "the pipeline TOML has no such table; see docs/estimate-weather-traffic.md".into(),
    }
}

/// Runs a parsed `estimate` command, printing one line per input. `Ok(true)`: every input
/// succeeded; `Ok(false)`: some failed (the others were written); `Err`: usage or configuration.
pub fn run(what: &EstimateWhat, cfg: &EstimateConfig) -> Result<bool, StageError> {
    match what {
        EstimateWhat::Road(a) => road::run_cli(a, &cfg.road).map_err(|e| StageError::Road(Box::new(e))),
        EstimateWhat::Weather(a) => {
            let w = cfg.weather.as_ref().ok_or_else(|| missing("estimate.weather"))?;
            if a.name.is_some() && a.inputs.len() > 1 {
                return Err(StageError::Config {
                    table: "command line".into(),
                    field: "--name".into(),
                    problem: "give --name with a single input only".into(),
                });
            }
            check_name(a.name.as_deref())?;
            let mut w = w.clone();
            if let Some(n) = a.bootstrap {
                w.bootstrap.replicates = usize::from(n);
            }
            let w = &w;
            let mut failed = 0;
            for input in &a.inputs {
                let name = a.name.clone().unwrap_or_else(|| format!("{}.weather.soc", crate::io::paths::component(&stem(input))));
                match weather::run::run_one(input, w, &a.out, &name) {
                    Ok(d) => {
                        crate::io::report::ok_line(format_args!(
                            "{}: {} hours -> {} and {}",
                            input.display(),
                            d.soc.hours,
                            d.json.display(),
                            d.mcap.display()
                        ));
                        print_lines(&d.soc.fitted, &d.soc.not_fitted, &d.soc.warnings);
                        if let Some(b) = &d.bootstrap {
                            println!("  bootstrap -> {}", b.display());
                        }
                    }
                    Err(e) => {
                        failed += 1;
                        crate::io::report::fail_line(input.display(), e);
                    }
                }
            }
            println!("estimated the weather sOC of {} of {} input(s); {failed} failed", a.inputs.len() - failed, a.inputs.len());
            Ok(failed == 0)
        }
        EstimateWhat::Traffic(a) => {
            let t = cfg.traffic.as_ref().ok_or_else(|| missing("estimate.traffic"))?;
            check_name(Some(&a.name))?;
            let inputs: Vec<(String, PathBuf)> = a.inputs.iter().map(|s| road_input(s)).collect();
            let run = traffic::run::run(&inputs, t, &a.out, &a.name)?;
            for (road, p) in &run.done {
                crate::io::report::ok_line(format_args!("{}: road type {road}", p.display()));
            }
            for (p, e) in &run.failed {
                crate::io::report::fail_line(p.display(), e);
            }
            if let (Some((j, m)), Some(f)) = (&run.written, &run.file) {
                println!("wrote {} and {}", j.display(), m.display());
                let w: Vec<String> = f.road_inputs.iter().flat_map(|r| r.warnings.clone()).collect();
                print_lines(&f.fitted, &f.not_fitted, &w);
            } else {
                println!("nothing written: no road type could be read");
            }
            Ok(run.failed.is_empty())
        }
    }
}

/// `--name` becomes a file name: it must be one safe path component ([`crate::io::paths`]).
fn check_name(name: Option<&str>) -> Result<(), StageError> {
    match name {
        Some(n) => crate::io::paths::check_file_name("--name", n).map_err(|problem| StageError::Config {
            table: "command line".into(),
            field: "--name".into(),
            problem,
        }),
        None => Ok(()),
    }
}

fn stem(p: &Path) -> String {
    p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "input".into())
}

fn print_lines(fitted: &[String], not_fitted: &[String], warnings: &[String]) {
    for s in fitted {
        println!("     fitted: {s}");
    }
    for s in not_fitted {
        println!("     not fitted: {s}");
    }
    for s in warnings {
        println!("     warning: {s}");
    }
}
