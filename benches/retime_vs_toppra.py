"""poe's TOPP-RA beside the `toppra` package on identical inputs (issue #18, item 4; so far the
demo Bézier only).

    python benches/retime_vs_toppra.py        # needs numpy, scipy and toppra (pip install toppra)

Runs `cargo run --release -p poe-ik --example retime_demo -- WAYPOINTS.csv`, which writes the NR
plan of assets/paths/bezier_demo.toml (1001 joint positions, each with the chord-length path
parameter s poe gives it) and prints poe's durations and median times. The same knots become the
*same* path for toppra: a cubic spline in s ∈ [0, 1] clamped to the end slopes poe uses (the
parabola through the three end waypoints), so both interpolate one cubic spline. Same grid (201 points), same limits (the Sawyer's velocity limits, 10 rad/s²),
the same discretization (collocation: the limits at each grid point on (s̈_i, ṡ_i²)). toppra's
time is `compute_parameterization` (its two passes; the constraint setup is inside it too) with
its default solver; poe's is `toppra()` (constraint rows and both passes). Prints both durations
and times and exits 1 if the durations differ by more than 1 %.
"""

from __future__ import annotations

import importlib.metadata
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import toppra
import toppra.algorithm as algo
import toppra.constraint as constraint

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The Sawyer's velocity limits (crates/poe-core/src/robots.rs, the official URDF's).
VLIM = np.array([1.74, 1.328, 1.957, 1.957, 3.485, 3.485, 4.545])
ALIM = 10.0
GRID = 201


def end_slopes(s: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    def slope(k: int, near: int, far: int) -> np.ndarray:
        h1, h2 = s[near] - s[k], s[far] - s[k]
        return ((q[near] - q[k]) * h2 * h2 - (q[far] - q[k]) * h1 * h1) / (h1 * h2 * (h2 - h1))

    n = len(s)
    return slope(0, 1, 2), slope(n - 1, n - 2, n - 3)


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        csv = pathlib.Path(tmp) / "waypoints.csv"
        out = subprocess.run(
            ["cargo", "run", "-q", "--release", "-p", "poe-ik", "--example", "retime_demo", "--", str(csv)],
            cwd=ROOT, check=True, capture_output=True, text=True,
        ).stdout
        poe = json.loads(out.strip().splitlines()[-1])
        knots = np.loadtxt(csv, delimiter=",")
    s, q = knots[:, 0], knots[:, 1:]
    d0, dn = end_slopes(s, q)
    path = toppra.SplineInterpolator(s, q, bc_type=((1, d0), (1, dn)))
    n = q.shape[1]
    cons = [
        constraint.JointVelocityConstraint(np.vstack([-VLIM, VLIM]).T),
        constraint.JointAccelerationConstraint(
            np.vstack([-ALIM * np.ones(n), ALIM * np.ones(n)]).T,
            discretization_scheme=constraint.DiscretizationType.Collocation,
        ),
    ]
    inst = algo.TOPPRA(cons, path, gridpoints=np.linspace(0.0, 1.0, GRID), parametrizer="ParametrizeConstAccel")
    times = []
    for _ in range(11):
        t0 = time.perf_counter()
        inst.compute_parameterization(0.0, 0.0)
        times.append(time.perf_counter() - t0)
    duration = inst.compute_trajectory(0.0, 0.0).duration
    ms = float(np.median(times)) * 1e3
    ours, ours_ms = poe["velocity_acceleration_duration_s"], poe["velocity_acceleration_median_ms"]
    rel = abs(ours - duration) / duration
    print(f"demo Bézier, {len(q)} waypoints, {GRID} grid points, velocity + acceleration limits (collocation):")
    version = importlib.metadata.version("toppra")
    print(f"  toppra {version}: {duration:.6f} s in {ms:.2f} ms")
    print(f"  poe: {ours:.6f} s in {ours_ms:.3f} ms (durations differ by {rel:.2e}; {ms / ours_ms:.0f}x faster)")
    torque_s, torque_ms = poe["with_torque_duration_s"], poe["with_torque_median_ms"]
    print(f"  poe with the effort limits too: {torque_s:.6f} s in {torque_ms:.3f} ms")
    return 0 if rel <= 0.01 else 1


if __name__ == "__main__":
    sys.exit(main())
