#!/usr/bin/env bash
# poe vs Pinocchio kernels on real arms, one run (issue #16, item 4):
#
#     bash benches/pinocchio_arms.sh            [ONLY=name,name ROUNDS=5 MS=300]
#
# For the built-in Sawyer and then every arm of benches/arms.tsv (example-robot-data 6.0.0,
# installed in compare_pinocchio.sh's venv), runs benches/compare_pinocchio.sh with
# POE_MODEL=urdf: poe loads the URDF from the arm's base to its tip with every other joint locked
# at 0, Pinocchio's model of the same URDF is reduced the same way, both are checked to agree to
# 1e-9 on FK, Jacobians, RNEA, CRBA and ABA, and then timed in alternating rounds on one core.
# Prints one markdown table on stdout: per arm and op, poe ns, Pinocchio ns and poe/Pinocchio,
# each ratio from the two timers run side by side. An arm whose check fails is listed with the
# reason and not timed. The machine's CPU model is printed with the table.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WORK=${WORK:-$ROOT/target/compare-pinocchio}
export WORK ROUNDS=${ROUNDS:-5} MS=${MS:-300}
ONLY=${ONLY:-}
OUT=$WORK/arms
mkdir -p "$OUT"

# The Sawyer first: it also creates the venv; then example-robot-data into it.
bash "$ROOT/benches/compare_pinocchio.sh" > "$OUT/sawyer.txt" 2> "$OUT/sawyer.log"
PY=$WORK/venv/bin/python
if ! "$PY" -m pip show -q example-robot-data >/dev/null 2>&1; then
  "$PY" -m pip install -q example-robot-data==6.0.0 >&2
fi
ROBOTS=$("$PY" -c 'import importlib.metadata as m; print(m.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))')

names=(sawyer)
while IFS=$'\t' read -r name urdf base tip; do
  case $name in '#'* | '') continue ;; esac
  if [ -n "$ONLY" ] && ! [[ ",$ONLY," == *",$name,"* ]]; then continue; fi
  names+=("$name")
  echo "pinocchio_arms: $name ($urdf, $base -> $tip)" >&2
  if ! URDF=$ROBOTS/$urdf TOOL_FRAME=$tip BASE=$base POE_MODEL=urdf \
    bash "$ROOT/benches/compare_pinocchio.sh" > "$OUT/$name.txt" 2> "$OUT/$name.log"; then
    grep -m1 'error' "$OUT/$name.log" > "$OUT/$name.failed" || echo "failed" > "$OUT/$name.failed"
  else
    rm -f "$OUT/$name.failed"
  fi
done < "$ROOT/benches/arms.tsv"

cpu=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
echo "poe vs Pinocchio $(sed -n 's/.*Pinocchio \([0-9.]*\) .*/\1/p' "$OUT/sawyer.log" | head -1), $cpu, $(nproc) cores, $(date -u +%F); ns per call (poe / Pinocchio = ratio)"
echo
echo "| arm | DoF | fk | jacobian | rnea | crba | aba |"
echo "|---|---|---|---|---|---|---|"
for name in "${names[@]}"; do
  if [ -f "$OUT/$name.failed" ]; then
    echo "| $name | | not timed: $(cat "$OUT/$name.failed") | | | | |"
    continue
  fi
  dof=$(sed -n 's/.*dof \([0-9]*\).*/\1/p' "$OUT/$name.log" | head -1)
  row="| $name | $dof |"
  for op in fk jacobian rnea crba aba; do
    row+=$(awk -v o="$op" '$1 == "ratio" && $2 == o {printf " %.0f / %.0f = %.2f |", $3, $4, $5}' "$OUT/$name.txt")
  done
  echo "$row"
done
