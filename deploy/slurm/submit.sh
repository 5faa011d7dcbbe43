#!/usr/bin/env bash
# Submits the sharded opcycle chain to Slurm and prints the four job ids (deploy/README.md):
#
#   ingest    array 0..N-1   opcycle run PIPELINE --shard K/N --step ingest   --out OUT
#   plan      afterok:ingest opcycle run PIPELINE --step plan                 --out OUT
#   simulate  array 0..N-1   opcycle run PIPELINE --shard K/N --step simulate --out OUT  (afterok:plan)
#   aggregate afterok:simulate opcycle run PIPELINE --aggregate               --out OUT
#
# usage: submit.sh PIPELINE.toml N OUT
# The binary is $OPCYCLE_BIN (default: `opcycle` on PATH), resolved to an absolute path here, so the
# nodes must see it at that path, like PIPELINE, the logs it names and OUT (a shared filesystem).
# Job logs go to $OPCYCLE_SLURM_LOGS (default: OUT.slurm-logs, beside OUT, not inside it).
# Extra sbatch options for every job (partition, account, time, ...): $OPCYCLE_SBATCH_ARGS.
# $SBATCH replaces the sbatch command (the tests use a recording stand-in).
set -euo pipefail

usage() {
    echo "submit.sh: $*" >&2
    echo "usage: submit.sh PIPELINE.toml N OUT" >&2
    exit 2
}
[ $# -eq 3 ] || usage "expected 3 arguments, got $#"
pipeline=$1 n=$2 out=$3
[[ $n =~ ^[1-9][0-9]*$ ]] || usage "N must be a positive integer, got '$n'"
[ -f "$pipeline" ] || usage "$pipeline: no such pipeline file"

abspath() { # absolute path of $1 (which need not exist yet), without following symbolic links
    case $1 in
    /*) printf '%s\n' "$1" ;;
    *) printf '%s/%s\n' "$PWD" "${1#./}" ;;
    esac
}
bin=${OPCYCLE_BIN:-opcycle}
if [[ $bin != */* ]]; then
    resolved=$(command -v "$bin") || usage "$bin: not on PATH (set OPCYCLE_BIN)"
    bin=$resolved
fi
[ -x "$bin" ] || usage "$bin: not an executable (set OPCYCLE_BIN)"
bin=$(abspath "$bin")
pipeline=$(abspath "$pipeline")
out=$(abspath "${out%/}")
logs=$(abspath "${OPCYCLE_SLURM_LOGS:-$out.slurm-logs}")
mkdir -p "$logs"

script="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/opcycle-step.sbatch"
sbatch=${SBATCH:-sbatch}
read -r -a extra <<<"${OPCYCLE_SBATCH_ARGS:-}"

# submit NAME [sbatch options...] -- STEP: submits one job and prints its id.
submit() {
    local name=$1
    shift
    local opts=()
    while [ "$1" != -- ]; do
        opts+=("$1")
        shift
    done
    local step=$2
    local id
    id=$("$sbatch" --parsable --job-name="opcycle-$name" "${extra[@]}" "${opts[@]}" \
        "$script" "$step" "$pipeline" "$n" "$out" "$bin") || {
        echo "submit.sh: sbatch refused the $name job" >&2
        exit 1
    }
    id=${id%%;*} # --parsable prints "id" or "id;cluster"
    [[ $id =~ ^[0-9]+$ ]] || {
        echo "submit.sh: sbatch printed '$id', not a job id" >&2
        exit 1
    }
    printf '%s\n' "$id"
}

array="--array=0-$((n - 1))"
# --kill-on-invalid-dep: when a step fails, the later jobs are cancelled instead of pending forever.
j1=$(submit ingest "$array" --output="$logs/%x-%A_%a.log" -- ingest)
j2=$(submit plan --dependency="afterok:$j1" --kill-on-invalid-dep=yes --output="$logs/%x-%j.log" -- plan)
j3=$(submit simulate "$array" --dependency="afterok:$j2" --kill-on-invalid-dep=yes \
    --output="$logs/%x-%A_%a.log" -- simulate)
j4=$(submit aggregate --dependency="afterok:$j3" --kill-on-invalid-dep=yes --output="$logs/%x-%j.log" -- aggregate)

printf 'ingest %s\nplan %s\nsimulate %s\naggregate %s\n' "$j1" "$j2" "$j3" "$j4"
echo "submit.sh: logs in $logs; the results in $out once job $j4 has completed" >&2
