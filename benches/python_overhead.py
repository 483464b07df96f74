#!/usr/bin/env python3
"""The wheel's per-call overhead: a single Robot call from Python vs the same library call in Rust.

Usage (a venv with poe_py built in release mode; cargo on PATH):

    python benches/python_overhead.py [--repeat 9] [--rust-bin PATH]

Robot: the built-in Sawyer (7 joints). Inputs: 256 seeded (θ, θ̇, θ̈), θ within the joint limits,
as contiguous float64 (7,) arrays (the common case). Python times each call in a loop cycling
through the inputs (64 cycles per run). The Rust side is `benches/src/bin/py_overhead_rust.rs`
(built here with `cargo build --release -p poe-benches --bin py_overhead_rust` unless --rust-bin
is given) on the same inputs, written to a temporary file: the same `Model` call with a reused
`Data`. The two sides are interleaved — --repeat rounds, each one Rust run of every op then one
Python run of every op — on one CPU (this process and the Rust child pinned to the last CPU
where the OS allows it), and each side keeps its best round: on a shared machine whose speed
drifts, both figures then come from the same minutes.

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


def rust_binary(binary: str | None) -> str:
    if binary is None:
        subprocess.run(
            ["cargo", "build", "-q", "--release", "-p", "poe-benches", "--bin", "py_overhead_rust"], cwd=REPO, check=True
        )
        target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
        binary = str(target / "release" / "py_overhead_rust")
    return binary


def rust_times(binary: str, path: pathlib.Path) -> dict[str, float]:
    """One Rust run of every op (the child inherits this process's CPU affinity)."""
    out = subprocess.run([binary, str(path), "1"], capture_output=True, text=True, check=True).stdout
    return {op: float(ns) for op, ns in (line.split() for line in out.splitlines() if line.strip())}


def pin_to_last_cpu() -> str:
    try:
        cpu = max(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}"
    except (AttributeError, OSError):
        return "not pinned"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=9, help="interleaved rounds; each side keeps its best (9)")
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

    binary = rust_binary(args.rust_bin)
    pinned = pin_to_last_cpu()
    r = args.repeat
    ops = {
        "fk_space": lambda i: robot.fk_space(q[i]),
        "jacobian_space": lambda i: robot.jacobian_space(q[i]),
        "jacobian_body": lambda i: robot.jacobian_body(q[i]),
        "rnea": lambda i: robot.rnea(q[i], qd[i], qdd[i]),
        "mass_matrix": lambda i: robot.mass_matrix(q[i]),
    }
    rust: dict[str, float] = {}
    python: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as d:
        path = pathlib.Path(d) / "inputs.txt"
        np.savetxt(path, x, fmt="%.17g")
        for _ in range(r):
            for op, ns in rust_times(binary, path).items():
                rust[op] = min(rust.get(op, float("inf")), ns)
            for op, fn in [("harness", lambda i: q[i]), *ops.items()]:
                python[op] = min(python.get(op, float("inf")), best_ns(fn, 1))
    harness = python["harness"]

    print(f"poe_py {poe_py.__version__}, Sawyer (7 DoF), single (7,) float64 inputs; best of {r} interleaved rounds, {pinned}")
    print(f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, {os.cpu_count()} logical CPUs ({cpu_model()})")
    print(f"harness {harness:.1f} ns per loop iteration (subtracted from every Python figure)")
    print(f"model_build {rust.get('model_build', float('nan')):.1f} ns (Rust: Model::new + Data::new, what poe_py.mr's cache saves)")
    ok = True
    for op in ops:
        py_ns = python[op] - harness
        diff = py_ns - rust[op]
        ok &= diff <= LIMIT_NS
        print(f"overhead {op} {py_ns:.1f} {rust[op]:.1f} {diff:.1f}")
    print("contract met (every diff ≤ 1000 ns)" if ok else "contract NOT met (a diff > 1000 ns)")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
