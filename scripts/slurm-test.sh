#!/usr/bin/env bash
# The Slurm scale-out test (issue 12; deploy/README.md): starts a real one-node Slurm cluster on this
# machine, runs `opcycle run PIPELINE --out A` unsharded, submits deploy/slurm/submit.sh's chain
# (ingest array -> plan -> simulate array -> aggregate, afterok) with N shards to --out B, waits, and
# requires A and B to be identical file for file (`diff -r`, nothing excluded), with the sharded
# work done by the shards (opcycle's per-stage counts in the job logs); then submits the chain again
# and requires it to rerun nothing. The daemons it started are stopped on every exit (trap).
#
# The cluster follows the project design notes (section 10: a one-node cluster) (slurm-wlm + munge from Debian, root,
# localhost), with every piece of state under one temporary folder: slurm.conf is read through
# $SLURM_CONF (nothing is written to /etc), munged gets its own key, socket and pid file there
# (AuthInfo=socket=...), and the daemons listen on their own ports, so a Slurm or munge already on
# the machine is neither used nor disturbed.
#
# Installs slurm-wlm and munge with apt-get when they are missing (needs root). Outside CI it skips
# with a message when it cannot; in CI (OPCYCLE_CI=1, set by .ci/run) every such case fails.
#
# Environment: OPCYCLE_BIN (default: $CARGO_TARGET_DIR/release/opcycle, the binary `cargo test
# --release` has just built; CARGO_TARGET_DIR defaults to ./target), OPCYCLE_SLURM_PIPELINE (default
# pipelines/demo.toml), OPCYCLE_SLURM_SHARDS (3), OPCYCLE_SLURM_TIMEOUT_S (1800),
# OPCYCLE_SLURM_KEEP=1 keeps the temporary folder.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD

say() { echo "slurm-test: $*" >&2; }
fail() {
    say "FAIL: $*"
    exit 1
}
# Cannot run here: skip outside CI, fail in CI.
cannot() {
    if [ "${OPCYCLE_CI:-}" = 1 ]; then
        fail "$* (OPCYCLE_CI=1: the Slurm test must run)"
    fi
    say "SKIPPED: $* (set OPCYCLE_CI=1 to make this a failure)"
    exit 0
}

n=${OPCYCLE_SLURM_SHARDS:-3}
timeout_s=${OPCYCLE_SLURM_TIMEOUT_S:-1800}
pipeline=${OPCYCLE_SLURM_PIPELINE:-pipelines/demo.toml}
bin=${OPCYCLE_BIN:-${CARGO_TARGET_DIR:-target}/release/opcycle}
case $bin in /*) ;; *) bin=$repo/$bin ;; esac
case $pipeline in /*) ;; *) pipeline=$repo/$pipeline ;; esac
[ -x "$bin" ] || fail "$bin: no opcycle binary (run cargo build --release, or set OPCYCLE_BIN)"
[ -f "$pipeline" ] || fail "$pipeline: no such pipeline"
[[ $n =~ ^[1-9][0-9]*$ ]] || fail "OPCYCLE_SLURM_SHARDS must be a positive integer, got '$n'"

# --- install -----------------------------------------------------------------------------------
need=(slurmctld slurmd munged sbatch squeue scontrol scancel sinfo)
missing() {
    local c
    for c in "${need[@]}"; do command -v "$c" >/dev/null || return 0; done
    return 1
}
if missing; then
    [ "$(id -u)" = 0 ] || cannot "slurm-wlm/munge are not installed and installing them needs root"
    command -v apt-get >/dev/null || cannot "slurm-wlm/munge are not installed and there is no apt-get"
    say "installing slurm-wlm and munge (apt-get, about a minute)"
    if ! { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge; } \
        >/tmp/opcycle-slurm-apt.log 2>&1; then
        tail -20 /tmp/opcycle-slurm-apt.log >&2
        cannot "apt-get could not install slurm-wlm and munge (log: /tmp/opcycle-slurm-apt.log)"
    fi
    missing && cannot "after apt-get, still missing one of: ${need[*]}"
fi
[ "$(id -u)" = 0 ] || cannot "the one-node cluster runs as root (SlurmUser=root), and this is uid $(id -u)"

# --- the cluster: all state under $tmp --------------------------------------------------------
tmp=$(mktemp -d /tmp/opcycle-slurm.XXXXXX)
chmod 755 "$tmp"
mkdir -p "$tmp/munge" "$tmp/spool" "$tmp/state" "$tmp/log"
export SLURM_CONF=$tmp/slurm.conf
ok=0
pids_file() { [ -s "$1" ] && cat "$1"; }
stop_pid() { # stop_pid NAME PIDFILE: TERM, wait up to 10 s, then KILL; only the pid we started
    local pid
    pid=$(pids_file "$2") || return 0
    kill -0 "$pid" 2>/dev/null || return 0
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.2
    done
    say "$1 (pid $pid) ignored TERM; killing it"
    kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
    local rc=$?
    set +e
    if [ -n "${jobs_all:-}" ] && [ -s "$tmp/slurmctld.pid" ]; then
        scancel ${jobs_all//,/ } 2>/dev/null # a failed or timed-out run leaves no job behind
        sleep 1
    fi
    stop_pid slurmd "$tmp/slurmd.pid"
    stop_pid slurmctld "$tmp/slurmctld.pid"
    stop_pid munged "$tmp/munge/munged.pid"
    if [ "$ok" = 1 ] && [ "${OPCYCLE_SLURM_KEEP:-}" != 1 ]; then
        rm -rf "$tmp"
    else
        say "kept $tmp (daemon logs in $tmp/log, job logs in $tmp/B.slurm-logs and $tmp/B2.slurm-logs)"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

host=$(hostname)
# Ports of their own (a real Slurm uses 6817 and 6818): the first free pair from 16817 on, so two
# of these tests (or a real cluster) can run on one machine at once.
listening() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ctld_port=
for p in $(seq 16817 2 16897); do
    if ! listening "$p" && ! listening $((p + 1)); then
        ctld_port=$p d_port=$((p + 1))
        break
    fi
done
[ -n "$ctld_port" ] || fail "no free port pair in 16817..16898 for slurmctld and slurmd"

dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$tmp/munge/munge.key"
munged --force --socket="$tmp/munge/munge.socket" --key-file="$tmp/munge/munge.key" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
    --seed-file="$tmp/munge/munged.seed" || fail "munged did not start (log: $tmp/log/munged.log)"

cat >"$SLURM_CONF" <<EOF
ClusterName=local
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SlurmUser=root
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
MinJobAge=3600
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmdSpoolDir=$tmp/spool
StateSaveLocation=$tmp/state
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld || fail "slurmctld did not start (log: $tmp/log/slurmctld.log)"
slurmd || fail "slurmd did not start (log: $tmp/log/slurmd.log)"
for i in $(seq 60); do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    [ "$i" = 60 ] && {
        tail -20 "$tmp/log/slurmctld.log" "$tmp/log/slurmd.log" >&2
        fail "the node is '$state', not idle, 30 s after starting the daemons"
    }
    sleep 0.5
done
say "one-node cluster up on $host (Slurm $(sinfo -V | cut -d' ' -f2), $(nproc) CPUs, ports $ctld_port/$d_port)"

# --- A: the unsharded run ----------------------------------------------------------------------
say "A: $bin run $pipeline --out $tmp/A"
start=$(date +%s)
rc=0
"$bin" run "$pipeline" --out "$tmp/A" >"$tmp/A.log" 2>&1 || rc=$?
if [ "$rc" != 0 ]; then
    tail -30 "$tmp/A.log" >&2
    fail "the unsharded run exited $rc (log: $tmp/A.log)"
fi
say "A: done in $(($(date +%s) - start)) s"

# --- B: the chain under Slurm ------------------------------------------------------------------
job_report() { # every task's state and exit code, then every job log of $chain_logs
    local j f
    for j in ${jobs_all//,/ }; do
        scontrol -o show job "$j" 2>/dev/null | while read -r line; do
            echo "$line" | grep -oE '^JobId=[0-9]+|ArrayTaskId=[0-9]+|JobName=[^ ]+|JobState=[A-Z_]+|Reason=[^ ]+|ExitCode=[0-9:]+' |
                paste -sd' ' - >&2
        done
    done
    for f in "$chain_logs"/*.log; do
        [ -e "$f" ] || continue
        echo "----- $f" >&2
        tail -40 "$f" >&2
    done
}
# run_chain LOGDIR: submits the chain to --out $tmp/B with its job logs in LOGDIR, waits, and
# requires every task (N + 1 + N + 1) to have COMPLETED with exit code 0.
run_chain() {
    chain_logs=$1
    local start ids left states good
    start=$(date +%s)
    ids=$(cd "$tmp" && OPCYCLE_BIN=$bin OPCYCLE_SLURM_LOGS=$chain_logs "$repo/deploy/slurm/submit.sh" "$pipeline" "$n" "$tmp/B") ||
        fail "submit.sh failed"
    echo "$ids" | sed 's/^/slurm-test: submitted /' >&2
    jobs_all=$(echo "$ids" | awk '{print $2}' | paste -sd, -)
    [ "$(echo "$ids" | wc -l)" = 4 ] || fail "submit.sh printed $(echo "$ids" | wc -l) job lines, not 4"
    while :; do
        left=$(squeue -h -j "$jobs_all" -o '%i %T %r' 2>/dev/null || true)
        [ -z "$left" ] && break
        if grep -q DependencyNeverSatisfied <<<"$left"; then
            job_report
            fail "a step failed, so the later jobs can never start: $left"
        fi
        if [ $(($(date +%s) - start)) -gt "$timeout_s" ]; then
            echo "$left" >&2
            job_report
            fail "the chain had not finished after $timeout_s s (OPCYCLE_SLURM_TIMEOUT_S)"
        fi
        sleep 2
    done
    states=$(for j in ${jobs_all//,/ }; do scontrol -o show job "$j"; done |
        grep -oE 'JobState=[A-Z_]+ .*ExitCode=[0-9:]+' | sed -E 's/^JobState=([A-Z_]+) .*ExitCode=([0-9:]+)$/\1 \2/' || true)
    good=$(echo "$states" | grep -c '^COMPLETED 0:0$' || true)
    if [ "$good" != $((2 * n + 2)) ]; then
        job_report
        fail "$good of $((2 * n + 2)) tasks completed with exit code 0"
    fi
    say "B: the chain ($((2 * n + 2)) tasks, N=$n) finished in $(($(date +%s) - start)) s"
}
run_chain "$tmp/B.slurm-logs"

# --- the shards did the work ------------------------------------------------------------------
# A diff alone would also pass if the shards did nothing and the aggregate ran everything: the
# per-stage lines `STAGE: N run, M reused from the manifest, K failed` that opcycle prints must show
# the sharded stages' work done by the shards (summing to the unsharded run's) and none left to the
# aggregate.
ran() { # ran STAGE FILE...: the sum of N over the `STAGE: N run,` lines of the files
    local f
    for f in "${@:2}"; do [ -f "$f" ] || fail "$f: no such log (an unmatched glob?)"; done
    sed -nE "s/^$1: ([0-9]+) run, [0-9]+ reused.*/\1/p" "${@:2}" | awk '{s += $1} END {print s + 0}'
}
logs=$tmp/B.slurm-logs
for stage in ingest plan synth sim; do
    grep -qE "^$stage: [0-9]+ run, [0-9]+ reused" "$tmp/A.log" ||
        fail "the unsharded run printed no '$stage: N run, M reused ...' line (the check below reads it; log: $tmp/A.log)"
done
for pair in "ingest opcycle-ingest-*_*" "plan opcycle-plan-*" "synth opcycle-simulate-*_*" "sim opcycle-simulate-*_*"; do
    read -r stage pattern <<<"$pair"
    # shellcheck disable=SC2086 # the pattern is a glob
    in_a=$(ran "$stage" "$tmp/A.log") in_b=$(ran "$stage" $logs/$pattern.log) in_agg=$(ran "$stage" "$logs"/opcycle-aggregate-*.log)
    in_all=$(ran "$stage" "$logs"/*.log)
    [ "$in_a" -gt 0 ] || fail "the unsharded run ran no $stage unit: nothing to compare"
    [ "$in_b" = "$in_a" ] || fail "$stage: its Slurm step ran $in_b units, the unsharded run $in_a (job logs: $logs)"
    [ "$in_all" = "$in_a" ] || fail "$stage: the Slurm jobs ran $in_all units in all, the unsharded run $in_a: work done twice (job logs: $logs)"
    [ "$in_agg" = 0 ] || fail "$stage: the aggregate ran $in_agg units that the shards should have finished"
    say "$stage: $in_a units unsharded, $in_b in the Slurm steps, 0 left to the aggregate"
done

# --- compare ---------------------------------------------------------------------------------
files_a=$(find "$tmp/A" -type f | wc -l)
files_b=$(find "$tmp/B" -type f | wc -l)
[ "$files_a" -gt 0 ] || fail "the unsharded run wrote no file"
[ -n "$(find "$tmp/A" -name run-report.json)" ] || fail "the unsharded run wrote no run-report.json"
if ! diff -r "$tmp/A" "$tmp/B" >"$tmp/diff.txt" 2>&1; then
    head -40 "$tmp/diff.txt" >&2
    fail "A (unsharded, $files_a files) and B (Slurm, $files_b files) differ: $(wc -l <"$tmp/diff.txt") diff lines (full diff: $tmp/diff.txt)"
fi
say "the Slurm chain with N=$n equals the unsharded run file for file ($files_a files, $(du -sb "$tmp/A" | cut -f1) bytes)"

# --- resume: the same chain again runs nothing and changes nothing -----------------------------
run_chain "$tmp/B2.slurm-logs"
for stage in ingest plan synth sim; do
    # grep on the files, not `cat | grep -q`: grep -q stops at the first match, and with pipefail
    # the cat it leaves writing into a closed pipe would fail the check.
    grep -qhE "^$stage: 0 run, [1-9][0-9]* reused" "$tmp"/B2.slurm-logs/*.log ||
        fail "$stage: the resubmitted chain printed no '$stage: 0 run, M reused' line (job logs: $tmp/B2.slurm-logs)"
    again=$(ran "$stage" "$tmp"/B2.slurm-logs/*.log)
    [ "$again" = 0 ] || fail "$stage: the resubmitted chain ran $again units again (job logs: $tmp/B2.slurm-logs)"
done
if ! diff -r "$tmp/A" "$tmp/B" >"$tmp/diff.txt" 2>&1; then
    head -40 "$tmp/diff.txt" >&2
    fail "after the resubmitted chain, A and B differ (full diff: $tmp/diff.txt)"
fi
ok=1
say "PASS: the Slurm chain with N=$n equals the unsharded run file for file ($files_a files); resubmitted, it reran nothing"
