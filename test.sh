#!/usr/bin/env bash
# The whole test suite, from a clean clone: installs the Python oracle, regenerates the
# modern-robotics golden values and checks them against the committed ones, then runs formatting,
# lints, the no_std build, every Rust test and the Python readers of the CLI's MCAP files. Exits
# non-zero on the first failure.
set -euo pipefail
cd "$(dirname "$0")"
# Disk: one build, no incremental caches (they were 2.8 GB of a clean run and a one-shot build
# never reads them back), no pip cache. With the line-tables-only dev profile (Cargo.toml) a clean
# run stays near 5 GB in the clone; before, it took 17 GB and CI ran out of space.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
export PIP_NO_CACHE_DIR="${PIP_NO_CACHE_DIR:-1}"
target_dir="${CARGO_TARGET_DIR:-$PWD/target}"

echo "== Python oracle (modern-robotics) =="
python3 -m pip install --quiet --disable-pip-version-check "modern-robotics==1.1.1" "numpy>=1.24" \
    "pytest>=7" "mcap>=1.2" "mcap-ros2-support>=0.5" "jsonschema>=4.18" "pyarrow>=14"
python3 crates/poe-core/tests/golden/gen_mr_golden.py --check

echo "== the house: file sizes and what the IK crate compiles =="
# No source file over 800 lines (one algorithm, one file).
long=$(find crates -path '*/src/*' -name '*.rs' -exec wc -l {} + | awk '$2 != "total" && $1 > 800 {print}')
if [ -n "$long" ]; then
    echo "error: source files over 800 lines:" >&2
    echo "$long" >&2
    exit 1
fi
# The algorithms and the math compile no file-format code: no mcap, cdr, zstd, toml or urdf-rs.
for crate in poe-core poe-ik; do
    formats=$(cargo tree -p "$crate" -e normal --prefix none --locked | grep -E '^(mcap|cdr|zstd|zstd-sys|toml|urdf-rs) ' || true)
    if [ -n "$formats" ]; then
        echo "error: $crate depends on file-format crates (they belong in poe-io):" >&2
        echo "$formats" >&2
        exit 1
    fi
done
echo "ok: every file under crates/*/src has at most 800 lines; poe-core and poe-ik depend on no format crate"

echo "== cargo fmt / clippy =="
cargo fmt --all --check
cargo clippy --workspace --all-targets --locked -- -D warnings

echo "== poe-core without std (libm) =="
cargo build -p poe-core --no-default-features --features libm --locked

echo "== fuzz targets still build (cargo-fuzz needs nightly to run them; stable checks them) =="
cargo check --manifest-path fuzz/Cargo.toml --locked --quiet

echo "== cargo test =="
cargo test --workspace --locked

echo "== examples ladder =="
# The Rust steps (examples/examples/NN_name.rs), in order: each checks its own results and exits
# non-zero if a check fails. Sorted by name, so new steps are picked up without editing this loop.
# `cargo test` has built them with the workspace's features under the test profile; this build
# only links their names (`cargo run -p poe-examples` would build every crate a second time,
# with that package's features alone).
cargo build -q --workspace --examples --profile test --locked
for example in examples/examples/*.rs; do
    name=$(basename "$example" .rs)
    echo "-- $name"
    "$target_dir/debug/examples/$name"
done

echo "== Python readers of poe's MCAP files (written by the poe binary) =="
# With the poe binary `cargo test` just built for the CLI's end-to-end tests, the readers plan the
# default SI-PoE scenario and an NR path and read the files back.
poe_bin="$target_dir/debug/poe"
[ -x "$poe_bin" ] || { echo "error: $poe_bin missing: cargo test should have built it" >&2; exit 1; }
POE_BIN="$poe_bin" python3 -m pytest -q tests/python

echo "== the HTML viewer in a real browser (headless Chromium, WebGL by SwiftShader) =="
# poe view's page of the default scenario, screenshotted at t = 0 and t = end: the canvas is not
# blank, the arm moves between the two, the page reports no error (tests/browser). Debian's
# chromium is installed here when missing.
if ! command -v chromium >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -q chromium >/dev/null 2>&1 \
        || { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }
fi
POE_BIN="$poe_bin" python3 -m pytest -q tests/browser

echo "== Python wheel poe_py (built from source, stubtest, pytest) =="
POE_BIN="$poe_bin" bash crates/poe-py/run_tests.sh

echo "== the example-robot-data zoo against Pinocchio (tests/zoo, wheel venv) =="
# Every fixed-base chain of tests/zoo/zoo.toml loaded by poe_py and compared with Pinocchio 4's
# reduced model at seeded configurations (FK, J_s, J_b, RNEA, CRBA, forward dynamics, 1e-9
# relative); a robot poe refuses fails. The venv is run_tests.sh's (POE_PY_VENV, default .venv),
# where the wheel just built is installed; POE_BIN is the CLI for the CLI check.
zoo_py="${POE_PY_VENV:-$PWD/.venv}/bin/python"
"$zoo_py" -m pip install --quiet --disable-pip-version-check "pin==4.1.0" "example-robot-data==6.0.0" "jsonschema>=4.18" "mcap>=1.2" \
    "tomli>=2; python_version < '3.11'"
POE_BIN="$poe_bin" "$zoo_py" -m pytest -q -p no:cacheprovider tests/zoo

echo "== fleets of plans: poe batch, plan_many local and on a local Ray cluster (tests/ray, wheel venv) =="
# 50 generated mixed tasks (nr, si-poe, csa; some infeasible on purpose) through `poe batch`,
# plan_many(executor="local") and plan_many(executor="ray") on ray.init(num_cpus=2): the same
# statuses, messages and bit-identical trajectories; a killed batch resumed on Ray ends with
# the same summary. ray is the wheel's optional extra (poe_py[ray]), installed here.
"$zoo_py" -m pip install --quiet --disable-pip-version-check "ray>=2.9" "pyarrow>=14"
POE_BIN="$poe_bin" "$zoo_py" -m pytest -q -p no:cacheprovider tests/ray

echo "== disk used by this run =="
du -sh "$target_dir" "${POE_PY_VENV:-$PWD/.venv}" fuzz/target 2>/dev/null || true
