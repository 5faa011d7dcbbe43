#!/usr/bin/env bash
# Runs every test: sets up the Python venvs for the statsmodels/scipy references and the Rerun
# viewer checks (once, outside the clone), then the Rust test suite in release mode, with the
# `view` feature.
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
# `opcycle view` writes recordings with the rerun crate 0.36.3: they are checked (rrd verify/print,
# screenshots) by the command line of that version, in a second small venv.
VIEW_VENV="${OPCYCLE_VIEW_VENV:-$HOME/.cache/opcycle-rerun-venv}"
VIEW_REQ=tests/python/requirements-view.txt
if [ ! -x "$VIEW_VENV/bin/python" ] || ! cmp -s "$VIEW_REQ" "$VIEW_VENV/.opcycle-requirements"; then
    python3 -m venv "$VIEW_VENV"
    "$VIEW_VENV/bin/pip" install --quiet --disable-pip-version-check -r "$VIEW_REQ"
    cp "$VIEW_REQ" "$VIEW_VENV/.opcycle-requirements"
fi
export OPCYCLE_VIEW_PYTHON="$VIEW_VENV/bin/python"
export OPCYCLE_VIEW_RERUN="$VIEW_VENV/bin/rerun"
# The screenshot test renders the real viewer headless: Xvfb and Mesa's software Vulkan (lavapipe).
# Installed here when missing and we may (root with apt-get); otherwise that test skips, saying why.
if ! command -v Xvfb >/dev/null 2>&1 || [ ! -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb mesa-vulkan-drivers >/dev/null || echo "note: apt-get install xvfb mesa-vulkan-drivers failed: the viewer screenshot test will skip"
    else
        echo "note: Xvfb or mesa-vulkan-drivers missing and not root: the viewer screenshot test will skip"
    fi
fi
export CI=1   # turns Rerun's analytics off
# Format and lints first: they fail in seconds. (The allowed dependency arrows are checked by
# tests/it/arrows.rs inside the test run.)
cargo fmt --check
# One build, with the viewer (`opcycle view`, cargo feature `view`). The lean build without it
# (`cargo build --release`: `opcycle view` then exits 2 saying how to rebuild) is a second dependency
# build, so it is not repeated here; see docs/view.md.
cargo clippy --release --all-targets --features view --quiet -- -D warnings
cargo test --release --features view --no-fail-fast "$@"
# The Slurm scale-out chain on a real one-node cluster, with the binary cargo has just built.
./scripts/slurm-test.sh
