"""poe's TOPP-RA beside the `toppra` package on identical inputs (issue #18, item 4).

    python benches/retime_vs_toppra.py   # needs numpy, scipy, toppra, modern_robotics and poe_py

Runs `cargo run --release -p poe-ik --example retime_demo -- DIR`, which writes the comparison
set — the NR plan of assets/paths/bezier_demo.toml, the dissertation's line
(assets/paths/thesis_line.toml), the SI-PoE plan round the thesis's three spheres and 10 random
NR lines — as knots (each waypoint with the chord-length path parameter s poe gives it), poe's
torque-limited profile, and poe's durations and median times. The same knots become the *same*
path for toppra: a cubic spline in s ∈ [0, 1] clamped to the end slopes poe uses (the parabola
through the three end waypoints). Same grid (201 points), same limits (the Sawyer's velocity
limits, 10 rad/s², and with torques 0.6 of its effort limits), the same discretization (collocation:
the limits at each grid point on (s̈_i, ṡ_i²)). toppra's torques come from
modern_robotics.InverseDynamics on the Sawyer's MR form (poe_py.Robot.sawyer().to_mr()).

Timed: toppra's `compute_parameterization` (its two passes, constraint setup inside) with its
default solver; poe's `toppra()` (constraint rows and both passes), and poe's whole stage
(`toppra()` then the jerk stage at one stored sample per waypoint). Medians of 11 (toppra) and
101 (poe) runs.

Checked independently of poe: every limit at every grid point of poe's torque-limited profile —
θ̇ = θ′ṡ and θ̈ = θ′s̈ + θ″ṡ² from toppra's spline, τ by modern_robotics.InverseDynamics — to
1e-9 relative (velocity, acceleration) and 1e-6 (torque: MR's NearZero cutoff). Exits 1 if a
duration differs from toppra's by more than 1 % or a check fails.
"""

from __future__ import annotations

import importlib.metadata
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import modern_robotics as mr
import numpy as np
import toppra
import toppra.algorithm as algo
import toppra.constraint as constraint

import poe_py

ROOT = pathlib.Path(__file__).resolve().parents[1]
SAWYER = poe_py.Robot.sawyer()
LIMITS = SAWYER.joint_limits
VLIM = np.asarray(LIMITS["velocity"], dtype=float)
EFFORT_SCALE = 0.6  # as the example: at 1 the effort limits bind on none of these paths
TLIM = EFFORT_SCALE * np.asarray(LIMITS["effort"], dtype=float)
ALIM = 10.0
GRID = 201
MLIST, GLIST, SLIST = SAWYER.to_mr()
GRAVITY = np.array([0.0, 0.0, -9.81])


def inverse_dynamics(q, qd, qdd):
    return mr.InverseDynamics(q, qd, qdd, GRAVITY, np.zeros(6), MLIST, GLIST, SLIST)


def end_slopes(s: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    def slope(k: int, near: int, far: int) -> np.ndarray:
        h1, h2 = s[near] - s[k], s[far] - s[k]
        return ((q[near] - q[k]) * h2 * h2 - (q[far] - q[k]) * h1 * h1) / (h1 * h2 * (h2 - h1))

    n = len(s)
    return slope(0, 1, 2), slope(n - 1, n - 2, n - 3)


def toppra_run(path, n: int, torque: bool) -> tuple[float, float]:
    collocation = constraint.DiscretizationType.Collocation
    cons = [
        constraint.JointVelocityConstraint(np.vstack([-VLIM, VLIM]).T),
        constraint.JointAccelerationConstraint(
            np.vstack([-ALIM * np.ones(n), ALIM * np.ones(n)]).T, discretization_scheme=collocation
        ),
    ]
    if torque:
        cons.append(
            constraint.JointTorqueConstraint(
                inverse_dynamics, np.vstack([-TLIM, TLIM]).T, np.zeros(n), discretization_scheme=collocation
            )
        )
    inst = algo.TOPPRA(cons, path, gridpoints=np.linspace(0.0, 1.0, GRID), parametrizer="ParametrizeConstAccel")
    times = []
    for _ in range(11):
        t0 = time.perf_counter()
        inst.compute_parameterization(0.0, 0.0)
        times.append(time.perf_counter() - t0)
    trajectory = inst.compute_trajectory(0.0, 0.0)
    return (None if trajectory is None else trajectory.duration), float(np.median(times)) * 1e3


def check_profile(path, profile: np.ndarray) -> tuple[float, float]:
    """The largest velocity/acceleration ratio and the largest torque ratio of poe's profile at
    its grid points (independent evaluation)."""
    kinematic, torque = 0.0, 0.0
    for i, (s, x, u) in enumerate(profile):
        dq, ddq = path(s, 1), path(s, 2)
        sd = np.sqrt(max(x, 0.0))
        kinematic = max(kinematic, float(np.max(np.abs(dq * sd) / VLIM)))
        if i == len(profile) - 1:
            break  # no segment starts at the last grid point: only ṡ there
        qdd = dq * u + ddq * x
        kinematic = max(kinematic, float(np.max(np.abs(qdd) / ALIM)))
        torque = max(torque, float(np.max(np.abs(inverse_dynamics(path(s), dq * sd, qdd)) / TLIM)))
    return kinematic, torque


def main() -> int:
    ok = True
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            ["cargo", "run", "-q", "--release", "-p", "poe-ik", "--example", "retime_demo", "--", tmp],
            cwd=ROOT, check=True, capture_output=True, text=True,
        ).stdout  # fmt: skip
        for line in out.strip().splitlines():
            poe = json.loads(line)
            knots = np.loadtxt(pathlib.Path(tmp) / f"{poe['name']}.csv", delimiter=",", ndmin=2)
            profile = np.loadtxt(pathlib.Path(tmp) / f"{poe['name']}.profile.csv", delimiter=",", ndmin=2)
            s, q = knots[:, 0], knots[:, 1:]
            d0, dn = end_slopes(s, q)
            path = toppra.SplineInterpolator(s, q, bc_type=((1, d0), (1, dn)))
            row = {"name": poe["name"], "waypoints": poe["waypoints"]}
            for label, torque in [("va", False), ("torque", True)]:
                key = "velocity_acceleration" if not torque else "with_torque"
                duration, ms = toppra_run(path, q.shape[1], torque)
                if f"{key}_error" in poe:
                    # poe found no admissible speed: toppra must not find one either.
                    ok &= duration is None
                    row[label] = None
                    continue
                ours, ours_ms = poe[f"{key}_duration_s"], poe[f"{key}_median_ms"]
                rel = abs(ours - duration) / duration if duration is not None else float("inf")
                ok &= rel <= 0.01
                row[label] = (duration, ms, ours, ours_ms, rel, poe[f"{key}_stage_median_ms"],
                              poe[f"{key}_smoothed_duration_s"] / ours - 1)  # fmt: skip
            if row["torque"] is None:
                row["worst"] = None
                rows.append(row)
                continue
            kinematic, torque = check_profile(path, profile)
            ok &= kinematic <= 1.0 + 1e-9 and torque <= 1.0 + 1e-6
            row["worst"] = (kinematic, torque)
            rows.append(row)
    version = importlib.metadata.version("toppra")
    print(f"toppra {version} vs poe, {GRID} grid points, collocation, Sawyer velocity limits, {ALIM} rad/s², +τ: {EFFORT_SCALE} × effort limits")
    print("(t: toppra compute_parameterization; poe: toppra(); stage: poe's toppra() + jerk stage, 1 sample per waypoint)")
    head = f"{'path':<16} {'N':>5} | {'toppra s':>9} {'ms':>7} {'poe s':>9} {'ms':>6} {'rel':>8} {'x':>5} {'stage ms':>8} |"
    print(head + f" {'+τ toppra s':>11} {'ms':>7} {'poe s':>9} {'ms':>6} {'rel':>8} {'x':>5} {'stage ms':>8} {'jerk +':>6} | peak v/a, τ")
    for r in rows:
        cells = [f"{r['name']:<16} {r['waypoints']:>5}"]
        for label in ("va", "torque"):
            if r[label] is None:
                cells.append("no admissible speed (poe and toppra)")
                continue
            d, ms, ours, ours_ms, rel, stage, slow = r[label]
            cell = f"{d:>9.5f} {ms:>7.2f} {ours:>9.5f} {ours_ms:>6.3f} {rel:>8.1e} {ms / ours_ms:>5.0f} {stage:>8.3f}"
            if label == "torque":
                cell = f"{d:>11.5f}" + cell[9:] + f" {100 * slow:>5.1f}%"
            cells.append(cell)
        worst = "-" if r["worst"] is None else f"{r['worst'][0]:.9f} {r['worst'][1]:.9f}"
        print(" | ".join(cells) + f" | {worst}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
