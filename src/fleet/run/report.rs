//! The report of a fleet run: per customer `report/<customer>.json`, per synthetic set
//! `report/<set>/fuel-{summary,histogram}.{csv,parquet}` and `fuel-distribution.mcap` (and the same
//! over all the customer's sets in `report/<customer>/all/`), and the run's
//! `run-report.json` (missions, classes, the matrix, the reference missions and where their sOC
//! models came from, each vehicle's fuel distribution per synthetic set and over the customer,
//! the winner and by how much, the failures). Nothing in it depends on timing, thread count or
//! on which run or shard did the work, so a resumed or sharded run writes the same bytes.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use super::units::{CustomerPlan, Environment, IngestDone, SimDone};
use super::{Failure, Setup};
use crate::fleet::{Comparison, ModelSource, compare};
use crate::sim::run::{Distribution, RunLine, distributions};

/// Fuel over one set of dOCs.
#[derive(Clone, Debug, Serialize)]
pub struct FuelSummary {
    /// Runs per vehicle that finished.
    pub runs: usize,
    /// Per vehicle, on shared histogram bins.
    pub distributions: Vec<Distribution>,
    /// The shared bin edges, l/100 km.
    pub bin_edges_l_per_100km: Vec<f64>,
    /// The winner (two or more vehicles).
    pub comparison: Option<Comparison>,
}

/// One reference mission's synthetic set in the report.
#[derive(Clone, Debug, Serialize)]
pub struct SetReport {
    /// Set key.
    pub set: String,
    /// Reference mission file.
    pub reference: String,
    /// Why it is a reference.
    pub role: String,
    /// Topography class.
    pub class: Option<String>,
    /// Reference distance, km.
    pub distance_km: f64,
    /// Completed sOC.
    pub soc: String,
    /// Models from the mission itself, per pool, absent.
    pub model_sources: BTreeMap<String, usize>,
    /// The models taken from pools, and those absent with the reasons.
    pub completed: Vec<ModelSource>,
    /// The pools (name, missions).
    pub pools: Vec<(String, Vec<String>)>,
    /// Fuel.
    pub fuel: FuelSummary,
}

/// One customer.
#[derive(Clone, Debug, Serialize)]
pub struct CustomerReport {
    /// Customer.
    pub customer: String,
    /// Logs ingested.
    pub logs: usize,
    /// Missions.
    pub missions: usize,
    /// Missions with a topography class.
    pub classified: usize,
    /// Missions per class (slug -> count).
    pub classes: BTreeMap<String, usize>,
    /// Non-empty cells of the matrix: (class, distance bin, duration bin, count).
    pub matrix: Vec<(String, String, String, usize)>,
    /// The overall mode cell.
    pub mode_cell: Option<(String, String, String)>,
    /// The synthetic sets.
    pub sets: Vec<SetReport>,
    /// Fuel over all the customer's synthetic dOCs.
    pub fuel: FuelSummary,
}

/// `run-report.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    /// The pipeline.
    pub pipeline: String,
    /// Vehicles compared.
    pub vehicles: Vec<String>,
    /// dOCs per reference mission.
    pub docs_per_reference: usize,
    /// Weather and traffic sOCs.
    pub environment: Environment,
    /// Per customer.
    pub customers: Vec<CustomerReport>,
    /// Failures, by stage and input.
    pub failures: Vec<Failure>,
}

fn fuel(s: &Setup, runs: &[&SimDone], dir: &Path) -> Result<FuelSummary> {
    let names: Vec<String> = s.vehicles.iter().map(|v| v.truck.spec.name.clone()).collect();
    let lines: Vec<RunLine> = runs
        .iter()
        .filter(|r| r.error.is_none())
        .map(|r| RunLine {
            doc: r.doc.clone(),
            vehicle: r.vehicle.clone(),
            mcap: r.mcap.clone(),
            l_per_100km: r.l_per_100km,
            kg_co2: r.kg_co2,
            trip_time_s: r.trip_time_s,
            distance_km: r.distance_km,
            summary: None,
            notes: vec![],
            error: None,
        })
        .collect();
    let (dists, edges) = distributions(&lines, &names, &s.pipeline.sim);
    let per: Vec<Vec<(String, f64)>> =
        names.iter().map(|n| lines.iter().filter(|l| &l.vehicle == n).filter_map(|l| l.l_per_100km.map(|x| (l.doc.clone(), x))).collect()).collect();
    let starts: Vec<u64> = runs.iter().filter(|r| r.error.is_none()).map(|r| r.start_ns).collect();
    crate::sim::run::write_fuel_outputs(dir, &lines, &starts, &dists, &edges, &s.pipeline.sim)?;
    Ok(FuelSummary { runs: lines.len(), distributions: dists, bin_edges_l_per_100km: edges, comparison: compare(&names, &per) })
}

fn cell_name(p: &CustomerPlan, c: &crate::classify::matrix::Cell) -> (String, String, String) {
    (
        crate::classify::run::view::class_slug(c.class),
        p.matrix.distance_labels.get(c.distance_bin).cloned().unwrap_or_default(),
        p.matrix.duration_labels.get(c.duration_bin).cloned().unwrap_or_default(),
    )
}

fn print_fuel(indent: &str, f: &FuelSummary) {
    for d in &f.distributions {
        let q: Vec<String> = d.quantiles_l_per_100km.iter().map(|(q, x)| format!("q{:02.0} {x:.2}", q * 100.0)).collect();
        println!("{indent}{}: {} run(s), mean {:.2} l/100km, sd {:.2}, {}", d.vehicle, d.n, d.mean_l_per_100km, d.sd_l_per_100km, q.join(" "));
    }
    if let Some(c) = &f.comparison {
        println!(
            "{indent}winner: {} by {:.2} l/100km ({:.1} %) over {}; paired difference {:.2} +- {:.2} (1 se) over {} dOC(s), better on {:.0} % of them",
            c.winner,
            c.by_l_per_100km,
            c.by_percent,
            c.runner_up,
            c.paired_mean_l_per_100km,
            c.paired_se_l_per_100km,
            c.pairs,
            100.0 * c.winner_better_share
        );
    }
}

/// Builds, prints and writes the reports.
pub fn write(s: &Setup, ingested: &[IngestDone], plans: &[CustomerPlan], env: &Environment, runs: &[SimDone], failures: &[Failure]) -> Result<()> {
    let mut customers = Vec::new();
    for p in plans {
        let mut classes: BTreeMap<String, usize> = BTreeMap::new();
        for (_, c, _) in &p.classes {
            if let Some(c) = c {
                *classes.entry(c.clone()).or_default() += 1;
            }
        }
        let matrix = p
            .matrix
            .cells
            .iter()
            .filter(|c| c.count > 0)
            .map(|c| {
                let (a, b, d) = cell_name(p, c);
                (a, b, d, c.count)
            })
            .collect();
        let mut sets = Vec::new();
        let mut all_runs = Vec::new();
        for set in &p.sets {
            let mine: Vec<&SimDone> = runs.iter().filter(|r| r.set == set.key).collect();
            all_runs.extend(mine.iter().copied());
            let mut model_sources: BTreeMap<String, usize> = BTreeMap::new();
            for m in &set.sources {
                *model_sources.entry(m.source.clone()).or_default() += 1;
            }
            sets.push(SetReport {
                set: set.key.clone(),
                reference: set.mission.clone(),
                role: set.role.clone(),
                class: set.class.clone(),
                distance_km: set.distance_km,
                soc: set.soc.clone(),
                model_sources,
                completed: set.sources.iter().filter(|m| m.source != "own").cloned().collect(),
                pools: set.pools.iter().map(|x| (x.name.clone(), x.missions.clone())).collect(),
                fuel: fuel(s, &mine, &Path::new("report").join(&set.key))?,
            });
        }
        customers.push(CustomerReport {
            customer: p.customer.clone(),
            logs: ingested.iter().filter(|d| d.customer == p.customer).count(),
            missions: p.missions,
            classified: p.classes.iter().filter(|c| c.1.is_some()).count(),
            classes,
            matrix,
            mode_cell: p.matrix.overall_mode.as_ref().map(|c| cell_name(p, c)),
            sets,
            fuel: fuel(s, &all_runs, &Path::new("report").join(crate::io::paths::component(&p.customer)).join("all"))?,
        });
    }
    let mut failures = failures.to_vec();
    failures.sort();
    let rep = RunReport {
        pipeline: s.pipeline_key.clone(),
        vehicles: s.vehicles.iter().map(|v| v.truck.spec.name.clone()).collect(),
        docs_per_reference: s.pipeline.synth.n,
        environment: env.clone(),
        customers,
        failures,
    };
    for c in &rep.customers {
        let path = Path::new("report").join(format!("{}.json", crate::io::paths::component(&c.customer)));
        crate::io::atomic::write_json(&path, c).with_context(|| format!("{}: cannot write the report", path.display()))?;
        let classes: Vec<String> = c.classes.iter().map(|(k, n)| format!("{n} {k}")).collect();
        println!(
            "customer {}: {} log(s), {} mission(s), {} with a class ({}); mode cell {}",
            c.customer,
            c.logs,
            c.missions,
            c.classified,
            classes.join(", "),
            c.mode_cell.as_ref().map_or("none".to_string(), |(a, b, d)| format!("{a} / {b} / {d}"))
        );
        for set in &c.sets {
            let src: Vec<String> = set.model_sources.iter().map(|(k, n)| format!("{n} {k}")).collect();
            println!("  set {} ({}, {:.1} km): sOC models {}", set.set, set.role, set.distance_km, src.join(", "));
            print_fuel("    ", &set.fuel);
        }
        println!("  all the customer's synthetic dOCs:");
        print_fuel("    ", &c.fuel);
    }
    crate::io::atomic::write_json(Path::new("run-report.json"), &rep).context("run-report.json: cannot write")?;
    println!("wrote run-report.json and report/<customer>.json under {}", s.out.display());
    Ok(())
}
