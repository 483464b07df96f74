#!/usr/bin/env bash
# IK sweeps on the example-robot-data arms beside the Sawyer, one run (issue #16, item 4):
#
#     bash benches/ik_arms.sh [ik_arms options: --count N --repeat R --threads T --only A,B]
#
# Finds example-robot-data's robots/ directory from the pip package installed in $PY's
# environment (default: python3; example-robot-data 6.0.0), builds benches/src/bin/ik_arms.rs
# in release and runs it. See that file for what is measured.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PY=${PY:-python3}
ROBOTS=$("$PY" -c 'import importlib.metadata as m; print(m.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))')
[ -d "$ROBOTS" ] || { echo "ik_arms.sh: no example-robot-data robots/ at $ROBOTS (pip install example-robot-data==6.0.0)" >&2; exit 1; }
cd "$ROOT"
cargo run --quiet --release -p poe-benches --bin ik_arms -- --robots "$ROBOTS" "$@"
