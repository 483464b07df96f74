#!/usr/bin/env bash
# The Python tests of poe_py, from a clean clone: builds and installs the wheel from source into a
# venv (pip's build isolation fetches maturin), installs the test tools, checks the stub against
# the compiled module (mypy stubtest), then runs pytest. Exits non-zero on the first failure.
#
#   bash crates/poe-py/run_tests.sh            # venv at .venv in the repository root
#   POE_PY_VENV=/tmp/venv bash crates/poe-py/run_tests.sh
#
# Needs python3 >= 3.9 with the venv module, and cargo/rustc >= 1.89 on PATH. The wheel is built
# in release mode into the workspace's target/ (a warm target/ makes the rebuild a few seconds).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${POE_PY_VENV:-$repo/.venv}"
python="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
    echo "== creating venv $venv =="
    "$python" -m venv "$venv"
fi
py="$venv/bin/python"
pip=("$py" -m pip --disable-pip-version-check --quiet)

echo "== installing test tools (numpy, pytest, modern-robotics 1.1.1, mypy, mcap) =="
"${pip[@]}" install "numpy>=1.21" pytest "modern-robotics==1.1.1" mypy mcap

echo "== building and installing poe_py (pip install ./crates/poe-py) =="
# --force-reinstall: the version does not change between commits, so pip would keep an older build.
"${pip[@]}" install --force-reinstall --no-deps "$here"

echo "== stub check: mypy.stubtest poe_py._poe =="
# Run from the repository root, not crates/poe-py, so that the installed package is imported
# (crates/poe-py/python is not on sys.path).
(cd "$repo" && "$py" -m mypy.stubtest poe_py._poe)

echo "== the poe binary, for the CLI = wheel parity test =="
# The parity test runs the real CLI next to the wheel. ./test.sh passes the one `cargo test`
# built (POE_BIN); run alone, this script builds it.
if [ -z "${POE_BIN:-}" ] || [ ! -x "$POE_BIN" ]; then
    (cd "$repo" && cargo build -q -p poe-cli --locked)
    POE_BIN="${CARGO_TARGET_DIR:-$repo/target}/debug/poe"
fi
export POE_BIN
echo "POE_BIN=$POE_BIN"

echo "== pytest crates/poe-py/tests =="
cd "$here"
"$py" -m pytest -q -p no:cacheprovider tests

echo "== examples ladder (crates/poe-py/examples/*.py, in order) =="
# Each step checks its own results and exits non-zero if a check fails. The glob expands sorted
# by name, so the numbered steps run in reading order and new ones are picked up without editing
# this loop.
for example in "$here"/examples/*.py; do
    echo "-- $(basename "$example")"
    "$py" "$example"
done
