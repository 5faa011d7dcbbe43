//! The fleet run (`opcycle run`): the thesis's case-study workflow (Ch. 3, Fig. 3.2) as one command:
//! logs -> missions -> bird's-eye view -> reference missions -> sOCs -> synthetic dOCs -> simulation
//! with candidate trucks -> fuel distributions and the comparison.
//!
//! This core is plain data in, plain data out: which shard owns a unit of work, the seed a
//! reference mission's synthetic set draws from, the rule that completes a short reference
//! mission's sOC from pools of the customer's missions, and the comparison of the vehicles. The
//! runner (`run.rs`) does the files, the manifest of finished work and the parallelism.

pub mod config;
pub mod run;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::oc::hash::fnv1a64;

/// Shard `k` of `n` (0-based): owns the units whose key hashes to `k` (`--shard k/n`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..n`.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// Parses `k/n` with `0 <= k < n` (the form of `SLURM_ARRAY_TASK_ID` and `JOB_COMPLETION_INDEX`).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s:?}: use K/N with 0 <= K < N, e.g. 0/3 (K is 0-based like SLURM_ARRAY_TASK_ID)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n || n > 1_000_000 {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// The shard a unit key belongs to: FNV-1a of the key, mod `n` (stable across machines).
    pub fn of(key: &str, n: u64) -> u64 {
        fnv1a64(key.as_bytes()) % n
    }

    /// True when this shard owns `key`.
    pub fn owns(&self, key: &str) -> bool {
        Shard::of(key, self.n) == self.k
    }
}

/// The seed of one reference mission's synthetic set: derived from the run seed and the set's key
/// only, so a dOC is the same whichever shard, thread or run order produced it (dOC `i` then draws
/// from streams seeded by this seed and `i`, see `synth::rng`).
pub fn set_seed(seed: u64, key: &str) -> u64 {
    crate::synth::rng::splitmix64(crate::synth::rng::splitmix64(seed) ^ fnv1a64(key.as_bytes()))
}

/// Where one sub-model of a completed sOC came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSource {
    /// The model's path in the document (`road.stop_signs`, `road.per_road_type[motorway].topography`).
    pub model: String,
    /// `own` (the reference mission), a pool's name, or `absent` (no source had it).
    pub source: String,
    /// Why it is absent (each source's reason), when absent.
    pub reasons: Vec<String>,
}

fn is_fit(v: &Value) -> Option<bool> {
    // The serialized shape of `models::fit::Fit` (tag `status`: `fitted` | `not_fitted`).
    match v.get("status")?.as_str()? {
        "fitted" => Some(true),
        "not_fitted" => Some(false),
        _ => None,
    }
}

fn element_key(v: &Value, i: usize) -> String {
    match v.get("name").and_then(Value::as_str) {
        Some(n) => n.to_string(),
        None => i.to_string(),
    }
}

fn find_element<'a>(arr: &'a [Value], key: &str) -> Option<&'a Value> {
    arr.iter().enumerate().find(|(i, v)| element_key(v, *i) == key).map(|(_, v)| v)
}

/// Completes `own` (a serialized sOC part, e.g. the road sOC) from `pools` in order: every `Fit`
/// that `own` reports not fitted is replaced by the first pool's fitted one at the same place
/// (array elements matched by their `name`, e.g. road types, else by index). Fitted models are
/// never replaced; a model no source has stays not fitted with every source's reason.
///
/// `groups` lists top-level keys that must come from one source, led by the first: the road type
/// chain and the models conditioned on the road type (`road_type`, `speed_signs`,
/// `per_road_type`): when the lead is not fitted in `own` but in a pool, the whole group is taken
/// from that pool, so a sampled road type always has its speed limits.
///
/// Returns the completed value and the source of every model, in document order.
pub fn complete_from_pools(root: &str, own: &Value, pools: &[(&str, &Value)], groups: &[&[&str]]) -> (Value, Vec<ModelSource>) {
    let mut out = own.clone();
    let mut sources = Vec::new();
    let mut taken: Vec<&str> = Vec::new();
    for g in groups {
        let Some(lead) = g.first() else { continue };
        if own.get(*lead).and_then(is_fit) != Some(false) {
            continue;
        }
        if let Some((name, p)) = pools.iter().find(|(_, p)| p.get(*lead).and_then(is_fit) == Some(true)) {
            for k in *g {
                if let (Some(v), Value::Object(o)) = (p.get(*k), &mut out) {
                    o.insert((*k).to_string(), v.clone());
                    label(&format!("{root}.{k}"), v, name, &mut sources);
                    taken.push(k);
                }
            }
        }
    }
    let pool_vals: Vec<(&str, Option<&Value>)> = pools.iter().map(|(n, v)| (*n, Some(*v))).collect();
    if let Value::Object(m) = &mut out {
        for (k, child) in m.iter_mut() {
            if taken.contains(&k.as_str()) {
                continue;
            }
            let sub: Vec<(&str, Option<&Value>)> = pool_vals.iter().map(|(n, p)| (*n, p.and_then(|p| p.get(k.as_str())))).collect();
            walk(&format!("{root}.{k}"), child, &sub, &mut sources);
        }
    } else {
        walk(root, &mut out, &pool_vals, &mut sources);
    }
    sources.sort_by(|a, b| a.model.cmp(&b.model));
    (out, sources)
}

/// Records every `Fit` inside `v` (taken whole from pool `name`) as coming from it.
fn label(path: &str, v: &Value, name: &str, sources: &mut Vec<ModelSource>) {
    if let Some(fitted) = is_fit(v) {
        let (source, reasons) = if fitted {
            (name.to_string(), vec![])
        } else {
            ("absent".to_string(), vec![format!("{name}: {}", v.get("reason").and_then(Value::as_str).unwrap_or("not fitted"))])
        };
        sources.push(ModelSource { model: path.to_string(), source, reasons });
        return;
    }
    match v {
        Value::Object(m) => m.iter().for_each(|(k, c)| label(&format!("{path}.{k}"), c, name, sources)),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| label(&format!("{path}[{}]", element_key(c, i)), c, name, sources)),
        _ => {}
    }
}

/// The road sOC's coupled models (see [`complete_from_pools`]).
pub const ROAD_GROUPS: &[&[&str]] = &[&["road_type", "speed_signs", "per_road_type"]];

fn walk(path: &str, v: &mut Value, pools: &[(&str, Option<&Value>)], sources: &mut Vec<ModelSource>) {
    if let Some(fitted) = is_fit(v) {
        if fitted {
            sources.push(ModelSource { model: path.to_string(), source: "own".into(), reasons: vec![] });
            return;
        }
        let mut reasons = vec![format!("own: {}", v.get("reason").and_then(Value::as_str).unwrap_or("not fitted"))];
        for (name, p) in pools {
            match p {
                Some(p) if is_fit(p) == Some(true) => {
                    *v = (*p).clone();
                    sources.push(ModelSource { model: path.to_string(), source: (*name).to_string(), reasons: vec![] });
                    return;
                }
                Some(p) => reasons.push(format!("{name}: {}", p.get("reason").and_then(Value::as_str).unwrap_or("not fitted"))),
                None => reasons.push(format!("{name}: not in this pool")),
            }
        }
        sources.push(ModelSource { model: path.to_string(), source: "absent".into(), reasons });
        return;
    }
    match v {
        Value::Object(m) => {
            for (k, child) in m.iter_mut() {
                let sub: Vec<(&str, Option<&Value>)> = pools.iter().map(|(n, p)| (*n, p.and_then(|p| p.get(k.as_str())))).collect();
                walk(&format!("{path}.{k}"), child, &sub, sources);
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter_mut().enumerate() {
                let key = element_key(child, i);
                let sub: Vec<(&str, Option<&Value>)> =
                    pools.iter().map(|(n, p)| (*n, p.and_then(Value::as_array).and_then(|arr| find_element(arr, &key)))).collect();
                walk(&format!("{path}[{key}]"), child, &sub, sources);
            }
        }
        _ => {}
    }
}

/// One vehicle's fuel over a set of dOCs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VehicleFuel {
    /// Vehicle name.
    pub vehicle: String,
    /// Runs.
    pub n: usize,
    /// Mean fuel, l/100 km.
    pub mean_l_per_100km: f64,
    /// Sample standard deviation, l/100 km.
    pub sd_l_per_100km: f64,
}

/// The comparison of the candidate trucks on the same dOCs (paired: both drove every dOC).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The vehicle with the lowest mean fuel.
    pub winner: String,
    /// The runner-up.
    pub runner_up: String,
    /// Runner-up mean minus winner mean, l/100 km.
    pub by_l_per_100km: f64,
    /// The same, in % of the runner-up's mean.
    pub by_percent: f64,
    /// dOCs both vehicles completed (the pairs).
    pub pairs: usize,
    /// Mean of the paired differences (runner-up - winner), l/100 km.
    pub paired_mean_l_per_100km: f64,
    /// Standard error of that mean, l/100 km (sd of the differences / sqrt(pairs)).
    pub paired_se_l_per_100km: f64,
    /// Share of the dOCs on which the winner used less fuel.
    pub winner_better_share: f64,
}

/// Compares the vehicles on per-dOC fuel: `runs[v]` holds vehicle `v`'s (dOC key, l/100 km) pairs.
/// The winner is the lowest mean over the dOCs both completed (a tie goes to the first name); None
/// with fewer than two vehicles or no common dOC.
pub fn compare(vehicles: &[String], runs: &[Vec<(String, f64)>]) -> Option<Comparison> {
    if vehicles.len() < 2 || runs.len() != vehicles.len() {
        return None;
    }
    let maps: Vec<std::collections::BTreeMap<&str, f64>> =
        runs.iter().map(|r| r.iter().filter(|(_, x)| x.is_finite()).map(|(k, x)| (k.as_str(), *x)).collect()).collect();
    let common: Vec<&str> = maps[0].keys().copied().filter(|k| maps.iter().all(|m| m.contains_key(k))).collect();
    if common.is_empty() {
        return None;
    }
    let mean_of = |m: &std::collections::BTreeMap<&str, f64>| common.iter().map(|k| m[k]).sum::<f64>() / common.len() as f64;
    let means: Vec<f64> = maps.iter().map(mean_of).collect();
    let mut order: Vec<usize> = (0..vehicles.len()).collect();
    order.sort_by(|&a, &b| means[a].total_cmp(&means[b]).then(vehicles[a].cmp(&vehicles[b])));
    let (w, r) = (order[0], order[1]);
    let d: Vec<f64> = common.iter().map(|k| maps[r][k] - maps[w][k]).collect();
    let n = d.len() as f64;
    let dm = d.iter().sum::<f64>() / n;
    let se = if d.len() > 1 { (d.iter().map(|x| (x - dm).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt() } else { f64::NAN };
    Some(Comparison {
        winner: vehicles[w].clone(),
        runner_up: vehicles[r].clone(),
        by_l_per_100km: means[r] - means[w],
        by_percent: 100.0 * (means[r] - means[w]) / means[r],
        pairs: common.len(),
        paired_mean_l_per_100km: dm,
        paired_se_l_per_100km: se,
        winner_better_share: d.iter().filter(|x| **x > 0.0).count() as f64 / n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn shards_partition_the_keys_and_parse_strictly() {
        let keys: Vec<String> = (0..300).map(|i| format!("doc:baltic/ref{}/{}", i % 7, i)).collect();
        for n in [1u64, 2, 3, 7] {
            let mut owners = vec![0usize; keys.len()];
            for k in 0..n {
                let s = Shard { k, n };
                for (i, key) in keys.iter().enumerate() {
                    if s.owns(key) {
                        owners[i] += 1;
                    }
                }
            }
            assert!(owners.iter().all(|&c| c == 1), "n = {n}: every key in exactly one shard");
        }
        // Three shards over 300 keys: each gets a fair share (binomial sd ~8; 60 is > 5 sd away).
        let counts: Vec<usize> = (0..3).map(|k| keys.iter().filter(|key| Shard { k, n: 3 }.owns(key)).count()).collect();
        assert!(counts.iter().all(|&c| c > 60), "{counts:?}");
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
        for bad in ["3/3", "1", "a/3", "0/0", "-1/3", "1/3/4"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn set_seeds_depend_on_seed_and_key_only() {
        assert_eq!(set_seed(7, "a/b"), set_seed(7, "a/b"));
        assert_ne!(set_seed(7, "a/b"), set_seed(8, "a/b"));
        assert_ne!(set_seed(7, "a/b"), set_seed(7, "a/c"));
    }

    #[test]
    fn missing_models_come_from_the_first_pool_that_has_them() {
        let fitted = |x: f64| json!({"status": "fitted", "params": {"x": x}, "n_used": 3, "unit": "events"});
        let not = |r: &str| json!({"status": "not_fitted", "reason": r});
        let own = json!({
            "length_m": 9000.0,
            "stop_signs": not("too few events: 1"),
            "topography": fitted(1.0),
            "per_road_type": [{"name": "urban", "curviness": not("no curves")}, {"name": "rural", "curviness": not("no curves")}]
        });
        let class = json!({
            "length_m": 40000.0,
            "stop_signs": not("too few events: 3"),
            "topography": fitted(2.0),
            "per_road_type": [{"name": "rural", "curviness": fitted(5.0)}]
        });
        let all = json!({
            "stop_signs": fitted(9.0),
            "topography": fitted(3.0),
            "per_road_type": [{"name": "rural", "curviness": fitted(6.0)}, {"name": "urban", "curviness": fitted(7.0)}]
        });
        let (done, src) = complete_from_pools("road", &own, &[("class pool", &class), ("customer pool", &all)], &[]);
        assert_eq!(done["stop_signs"], fitted(9.0));
        assert_eq!(done["topography"], fitted(1.0), "a fitted own model is kept");
        assert_eq!(done["length_m"], json!(9000.0), "non-model values stay the reference's");
        assert_eq!(done["per_road_type"][0]["curviness"], fitted(7.0), "matched by name, not index");
        assert_eq!(done["per_road_type"][1]["curviness"], fitted(5.0));
        let by: Vec<(String, String)> = src.iter().map(|s| (s.model.clone(), s.source.clone())).collect();
        assert_eq!(
            by,
            vec![
                ("road.per_road_type[rural].curviness".into(), "class pool".into()),
                ("road.per_road_type[urban].curviness".into(), "customer pool".into()),
                ("road.stop_signs".into(), "customer pool".into()),
                ("road.topography".into(), "own".into()),
            ]
        );
        let (_, src) = complete_from_pools("road", &own, &[("class pool", &class)], &[]);
        let stop = src.iter().find(|s| s.model == "road.stop_signs").unwrap();
        assert_eq!(stop.source, "absent");
        assert_eq!(stop.reasons, vec!["own: too few events: 1".to_string(), "class pool: too few events: 3".to_string()]);
    }

    #[test]
    fn a_road_type_from_a_pool_brings_its_conditioned_models() {
        let fitted = |x: f64| json!({"status": "fitted", "params": {"x": x}, "n_used": 3, "unit": "events"});
        let not = |r: &str| json!({"status": "not_fitted", "reason": r});
        let own = json!({"road_type": not("one road type"), "speed_signs": fitted(1.0), "per_road_type": [], "topography": fitted(1.0)});
        let class = json!({"road_type": not("one road type"), "speed_signs": fitted(2.0), "per_road_type": []});
        let all = json!({"road_type": fitted(3.0), "speed_signs": fitted(3.0), "per_road_type": [{"name": "urban", "curviness": not("none")}], "topography": fitted(3.0)});
        let (done, src) = complete_from_pools("road", &own, &[("class", &class), ("all", &all)], ROAD_GROUPS);
        assert_eq!(done["road_type"], fitted(3.0));
        assert_eq!(done["speed_signs"], fitted(3.0), "the chain comes with its road types, replacing the own fit");
        assert_eq!(done["per_road_type"], all["per_road_type"]);
        assert_eq!(done["topography"], fitted(1.0));
        let by: Vec<(String, String)> = src.iter().map(|s| (s.model.clone(), s.source.clone())).collect();
        assert_eq!(
            by,
            vec![
                ("road.per_road_type[urban].curviness".into(), "absent".into()),
                ("road.road_type".into(), "all".into()),
                ("road.speed_signs".into(), "all".into()),
                ("road.topography".into(), "own".into()),
            ]
        );
        // The own road type fitted: nothing of the group moves.
        let own2 = json!({"road_type": fitted(1.0), "speed_signs": not("x"), "per_road_type": []});
        let (done, _) = complete_from_pools("road", &own2, &[("all", &all)], ROAD_GROUPS);
        assert_eq!(done["road_type"], fitted(1.0));
        assert_eq!(done["speed_signs"], fitted(3.0), "filled singly as usual");
    }

    #[test]
    fn the_comparison_is_paired_over_common_docs() {
        let v = vec!["big".to_string(), "small".to_string()];
        let runs = vec![
            vec![("a".into(), 30.0), ("b".into(), 32.0), ("c".into(), 40.0), ("x".into(), 1.0)],
            vec![("a".into(), 29.0), ("b".into(), 30.0), ("c".into(), 40.5)],
        ];
        let c = compare(&v, &runs).unwrap();
        assert_eq!(c.winner, "small");
        assert_eq!(c.pairs, 3, "dOC x only one vehicle drove is left out");
        assert!((c.by_l_per_100km - (34.0 - 33.166_666_666_666_664)).abs() < 1e-12);
        // differences big - small: 1, 2, -0.5 -> mean 0.8333, sd 1.258, se 0.7265.
        assert!((c.paired_mean_l_per_100km - 0.833_333_333_333_333_4).abs() < 1e-12);
        assert!((c.paired_se_l_per_100km - 0.726_483_157_256_779).abs() < 1e-9);
        assert!((c.winner_better_share - 2.0 / 3.0).abs() < 1e-12);
        assert!(compare(&v[..1], &runs[..1]).is_none());
    }
}
