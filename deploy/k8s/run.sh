#!/usr/bin/env bash
# Runs the sharded opcycle chain on Kubernetes (deploy/README.md). Kubernetes has no afterok, so
# this script orders the Jobs: it applies each step and waits for its Job to be Complete (or Failed:
# then it prints the pods' logs and stops) before applying the next.
#
#   run.sh [--demo] [--timeout SECONDS] N     pvc.yaml, [stage-demo.yaml,] ingest, plan, simulate, aggregate
#   run.sh --render N                         prints the manifests for N shards (what run.sh applies)
#
# N sets completions and parallelism of the two Indexed Jobs and the N of their --shard K/N
# (the shipped files are for N = 3). $KUBECTL replaces kubectl (e.g. "kubectl -n fleet").
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

usage() {
    echo "run.sh: $*" >&2
    echo "usage: run.sh [--demo] [--timeout SECONDS] N | run.sh --render N" >&2
    exit 2
}
render=0 demo=0 timeout_s=86400
while [ $# -gt 1 ]; do
    case $1 in
    --render) render=1 ;;
    --demo) demo=1 ;;
    --timeout)
        timeout_s=$2
        shift
        ;;
    *) usage "unknown option '$1'" ;;
    esac
    shift
done
[ $# -eq 1 ] || usage "expected N"
n=$1
[[ $n =~ ^[1-9][0-9]*$ ]] || usage "N must be a positive integer, got '$n'"
[[ $timeout_s =~ ^[1-9][0-9]*$ ]] || usage "--timeout must be a positive number of seconds"

steps=(ingest plan simulate aggregate)

# The manifest of one file for N shards: the shipped files say N = 3 in exactly these three places.
manifest() {
    local f=$here/$1.yaml
    [ -f "$f" ] || usage "$f: missing"
    sed -E -e "s/^(  completions:) 3( |$)/\1 $n\2/" -e "s/^(  parallelism:) 3( |$)/\1 $n\2/" \
        -e "s#\"\\\$\\(JOB_COMPLETION_INDEX\\)/3\"#\"\$(JOB_COMPLETION_INDEX)/$n\"#" "$f"
}

if [ "$render" = 1 ]; then
    [ "$demo" = 0 ] || usage "--render takes no --demo"
    first=1
    for f in pvc "${steps[@]}"; do
        [ "$first" = 1 ] || echo ---
        first=0
        manifest "$f"
    done
    exit 0
fi

read -r -a kubectl <<<"${KUBECTL:-kubectl}"
command -v "${kubectl[0]}" >/dev/null || usage "${kubectl[0]}: not found"

# wait_job NAME: waits until the Job is Complete (returns) or Failed / timed out (logs, exits 1).
wait_job() {
    local job=$1 start state
    start=$(date +%s)
    while :; do
        state=$("${kubectl[@]}" get job "$job" \
            -o 'jsonpath={range .status.conditions[?(@.status=="True")]}{.type}{" "}{end}')
        case " $state " in
        *" Complete "*)
            echo "run.sh: $job complete" >&2
            return 0
            ;;
        *" Failed "*) ;;
        *)
            if [ $(($(date +%s) - start)) -le "$timeout_s" ]; then
                sleep 5
                continue
            fi
            ;;
        esac
        echo "run.sh: $job did not complete (conditions: ${state:-none}); its pods' logs:" >&2
        "${kubectl[@]}" logs -l "job-name=$job" --all-containers --prefix --tail=100 >&2 || true
        exit 1
    done
}

"${kubectl[@]}" apply -f "$here/pvc.yaml"
if [ "$demo" = 1 ]; then
    "${kubectl[@]}" delete job opcycle-stage-demo --ignore-not-found
    "${kubectl[@]}" apply -f "$here/stage-demo.yaml"
    wait_job opcycle-stage-demo
fi
for step in "${steps[@]}"; do
    # A Job's pod template cannot change once created: the previous run's Job goes first (its
    # finished work stays on the volume, and opcycle skips it).
    "${kubectl[@]}" delete job "opcycle-$step" --ignore-not-found
    manifest "$step" | "${kubectl[@]}" apply -f -
    wait_job "opcycle-$step"
done
echo "run.sh: done; the results are in /shared/out on the volume opcycle-shared" >&2
