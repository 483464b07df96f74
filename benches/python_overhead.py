#!/usr/bin/env python3
"""The wheel's per-call overhead: a single Robot call from Python vs the same library call in Rust.

Usage (a venv with poe_py built in release mode; cargo on PATH):

    python benches/python_overhead.py [--repeat 7] [--rust-bin PATH]

Robot: the built-in Sawyer (7 joints). Inputs: 256 seeded (θ, θ̇, θ̈), θ within the joint limits,
as contiguous float64 (7,) arrays (the common case). Python times each call in a loop cycling
through the inputs (best of --repeat runs of 64 cycles). The Rust side is
`benches/src/bin/py_overhead_rust.rs` (built here with `cargo build --release -p poe-benches
--bin py_overhead_rust` unless --rust-bin is given) on the same inputs, written to a temporary
file: the same `Model` call with a reused `Data`, best of --repeat runs.

The Python figure is net of the benchmark loop itself (`for i ...: f(i % K)` with a lambda that
only indexes its input, printed as `harness`), so `diff` is what the wheel adds to the library
call: the interpreter's call into the extension, argument parsing, dtype/shape/finiteness checks,
the output array and its finiteness check. Prints one line per op:

    overhead <op> <python_ns> <rust_ns> <diff_ns>

and `contract met` when every diff is ≤ 1000 ns (issue 20: ≤ 1 µs above the Rust call for single
(7,) inputs).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

import poe_py

REPO = pathlib.Path(__file__).resolve().parents[1]
K = 256
CYCLES = 64
LIMIT_NS = 1000.0


def cpu_model() -> str:
    """The CPU model (/proc/cpuinfo's "model name", as `lscpu | grep 'Model name'`)."""
    try:
        for line in open("/proc/cpuinfo", encoding="utf-8"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def best_ns(fn, repeat: int) -> float:
    best = float("inf")
    n = CYCLES * K
    for _ in range(repeat):
        t0 = time.perf_counter()
        for i in range(n):
            fn(i % K)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e9


def rust_times(path: pathlib.Path, repeat: int, binary: str | None) -> dict[str, float]:
    if binary is None:
        subprocess.run(
            ["cargo", "build", "-q", "--release", "-p", "poe-benches", "--bin", "py_overhead_rust"], cwd=REPO, check=True
        )
        target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
        binary = str(target / "release" / "py_overhead_rust")
    out = subprocess.run([binary, str(path), str(repeat)], capture_output=True, text=True, check=True).stdout
    return {op: float(ns) for op, ns in (line.split() for line in out.splitlines() if line.strip())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7, help="runs per timing; the best is kept (7)")
    ap.add_argument("--seed", type=int, default=20)
    ap.add_argument("--rust-bin", default=None, help="a built py_overhead_rust (default: build it with cargo)")
    args = ap.parse_args()

    robot = poe_py.Robot.sawyer()
    lim = robot.joint_limits
    rng = np.random.default_rng(args.seed)
    x = np.hstack([rng.uniform(lim["lower"], lim["upper"], size=(K, 7)), rng.uniform(-1, 1, size=(K, 14))])
    q = [np.ascontiguousarray(r[:7]) for r in x]
    qd = [np.ascontiguousarray(r[7:14]) for r in x]
    qdd = [np.ascontiguousarray(r[14:]) for r in x]

    with tempfile.TemporaryDirectory() as d:
        path = pathlib.Path(d) / "inputs.txt"
        np.savetxt(path, x, fmt="%.17g")
        rust = rust_times(path, args.repeat, args.rust_bin)

    r = args.repeat
    harness = best_ns(lambda i: q[i], r)
    ops = {
        "fk_space": lambda i: robot.fk_space(q[i]),
        "jacobian_space": lambda i: robot.jacobian_space(q[i]),
        "jacobian_body": lambda i: robot.jacobian_body(q[i]),
        "rnea": lambda i: robot.rnea(q[i], qd[i], qdd[i]),
        "mass_matrix": lambda i: robot.mass_matrix(q[i]),
    }
    print(f"poe_py {poe_py.__version__}, Sawyer (7 DoF), single (7,) float64 inputs; best of {r} runs")
    print(f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, {os.cpu_count()} logical CPUs ({cpu_model()})")
    print(f"harness {harness:.1f} ns per loop iteration (subtracted from every Python figure)")
    print(f"model_build {rust.get('model_build', float('nan')):.1f} ns (Rust: Model::new + Data::new, what poe_py.mr's cache saves)")
    ok = True
    for op, fn in ops.items():
        py_ns = best_ns(fn, r) - harness
        diff = py_ns - rust[op]
        ok &= diff <= LIMIT_NS
        print(f"overhead {op} {py_ns:.1f} {rust[op]:.1f} {diff:.1f}")
    print("contract met (every diff ≤ 1000 ns)" if ok else "contract NOT met (a diff > 1000 ns)")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
