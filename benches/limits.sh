#!/usr/bin/env bash
# What a request at poe's size limits costs (#14): wall time and peak memory of the release `poe`
# binary for tasks near --max-samples, --max-obstacles and --max-control-points, one run each.
# Prints a Markdown table for benches/README.md (with lscpu's model name).
#
#   bash benches/limits.sh            # builds target/release/poe first
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q --release -p poe-cli --locked
poe="${CARGO_TARGET_DIR:-$PWD/target}/release/poe"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
echo
echo "| request | samples | wall [s] | peak RSS [MB] | output [MB] |"
echo "|---|---|---|---|---|"
measure() { # label, output file or "", poe args...
    local label=$1 out=$2
    shift 2
    local t
    t=$( { /usr/bin/time -f "%e %M" "$poe" "$@" -q --json > "$work/out.json"; } 2>&1 | tail -1)
    local samples
    samples=$(python3 -c "import json,sys; print(json.load(open('$work/out.json'))['samples'])")
    local size="–"
    if [ -n "$out" ]; then size=$(python3 -c "import os; print(f'{os.path.getsize(\"$out\")/1e6:.1f}')"); rm -f "$out"; fi
    read -r wall rss <<< "$t"
    echo "| $label | $samples | $wall | $(( rss / 1024 )) | $size |"
}
line=(--to 0.85,0.25,0.45 --start-joints 0,-0.3,0,0.6,0,-0.3,0)
for n in 10000 100000 250000; do
    dt=$(python3 -c "print(10/($n-1))")
    measure "nr, line, $n samples" "" plan "${line[@]}" --duration 10 --dt "$dt"
    measure "nr, line, $n samples, -o FILE.mcap" "$work/p.mcap" plan "${line[@]}" --duration 10 --dt "$dt" -o "$work/p.mcap"
done
measure "si-poe default scenario (3 spheres), dt 0.1" "" plan --method si-poe
measure "si-poe default scenario (3 spheres), dt 0.02" "" plan --method si-poe --dt 0.02
# Obstacles: the default scenario's path with k extra spheres far from the arm (each is checked).
for k in 100 1000; do
    python3 - "$work/obs.toml" "$k" <<'PY'
import sys
path, k = sys.argv[1], int(sys.argv[2])
spheres = open("assets/scenarios/thesis_spheres.toml").read()
far = "".join(f"[[obstacle]]\nshape = \"sphere\"\ncenter = [{5 + i % 10}, {i // 10 % 10}, {i // 100}]\nradius = 0.1\n" for i in range(k))
open(path, "w").write(spheres + far)
PY
    measure "si-poe default path, $((k + 3)) obstacles" "" plan --method si-poe --path assets/scenarios/thesis_path.toml \
        --obstacles "$work/obs.toml" --max-obstacles 2000
done
# Control points: a Bézier path with k points (all but the first at one place).
for k in 10 100 1000; do
    python3 - "$work/cp.toml" "$k" <<'PY'
import sys
path, k = sys.argv[1], int(sys.argv[2])
pts = ", ".join(["[0.986, 0.1517, 0.317]"] + ["[0.9, 0.3, 0.45]"] * (k - 1))
open(path, "w").write(f"duration = 10.0\ndt = 0.01\n[bezier]\ncontrol_points = [{pts}]\n")
PY
    measure "nr, Bézier of $k control points" "" plan --path "$work/cp.toml" --max-control-points 1000
done
