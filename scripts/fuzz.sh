#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for SECONDS each (default 120), one after the other.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). Not part of CI. Each target runs with
# a per-input time limit (-timeout=10 s) and a memory limit (-rss_limit_mb=2048); the seed corpus in
# fuzz/corpus/<target>/ is read but never written: new inputs go to $FUZZ_WORK/corpus/<target>/
# (FUZZ_WORK defaults to the build folder, CARGO_TARGET_DIR or $HOME/.cache/opcycle-fuzz-target). Crashes are written to
# fuzz/artifacts/<target>/; the script ends with status 1 if any target failed, and prints one summary line
# per target (executions, corpus size, status).
set -u
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-120}"
shift || true
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/opcycle-fuzz-target}"
WORK="${FUZZ_WORK:-$CARGO_TARGET_DIR}"
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  mapfile -t TARGETS < <(cargo +nightly fuzz list)
fi
# No sanitizer: the crate has no unsafe code of its own, and panics, overflow checks (debug assertions are on),
# time and memory limits are what the targets check; without ASan builds and runs are several times faster.
SAN="${FUZZ_SANITIZER:-none}"
cargo +nightly fuzz build --sanitizer "$SAN" || exit 2
status=0
summary=()
for t in "${TARGETS[@]}"; do
  mkdir -p "$WORK/corpus/$t" "fuzz/artifacts/$t"
  log="$WORK/fuzz-$t.log"
  echo "=== $t: ${SECONDS_EACH}s (log $log)"
  cargo +nightly fuzz run --sanitizer "$SAN" "$t" "$WORK/corpus/$t" "fuzz/corpus/$t" -- \
    -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  corpus=$(ls "$WORK/corpus/$t" | wc -l)
  if [ $rc -eq 0 ]; then st=ok; else st="FAILED (rc $rc, see $log and fuzz/artifacts/$t/)"; status=1; fi
  summary+=("$t: ${execs:-?} executions in ${SECONDS_EACH}s, corpus $corpus, $st")
  echo "${summary[-1]}"
done
echo "=== summary"
printf '%s\n' "${summary[@]}"
exit $status
