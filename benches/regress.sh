#!/usr/bin/env bash
# Performance regression check on a fast subset of the criterion benches.
#
#     bash benches/regress.sh save     # record the baseline (e.g. on main, before a change)
#     bash benches/regress.sh          # after the change: compare, exit 1 on a slowdown
#
# Each mode runs the subset RUNS times. `save` passes `--save-baseline $BASELINE` to criterion
# (so `cargo bench -p poe-benches --bench core -- --baseline $BASELINE` also works by hand) and
# keeps each run's estimates; `check` passes `--baseline-lenient $BASELINE` (criterion prints its own
# change report) and keeps each run's estimates too. Then, per benchmark:
#   base = median over the saved runs of criterion's median time, cur = the same for this check;
#   it is a REGRESSION when cur > base · (1 + THRESHOLD/100) AND the fastest current run is
#   slower than the slowest baseline run (the run-to-run ranges do not overlap: noise-aware).
# Exit status: 0 no regression, 1 regression(s), 2 usage error or no baseline saved.
#
# Settings (environment variables):
#   BASELINE=regress   THRESHOLD=10 (%)   RUNS=3
#   BENCH=core|ik|si_poe   FILTER (criterion regex on "<group>/<case>"; per family by default:
#     core '/(sawyer|chain16)$', ik '^ik/', si_poe '^si_poe/' — the default scenario's four modes)
#   WARMUP=0.5 MEASURE=1   (seconds per benchmark per run)
# The machine is shared: run save and check under similar load, and never from a test suite;
# these are timings, not assertions (.ci/run does not call this script).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
MODE=${1:-check}
BASELINE=${BASELINE:-regress}
THRESHOLD=${THRESHOLD:-10}
RUNS=${RUNS:-3}
BENCH=${BENCH:-core}
case $BENCH in
  ik) default_filter='^ik/' ;;
  si_poe) default_filter='^si_poe/' ;;
  *) default_filter='/(sawyer|chain16)$' ;;
esac
FILTER=${FILTER:-$default_filter}
WARMUP=${WARMUP:-0.5}
MEASURE=${MEASURE:-1}
CRIT=${CRITERION_HOME:-${CARGO_TARGET_DIR:-$ROOT/target}/criterion}
STORE=$CRIT/.regress

case $MODE in
  save) label=$BASELINE; crit_args=(--save-baseline "$BASELINE") ;;
  check)
    label=current
    if ! [ -d "$STORE/$BASELINE" ]; then
      echo "regress: no baseline '$BASELINE' saved; run: bash benches/regress.sh save" >&2
      exit 2
    fi
    crit_args=(--baseline-lenient "$BASELINE")
    ;;
  *) echo "usage: regress.sh [save|check]" >&2; exit 2 ;;
esac

cd "$ROOT"
echo "regress: building the $BENCH bench" >&2
cargo bench -p poe-benches --bench "$BENCH" --no-run --quiet >&2
rm -rf "${STORE:?}/$label"
for r in $(seq 1 "$RUNS"); do
  echo "regress: $MODE run $r/$RUNS ($BENCH, filter $FILTER)" >&2
  marker=$(mktemp)
  cargo bench -p poe-benches --bench "$BENCH" --quiet -- \
    --warm-up-time "$WARMUP" --measurement-time "$MEASURE" --nresamples 10000 \
    "${crit_args[@]}" "$FILTER" >&2
  # Keep this run's estimates: every new/benchmark.json written since the marker.
  find "$CRIT" -path '*/new/benchmark.json' -newer "$marker" -print0 |
    while IFS= read -r -d '' f; do
      d=$(dirname "$f")
      id=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["full_id"])' "$f")
      mkdir -p "$STORE/$label/r$r/$id"
      cp "$d/estimates.json" "$STORE/$label/r$r/$id/estimates.json"
    done
  rm -f "$marker"
done

if [ "$MODE" = save ]; then
  n=$(find "$STORE/$BASELINE/r1" -name estimates.json | wc -l)
  echo "regress: saved baseline '$BASELINE': $n benchmarks x $RUNS runs in $STORE/$BASELINE" >&2
  exit 0
fi

python3 - "$STORE/$BASELINE" "$STORE/current" "$THRESHOLD" <<'EOF'
import json, os, statistics, sys

base_dir, cur_dir, threshold = sys.argv[1], sys.argv[2], float(sys.argv[3])

def load(root):
    runs = {}
    for run in sorted(os.listdir(root)):
        for dirpath, _, files in os.walk(os.path.join(root, run)):
            if "estimates.json" in files:
                bench = os.path.relpath(dirpath, os.path.join(root, run))
                est = json.load(open(os.path.join(dirpath, "estimates.json")))
                runs.setdefault(bench, []).append(est["median"]["point_estimate"])
    return runs

base, cur = load(base_dir), load(cur_dir)
bad = 0
print(f"{'benchmark':32} {'base ns':>10} {'now ns':>10} {'change':>8}  verdict (threshold {threshold:g} %)")
for bench in sorted(cur):
    if bench not in base:
        print(f"{bench:32} {'-':>10} {statistics.median(cur[bench]):10.1f} {'':>8}  new (no baseline)")
        continue
    b, c = statistics.median(base[bench]), statistics.median(cur[bench])
    change = 100.0 * (c / b - 1.0)
    if change > threshold and min(cur[bench]) > max(base[bench]):
        verdict = "REGRESSION"
        bad += 1
    elif change > threshold:
        verdict = "slower, within noise (run ranges overlap)"
    elif change < -threshold and max(cur[bench]) < min(base[bench]):
        verdict = "faster"
    else:
        verdict = "ok"
    print(f"{bench:32} {b:10.1f} {c:10.1f} {change:+7.1f}%  {verdict}")
missing = sorted(set(base) - set(cur))
if missing:
    print("not run this time:", ", ".join(missing))
print(f"regress: {bad} regression(s)")
sys.exit(1 if bad else 0)
EOF
