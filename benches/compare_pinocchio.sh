#!/usr/bin/env bash
# poe vs Pinocchio on the same Sawyer, same machine, one run. One command:
#
#     bash benches/compare_pinocchio.sh
#
# It installs Pinocchio's pip wheel (and the cmeel Eigen headers) into a venv, builds a C++ timer
# against the wheel's headers and poe's timer in release, checks that both compute the same FK,
# Jacobians, RNEA torques, CRBA mass matrix and ABA accelerations to 1e-9, then times them in
# alternating rounds and prints, on stdout, the machine and one line per operation:
#
#     cpu <lscpu model name> (family F, model M, AVX-512|AVX2) | <cores> cores | <date>
#     ratio <op> <poe_ns> <pinocchio_ns> <poe/pin>
#     instructions <op> <poe> <pinocchio> <poe/pin>        (with valgrind; COUNT=0 skips)
#
# op in fk, jacobian, jacobian_body, rnea, crba, aba. `instructions` are per call, counted by
# callgrind inside the timers' call_<op> functions only (`count` mode, N=COUNT_CALLS calls):
# repeatable on a shared machine and independent of the CPU's clock, unlike the wall-clock
# ratios. Everything else (versions, flags, the check table) goes to stderr.
#
# Settings (environment variables):
#   ROUNDS=7        alternating rounds (poe first in odd rounds, Pinocchio first in even ones);
#                   each figure is the median over rounds of each process's median
#   MS=300          timing per op per process, in ms (21 batches)
#   COUNT=1  COUNT_CALLS=1000   instruction counts with callgrind (skipped without valgrind; on
#                   a CPU with AVX-512, which valgrind cannot decode, of x86-64-v3 builds)
#   MODEL=auto      auto: assets/sawyer.urdf through Pinocchio's URDF parser if it exists, else
#                   the joint tree poe_timer writes from poe's numbers; or `urdf` / `poe`
#   URDF=assets/sawyer.urdf   TOOL_FRAME=tool   the URDF and the name of poe's tool frame in it
#   POE_MODEL=builtin   builtin: poe times its built-in Sawyer (against $URDF on Pinocchio's
#                   side); urdf: poe loads $URDF itself, from $BASE (default: the URDF's root)
#                   to the tip link $TOOL_FRAME, with every other joint locked at 0, and
#                   Pinocchio's model of $URDF is reduced the same way (pin_dump_urdf.py
#                   --reduce): any serial arm, e.g. benches/pinocchio_arms.sh's zoo
#   PIN_VARIANT=header   header: Pinocchio's templates compiled into the timer with the flags
#                   below (default); lib: call the wheel's precompiled libpinocchio_default.so
#                   (its own flags; the timer then is built without -march=native, for ABI)
#   PIN_VERSION=4.1.0  EIGEN_VERSION=3.4.1 (cmeel-eigen)   CXX=g++
#   WORK=target/compare-pinocchio   venv, builds and run files (poe's timer builds in
#                   $WORK/cargo so the shared target dir is not invalidated by RUSTFLAGS)
#
# Flags: Pinocchio  -std=c++17 -O3 -march=native -DNDEBUG (+ the wheel's Boost defines);
#        poe        cargo --release (opt-level 3, thin LTO, 1 codegen unit) -C target-cpu=native.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WORK=${WORK:-$ROOT/target/compare-pinocchio}
ROUNDS=${ROUNDS:-7}
COUNT=${COUNT:-1}
COUNT_CALLS=${COUNT_CALLS:-1000}
MS=${MS:-300}
MODEL=${MODEL:-auto}
URDF=${URDF:-$ROOT/assets/sawyer.urdf}
TOOL_FRAME=${TOOL_FRAME:-tool}
POE_MODEL=${POE_MODEL:-builtin}
BASE=${BASE:-}
PIN_VARIANT=${PIN_VARIANT:-header}
PIN_VERSION=${PIN_VERSION:-4.1.0}
EIGEN_VERSION=${EIGEN_VERSION:-3.4.1}
CXX=${CXX:-g++}
CXXFLAGS_PIN="-std=c++17 -O3 -march=native -DNDEBUG"
RUSTFLAGS_POE="-C target-cpu=native"

log() { echo "compare_pinocchio: $*" >&2; }
die() { log "error: $*"; exit 1; }

mkdir -p "$WORK/run"
RUN=$WORK/run

# ---- 1. Pinocchio's wheel ---------------------------------------------------------------------
VENV=$WORK/venv
PY=$VENV/bin/python
if ! [ -x "$PY" ]; then
  log "creating venv $VENV"
  python3 -m venv "$VENV"
fi
if ! "$PY" -c "import pinocchio, sys; sys.exit(pinocchio.__version__ != '$PIN_VERSION')" 2>/dev/null \
  || ! "$PY" -m pip show -q cmeel-eigen >/dev/null 2>&1; then
  log "pip install pin==$PIN_VERSION cmeel-eigen==$EIGEN_VERSION"
  "$PY" -m pip install -q "pin==$PIN_VERSION" "cmeel-eigen==$EIGEN_VERSION" >&2
fi
SITE=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
PREFIX=$SITE/cmeel.prefix
[ -f "$PREFIX/include/pinocchio/config.hpp" ] || die "no Pinocchio headers under $PREFIX"
EIGEN_INC=$PREFIX/include/eigen3
if ! [ -f "$EIGEN_INC/Eigen/Core" ]; then
  # cmeel-eigen normally provides them; fall back to Debian's package.
  if ! [ -f /usr/include/eigen3/Eigen/Core ]; then
    log "apt-get install libeigen3-dev"
    (apt-get update -qq && apt-get install -y -qq libeigen3-dev) >&2
  fi
  EIGEN_INC=/usr/include/eigen3
fi

# ---- 2. the C++ timer -------------------------------------------------------------------------
PIN_DEFS="-DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30"
PIN_DEFS+=" -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12"
SRC=$ROOT/benches/cpp/pin_timer.cpp
if [ "$PIN_VARIANT" = lib ]; then
  CXXFLAGS_PIN="-std=c++17 -O3 -DNDEBUG"
  BUILD_CMD=("$CXX" $CXXFLAGS_PIN $PIN_DEFS -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
    -I"$PREFIX/include" -I"$EIGEN_INC" "$SRC" -o "$WORK/pin_timer_lib"
    -L"$PREFIX/lib" -lpinocchio_default -Wl,-rpath,"$PREFIX/lib")
  PIN_TIMER=$WORK/pin_timer_lib
else
  BUILD_CMD=("$CXX" $CXXFLAGS_PIN $PIN_DEFS -I"$PREFIX/include" -I"$EIGEN_INC" "$SRC"
    -o "$WORK/pin_timer")
  PIN_TIMER=$WORK/pin_timer
fi
STAMP="$PIN_TIMER.cmd"
WANT="$(printf '%q ' "${BUILD_CMD[@]}") $(sha256sum "$SRC" | cut -c1-16)"
if ! [ -x "$PIN_TIMER" ] || [ "$(cat "$STAMP" 2>/dev/null)" != "$WANT" ]; then
  log "building the Pinocchio timer ($CXX $CXXFLAGS_PIN; takes 1-2 min; log $PIN_TIMER.log)"
  if ! "${BUILD_CMD[@]}" > "$PIN_TIMER.log" 2>&1; then
    grep -E 'error' "$PIN_TIMER.log" | head -20 >&2
    die "the Pinocchio timer did not build (see $PIN_TIMER.log)"
  fi
  echo "$WANT" > "$STAMP"
fi

# ---- 3. poe's timer ---------------------------------------------------------------------------
log "building poe_timer (cargo --release, RUSTFLAGS=$RUSTFLAGS_POE, target dir $WORK/cargo)"
(cd "$ROOT" && CARGO_TARGET_DIR=$WORK/cargo RUSTFLAGS=$RUSTFLAGS_POE \
  cargo build --quiet --release -p poe-benches --bin poe_timer) >&2
POE_TIMER=$WORK/cargo/release/poe_timer

# ---- 4. the same model and inputs on both sides, checked --------------------------------------
REDUCE=()
case $POE_MODEL in
  builtin) unset POE_TIMER_URDF POE_TIMER_BASE POE_TIMER_TIP ;;
  urdf)
    [ -f "$URDF" ] || die "POE_MODEL=urdf needs URDF= a file (got $URDF)"
    export POE_TIMER_URDF=$URDF POE_TIMER_BASE=$BASE POE_TIMER_TIP=$TOOL_FRAME
    MODEL=urdf
    REDUCE=(--reduce)
    log "poe's model: $URDF from ${BASE:-its root} to $TOOL_FRAME"
    ;;
  *) die "POE_MODEL must be builtin or urdf" ;;
esac
"$POE_TIMER" dump "$RUN"
"$POE_TIMER" check "$RUN"
case $MODEL in
  auto) if [ -f "$URDF" ]; then MODEL=urdf; else MODEL=poe; fi ;;
  urdf | poe) ;;
  *) die "MODEL must be auto, urdf or poe" ;;
esac
if [ "$MODEL" = urdf ]; then
  [ -f "$URDF" ] || die "no URDF at $URDF"
  "$PY" "$ROOT/benches/pin_dump_urdf.py" "$URDF" "$TOOL_FRAME" "$RUN/pin_model.txt" ${REDUCE[@]+"${REDUCE[@]}"}
  PIN_MODEL=$RUN/pin_model.txt
  log "model: $URDF through Pinocchio's URDF parser (tool frame '$TOOL_FRAME')"
else
  PIN_MODEL=$RUN/poe_model.txt
  log "model: joint tree from poe's numbers ($PIN_MODEL)$([ -f "$URDF" ] || echo "; no URDF at $URDF")"
fi

log "check at $(head -1 "$RUN/poe_values.txt" | cut -d' ' -f3) configurations (tolerance 1e-9, relative to max(1, |pin|)):"
if ! "$PIN_TIMER" check "$PIN_MODEL" "$RUN/inputs.txt" "$RUN/poe_values.txt" >&2; then
  die "poe and Pinocchio disagree (table above): no timing"
fi

# ---- 5. interleaved timing --------------------------------------------------------------------
PIN_CMD=("$PIN_TIMER" time "$PIN_MODEL" "$RUN/inputs.txt" "$MS")
POE_CMD=("$POE_TIMER" time "$RUN" "$MS")
if command -v taskset >/dev/null && [ "$(nproc)" -ge 2 ]; then
  PIN_CMD=(taskset -c 1 "${PIN_CMD[@]}")
  POE_CMD=(taskset -c 1 "${POE_CMD[@]}")
fi
: > "$RUN/times.txt"
log "timing: $ROUNDS rounds x $MS ms per op per side"
for r in $(seq 1 "$ROUNDS"); do
  if [ $((r % 2)) = 1 ]; then order="poe pin"; else order="pin poe"; fi
  for side in $order; do
    if [ "$side" = poe ]; then "${POE_CMD[@]}"; else "${PIN_CMD[@]}"; fi |
      sed "s/^/$side $r /" >> "$RUN/times.txt"
  done
done

median() { sort -g | awk '{v[NR]=$1} END {print (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2)}'; }
med() { awk -v s="$1" -v o="$2" '$1==s && $3==o {print $4}' "$RUN/times.txt" | median; }

rustv=$(rustc --version)
cpu=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
# The model name alone does not tell one EPYC generation from the next: add family and model,
# and whether the CPU has AVX-512.
fam=$(lscpu | sed -n 's/^CPU family: *//p' | head -1)
mdl=$(lscpu | sed -n 's/^Model: *//p' | head -1)
grep -qw avx512f /proc/cpuinfo 2>/dev/null && simd=AVX-512 || simd=AVX2
[ -n "$fam" ] && cpu="$cpu (family $fam, model $mdl, $simd)"
log "machine: $cpu, $(nproc) cores; $rustv; Pinocchio $PIN_VERSION ($PIN_VARIANT, $CXX $($CXX -dumpversion) $CXXFLAGS_PIN); poe RUSTFLAGS=$RUSTFLAGS_POE"
OPS="fk jacobian jacobian_body rnea crba aba"
echo "cpu $cpu | $(nproc) cores | $(date -u +%F)"
for op in $OPS; do
  a=$(med poe $op)
  b=$(med pin $op)
  awk -v o=$op -v a="$a" -v b="$b" 'BEGIN {printf "ratio %s %.1f %.1f %.3f\n", o, a, b, a/b}'
done

# ---- 6. instruction counts (callgrind) ---------------------------------------------------------
if [ "$COUNT" = 1 ] && command -v valgrind >/dev/null; then
  log "instruction counts: callgrind, $COUNT_CALLS calls per op, counted inside call_<op> only"
  # valgrind (3.19 here) cannot decode AVX-512: on a CPU that has it, -march=native code would
  # stop callgrind, so both timers are rebuilt for x86-64-v3 (AVX2 + FMA) just for the counts.
  if grep -qw avx512f /proc/cpuinfo 2>/dev/null && [[ "$CXXFLAGS_PIN $RUSTFLAGS_POE" == *native* ]]; then
    log "this CPU has AVX-512: counting x86-64-v3 builds of both timers (the timings above are native)"
    if [ "$PIN_VARIANT" != lib ]; then
      V3_CMD=("$CXX" ${CXXFLAGS_PIN/-march=native/-march=x86-64-v3} $PIN_DEFS -I"$PREFIX/include" -I"$EIGEN_INC"
        "$SRC" -o "$WORK/pin_timer_v3")
      V3_STAMP=$WORK/pin_timer_v3.cmd
      V3_WANT="$(printf '%q ' "${V3_CMD[@]}") $(sha256sum "$SRC" | cut -c1-16)"
      if ! [ -x "$WORK/pin_timer_v3" ] || [ "$(cat "$V3_STAMP" 2>/dev/null)" != "$V3_WANT" ]; then
        log "building the x86-64-v3 Pinocchio timer for the counts (1-2 min)"
        "${V3_CMD[@]}" > "$WORK/pin_timer_v3.log" 2>&1 || die "the x86-64-v3 Pinocchio timer did not build"
        echo "$V3_WANT" > "$V3_STAMP"
      fi
      PIN_TIMER=$WORK/pin_timer_v3
    fi
    log "building the x86-64-v3 poe_timer for the counts (target dir $WORK/cargo-v3)"
    (cd "$ROOT" && CARGO_TARGET_DIR=$WORK/cargo-v3 RUSTFLAGS="-C target-cpu=x86-64-v3" \
      cargo build --quiet --release -p poe-benches --bin poe_timer) >&2
    POE_TIMER=$WORK/cargo-v3/release/poe_timer
  fi
  ir() { # ir <out-file> <command...>: instructions collected by callgrind
    local out=$1; shift
    valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect="*call_${OP}*" "$@" \
      > /dev/null 2>&1 || die "callgrind failed on: $*"
    sed -n 's/^summary: *//p; s/^totals: *//p' "$out" | head -1 | awk '{print $1}'
  }
  for OP in $OPS; do
    a=$(ir "$RUN/cg.poe.$OP" "$POE_TIMER" count "$RUN" "$OP" "$COUNT_CALLS")
    b=$(ir "$RUN/cg.pin.$OP" "$PIN_TIMER" count "$PIN_MODEL" "$RUN/inputs.txt" "$OP" "$COUNT_CALLS")
    awk -v o="$OP" -v a="$a" -v b="$b" -v n="$COUNT_CALLS" \
      'BEGIN {printf "instructions %s %.0f %.0f %.3f\n", o, a/n, b/n, a/b}'
  done
fi
