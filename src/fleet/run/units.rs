//! The units of work of a fleet run, stage by stage (see the module documentation of `run.rs`).
//! Every unit: key, hash of inputs and configuration, skip when the manifest holds it, else clear
//! its old outputs, do it through the stage's own runner functions, record it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::manifest::{Entry, Manifest};
use super::{Failure, Progress, Setup, Source, StageCount};
use crate::fleet::{ModelSource, complete_from_pools, set_seed};
use crate::io::hash::{file_hash, json_hash};
use crate::io::paths::component;

/// One mission an ingest unit wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionDone {
    /// The mission OC file (relative to the output folder).
    pub path: String,
    /// Content hash (hex).
    pub hash: String,
    /// Distance, m.
    pub distance_m: f64,
    /// Duration, s.
    pub duration_s: f64,
}

/// What an ingest unit did (its manifest result).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IngestDone {
    /// The log's key.
    pub log: String,
    /// Customer.
    pub customer: String,
    /// Vehicle.
    pub vehicle: String,
    /// Where the identity came from.
    pub identity_source: String,
    /// Missions written.
    pub missions: Vec<MissionDone>,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// A unit's outcome: its result and whether it was reused from the manifest, or why it failed.
type Unit<T> = Result<(T, bool), String>;

fn result_of<T: serde::de::DeserializeOwned>(e: &Entry) -> Option<T> {
    serde_json::from_value(e.result.clone()).ok()
}

fn to_value<T: Serialize>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

/// Prints what a run would do.
pub fn print_plan(s: &Setup) {
    println!("pipeline {} (folder {})", s.pipeline_key, s.base.display());
    println!("output   {}", s.out.display());
    if let Some(sh) = s.shard {
        let mine = s.logs.iter().filter(|l| sh.owns(&format!("ingest:{}", l.key))).count();
        println!("shard    {}/{}: {mine} of {} log(s) in the ingest step", sh.k, sh.n, s.logs.len());
    }
    println!("steps    ingest -> plan (classify, estimate) -> simulate (synth, sim) -> report; last: {:?}", s.step);
    // The manifest's paths are relative to the output folder: look there once (nothing is written).
    let m = Manifest::new(String::new());
    let have_out = s.out.is_dir() && std::env::set_current_dir(&s.out).is_ok();
    for l in &s.logs {
        let done = if have_out && m.get(&format!("ingest:{}", l.key)).is_some() { " (recorded)" } else { "" };
        println!("log      {}{done}", l.key);
    }
    for v in &s.vehicles {
        println!("vehicle  {} ({})", v.truck.spec.name, v.path.display());
    }
    let src = |x: &Source| match x {
        Source::None => "none: the models stay absent in every dOC".to_string(),
        Source::Records(r) => format!("fitted from {}", r.iter().map(|(n, p)| format!("{n}={}", p.display())).collect::<Vec<_>>().join(", ")),
        Source::Soc(p) => format!("sOC {}", p.display()),
    };
    println!("weather  {}", src(&s.weather));
    println!("traffic  {}", src(&s.traffic));
    let sy = &s.pipeline.synth;
    println!(
        "synth    {} dOC(s) per reference mission ({:?} references), seed {}{}; pooling of missing models: {}",
        sy.n,
        s.run().references,
        sy.seed,
        if sy.mirror { ", mirrored" } else { "" },
        if s.run().pool_missing_models { "class pool, then customer pool" } else { "off" }
    );
}

/// Runs (or reuses) every ingest unit; returns the ingested logs (sorted by key).
pub fn ingest(s: &Setup, m: &Manifest, failures: &mut Vec<Failure>) -> Vec<IngestDone> {
    let t0 = std::time::Instant::now();
    let files: Vec<(PathBuf, Option<PathBuf>)> = s.logs.iter().map(|l| (l.path.clone(), l.root.clone())).collect();
    let idents = crate::ingest::run::plan_identities(&files);
    let cfg_hash = json_hash(&(&s.pipeline.ingest, s.dbc_hash));
    let owned: Vec<usize> = (0..s.logs.len()).filter(|&i| s.owns(&format!("ingest:{}", s.logs[i].key))).collect();
    let progress = Progress::new("ingest", owned.len());
    let results: Vec<(usize, Unit<IngestDone>)> = owned
        .par_iter()
        .map(|&i| {
            let l = &s.logs[i];
            let r = ingest_one(s, m, l, &idents[i], cfg_hash);
            progress.tick();
            (i, r)
        })
        .collect();
    let mut count = StageCount::default();
    let mut out = Vec::new();
    for (i, r) in results {
        let l = &s.logs[i];
        match r {
            Ok((d, reused)) => {
                if reused {
                    count.reused += 1;
                } else {
                    count.ran += 1;
                }
                let km: f64 = d.missions.iter().map(|m| m.distance_m).sum::<f64>() / 1000.0;
                crate::io::report::ok_line(format_args!(
                    "ingest {}: {}/{}: {} mission(s), {km:.1} km{}",
                    l.key,
                    d.customer,
                    d.vehicle,
                    d.missions.len(),
                    if reused { " (reused)" } else { "" }
                ));
                out.push(d);
            }
            Err(e) => {
                count.failed += 1;
                failures.push(Failure { stage: "ingest".into(), input: l.key.clone(), reason: e });
            }
        }
    }
    // A sharded ingest step also hands on the other shards' finished logs (for --step plan).
    if s.shard.is_some() {
        for (i, l) in s.logs.iter().enumerate() {
            if !owned.contains(&i)
                && let Some(d) = m.get(&format!("ingest:{}", l.key)).as_ref().and_then(result_of::<IngestDone>)
            {
                out.push(d);
            }
        }
    }
    // Mission OC files used in place: identity from each file's summary (no manifest record:
    // reading them is all there is to do).
    let read: Vec<Result<IngestDone, String>> = s
        .missions
        .par_iter()
        .map(|(p, key)| {
            let summary = crate::mcapio::contract::read_summary(p).map_err(|e| e.to_string())?;
            let h = file_hash(p).map_err(|e| e.to_string())?;
            Ok(IngestDone {
                log: format!("mission:{key}"),
                customer: summary.id.customer.clone(),
                vehicle: summary.id.vehicle.clone(),
                identity_source: "mission file".into(),
                missions: vec![MissionDone {
                    path: p.display().to_string(),
                    hash: super::manifest::hex(h),
                    distance_m: summary.distance_m,
                    duration_s: summary.duration_s(),
                }],
                warnings: vec![],
            })
        })
        .collect();
    for (r, (_, key)) in read.into_iter().zip(&s.missions) {
        match r {
            Ok(d) => out.push(d),
            Err(e) => failures.push(Failure { stage: "missions".into(), input: key.clone(), reason: e }),
        }
    }
    out.sort_by(|a, b| a.log.cmp(&b.log));
    count.line("ingest", t0);
    out
}

fn ingest_one(
    s: &Setup,
    m: &Manifest,
    l: &super::LogInput,
    ident: &Result<crate::ingest::run::InputIdentity, crate::ingest::run::IngestError>,
    cfg_hash: u64,
) -> Result<(IngestDone, bool), String> {
    let ident = ident.as_ref().map_err(|e| e.to_string())?;
    let key = format!("ingest:{}", l.key);
    let content = file_hash(&l.path).map_err(|e| e.to_string())?;
    let inputs = json_hash(&(content, &ident.customer, &ident.vehicle, &ident.log, ident.source));
    if let Some(e) = m.done(&key, inputs, cfg_hash)
        && let Some(d) = result_of::<IngestDone>(&e)
    {
        return Ok((d, true));
    }
    m.clear(&key);
    let rep = crate::ingest::run::ingest_with_identity(&l.path, ident, &s.pipeline.ingest, &s.dbc, Path::new("ingest")).map_err(|e| e.to_string())?;
    let outputs: Vec<PathBuf> = rep.missions.iter().map(|mi| mi.output.clone()).collect();
    let mut d = IngestDone {
        log: l.key.clone(),
        customer: rep.customer.clone(),
        vehicle: rep.vehicle.clone(),
        identity_source: rep.identity_source.clone(),
        missions: Vec::new(),
        warnings: rep.warnings.clone(),
    };
    for mi in &rep.missions {
        let h = file_hash(&mi.output).map_err(|e| e.to_string())?;
        d.missions.push(MissionDone {
            path: mi.output.display().to_string(),
            hash: super::manifest::hex(h),
            distance_m: mi.distance_m,
            duration_s: mi.duration_s,
        });
    }
    m.record(&key, inputs, cfg_hash, &outputs, to_value(&d)).map_err(|e| format!("cannot record the finished log: {e}"))?;
    Ok((d, false))
}

/// A pool of missions fitted for the completion rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoolDone {
    /// Pool name (`class pool (hilly)`, `customer pool`).
    pub name: String,
    /// Its road sOC JSON.
    pub soc: String,
    /// The missions in it.
    pub missions: Vec<String>,
    /// Why missions were left out.
    pub notes: Vec<String>,
}

/// One reference mission's synthetic set, as planned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetPlan {
    /// The set's key (`<customer>/<vehicle>/<mission stem>`).
    pub key: String,
    /// The reference mission file.
    pub mission: String,
    /// Its hash (hex).
    pub mission_hash: String,
    /// Why it is a reference (`class`, `mode_cell`).
    pub role: String,
    /// Its topography class (slug), if any.
    pub class: Option<String>,
    /// Its distance, km.
    pub distance_km: f64,
    /// The road sOC of the mission alone.
    pub own_soc: String,
    /// The completed road sOC the set is sampled from.
    pub soc: String,
    /// Its hash (hex).
    pub soc_hash: String,
    /// Where each sub-model of the completed sOC came from.
    pub sources: Vec<ModelSource>,
    /// The pools used (with their missions).
    pub pools: Vec<PoolDone>,
    /// The set's seed (from the run seed and the key).
    pub seed: u64,
    /// Folder of the set's dOCs.
    pub synth_dir: String,
}

/// One customer's plan (`plan/<customer>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CustomerPlan {
    /// Customer.
    pub customer: String,
    /// Mission files classified.
    pub missions: usize,
    /// The mission matrix (classes x distance x duration bins) with modes and references.
    pub matrix: crate::classify::matrix::MissionMatrix,
    /// Per mission: file, class slug (None: unclassified) and why.
    pub classes: Vec<(String, Option<String>, String)>,
    /// Files classify skipped, with reasons.
    pub skipped: Vec<(String, String)>,
    /// The synthetic sets.
    pub sets: Vec<SetPlan>,
}

/// Runs (or reuses) the plan unit of every customer.
pub fn plan(s: &Setup, m: &Manifest, ingested: &[IngestDone], failures: &mut Vec<Failure>) -> Vec<CustomerPlan> {
    let t0 = std::time::Instant::now();
    let mut by_customer: BTreeMap<String, Vec<&MissionDone>> = BTreeMap::new();
    for d in ingested {
        for mi in &d.missions {
            by_customer.entry(d.customer.clone()).or_default().push(mi);
        }
    }
    let cfg_hash =
        json_hash(&(&s.pipeline.classify, &s.pipeline.estimate.road, s.run().references, s.run().pool_missing_models, s.pipeline.synth.seed));
    let progress = Progress::new("plan", by_customer.len());
    let results: Vec<(String, Unit<CustomerPlan>)> = by_customer
        .par_iter()
        .map(|(c, ms)| {
            let mut ms: Vec<&MissionDone> = ms.clone();
            ms.sort_by(|a, b| a.path.cmp(&b.path));
            let r = plan_one(s, m, c, &ms, cfg_hash);
            progress.tick();
            (c.clone(), r)
        })
        .collect();
    let mut count = StageCount::default();
    let mut out = Vec::new();
    for (c, r) in results {
        match r {
            Ok((p, reused)) => {
                if reused {
                    count.reused += 1;
                } else {
                    count.ran += 1;
                }
                let classified = p.classes.iter().filter(|x| x.1.is_some()).count();
                crate::io::report::ok_line(format_args!(
                    "plan {c}: {} mission(s), {classified} with a topography class, {} reference mission(s){}",
                    p.missions,
                    p.sets.len(),
                    if reused { " (reused)" } else { "" }
                ));
                for set in &p.sets {
                    let n = |src: &str| set.sources.iter().filter(|x| x.source == src).count();
                    let pooled = set.sources.iter().filter(|x| x.source != "own" && x.source != "absent").count();
                    println!(
                        "     {}: {} ({:.1} km): sOC models own {}, from pools {pooled}, absent {}",
                        set.key,
                        set.role,
                        set.distance_km,
                        n("own"),
                        n("absent")
                    );
                }
                out.push(p);
            }
            Err(e) => {
                count.failed += 1;
                failures.push(Failure { stage: "plan".into(), input: c, reason: e });
            }
        }
    }
    count.line("plan", t0);
    out
}

fn read_doc(path: &Path) -> Result<crate::estimate::road::doc::RoadSocDocument, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn plan_one(s: &Setup, m: &Manifest, customer: &str, missions: &[&MissionDone], cfg_hash: u64) -> Result<(CustomerPlan, bool), String> {
    use crate::estimate::road::inputs::{from_mission, pool};
    use crate::estimate::road::run::fit_and_write;
    let key = format!("plan:{customer}");
    let inputs = json_hash(&missions.iter().map(|x| (&x.path, &x.hash)).collect::<Vec<_>>());
    if let Some(e) = m.done(&key, inputs, cfg_hash)
        && let Some(p) = result_of::<CustomerPlan>(&e)
    {
        return Ok((p, true));
    }
    m.clear(&key);
    let files: Vec<PathBuf> = missions.iter().map(|x| PathBuf::from(&x.path)).collect();
    let classify_out = Path::new("classify");
    let rep = crate::classify::run::classify_files(&files, &s.pipeline.classify, classify_out).map_err(|e| e.to_string())?;
    let mut outputs: Vec<PathBuf> = rep.classified.iter().map(|c| c.output.clone()).collect();
    let Some(cust) = rep.customers.get(customer) else {
        return Err(format!("no mission of {customer} could be classified: {:?}", rep.skipped));
    };
    outputs.extend(cust.files.iter().cloned());
    let class_of = |p: &Path| rep.classified.iter().find(|c| c.input == p).and_then(|c| c.mission.class());
    let classes: Vec<(String, Option<String>, String)> = rep
        .classified
        .iter()
        .map(|c| (c.input.display().to_string(), c.mission.class().map(crate::classify::run::view::class_slug), c.mission.topography_note.clone()))
        .collect();
    let road_cfg = &s.pipeline.estimate.road;
    let mut sets = Vec::new();
    let refs: Vec<&crate::classify::matrix::Reference> = cust
        .matrix
        .references
        .iter()
        .filter(|r| match s.run().references {
            crate::fleet::config::ReferenceRule::All => true,
            crate::fleet::config::ReferenceRule::Class => r.role == crate::classify::matrix::ReferenceRole::Class,
            crate::fleet::config::ReferenceRule::ModeCell => r.role == crate::classify::matrix::ReferenceRole::ModeCell,
        })
        .collect();
    // Road inputs of every mission (the pools need them); read once.
    let mut inputs_by_path = BTreeMap::new();
    for f in &files {
        if rep.classified.iter().any(|c| &c.input == f) {
            let oc = crate::mcapio::contract::read_mission(f).map_err(|e| e.to_string())?;
            inputs_by_path.insert(f.clone(), from_mission(&oc, &f.display().to_string(), road_cfg));
        }
    }
    let est_dir = crate::io::paths::customer_dir(Path::new("estimate"), customer);
    let mut pools_done = BTreeMap::new();
    type Pools = BTreeMap<String, (PoolDone, crate::estimate::road::doc::RoadSocDocument)>;
    let fit_pool =
        |pools_done: &mut Pools, name: &str, file: &str, members: Vec<&PathBuf>, spacing: f64, outputs: &mut Vec<PathBuf>| -> Result<(), String> {
            if pools_done.contains_key(name) {
                return Ok(());
            }
            let mut notes = Vec::new();
            let mut parts = Vec::new();
            let mut names = Vec::new();
            for p in members {
                let inp = &inputs_by_path[p];
                if (inp.spacing_m - spacing).abs() > 1e-9 * spacing {
                    notes.push(format!("{}: grid spacing {} m differs from the reference's {spacing} m: left out", p.display(), inp.spacing_m));
                } else {
                    parts.push(inp.clone());
                    names.push(p.display().to_string());
                }
            }
            let inp = pool(name, parts);
            let base = est_dir.join(file);
            let fo = fit_and_write(&inp, true, &base, name, road_cfg).map_err(|e| e.to_string())?;
            outputs.extend(fo.outputs.iter().cloned());
            let json = fo.outputs[0].clone();
            let doc = read_doc(&json)?;
            pools_done.insert(name.to_string(), (PoolDone { name: name.to_string(), soc: json.display().to_string(), missions: names, notes }, doc));
            Ok(())
        };
    // A mission that is the reference of its class and of the mode cell gets one set.
    let mut roles: BTreeMap<&crate::oc::MissionId, Vec<&str>> = BTreeMap::new();
    for r in &refs {
        roles.entry(&r.id).or_default().push(match r.role {
            crate::classify::matrix::ReferenceRole::Class => "class",
            crate::classify::matrix::ReferenceRole::ModeCell => "mode_cell",
        });
    }
    let mut seen = std::collections::BTreeSet::new();
    for r in refs {
        if !seen.insert(&r.id) {
            continue;
        }
        let Some(path) = rep.classified.iter().find(|c| c.mission.id == r.id).map(|c| c.input.clone()) else { continue };
        let own_inp = &inputs_by_path[&path];
        let spacing = own_inp.spacing_m;
        let set_key = format!("{}/{}/{}", component(customer), component(&r.id.vehicle), component(&r.id.stem()));
        let own_base =
            crate::io::paths::vehicle_dir(Path::new("estimate"), customer, &r.id.vehicle).join(format!("{}.road.soc", component(&r.id.stem())));
        let fo = fit_and_write(own_inp, false, &own_base, &path.display().to_string(), road_cfg).map_err(|e| e.to_string())?;
        outputs.extend(fo.outputs.iter().cloned());
        let own_json = fo.outputs[0].clone();
        let mut doc = read_doc(&own_json)?;
        let class = class_of(&path);
        let mut pool_names = Vec::new();
        if s.run().pool_missing_models {
            if let Some(k) = class {
                let slug = crate::classify::run::view::class_slug(k);
                let members: Vec<&PathBuf> = inputs_by_path.keys().filter(|p| class_of(p) == Some(k)).collect();
                let name = format!("class pool ({slug})");
                fit_pool(&mut pools_done, &name, &format!("pool-class-{slug}.road.soc"), members, spacing, &mut outputs)?;
                pool_names.push(name);
            }
            let members: Vec<&PathBuf> = inputs_by_path.keys().collect();
            fit_pool(&mut pools_done, "customer pool", "pool-customer.road.soc", members, spacing, &mut outputs)?;
            pool_names.push("customer pool".to_string());
        }
        let road_pools: Vec<(&str, serde_json::Value)> = pool_names.iter().map(|n| (n.as_str(), to_value(&pools_done[n].1.road))).collect();
        let mission_pools: Vec<(&str, serde_json::Value)> = pool_names.iter().map(|n| (n.as_str(), to_value(&pools_done[n].1.mission))).collect();
        let rp: Vec<(&str, &serde_json::Value)> = road_pools.iter().map(|(n, v)| (*n, v)).collect();
        let mp: Vec<(&str, &serde_json::Value)> = mission_pools.iter().map(|(n, v)| (*n, v)).collect();
        let (road, mut sources) = complete_from_pools("road", &to_value(&doc.road), &rp, crate::fleet::ROAD_GROUPS);
        let (mission, msources) = complete_from_pools("mission", &to_value(&doc.mission), &mp, &[]);
        sources.extend(msources);
        doc.road = serde_json::from_value(road).map_err(|e| format!("completing the road sOC of {}: {e}", path.display()))?;
        doc.mission = serde_json::from_value(mission).map_err(|e| format!("completing the mission sOC of {}: {e}", path.display()))?;
        doc.models = crate::estimate::road::doc::model_statuses(&doc);
        let from_pools: Vec<String> =
            sources.iter().filter(|x| x.source != "own" && x.source != "absent").map(|x| format!("{} <- {}", x.model, x.source)).collect();
        if !from_pools.is_empty() {
            doc.notes.push(format!("completed by opcycle run from pools of the customer's missions: {}", from_pools.join("; ")));
        }
        let soc = own_base.with_file_name(format!("{}.synth.soc.json", component(&r.id.stem())));
        crate::io::atomic::write_json(&soc, &doc).map_err(|e| format!("{}: {e}", soc.display()))?;
        outputs.push(soc.clone());
        let mission_hash = missions.iter().find(|x| Path::new(&x.path) == path).map(|x| x.hash.clone()).unwrap_or_default();
        sets.push(SetPlan {
            key: set_key.clone(),
            mission: path.display().to_string(),
            mission_hash,
            role: roles[&r.id].join("+"),
            class: class.map(crate::classify::run::view::class_slug),
            distance_km: r.distance_km,
            own_soc: own_json.display().to_string(),
            soc_hash: super::manifest::hex(file_hash(&soc).map_err(|e| e.to_string())?),
            soc: soc.display().to_string(),
            sources,
            pools: pool_names.iter().map(|n| pools_done[n].0.clone()).collect(),
            seed: set_seed(s.pipeline.synth.seed, &set_key),
            synth_dir: Path::new("synth").join(&set_key).display().to_string(),
        });
    }
    let plan = CustomerPlan {
        customer: customer.to_string(),
        missions: files.len(),
        matrix: cust.matrix.clone(),
        classes,
        skipped: rep.skipped.iter().map(|(p, w)| (p.display().to_string(), w.clone())).collect(),
        sets,
    };
    let plan_file = Path::new("plan").join(format!("{}.json", component(customer)));
    crate::io::atomic::write_json(&plan_file, &plan).map_err(|e| format!("{}: {e}", plan_file.display()))?;
    outputs.push(plan_file);
    outputs.sort();
    outputs.dedup();
    m.record(&key, inputs, cfg_hash, &outputs, to_value(&plan)).map_err(|e| format!("cannot record the plan: {e}"))?;
    Ok((plan, false))
}

/// The weather and traffic sOCs of the run (paths relative to the output folder, with hashes).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Environment {
    /// Weather sOC JSON and its hash.
    pub weather: Option<(String, String)>,
    /// Traffic sOC JSON and its hash.
    pub traffic: Option<(String, String)>,
}

/// Fits (or reuses) the weather and traffic sOCs.
pub fn environment(s: &Setup, m: &Manifest, failures: &mut Vec<Failure>) -> Environment {
    let mut env = Environment::default();
    for what in ["weather", "traffic"] {
        let src = if what == "weather" { &s.weather } else { &s.traffic };
        if matches!(src, Source::None) {
            println!("{what}: no source in [run.{what}]: the {what} models are absent in every dOC");
            continue;
        }
        let t0 = std::time::Instant::now();
        match env_one(s, m, what, src) {
            Ok((file, reused)) => {
                crate::io::report::ok_line(format_args!(
                    "{what}: {}{} ({:.2} s)",
                    file.0,
                    if reused { " (reused)" } else { "" },
                    t0.elapsed().as_secs_f64()
                ));
                if what == "weather" {
                    env.weather = Some(file);
                } else {
                    env.traffic = Some(file);
                }
            }
            Err(e) => failures.push(Failure { stage: "estimate".into(), input: what.into(), reason: e }),
        }
    }
    env
}

fn env_one(s: &Setup, m: &Manifest, what: &str, src: &Source) -> Result<((String, String), bool), String> {
    let key = format!("{what}:");
    let (inputs, cfg_hash) = match src {
        Source::None => unreachable!("checked by the caller"),
        Source::Soc(p) => (file_hash(p).map_err(|e| e.to_string())?, 0),
        Source::Records(r) => {
            let mut h = Vec::new();
            for (n, p) in r {
                h.push((n.clone(), file_hash(p).map_err(|e| e.to_string())?));
            }
            let c = if what == "weather" { json_hash(&s.pipeline.estimate.weather) } else { json_hash(&s.pipeline.estimate.traffic) };
            (json_hash(&h), c)
        }
    };
    if let Some(e) = m.done(&key, inputs, cfg_hash)
        && let Some(f) = result_of::<(String, String)>(&e)
    {
        return Ok((f, true));
    }
    m.clear(&key);
    let dir = Path::new("estimate");
    let json = dir.join(format!("{what}.soc.json"));
    let mut outputs = vec![json.clone()];
    match (what, src) {
        ("weather", Source::Soc(p)) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            let w: crate::estimate::weather::run::WeatherSocFile =
                serde_json::from_str(&text).map_err(|e| format!("{}: not a weather sOC: {e}", p.display()))?;
            crate::synth::validate::validate_weather(&w.soc).map_err(|e| format!("{}: {e}", p.display()))?;
            crate::io::atomic::write_json(&json, &w).map_err(|e| e.to_string())?;
        }
        ("traffic", Source::Soc(p)) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            let t: crate::estimate::traffic::run::TrafficSocFile =
                serde_json::from_str(&text).map_err(|e| format!("{}: not a traffic sOC: {e}", p.display()))?;
            crate::estimate::traffic::doc::check_format(&t.format).map_err(|e| format!("{}: {e}", p.display()))?;
            crate::synth::validate::validate_traffic(&t.soc).map_err(|e| format!("{}: {e}", p.display()))?;
            crate::io::atomic::write_json(&json, &t).map_err(|e| e.to_string())?;
        }
        ("weather", Source::Records(r)) => {
            let cfg = s.pipeline.estimate.weather.as_ref().ok_or("no [estimate.weather] table")?;
            let done = crate::estimate::weather::run::run_one(&r[0].1, cfg, dir, "weather.soc").map_err(|e| e.to_string())?;
            outputs = vec![done.json, done.mcap];
        }
        (_, Source::Records(r)) => {
            let cfg = s.pipeline.estimate.traffic.as_ref().ok_or("no [estimate.traffic] table")?;
            let tr = crate::estimate::traffic::run::run(r, cfg, dir, "traffic.soc").map_err(|e| e.to_string())?;
            if let Some((p, e)) = tr.failed.first() {
                return Err(format!("{}: {e}", p.display()));
            }
            let (j, mc) = tr.written.ok_or("no road type could be fitted")?;
            outputs = vec![j, mc];
        }
        _ => unreachable!("weather or traffic"),
    }
    let h = super::manifest::hex(file_hash(&json).map_err(|e| e.to_string())?);
    let f = (json.display().to_string(), h);
    m.record(&key, inputs, cfg_hash, &outputs, to_value(&f)).map_err(|e| format!("cannot record {what}: {e}"))?;
    Ok((f, false))
}

/// One dOC a synth unit wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DocDone {
    /// The dOC file.
    pub path: String,
    /// Its hash (hex).
    pub hash: String,
    /// True for a mirrored twin.
    pub mirror: bool,
    /// Absent models.
    pub absent: Vec<String>,
}

/// One simulation (its manifest result and report line).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimDone {
    /// The set's key.
    pub set: String,
    /// The dOC file.
    pub doc: String,
    /// Vehicle name.
    pub vehicle: String,
    /// Run MCAP.
    pub mcap: Option<String>,
    /// The dOC's start, ns since the Unix epoch.
    #[serde(default)]
    pub start_ns: u64,
    /// Fuel, l/100 km.
    pub l_per_100km: Option<f64>,
    /// CO2, kg.
    pub kg_co2: Option<f64>,
    /// Trip time, s.
    pub trip_time_s: Option<f64>,
    /// Distance, km.
    pub distance_km: Option<f64>,
    /// Why it failed.
    pub error: Option<String>,
}

/// A dOC unit's simulations and counts (synth ran, synth reused, sim ran, sim reused), or why it failed.
type SetUnit = Result<(Vec<SimDone>, [usize; 4]), String>;

struct SetInputs {
    doc: crate::estimate::road::doc::RoadSocDocument,
    reference: crate::oc::MissionOc,
}

/// Synthesises and simulates every owned dOC unit; returns every finished simulation (sorted).
pub fn simulate(s: &Setup, m: &Manifest, plans: &[CustomerPlan], env: &Environment, failures: &mut Vec<Failure>) -> Vec<SimDone> {
    let t0 = std::time::Instant::now();
    let read_json = |p: &str| -> Result<String, String> { std::fs::read_to_string(p).map_err(|e| format!("{p}: {e}")) };
    let weather: Option<crate::estimate::weather::run::WeatherSocFile> =
        env.weather.as_ref().and_then(|(p, _)| read_json(p).ok().and_then(|t| serde_json::from_str(&t).ok()));
    let traffic: Option<crate::estimate::traffic::run::TrafficSocFile> =
        env.traffic.as_ref().and_then(|(p, _)| read_json(p).ok().and_then(|t| serde_json::from_str(&t).ok()));
    let sets: Vec<(&CustomerPlan, &SetPlan)> = plans.iter().flat_map(|p| p.sets.iter().map(move |x| (p, x))).collect();
    let n = s.pipeline.synth.n as u64;
    let units: Vec<(usize, u64)> =
        (0..sets.len()).flat_map(|k| (0..n).map(move |i| (k, i))).filter(|&(k, i)| s.owns(&format!("synth:{}/{i}", sets[k].1.key))).collect();
    // Each set's inputs, read once (only for sets with owned units).
    let loaded: Vec<Option<Result<SetInputs, String>>> = sets
        .par_iter()
        .enumerate()
        .map(|(k, (_, set))| {
            if !units.iter().any(|u| u.0 == k) {
                return None;
            }
            Some((|| {
                let doc = read_doc(Path::new(&set.soc))?;
                crate::synth::validate::validate_road(&doc.road).map_err(|e| format!("{}: {e}", set.soc))?;
                crate::synth::validate::validate_mission(&doc.mission).map_err(|e| format!("{}: {e}", set.soc))?;
                if let Some(t) = &traffic {
                    // [synth] traffic_road_types against this set's road classes, once per set.
                    crate::synth::traffic::resolve_traffic_map(&doc.road, &t.soc, &s.pipeline.synth.traffic_road_types)
                        .map_err(|e| format!("{}: {e}", set.soc))?;
                }
                let reference = crate::mcapio::contract::read_mission(Path::new(&set.mission)).map_err(|e| e.to_string())?;
                Ok(SetInputs { doc, reference })
            })())
        })
        .collect();
    let synth_cfg_hash = json_hash(&s.pipeline.synth);
    let sim_cfg_hash = json_hash(&s.pipeline.sim);
    let env_hash = json_hash(env);
    let opts = crate::sim::docsim::SimOptions { dt_s: s.pipeline.sim.dt_s, payload_kg: None, profile_step_m: s.pipeline.sim.profile_step_m };
    let progress = Progress::new("simulate", units.len());
    let busy = [std::sync::atomic::AtomicU64::new(0), std::sync::atomic::AtomicU64::new(0)];
    let results: Vec<(String, SetUnit)> = units
        .par_iter()
        .map(|&(k, i)| {
            let (plan, set) = sets[k];
            let key = format!("synth:{}/{i}", set.key);
            let r = match &loaded[k] {
                Some(Ok(inp)) => {
                    simulate_one(s, m, plan, set, inp, i, env, (&weather, &traffic), (synth_cfg_hash, sim_cfg_hash, env_hash), &opts, &busy)
                }
                Some(Err(e)) => Err(e.clone()),
                None => Err("set not loaded".into()),
            };
            progress.tick();
            (key, r)
        })
        .collect();
    let mut synth_count = StageCount::default();
    let mut sim_count = StageCount::default();
    let mut runs = Vec::new();
    for (key, r) in results {
        match r {
            Ok((lines, [sr, su, mr, mu])) => {
                synth_count.ran += sr;
                synth_count.reused += su;
                sim_count.ran += mr;
                sim_count.reused += mu;
                for l in lines {
                    if let Some(e) = &l.error {
                        sim_count.failed += 1;
                        failures.push(Failure { stage: "sim".into(), input: format!("{} @ {}", l.doc, l.vehicle), reason: e.clone() });
                    }
                    runs.push(l);
                }
            }
            Err(e) => {
                synth_count.failed += 1;
                failures.push(Failure { stage: "synth".into(), input: key, reason: e });
            }
        }
    }
    // A sharded step leaves the other shards' runs to the aggregate; the report reads them all.
    runs.sort_by(|a, b| (&a.set, &a.doc, &a.vehicle).cmp(&(&b.set, &b.doc, &b.vehicle)));
    let thread_s = |k: usize| busy[k].load(std::sync::atomic::Ordering::Relaxed) as f64 * 1e-9;
    println!("simulate: {:.2} s wall; {:.2} thread-s in synth, {:.2} thread-s in sim", t0.elapsed().as_secs_f64(), thread_s(0), thread_s(1));
    synth_count.line("synth", t0);
    sim_count.line("sim", t0);
    runs
}

#[allow(clippy::too_many_arguments)]
fn simulate_one(
    s: &Setup,
    m: &Manifest,
    plan: &CustomerPlan,
    set: &SetPlan,
    inp: &SetInputs,
    i: u64,
    files: &Environment,
    env: (&Option<crate::estimate::weather::run::WeatherSocFile>, &Option<crate::estimate::traffic::run::TrafficSocFile>),
    hashes: (u64, u64, u64),
    opts: &crate::sim::docsim::SimOptions,
    busy: &[std::sync::atomic::AtomicU64; 2],
) -> SetUnit {
    let add = |k: usize, t: std::time::Instant| busy[k].fetch_add(t.elapsed().as_nanos() as u64, std::sync::atomic::Ordering::Relaxed);
    let t_synth = std::time::Instant::now();
    let (synth_cfg_hash, sim_cfg_hash, env_hash) = hashes;
    let mut counts = [0usize; 4];
    let key = format!("synth:{}/{i}", set.key);
    let inputs = json_hash(&(&set.soc_hash, &set.mission_hash, env_hash, set.seed));
    let docs: Vec<DocDone> = match m.done(&key, inputs, synth_cfg_hash).as_ref().and_then(result_of::<Vec<DocDone>>) {
        Some(d) => {
            counts[1] += 1;
            d
        }
        None => {
            m.clear(&key);
            let mut cfg = s.pipeline.synth.clone();
            cfg.seed = set.seed;
            let log = format!("{}-synth", component(&inp.doc.name));
            let settings = cfg.settings(&plan.customer, "synth", &log);
            let sinp = crate::synth::core::SynthInputs {
                road: &inp.doc.road,
                mission: &inp.doc.mission,
                weather: env.0.as_ref().map(|w| (&w.soc, (w.local_utc_offset_h * 3600.0).round() as i64)),
                traffic: env.1.as_ref().map(|t| (&t.soc, (t.local_utc_offset_h * 3600.0).round() as i64)),
                reference: Some(&inp.reference),
            };
            let made = crate::synth::core::synthesize(&sinp, &settings, i, cfg.mirror).map_err(|e| e.to_string())?;
            let mut prov = BTreeMap::new();
            prov.insert("road_soc".to_string(), set.soc.clone());
            prov.insert("weather_soc".to_string(), files.weather.as_ref().map(|w| w.0.clone()).unwrap_or_default());
            prov.insert("traffic_soc".to_string(), files.traffic.as_ref().map(|w| w.0.clone()).unwrap_or_default());
            prov.insert("reference".to_string(), set.mission.clone());
            prov.insert("seed".to_string(), set.seed.to_string());
            prov.insert("set".to_string(), set.key.clone());
            prov.insert(
                "streams".to_string(),
                "StdRng::seed_from_u64(splitmix64(splitmix64(splitmix64(seed) ^ index) ^ model tag)); seed from (run seed, set)".into(),
            );
            let dir = PathBuf::from(&set.synth_dir);
            let mut outputs = Vec::new();
            let mut docs = Vec::new();
            for d in &made {
                let written = crate::synth::run::write_one(d, &dir, cfg.vdri, &prov)?;
                let h = file_hash(&written[0]).map_err(|e| e.to_string())?;
                docs.push(DocDone {
                    path: written[0].display().to_string(),
                    hash: super::manifest::hex(h),
                    mirror: d.mirror,
                    absent: d.absent.clone(),
                });
                outputs.extend(written);
            }
            m.record(&key, inputs, synth_cfg_hash, &outputs, to_value(&docs)).map_err(|e| format!("cannot record {key}: {e}"))?;
            counts[0] += 1;
            docs
        }
    };
    add(0, t_synth);
    let t_sim = std::time::Instant::now();
    let mut lines = Vec::new();
    for d in &docs {
        let mut oc = None;
        for v in &s.vehicles {
            let name = &v.truck.spec.name;
            let skey = format!("sim:{}@{name}", d.path);
            let sin = json_hash(&(&d.hash, v.hash));
            if let Some(l) = m.done(&skey, sin, sim_cfg_hash).as_ref().and_then(result_of::<SimDone>) {
                counts[3] += 1;
                lines.push(l);
                continue;
            }
            m.clear(&skey);
            if oc.is_none() {
                let p = Path::new(&d.path);
                let mission = crate::mcapio::contract::read_mission(p).map_err(|e| e.to_string())?;
                let series = crate::mcapio::synth::read_series(p).map_err(|e| e.to_string())?;
                oc = Some((mission, series));
            }
            let Some((oc, series)) = oc.as_ref() else { continue };
            let stem = Path::new(&d.path).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let stem = stem.strip_suffix(".oc.mcap").unwrap_or(&stem).to_string();
            let dest = Path::new("sim").join(&set.key).join(component(name)).join(format!("{stem}.sim.mcap"));
            let line =
                crate::sim::run::run_one(Path::new(&d.path), oc, series, &v.truck, opts, s.pipeline.sim.write_run_mcap.then_some(dest.as_path()));
            let done = SimDone {
                set: set.key.clone(),
                doc: d.path.clone(),
                vehicle: name.clone(),
                mcap: line.mcap.clone(),
                start_ns: oc.summary.start_ns,
                l_per_100km: line.l_per_100km,
                kg_co2: line.kg_co2,
                trip_time_s: line.trip_time_s,
                distance_km: line.distance_km,
                error: line.error.clone(),
            };
            if done.error.is_none() {
                let outs: Vec<PathBuf> = done.mcap.iter().map(PathBuf::from).collect();
                m.record(&skey, sin, sim_cfg_hash, &outs, to_value(&done)).map_err(|e| format!("cannot record {skey}: {e}"))?;
            }
            counts[2] += 1;
            lines.push(done);
        }
    }
    add(1, t_sim);
    Ok((lines, counts))
}
