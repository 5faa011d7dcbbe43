#!/usr/bin/env bash
# One step of the sharded opcycle chain as a Slurm job (deploy/README.md). submit.sh submits it four
# times: ingest (array), plan, simulate (array), aggregate, each --dependency=afterok on the one before.
#
#   sbatch --array=0-2 opcycle-step.sbatch ingest   PIPELINE.toml 3 OUT [OPCYCLE_BIN]
#   sbatch             opcycle-step.sbatch plan     PIPELINE.toml 3 OUT [OPCYCLE_BIN]
#   sbatch --array=0-2 opcycle-step.sbatch simulate PIPELINE.toml 3 OUT [OPCYCLE_BIN]
#   sbatch             opcycle-step.sbatch aggregate PIPELINE.toml 3 OUT [OPCYCLE_BIN]
#
# A sharded step runs shard K = SLURM_ARRAY_TASK_ID of N: `opcycle run PIPELINE --shard K/N --step
# STEP --out OUT`. The array must be exactly 0..N-1 (checked below, so that every shard runs once and
# none twice); OUT must be on a filesystem every node sees. There is no #SBATCH --array line: it
# would also turn plan and aggregate into arrays; the array is given on the command line.
#SBATCH --job-name=opcycle
#SBATCH --ntasks=1
set -euo pipefail

usage() {
    echo "opcycle-step.sbatch: $*" >&2
    echo "usage: opcycle-step.sbatch ingest|plan|simulate|aggregate PIPELINE.toml N OUT [OPCYCLE_BIN]" >&2
    exit 2
}

[ $# -eq 4 ] || [ $# -eq 5 ] || usage "expected 4 or 5 arguments, got $#"
step=$1 pipeline=$2 n=$3 out=$4
bin=${5:-${OPCYCLE_BIN:-opcycle}}
[[ $n =~ ^[1-9][0-9]*$ ]] || usage "N must be a positive integer, got '$n'"

case $step in
ingest | simulate)
    k=${SLURM_ARRAY_TASK_ID:-}
    [ -n "$k" ] || usage "$step is sharded: submit it as a job array, --array=0-$((n - 1))"
    # The shard is the array index itself; the array must cover 0..N-1 exactly once.
    lo=${SLURM_ARRAY_TASK_MIN:-$k} hi=${SLURM_ARRAY_TASK_MAX:-$k} count=${SLURM_ARRAY_TASK_COUNT:-$n}
    if [ "$lo" != 0 ] || [ "$hi" != $((n - 1)) ] || [ "$count" != "$n" ]; then
        usage "array $lo-$hi ($count tasks) does not cover shards 0..$((n - 1)) of N=$n once each"
    fi
    [[ $k =~ ^[0-9]+$ ]] && [ "$k" -lt "$n" ] || usage "array index '$k' is not a shard 0..$((n - 1))"
    cmd=("$bin" run "$pipeline" --shard "$k/$n" --step "$step" --out "$out")
    ;;
plan)
    cmd=("$bin" run "$pipeline" --step plan --out "$out")
    ;;
aggregate)
    cmd=("$bin" run "$pipeline" --aggregate --out "$out")
    ;;
*)
    usage "unknown step '$step'"
    ;;
esac

echo "opcycle-step: job ${SLURM_JOB_ID:-?} on $(hostname): ${cmd[*]}" >&2
# opcycle's exit code is the job's: 0 all good, 1 some inputs failed (the others finished; the
# failure lines are above), 2 usage or configuration error. Any non-zero code fails the job, so the
# afterok chain stops there; fix or drop the input and resubmit: finished work is skipped.
exec "${cmd[@]}"
