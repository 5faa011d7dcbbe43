#!/usr/bin/env bash
# Runs every test: sets up the Python venv for the statsmodels/scipy references and the Rerun
# viewer checks (once, outside the clone), then the Rust test suite in release mode.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${OPCYCLE_VENV:-$HOME/.cache/opcycle-venv}"
REQ=tests/python/requirements.txt
if [ ! -x "$VENV/bin/python" ] || ! cmp -s "$REQ" "$VENV/.opcycle-requirements"; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet --disable-pip-version-check -r "$REQ"
    cp "$REQ" "$VENV/.opcycle-requirements"
fi
export OPCYCLE_PYTHON="$VENV/bin/python"
export OPCYCLE_RERUN="$VENV/bin/rerun"
export CI=1   # turns Rerun's analytics off
# Format and lints first: they fail in seconds. (The allowed dependency arrows are checked by
# tests/it/arrows.rs inside the test run.)
cargo fmt --check
cargo clippy --release --all-targets --quiet -- -D warnings
cargo test --release --no-fail-fast "$@"
# The Slurm scale-out chain on a real one-node cluster, with the binary cargo has just built.
./scripts/slurm-test.sh
