//! The scale-out files of `deploy/` (issue 12, `deploy/README.md`): Kubernetes cannot run on these
//! machines, so its manifests are parsed and checked here (Indexed Jobs, command lines, the
//! index-to-shard arithmetic, the shared volume, and the order `run.sh` applies them in, with a
//! stand-in `kubectl`); the Slurm scripts are run with stand-ins for `sbatch` and `opcycle` to check
//! the `--array` range, the afterok chain and the array-index-to-shard mapping. The real Slurm run
//! is `scripts/slurm-test.sh`.

use serde::Deserialize;
use serde_norway::Value;
use std::collections::BTreeMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The four steps in chain order, and whether each is sharded.
const STEPS: [(&str, bool); 4] = [("ingest", true), ("plan", false), ("simulate", true), ("aggregate", false)];
/// The Kubernetes expansion of the completion index in a container command line.
const INDEX_REF: &str = "$(JOB_COMPLETION_INDEX)";

/// Every YAML document of `text` (a `---`-separated stream), naming `what` on a parse error.
fn yaml_docs(text: &str, what: &str) -> Vec<Value> {
    serde_norway::Deserializer::from_str(text)
        .map(|d| Value::deserialize(d).unwrap_or_else(|e| panic!("{what}: not YAML: {e}")))
        .filter(|v| !v.is_null())
        .collect()
}

/// `v` at the dotted `path` (numeric parts index sequences), or a panic naming `what` and the path.
fn at<'a>(v: &'a Value, path: &str, what: &str) -> &'a Value {
    let mut cur = v;
    for part in path.split('.') {
        cur = match part.parse::<usize>() {
            Ok(i) => cur.get(i),
            Err(_) => cur.get(part),
        }
        .unwrap_or_else(|| panic!("{what}: no {path} (stops at {part:?})"));
    }
    cur
}
fn s<'a>(v: &'a Value, path: &str, what: &str) -> &'a str {
    at(v, path, what).as_str().unwrap_or_else(|| panic!("{what}: {path} is not a string"))
}
fn u(v: &Value, path: &str, what: &str) -> u64 {
    at(v, path, what).as_u64().unwrap_or_else(|| panic!("{what}: {path} is not a non-negative integer"))
}
fn seq<'a>(v: &'a Value, path: &str, what: &str) -> &'a Vec<Value> {
    at(v, path, what).as_sequence().unwrap_or_else(|| panic!("{what}: {path} is not a list"))
}

/// The Jobs by `metadata.name`, and the PersistentVolumeClaims.
fn by_kind(docs: &[Value]) -> (BTreeMap<String, &Value>, Vec<&Value>) {
    let mut jobs = BTreeMap::new();
    let mut pvcs = Vec::new();
    for d in docs {
        match s(d, "kind", "a manifest") {
            "Job" => {
                let name = s(d, "metadata.name", "a Job").to_string();
                assert!(jobs.insert(name.clone(), d).is_none(), "two Jobs named {name}");
            }
            "PersistentVolumeClaim" => pvcs.push(d),
            k => panic!("unexpected kind {k}"),
        }
    }
    (jobs, pvcs)
}

/// The shard that pod `index` of an Indexed Job runs: its `--shard` argument with the completion
/// index expanded as Kubernetes does, parsed as `K/N`.
fn shard_of(shard_arg: &str, index: u64) -> (u64, u64) {
    let expanded = shard_arg.replace(INDEX_REF, &index.to_string());
    let (k, n) = expanded.split_once('/').unwrap_or_else(|| panic!("--shard {shard_arg}: not K/N"));
    (
        k.parse().unwrap_or_else(|_| panic!("--shard {expanded}: K is not a number")),
        n.parse().unwrap_or_else(|_| panic!("--shard {expanded}: N is not a number")),
    )
}

/// Checks the four step Jobs of `docs` as a chain of `n` shards and returns the shared mount path.
fn check_k8s_chain(docs: &[Value], n: u64, what: &str) -> String {
    let (jobs, pvcs) = by_kind(docs);
    assert_eq!(pvcs.len(), 1, "{what}: expected one PersistentVolumeClaim");
    let claim = s(pvcs[0], "metadata.name", "the claim");
    let modes = seq(pvcs[0], "spec.accessModes", "the claim");
    assert!(modes.iter().any(|m| m.as_str() == Some("ReadWriteMany")), "{what}: the claim must be ReadWriteMany (shards run on several nodes)");
    let mut mount: Option<String> = None;
    let mut out: Option<String> = None;
    for (step, sharded) in STEPS {
        let name = format!("opcycle-{step}");
        let job = jobs.get(&name).unwrap_or_else(|| panic!("{what}: no Job {name}"));
        let w = format!("{what}: {name}");
        let spec = at(job, "spec", &w);
        let pod = at(spec, "template.spec", &w);
        assert_eq!(s(pod, "restartPolicy", &w), "Never", "{w}: podFailurePolicy needs restartPolicy Never");
        let containers = seq(pod, "containers", &w);
        assert_eq!(containers.len(), 1, "{w}: one container");
        let c = &containers[0];
        // The command line: command followed by args, as the kubelet runs it.
        let mut argv: Vec<String> = seq(c, "command", &w).iter().map(|a| a.as_str().expect("a string argument").to_string()).collect();
        if let Some(args) = c.get("args") {
            argv.extend(args.as_sequence().expect("args is a list").iter().map(|a| a.as_str().expect("a string argument").to_string()));
        }
        let env: BTreeMap<&str, &Value> =
            c.get("env").and_then(Value::as_sequence).map(|e| e.iter().map(|v| (s(v, "name", &w), v)).collect()).unwrap_or_default();
        // Every $(VAR) must be defined in env: Kubernetes leaves an undefined one verbatim.
        for a in &argv {
            let mut rest = a.as_str();
            while let Some(i) = rest.find("$(") {
                let j = rest[i..].find(')').unwrap_or_else(|| panic!("{w}: unclosed $( in {a}"));
                let var = &rest[i + 2..i + j];
                assert!(env.contains_key(var), "{w}: {a} names ${var} that the container's env does not define");
                rest = &rest[i + j..];
            }
        }
        assert_eq!(&argv[..2], ["opcycle", "run"], "{w}: {argv:?}");
        let pipeline = &argv[2];
        assert_eq!(pipeline, "$(OPCYCLE_PIPELINE)", "{w}: the pipeline is taken from OPCYCLE_PIPELINE");
        let tail: Vec<&str> = argv[3..].iter().map(String::as_str).collect();
        let (job_out, shard_arg) = if sharded {
            assert_eq!(tail.len(), 6, "{w}: {argv:?}");
            assert_eq!([tail[0], tail[2], tail[3], tail[4]], ["--shard", "--step", step, "--out"], "{w}: {argv:?}");
            (tail[5].to_string(), Some(tail[1].to_string()))
        } else {
            let step_args: &[&str] = if step == "plan" { &["--step", "plan"] } else { &["--aggregate"] };
            assert_eq!(tail.len(), step_args.len() + 2, "{w}: {argv:?}");
            assert_eq!(&tail[..step_args.len()], step_args, "{w}: {argv:?}");
            assert_eq!(tail[step_args.len()], "--out", "{w}: {argv:?}");
            assert!(spec.get("completionMode").is_none_or(|m| m.as_str() == Some("NonIndexed")), "{w}: not indexed");
            assert_eq!(u(spec, "completions", &w), 1, "{w}");
            assert_eq!(u(spec, "parallelism", &w), 1, "{w}");
            (tail[step_args.len() + 1].to_string(), None)
        };
        if let Some(shard_arg) = shard_arg {
            assert_eq!(s(spec, "completionMode", &w), "Indexed", "{w}");
            let completions = u(spec, "completions", &w);
            let parallelism = u(spec, "parallelism", &w);
            assert_eq!(completions, n, "{w}: completions");
            assert!((1..=completions).contains(&parallelism), "{w}: parallelism {parallelism} outside 1..={completions}");
            assert!(shard_arg.starts_with(INDEX_REF), "{w}: --shard {shard_arg} must start with {INDEX_REF}");
            let field = s(env[&"JOB_COMPLETION_INDEX"], "valueFrom.fieldRef.fieldPath", &w);
            assert_eq!(field, "metadata.annotations['batch.kubernetes.io/job-completion-index']", "{w}");
            // The Job controller runs indexes 0..completions-1, once each: they must be the shards
            // 0..N-1 of one N equal to completions, each exactly once.
            let mut hits = vec![0u32; n as usize];
            for index in 0..completions {
                let (k, shards) = shard_of(&shard_arg, index);
                assert_eq!(shards, completions, "{w}: pod {index} runs --shard {k}/{shards}, but completions is {completions}");
                assert!(k < shards, "{w}: pod {index} runs shard {k} of {shards}");
                hits[k as usize] += 1;
            }
            assert_eq!(hits, vec![1; n as usize], "{w}: shard hit counts");
            let rules = seq(spec, "podFailurePolicy.rules", &w);
            assert!(rules.iter().any(|r| r.get("action").and_then(Value::as_str) == Some("FailIndex")), "{w}: opcycle's exit codes fail the index");
            assert!(u(spec, "backoffLimitPerIndex", &w) >= 1, "{w}");
        }
        // The shared volume: the one claim, mounted at one path in every Job, holding --out, and the
        // working directory (relative paths of the pipeline resolve on the volume).
        let vols = seq(pod, "volumes", &w);
        let vol = vols
            .iter()
            .find(|v| v.get("persistentVolumeClaim").and_then(|p| p.get("claimName")).and_then(Value::as_str) == Some(claim))
            .unwrap_or_else(|| panic!("{w}: no volume of the claim {claim}"));
        let vol_name = s(vol, "name", &w);
        let mounts = seq(c, "volumeMounts", &w);
        let m: Vec<&str> = mounts.iter().filter(|m| s(m, "name", &w) == vol_name).map(|m| s(m, "mountPath", &w)).collect();
        assert_eq!(m.len(), 1, "{w}: the shared volume is mounted once");
        match &mount {
            None => mount = Some(m[0].to_string()),
            Some(p) => assert_eq!(p, m[0], "{w}: mounted at another path than the first Job"),
        }
        let mp = mount.as_deref().unwrap();
        assert!(job_out.starts_with(&format!("{mp}/")), "{w}: --out {job_out} is not on the shared volume {mp}");
        match &out {
            None => out = Some(job_out),
            Some(o) => assert_eq!(o, &job_out, "{w}: another --out than the first Job"),
        }
        assert_eq!(s(c, "workingDir", &w), mp, "{w}: workingDir");
        let pipeline_path = s(env[&"OPCYCLE_PIPELINE"], "value", &w);
        assert!(pipeline_path.starts_with(&format!("{mp}/")), "{w}: the pipeline {pipeline_path} is not on the shared volume");
    }
    assert_eq!(jobs.keys().filter(|k| STEPS.iter().any(|(s, _)| **k == format!("opcycle-{s}"))).count(), 4, "{what}");
    mount.unwrap()
}

#[test]
fn the_shipped_kubernetes_manifests_are_a_chain_of_three_shards_on_one_volume() {
    let dir = repo().join("deploy/k8s");
    let mut docs = Vec::new();
    let mut files = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "yaml") {
            let text = std::fs::read_to_string(&p).unwrap();
            let d = yaml_docs(&text, &p.display().to_string());
            assert_eq!(d.len(), 1, "{}: one document per file", p.display());
            files.push(p.file_name().unwrap().to_string_lossy().into_owned());
            docs.extend(d);
        }
    }
    files.sort();
    assert_eq!(files, ["aggregate.yaml", "ingest.yaml", "plan.yaml", "pvc.yaml", "simulate.yaml", "stage-demo.yaml"]);
    let mount = check_k8s_chain(&docs, 3, "deploy/k8s");
    // The demo staging Job writes onto the same volume at the same path.
    let (jobs, _) = by_kind(&docs);
    let stage = jobs["opcycle-stage-demo"];
    let m = seq(stage, "spec.template.spec.containers.0.volumeMounts", "stage-demo");
    assert_eq!(s(&m[0], "mountPath", "stage-demo"), mount);
    let cmd = seq(stage, "spec.template.spec.containers.0.command", "stage-demo");
    assert_eq!(cmd.last().and_then(Value::as_str), Some(format!("{mount}/").as_str()), "stage-demo copies onto the volume");
}

fn run_sh(args: &[&str], kubectl: Option<&Path>) -> Output {
    let mut c = Command::new("bash");
    c.arg(repo().join("deploy/k8s/run.sh")).args(args);
    if let Some(k) = kubectl {
        c.env("KUBECTL", k);
    }
    c.output().expect("run bash")
}

#[test]
fn run_sh_renders_the_chain_for_every_n() {
    for n in [1u64, 2, 3, 7, 16] {
        let o = run_sh(&["--render", &n.to_string()], None);
        assert!(o.status.success(), "run.sh --render {n}: {}", String::from_utf8_lossy(&o.stderr));
        let docs = yaml_docs(&String::from_utf8(o.stdout).unwrap(), &format!("run.sh --render {n}"));
        assert_eq!(docs.len(), 5, "run.sh --render {n}: the claim and four Jobs");
        check_k8s_chain(&docs, n, &format!("run.sh --render {n}"));
    }
    for bad in ["0", "-1", "x", "3/3"] {
        let o = run_sh(&["--render", bad], None);
        assert_eq!(o.status.code(), Some(2), "run.sh --render {bad} must be a usage error");
    }
}

/// Writes an executable shell script.
fn script(path: &Path, body: &str) {
    std::fs::write(path, format!("#!/usr/bin/env bash\n{body}")).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn run_sh_waits_for_each_job_before_the_next_and_stops_at_a_failed_one() {
    let dir = crate::support::tmpdir("deploy-kubectl");
    let fake = dir.join("kubectl");
    // Records each call; `apply -f -` records the Job it was fed; `get job X` says Complete, or
    // Failed for $FAKE_FAIL.
    script(
        &fake,
        r#"log="$(dirname "$0")/calls"
if [ "$1 $2" = "apply -f" ] && [ "$3" = - ]; then
    m=$(cat); echo "apply $(echo "$m" | sed -n 's/^  name: //p' | head -1) completions=$(echo "$m" | sed -n 's/^  completions: \([0-9]*\).*/\1/p')" >>"$log"
elif [ "$1 $2" = "get job" ]; then
    echo "get $3" >>"$log"; if [ "$3" = "${FAKE_FAIL:-}" ]; then printf 'Failed '; else printf 'Complete '; fi
else
    echo "$1 $2 $3" >>"$log"
fi
"#,
    );
    let calls = || -> Vec<String> {
        std::fs::read_to_string(dir.join("calls"))
            .unwrap()
            .lines()
            .map(|l| l.replace(&format!("{}/", repo().join("deploy/k8s").display()), ""))
            .collect()
    };
    let o = run_sh(&["4"], Some(&fake));
    assert!(o.status.success(), "run.sh 4: {}", String::from_utf8_lossy(&o.stderr));
    let mut want = vec!["apply -f pvc.yaml".to_string()];
    for (step, sharded) in STEPS {
        want.push(format!("delete job opcycle-{step}"));
        want.push(format!("apply opcycle-{step} completions={}", if sharded { 4 } else { 1 }));
        want.push(format!("get opcycle-{step}"));
    }
    assert_eq!(calls(), want);

    std::fs::remove_file(dir.join("calls")).unwrap();
    let o = Command::new("bash")
        .arg(repo().join("deploy/k8s/run.sh"))
        .arg("4")
        .env("KUBECTL", &fake)
        .env("FAKE_FAIL", "opcycle-simulate")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "a Failed Job stops run.sh");
    let got = calls();
    assert_eq!(got.last().map(String::as_str), Some("logs -l job-name=opcycle-simulate"), "{got:?}");
    assert!(!got.iter().any(|c| c.contains("aggregate")), "nothing after the failed step: {got:?}");
}

/// A stand-in `sbatch` that records each call's arguments (one per line, then `--end--`) and prints
/// ids 101, 102, ... with a cluster suffix, as `--parsable` may.
fn fake_sbatch(dir: &Path) -> PathBuf {
    let p = dir.join("sbatch");
    script(
        &p,
        r#"d="$(dirname "$0")"; n=$(($(cat "$d/next" 2>/dev/null || echo 100) + 1)); echo $n >"$d/next"
printf '%s\n' "$@" --end-- >>"$d/sbatch-calls"; echo "$n;local"
"#,
    );
    p
}

/// Parses `--array=A-B` into the indexes it runs (Slurm's syntax also allows lists and steps; the
/// submit script must write a plain range).
fn array_indexes(opt: &str) -> Vec<u64> {
    let r = opt.strip_prefix("--array=").unwrap_or_else(|| panic!("{opt}: not --array="));
    let (a, b) = r.split_once('-').unwrap_or_else(|| panic!("{opt}: not a range A-B"));
    (a.parse().unwrap()..=b.parse().unwrap()).collect()
}

/// Runs the Slurm step script as a task of an array over `array` with index `k` (None: not an
/// array task), with a stand-in opcycle that prints its arguments one per line.
/// An array task: the array's indexes and this task's index.
type ArrayTask<'a> = Option<(&'a [u64], u64)>;

fn step_script(dir: &Path, args: &[&str], array: ArrayTask) -> Output {
    let mut c = Command::new("bash");
    c.arg(repo().join("deploy/slurm/opcycle-step.sbatch")).args(args).current_dir(dir);
    for v in ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX", "SLURM_ARRAY_TASK_COUNT", "OPCYCLE_BIN"] {
        c.env_remove(v);
    }
    if let Some((idx, k)) = array {
        c.env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_ARRAY_TASK_MIN", idx.iter().min().unwrap().to_string())
            .env("SLURM_ARRAY_TASK_MAX", idx.iter().max().unwrap().to_string())
            .env("SLURM_ARRAY_TASK_COUNT", idx.len().to_string());
    }
    c.output().unwrap()
}

#[test]
fn submit_sh_chains_four_jobs_afterok_and_the_array_tasks_are_the_shards() {
    let dir = crate::support::tmpdir("deploy-sbatch");
    let sbatch = fake_sbatch(&dir);
    let bin = dir.join("opcycle");
    script(&bin, "printf '%s\\n' \"$@\"\n");
    std::fs::write(dir.join("p.toml"), "").unwrap();
    let script_path = repo().join("deploy/slurm/opcycle-step.sbatch");
    for n in [1u64, 3, 5] {
        let _ = std::fs::remove_file(dir.join("sbatch-calls"));
        let _ = std::fs::remove_file(dir.join("next"));
        let o = Command::new("bash")
            .arg(repo().join("deploy/slurm/submit.sh"))
            .args(["p.toml", &n.to_string(), "out"])
            .current_dir(&dir)
            .env("SBATCH", &sbatch)
            .env("OPCYCLE_BIN", &bin)
            .env_remove("OPCYCLE_SLURM_LOGS")
            .env_remove("OPCYCLE_SBATCH_ARGS")
            .output()
            .unwrap();
        assert!(o.status.success(), "submit.sh N={n}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(String::from_utf8(o.stdout).unwrap(), "ingest 101\nplan 102\nsimulate 103\naggregate 104\n", "the printed job ids");
        let text = std::fs::read_to_string(dir.join("sbatch-calls")).unwrap();
        let calls: Vec<Vec<&str>> = text.split("--end--\n").filter(|c| !c.is_empty()).map(|c| c.lines().collect()).collect();
        assert_eq!(calls.len(), 4, "N={n}: four sbatch calls");
        let (p, out) = (dir.join("p.toml"), dir.join("out"));
        for (i, ((step, sharded), call)) in STEPS.iter().zip(&calls).enumerate() {
            let w = format!("N={n} {step}: {call:?}");
            // The job script and its arguments close the call: absolute paths, the nodes run elsewhere.
            let tail = &call[call.len() - 6..];
            let want = [script_path.to_str().unwrap(), step, p.to_str().unwrap(), &n.to_string(), out.to_str().unwrap(), bin.to_str().unwrap()];
            assert_eq!(tail, want, "{w}");
            let opts = &call[..call.len() - 6];
            assert!(opts.contains(&"--parsable"), "{w}");
            assert!(opts.contains(&format!("--job-name=opcycle-{step}").as_str()), "{w}");
            let deps: Vec<&&str> = opts.iter().filter(|o| o.starts_with("--dependency")).collect();
            if i == 0 {
                assert!(deps.is_empty(), "{w}");
            } else {
                assert_eq!(deps, [&format!("--dependency=afterok:{}", 100 + i).as_str()], "{w}: afterok on the previous job");
                assert!(opts.contains(&"--kill-on-invalid-dep=yes"), "{w}");
            }
            let log = opts.iter().find_map(|o| o.strip_prefix("--output=")).unwrap_or_else(|| panic!("{w}: no --output"));
            assert!(!Path::new(log).starts_with(&out), "{w}: job logs inside OUT would break the file-for-file comparison");
            let arrays: Vec<&&str> = opts.iter().filter(|o| o.starts_with("--array")).collect();
            if !sharded {
                assert!(arrays.is_empty(), "{w}: not an array");
                let o = step_script(&dir, &tail[1..], None);
                assert!(o.status.success(), "{w}: {}", String::from_utf8_lossy(&o.stderr));
                let step_args: &[&str] = if *step == "plan" { &["--step", "plan"] } else { &["--aggregate"] };
                let want: Vec<&str> =
                    ["run", p.to_str().unwrap()].into_iter().chain(step_args.iter().copied()).chain(["--out", out.to_str().unwrap()]).collect();
                assert_eq!(String::from_utf8(o.stdout).unwrap().lines().collect::<Vec<_>>(), want, "{w}");
                continue;
            }
            assert_eq!(arrays.len(), 1, "{w}");
            let idx = array_indexes(arrays[0]);
            // Each array task runs the job script with its index: together the shards 0..N-1 once each.
            let mut hits = vec![0u32; n as usize];
            for &k in &idx {
                let o = step_script(&dir, &[step, "p.toml", &n.to_string(), "out", bin.to_str().unwrap()], Some((&idx, k)));
                assert!(o.status.success(), "{w} task {k}: {}", String::from_utf8_lossy(&o.stderr));
                let argv: Vec<String> = String::from_utf8(o.stdout).unwrap().lines().map(str::to_string).collect();
                assert_eq!(argv.len(), 8, "{w} task {k}: {argv:?}");
                assert_eq!(
                    [&argv[0], &argv[1], &argv[2], &argv[4], &argv[5], &argv[6], &argv[7]],
                    ["run", "p.toml", "--shard", "--step", step, "--out", "out"]
                );
                let (sk, sn) = shard_of(&argv[3], k);
                assert_eq!(sn, n, "{w} task {k}");
                assert!(sk < sn, "{w} task {k}");
                hits[sk as usize] += 1;
            }
            assert_eq!(hits, vec![1; n as usize], "{w}: shard hit counts");
        }
    }
    // Usage errors: exit 2, nothing submitted.
    let _ = std::fs::remove_file(dir.join("sbatch-calls"));
    for args in [&["p.toml", "0", "out"][..], &["p.toml", "x", "out"], &["missing.toml", "3", "out"], &["p.toml", "3"]] {
        let o = Command::new("bash")
            .arg(repo().join("deploy/slurm/submit.sh"))
            .args(args)
            .current_dir(&dir)
            .env("SBATCH", &sbatch)
            .env("OPCYCLE_BIN", &bin)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "submit.sh {args:?}");
    }
    assert!(!dir.join("sbatch-calls").exists(), "a usage error submitted a job");
}

#[test]
fn the_slurm_step_script_refuses_an_array_that_is_not_every_shard_once() {
    let dir = crate::support::tmpdir("deploy-step");
    let bin = dir.join("opcycle");
    script(&bin, "echo ran >\"$(dirname \"$0\")/ran\"\n");
    let b = bin.to_str().unwrap();
    let cases: [(&[&str], ArrayTask); 6] = [
        (&["ingest", "p.toml", "3", "out", b], None),                    // not an array task
        (&["ingest", "p.toml", "3", "out", b], Some((&[0, 1], 1))),      // too few tasks
        (&["simulate", "p.toml", "3", "out", b], Some((&[1, 2, 3], 3))), // off by one
        (&["ingest", "p.toml", "0", "out", b], Some((&[0], 0))),         // N = 0
        (&["reduce", "p.toml", "3", "out", b], None),                    // no such step
        (&["plan", "p.toml", "3"], None),                                // missing OUT
    ];
    for (args, array) in cases {
        let o = step_script(&dir, args, array);
        assert_eq!(o.status.code(), Some(2), "{args:?} {array:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(!dir.join("ran").exists(), "{args:?} {array:?} ran opcycle");
    }
    // And opcycle's own exit code is the job's (the afterok chain stops on 1 and 2).
    script(&bin, "exit 1\n");
    let o = step_script(&dir, &["aggregate", "p.toml", "3", "out", b], None);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn the_deploy_shell_scripts_parse() {
    let files = ["deploy/slurm/submit.sh", "deploy/slurm/opcycle-step.sbatch", "deploy/k8s/run.sh", "scripts/slurm-test.sh", "scripts/test.sh"];
    for f in files {
        let p = repo().join(f);
        assert!(p.is_file(), "{f}: missing");
        let o = Command::new("bash").arg("-n").arg(&p).output().unwrap();
        assert!(o.status.success(), "bash -n {f}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // The test command runs the Slurm test after cargo test.
    let test_sh = std::fs::read_to_string(repo().join("scripts/test.sh")).unwrap();
    let cargo = test_sh.find("cargo test").expect("scripts/test.sh runs cargo test");
    let slurm = test_sh.find("./scripts/slurm-test.sh").expect("scripts/test.sh runs scripts/slurm-test.sh");
    assert!(slurm > cargo, "the Slurm test runs after cargo test (it uses the binary cargo built)");
}

/// The container command line of Job `name` in `docs`.
fn job_argv(docs: &[Value], name: &str) -> Vec<String> {
    let (jobs, _) = by_kind(docs);
    let job = jobs.get(name).unwrap_or_else(|| panic!("no Job {name}"));
    seq(job, "spec.template.spec.containers.0.command", name).iter().map(|a| a.as_str().expect("a string argument").to_string()).collect()
}

#[test]
fn opcycle_run_accepts_every_shipped_command_line() {
    // Each pod's command line, with the index and the pipeline expanded and --out moved to a
    // temporary folder, run as `--dry-run` by the real binary: the flags, the K/N and the step
    // names must be what `opcycle run` takes. --dry-run writes nothing.
    let dir = crate::support::tmpdir("deploy-dry-run");
    let exe = env!("CARGO_BIN_EXE_opcycle");
    let pipeline = repo().join("pipelines/demo.toml");
    let text = String::from_utf8(run_sh(&["--render", "3"], None).stdout).unwrap();
    let docs = yaml_docs(&text, "run.sh --render 3");
    let mut runs = 0;
    for (step, sharded) in STEPS {
        let argv = job_argv(&docs, &format!("opcycle-{step}"));
        for index in 0..if sharded { 4 } else { 1 } {
            let out = dir.join(format!("{step}-{index}"));
            let args: Vec<String> = argv[1..]
                .iter()
                .map(|a| a.replace(INDEX_REF, &index.to_string()).replace("$(OPCYCLE_PIPELINE)", pipeline.to_str().unwrap()))
                .map(|a| if a.starts_with("/shared/") { out.display().to_string() } else { a })
                .chain(["--dry-run".to_string()])
                .collect();
            let o = Command::new(exe).args(&args).output().unwrap();
            // Index 3 is one past the last pod: opcycle must refuse shard 3/3 as a usage error.
            let want = if sharded && index == 3 { 2 } else { 0 };
            assert_eq!(o.status.code(), Some(want), "opcycle {args:?}: {}", String::from_utf8_lossy(&o.stderr));
            assert!(!out.exists(), "opcycle {args:?} --dry-run wrote {}", out.display());
            runs += 1;
        }
    }
    assert_eq!(runs, 4 + 1 + 4 + 1);
    // The Slurm job script's command lines, through a wrapper that adds --dry-run.
    let wrapper = dir.join("opcycle-dry");
    script(&wrapper, &format!("exec {exe:?} \"$@\" --dry-run\n"));
    for (step, sharded) in STEPS {
        let idx = [0u64, 1, 2];
        for &k in if sharded { &idx[..] } else { &idx[..1] } {
            let out = dir.join(format!("slurm-{step}-{k}"));
            let args = [step, pipeline.to_str().unwrap(), "3", out.to_str().unwrap(), wrapper.to_str().unwrap()];
            let o = step_script(&dir, &args, sharded.then_some((&idx[..], k)));
            assert!(o.status.success(), "opcycle-step.sbatch {args:?}: {}", String::from_utf8_lossy(&o.stderr));
            assert!(!out.exists(), "--dry-run wrote {}", out.display());
        }
    }
}
