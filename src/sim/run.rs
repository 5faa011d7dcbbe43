//! The `opcycle sim` runner: every dOC (mission OC file) x every vehicle TOML, in parallel (rayon),
//! deterministic (output order and bytes do not depend on the thread count).
//!
//! Outputs under `--out`:
//! - `<vehicle>/<doc stem>.sim.mcap` per run: eight `/sim/<group>` topics (`std_msgs/msg/Float64MultiArray`,
//!   one message per simulated second with the group's values, log time = the dOC's start + t; the
//!   value names are in the metadata as `topic./sim/<group>`, see [`GROUPS`]), `/sim/position`
//!   (`sensor_msgs/msg/NavSatFix`, the route on the map where the dOC has one), and the summary as the
//!   `opcycle.sim` metadata record;
//! - `fuel-summary.{csv,parquet}`: per vehicle n, mean, sd and quantiles of l/100 km and kg CO2;
//! - `fuel-histogram.{csv,parquet}`: per vehicle the counts of l/100 km on bins shared by all vehicles
//!   (Fig. 3.4);
//! - `fuel-distribution.mcap`: the same distributions as MCAP (one message per run per vehicle, and
//!   the statistics and histogram as metadata);
//! - `sim-report.json`: every run with `l_per_100km`, `kg_co2`, `trip_time_s`, `distance_km`, or its error.
//!
//! A dOC that cannot be read or driven (e.g. a grade the truck cannot climb) is one failed line;
//! the others carry on. A vehicle file that does not load is a configuration error naming the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use polars::prelude::*;
use rayon::prelude::*;

use super::config::SimConfig;
use super::docsim::{Limit, SimOptions, SimResult, Truck, simulate};
use super::route::{DocSeries, SimRoute};
use super::vehspec::VehicleSpec;
use crate::io::report::Outcome;
use crate::mcapio::ros2::{self, LogLevel};
use crate::mcapio::write::{OutMcap, OutOptions};
use crate::mcapio::{McapIoError, contract};
use crate::oc::{GnssFix, MissionOc};

/// Arguments of `opcycle sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// dOC files (`*.oc.mcap`: ingested missions, `import-vecto` outputs) or folders searched recursively.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Vehicle TOMLs (`pipelines/vehicles/<name>.toml`); every dOC is driven by each.
    #[arg(long, required = true, num_args = 1..)]
    pub vehicle: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Payload for every run, kg (overrides the dOC's cargo; e.g. VECTO's empty, reference, full loads).
    #[arg(long)]
    pub payload_kg: Option<f64>,
    /// Pipeline TOML (its `[sim]` table); defaults apply without it.
    #[arg(long)]
    pub pipeline: Option<PathBuf>,
}

/// Errors that stop the whole command (per-run failures are report lines).
#[derive(Debug, thiserror::Error)]
pub enum SimRunError {
    /// A vehicle file is unusable.
    #[error("{path}: {detail}")]
    Vehicle {
        /// The file.
        path: PathBuf,
        /// What is wrong (names the field or point).
        detail: String,
    },
    /// An argument or setting is out of range.
    #[error("{0}")]
    Argument(String),
    /// Inputs cannot be listed.
    #[error("{path}: {detail}")]
    Input {
        /// The input.
        path: PathBuf,
        /// Why.
        detail: String,
    },
    /// An output cannot be written.
    #[error("{path}: {detail}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
}

/// Reads, parses and validates one vehicle TOML; errors name the file and the field or point.
pub fn load_vehicle(path: &Path) -> Result<Truck, SimRunError> {
    let err = |detail: String| SimRunError::Vehicle { path: path.to_path_buf(), detail };
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
    let spec: VehicleSpec = toml::from_str(&text).map_err(|e| err(format!("invalid vehicle TOML: {e}")))?;
    Truck::new(&spec).map_err(|e| err(e.to_string()))
}

/// One run's line in `sim-report.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunLine {
    /// The dOC file.
    pub doc: String,
    /// Vehicle name.
    pub vehicle: String,
    /// Run MCAP (None when not written or failed).
    pub mcap: Option<String>,
    /// Fuel, L/100 km (None on failure).
    pub l_per_100km: Option<f64>,
    /// CO2, kg.
    pub kg_co2: Option<f64>,
    /// Trip time, s.
    pub trip_time_s: Option<f64>,
    /// Distance, km.
    pub distance_km: Option<f64>,
    /// Full summary.
    pub summary: Option<super::docsim::SimSummary>,
    /// Route notes (assumptions made building the route).
    pub notes: Vec<String>,
    /// Error, when the run failed.
    pub error: Option<String>,
}

/// A vehicle's fuel distribution.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Distribution {
    /// Vehicle name.
    pub vehicle: String,
    /// Successful runs.
    pub n: usize,
    /// Mean l/100 km.
    pub mean_l_per_100km: f64,
    /// Sample standard deviation (n - 1) of l/100 km.
    pub sd_l_per_100km: f64,
    /// `(q, value)` quantiles of l/100 km (linear between order statistics, type 7).
    pub quantiles_l_per_100km: Vec<(f64, f64)>,
    /// Mean kg CO2 per run.
    pub mean_kg_co2: f64,
    /// Histogram counts on the shared bins.
    pub histogram: Vec<usize>,
}

pub use crate::models::special::quantile_sorted;

/// Distributions of every vehicle over shared bins `edges` (n_bins + 1 edges from the overall
/// minimum to maximum; a value equal to the top edge goes into the last bin).
pub fn distributions(lines: &[RunLine], vehicles: &[String], cfg: &SimConfig) -> (Vec<Distribution>, Vec<f64>) {
    let all: Vec<f64> = lines.iter().filter_map(|l| l.l_per_100km).collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let nb = cfg.histogram_bins;
    let (lo, hi) = if all.is_empty() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let edges: Vec<f64> = (0..=nb).map(|k| lo + (hi - lo) * k as f64 / nb as f64).collect();
    let mut out = Vec::new();
    for v in vehicles {
        let mut x: Vec<f64> = lines.iter().filter(|l| &l.vehicle == v).filter_map(|l| l.l_per_100km).collect();
        let co2: Vec<f64> = lines.iter().filter(|l| &l.vehicle == v).filter_map(|l| l.kg_co2).collect();
        x.sort_by(f64::total_cmp);
        let n = x.len();
        let mean = if n > 0 { x.iter().sum::<f64>() / n as f64 } else { f64::NAN };
        let sd = if n > 1 { (x.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() } else { f64::NAN };
        let mut hist = vec![0usize; nb];
        for a in &x {
            let k = (((a - lo) / (hi - lo)) * nb as f64).floor() as usize;
            hist[k.min(nb - 1)] += 1;
        }
        out.push(Distribution {
            vehicle: v.clone(),
            n,
            mean_l_per_100km: mean,
            sd_l_per_100km: sd,
            quantiles_l_per_100km: cfg.quantiles.iter().map(|&q| (q, quantile_sorted(&x, q))).collect(),
            mean_kg_co2: if co2.is_empty() { f64::NAN } else { co2.iter().sum::<f64>() / co2.len() as f64 },
            histogram: hist,
        });
    }
    (out, edges)
}

/// The trace quantities written per run: one topic per group, its values in the order of the
/// names (Rerun plots a multi-value `Float64MultiArray` as one panel with a line per value
/// `[0]`, `[1]`, ...; it opens at most 8 time-series panels by default, so there are 8 groups).
type Group = (&'static str, &'static [&'static str], fn(&super::docsim::TraceRow) -> Vec<f64>);
/// The groups, in topic order (`/sim/<name>`).
pub const GROUPS: [Group; 8] = [
    ("speed_mps", &["speed_mps", "desired_speed_mps"], |r| vec![r.v_mps, r.v_des_mps]),
    ("limit", &["desired_speed_limit_code", "power_limited"], |r| vec![f64::from(r.limit), f64::from(r.power_limited)]),
    ("gear", &["gear"], |r| vec![f64::from(r.gear)]),
    ("engine_speed_rpm", &["engine_speed_rpm"], |r| vec![r.engine_rpm]),
    ("engine_torque_nm", &["engine_torque_nm"], |r| vec![r.engine_nm]),
    ("power_w", &["grade_w", "roll_w", "air_w", "inertia_w", "brake_w"], |r| vec![r.p_grade_w, r.p_roll_w, r.p_air_w, r.p_inertia_w, r.p_brake_w]),
    ("fuel_l", &["fuel_rate_lph", "fuel_cumulative_l"], |r| {
        let l = |g: f64| g / 1000.0 / super::vehicle::DIESEL_DENSITY_KG_PER_L;
        vec![l(r.fuel_gph), l(r.fuel_cum_g)]
    }),
    ("route", &["distance_km", "payload_t", "grade_pct"], |r| vec![r.s_m / 1000.0, r.payload_kg / 1000.0, r.grade_pct]),
];

fn summary_metadata(doc: &Path, truck: &Truck, res: &SimResult, notes: &[String]) -> BTreeMap<String, String> {
    let s = &res.summary;
    let e = &s.energy;
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put("doc", doc.display().to_string());
    put("vehicle", truck.spec.name.clone());
    put("l_per_100km", format!("{}", s.l_per_100km));
    put("kg_co2", format!("{}", s.kg_co2));
    put("co2_kg_per_kg_fuel", format!("{}", super::docsim::CO2_KG_PER_KG_DIESEL));
    put("fuel_l", format!("{}", s.fuel_l));
    put("trip_time_s", format!("{}", s.trip_time_s));
    put("standing_s", format!("{}", s.standing_s));
    put("distance_km", format!("{}", s.distance_m / 1000.0));
    put("mean_speed_kmh", format!("{}", s.mean_speed_kmh));
    put("share_power_limited", format!("{}", s.share_power_limited));
    put("share_below_desired", format!("{}", s.share_below_desired));
    put("share_traffic_limited", format!("{}", s.share_traffic_limited));
    put("payload_start_kg", format!("{}", s.payload_start_kg));
    put("payload_end_kg", format!("{}", s.payload_end_kg));
    put("stops", format!("{}", s.stops));
    for (k, v) in [
        ("engine", e.engine_j),
        ("engine_positive", e.engine_positive_j),
        ("grade", e.grade_j),
        ("roll", e.roll_j),
        ("air", e.air_j),
        ("inertia", e.inertia_j),
        ("driveline_loss", e.driveline_loss_j),
        ("service_brake", e.service_brake_j),
        ("retarder", e.retarder_j),
        ("aux", e.aux_j),
        ("pto", e.pto_j),
    ] {
        put(&format!("energy_{k}_mj"), format!("{}", v / 1e6));
    }
    put("energy_balance_residual_j", format!("{}", e.residual_j()));
    let legend: Vec<String> = [Limit::Legal, Limit::Curve, Limit::Traffic, Limit::Event, Limit::Stop, Limit::Preview]
        .iter()
        .map(|l| format!("{}={}", *l as u8, l.name()))
        .collect();
    put("desired_speed_limit_codes", format!("{}, 6=standing", legend.join(", ")));
    for (name, fields, _) in GROUPS.iter() {
        put(&format!("topic./sim/{name}"), fields.join(","));
    }
    put("notes", notes.join("\n"));
    m
}

fn write_run_mcap(
    dest: &Path,
    doc: &Path,
    oc: &MissionOc,
    route: &SimRoute,
    truck: &Truck,
    res: &SimResult,
    notes: &[String],
) -> Result<(), McapIoError> {
    let mut out = OutMcap::create(dest, OutOptions::default())?;
    let mut chans = Vec::with_capacity(GROUPS.len());
    for (name, _, _) in GROUPS.iter() {
        chans.push(out.ros2_channel(&format!("/sim/{name}"), "std_msgs/msg/Float64MultiArray")?);
    }
    let pos = if route.latlon.is_empty() { None } else { Some(out.ros2_channel("/sim/position", "sensor_msgs/msg/NavSatFix")?) };
    let log = out.ros2_channel("/sim/log", "rcl_interfaces/msg/Log")?;
    let t0 = oc.summary.start_ns;
    for r in &res.trace {
        let t_ns = t0 + (r.t_s * 1e9).round() as u64;
        for (c, (_, _, f)) in chans.iter().zip(GROUPS.iter()) {
            out.write(*c, t_ns, &ros2::encode_f64_array(&f(r)))?;
        }
        if let Some(p) = pos {
            let x = (r.s_m / route.spacing_m).max(0.0);
            let i = (x as usize).min(route.latlon.len() - 1);
            let j = (i + 1).min(route.latlon.len() - 1);
            let w = x - i as f64;
            let (la, lo) = (
                route.latlon[i][0] + (route.latlon[j][0] - route.latlon[i][0]) * w,
                route.latlon[i][1] + (route.latlon[j][1] - route.latlon[i][1]) * w,
            );
            let fix = GnssFix { t_ns, lat_deg: la, lon_deg: lo, alt_m: f64::NAN, valid: true, horiz_std_m: f64::NAN };
            out.write(p, t_ns, &ros2::encode_nav_sat_fix(&fix, "sim"))?;
        }
    }
    let s = &res.summary;
    let end = t0 + (s.trip_time_s * 1e9).round() as u64;
    let line = format!(
        "{} on {}: {:.2} l/100km, {:.1} kg CO2, {:.1} km in {:.0} s",
        truck.spec.name,
        doc.display(),
        s.l_per_100km,
        s.kg_co2,
        s.distance_m / 1000.0,
        s.trip_time_s
    );
    out.write(log, end, &ros2::encode_log(end, LogLevel::Info, "opcycle.sim", &line))?;
    out.metadata("opcycle.sim", summary_metadata(doc, truck, res, notes))?;
    out.finish()?;
    Ok(())
}

fn stem(p: &Path) -> String {
    let n = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    n.strip_suffix(".oc.mcap").map(str::to_string).unwrap_or(n)
}

impl RunLine {
    /// A run that could not start.
    pub fn failed(doc: &Path, truck: &Truck, error: String) -> RunLine {
        RunLine {
            doc: doc.display().to_string(),
            vehicle: truck.spec.name.clone(),
            mcap: None,
            l_per_100km: None,
            kg_co2: None,
            trip_time_s: None,
            distance_km: None,
            summary: None,
            notes: vec![],
            error: Some(error),
        }
    }
}

/// Drives one dOC (`oc`, read from `doc`) with one truck; writes the run's MCAP to `mcap` when
/// given. Deterministic: the same inputs give the same line and the same bytes.
/// `series` are the dOC's series over time beyond the mission OC contract
/// (`mcapio::synth::read_series`; wind, precipitation, PTO), applied to the route.
pub fn run_one(doc: &Path, oc: &MissionOc, series: &DocSeries, truck: &Truck, opts: &SimOptions, mcap: Option<&Path>) -> RunLine {
    let mut line = RunLine::failed(doc, truck, String::new());
    line.error = None;
    let route = match SimRoute::from_mission(oc, truck.spec.mass.empty_kg()) {
        Ok(mut r) => {
            r.apply_series(&oc.grid.t_ns, series);
            r
        }
        Err(e) => {
            line.error = Some(format!("{}: {e}", doc.display()));
            return line;
        }
    };
    line.notes = route.notes.clone();
    match simulate(truck, &route, opts) {
        Ok(res) => {
            let s = &res.summary;
            line.l_per_100km = Some(s.l_per_100km);
            line.kg_co2 = Some(s.kg_co2);
            line.trip_time_s = Some(s.trip_time_s);
            line.distance_km = Some(s.distance_m / 1000.0);
            line.summary = Some(s.clone());
            if let Some(dest) = mcap {
                match write_run_mcap(dest, doc, oc, &route, truck, &res, &route.notes) {
                    Ok(()) => line.mcap = Some(dest.display().to_string()),
                    Err(e) => line.error = Some(format!("{}: {e}", dest.display())),
                }
            }
        }
        Err(e) => line.error = Some(format!("{}: {e}", doc.display())),
    }
    line
}

/// Runs `opcycle sim`.
pub fn run(args: &SimArgs, cfg: &SimConfig) -> Result<Outcome, SimRunError> {
    cfg.validate().map_err(SimRunError::Argument)?;
    if let Some(p) = args.payload_kg
        && !(p.is_finite() && p >= 0.0)
    {
        return Err(SimRunError::Argument(format!("--payload-kg {p}: must be >= 0")));
    }
    let trucks: Vec<Truck> = args.vehicle.iter().map(|p| load_vehicle(p)).collect::<Result<_, _>>()?;
    let mut names: Vec<String> = trucks.iter().map(|t| t.spec.name.clone()).collect();
    {
        let mut sorted = names.clone();
        sorted.sort();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(SimRunError::Argument(format!("two vehicle files are named {:?}: names must differ", w[0])));
        }
    }
    if let (Some(p), Some(t)) = (args.payload_kg, trucks.iter().find(|t| args.payload_kg.is_some_and(|p| p > t.spec.mass.max_payload_kg() + 1e-6))) {
        return Err(SimRunError::Argument(format!("--payload-kg {p} exceeds {}'s largest payload {} kg", t.spec.name, t.spec.mass.max_payload_kg())));
    }
    let found = crate::io::inputs::discover(&args.inputs, ".oc.mcap")
        .map_err(|e| SimRunError::Input { path: args.inputs.first().cloned().unwrap_or_default(), detail: e.to_string() })?;
    let docs: Vec<PathBuf> = found.into_iter().map(|(p, _)| p).collect();
    if docs.is_empty() {
        return Err(SimRunError::Input { path: args.inputs.first().cloned().unwrap_or_default(), detail: "no *.oc.mcap files".into() });
    }
    let read: Vec<Result<(MissionOc, DocSeries), String>> = docs
        .par_iter()
        .map(|p| {
            let oc = contract::read_mission(p).map_err(|e| e.to_string())?;
            let series = crate::mcapio::synth::read_series(p).map_err(|e| e.to_string())?;
            Ok((oc, series))
        })
        .collect();
    let opts = SimOptions { dt_s: cfg.dt_s, payload_kg: args.payload_kg, profile_step_m: cfg.profile_step_m };
    // Run MCAP names: <vehicle>/<stem>.sim.mcap; a repeated stem (two folders) gets its index.
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let stems: Vec<String> = docs
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let s = stem(p);
            let c = seen.entry(s.clone()).or_insert(0);
            *c += 1;
            if *c > 1 { format!("{s}.{k}") } else { s }
        })
        .collect();
    let jobs: Vec<(usize, usize)> = (0..docs.len()).flat_map(|d| (0..trucks.len()).map(move |v| (d, v))).collect();
    let lines: Vec<RunLine> = jobs
        .par_iter()
        .map(|&(d, v)| {
            let truck = &trucks[v];
            let dest =
                args.out.join(crate::io::paths::component(&truck.spec.name)).join(format!("{}.sim.mcap", crate::io::paths::component(&stems[d])));
            match &read[d] {
                Ok((oc, series)) => run_one(&docs[d], oc, series, truck, &opts, cfg.write_run_mcap.then_some(dest.as_path())),
                Err(e) => RunLine::failed(&docs[d], truck, e.clone()),
            }
        })
        .collect();
    for l in &lines {
        match (&l.error, l.l_per_100km) {
            (None, Some(f)) => println!(
                "ok   {} x {}: {:.2} l/100km, {:.1} kg CO2, {:.2} km in {:.0} s",
                l.vehicle,
                l.doc,
                f,
                l.kg_co2.unwrap_or(f64::NAN),
                l.distance_km.unwrap_or(f64::NAN),
                l.trip_time_s.unwrap_or(f64::NAN)
            ),
            (Some(e), _) => println!("FAIL {} x {}: {e}", l.vehicle, l.doc),
            _ => {}
        }
    }
    names.dedup();
    let (dists, edges) = distributions(&lines, &names, cfg);
    write_tables(&args.out, &dists, &edges, cfg)?;
    let dm = args.out.join("fuel-distribution.mcap");
    // Each run's log time in fuel-distribution.mcap: its dOC's start (a real time, never an index).
    let starts: Vec<u64> = jobs.iter().map(|&(d, _)| read[d].as_ref().map_or(0, |(oc, _)| oc.summary.start_ns)).collect();
    write_distribution_mcap(&dm, &lines, &starts, &dists, &edges).map_err(|e| SimRunError::Write { path: dm.clone(), detail: e.to_string() })?;
    let report = serde_json::json!({
        "co2_kg_per_kg_fuel": super::docsim::CO2_KG_PER_KG_DIESEL,
        "diesel_density_kg_per_l": super::vehicle::DIESEL_DENSITY_KG_PER_L,
        "dt_s": cfg.dt_s,
        "payload_kg": args.payload_kg,
        "histogram_edges_l_per_100km": edges,
        "distributions": dists,
        "runs": lines,
    });
    let rp = args.out.join("sim-report.json");
    crate::io::atomic::write_json(&rp, &report).map_err(|e| SimRunError::Write { path: rp.clone(), detail: e.to_string() })?;
    for d in &dists {
        println!("{}: {} runs, mean {:.2} l/100km, sd {:.2}", d.vehicle, d.n, d.mean_l_per_100km, d.sd_l_per_100km);
    }
    println!("wrote {}", rp.display());
    Ok(Outcome::from_all_ok(lines.iter().all(|l| l.error.is_none())))
}

/// `fuel-distribution.mcap`: per vehicle a topic `/sim/fuel_l_per_100km/<vehicle>` with one message
/// per successful run (log time = the start of the run's dOC, `starts[k]` for `lines[k]`: a real time,
/// not the run's index) and a metadata record `opcycle.sim.distribution.<vehicle>` with the
/// statistics, the shared bin edges and the counts (`opcycle view` draws them as Fig. 3.4).
fn write_distribution_mcap(dest: &Path, lines: &[RunLine], starts: &[u64], dists: &[Distribution], edges: &[f64]) -> Result<(), McapIoError> {
    let mut out = OutMcap::create(dest, OutOptions::default())?;
    let join = |v: &mut dyn Iterator<Item = String>| v.collect::<Vec<_>>().join(",");
    for d in dists {
        let c = out.ros2_channel(&format!("/sim/fuel_l_per_100km/{}", d.vehicle), "std_msgs/msg/Float64MultiArray")?;
        for (k, l) in lines.iter().enumerate().filter(|(_, l)| l.vehicle == d.vehicle) {
            if let Some(f) = l.l_per_100km {
                let t = starts.get(k).copied().unwrap_or(0);
                out.write(c, t, &ros2::encode_f64_array(&[f]))?;
            }
        }
        let mut m = BTreeMap::new();
        m.insert("n".to_string(), d.n.to_string());
        m.insert("mean_l_per_100km".to_string(), format!("{}", d.mean_l_per_100km));
        m.insert("sd_l_per_100km".to_string(), format!("{}", d.sd_l_per_100km));
        m.insert("mean_kg_co2".to_string(), format!("{}", d.mean_kg_co2));
        for (q, v) in &d.quantiles_l_per_100km {
            m.insert(format!("q{:02}_l_per_100km", (q * 100.0).round() as i64), format!("{v}"));
        }
        m.insert("histogram_edges_l_per_100km".to_string(), join(&mut edges.iter().map(|e| format!("{e}"))));
        m.insert("histogram_counts".to_string(), join(&mut d.histogram.iter().map(|c| c.to_string())));
        out.metadata(&format!("opcycle.sim.distribution.{}", d.vehicle), m)?;
    }
    out.finish()?;
    Ok(())
}

/// Writes the fuel distributions of a set of runs into `out`: `fuel-summary.{csv,parquet}`,
/// `fuel-histogram.{csv,parquet}` and `fuel-distribution.mcap` (the fleet run writes one per
/// synthetic set). Returns the files.
/// `starts` are the runs' dOC start times (ns), one per line.
pub fn write_fuel_outputs(
    out: &Path,
    lines: &[RunLine],
    starts: &[u64],
    dists: &[Distribution],
    edges: &[f64],
    cfg: &SimConfig,
) -> Result<Vec<PathBuf>, SimRunError> {
    write_tables(out, dists, edges, cfg)?;
    let dm = out.join("fuel-distribution.mcap");
    write_distribution_mcap(&dm, lines, starts, dists, edges).map_err(|e| SimRunError::Write { path: dm.clone(), detail: e.to_string() })?;
    let mut files: Vec<PathBuf> =
        ["fuel-summary", "fuel-histogram"].iter().flat_map(|b| [out.join(format!("{b}.csv")), out.join(format!("{b}.parquet"))]).collect();
    files.push(dm);
    Ok(files)
}

fn write_tables(out: &Path, dists: &[Distribution], edges: &[f64], cfg: &SimConfig) -> Result<(), SimRunError> {
    let werr = |p: &Path, e: String| SimRunError::Write { path: p.to_path_buf(), detail: e };
    let opt = |x: f64| if x.is_finite() { Some(x) } else { None };
    let mut cols = vec![
        Column::new("vehicle".into(), dists.iter().map(|d| d.vehicle.clone()).collect::<Vec<_>>()),
        Column::new("n".into(), dists.iter().map(|d| d.n as u64).collect::<Vec<_>>()),
        Column::new("mean_l_per_100km".into(), dists.iter().map(|d| opt(d.mean_l_per_100km)).collect::<Vec<_>>()),
        Column::new("sd_l_per_100km".into(), dists.iter().map(|d| opt(d.sd_l_per_100km)).collect::<Vec<_>>()),
        Column::new("mean_kg_co2".into(), dists.iter().map(|d| opt(d.mean_kg_co2)).collect::<Vec<_>>()),
    ];
    for (k, q) in cfg.quantiles.iter().enumerate() {
        cols.push(Column::new(
            format!("q{:02}_l_per_100km", (q * 100.0).round() as i64).into(),
            dists.iter().map(|d| opt(d.quantiles_l_per_100km[k].1)).collect::<Vec<_>>(),
        ));
    }
    let mut hv = Vec::new();
    let (mut lo, mut hi, mut cnt) = (Vec::new(), Vec::new(), Vec::new());
    for d in dists {
        for (b, c) in d.histogram.iter().enumerate() {
            hv.push(d.vehicle.clone());
            lo.push(edges[b]);
            hi.push(edges[b + 1]);
            cnt.push(*c as u64);
        }
    }
    let hcols = vec![
        Column::new("vehicle".into(), hv),
        Column::new("bin_lo_l_per_100km".into(), lo),
        Column::new("bin_hi_l_per_100km".into(), hi),
        Column::new("count".into(), cnt),
    ];
    for (base, cols) in [("fuel-summary", cols), ("fuel-histogram", hcols)] {
        let mut df = DataFrame::new_infer_height(cols).map_err(|e| werr(out, e.to_string()))?;
        let pq = out.join(format!("{base}.parquet"));
        crate::io::atomic::write_atomic(&pq, |f| ParquetWriter::new(f).finish(&mut df).map(|_| ()).map_err(std::io::Error::other))
            .map_err(|e| werr(&pq, e.to_string()))?;
        let csv = out.join(format!("{base}.csv"));
        crate::io::atomic::write_atomic(&csv, |f| {
            let mut w = std::io::BufWriter::new(f);
            CsvWriter::new(&mut w).include_header(true).finish(&mut df).map_err(std::io::Error::other)
        })
        .map_err(|e| werr(&csv, e.to_string()))?;
    }
    Ok(())
}
