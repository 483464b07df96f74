#!/usr/bin/env python3
"""poe_py against modern_robotics: per-call and batch timings, printed as ratios in one run.

Usage (inside a venv with poe_py built in release mode and modern-robotics installed):

    pip install ./crates/poe-py modern-robotics      # or: maturin develop --release -m crates/poe-py/Cargo.toml
    python benches/python_vs_mr.py [--batch 10000] [--repeat 5] [--threads N]

Robot: the Sawyer (7 revolute joints), in MR form from `Robot.sawyer().to_mr()` (Mlist, Glist,
Slist), so both sides compute the same model. Inputs: seeded uniform θ in the joint limits,
θ̇, θ̈ in [−1, 1]. Every timing is the best of --repeat runs (time.perf_counter), each run
cycling through 256 different inputs (batch: one call on --batch configurations).

Rows:
  - FK single call:  mr.FKinSpace(M, Slist, θ)            vs Robot.fk_space(θ)
  - RNEA single call: mr.InverseDynamics(θ, θ̇, θ̈, g, F, Mlist, Glist, Slist) vs Robot.rnea(θ, θ̇, θ̈)
  - FK batch of N:    a Python loop of N mr.FKinSpace     vs one Robot.fk_space((N, 7))
  - RNEA batch of N:  a loop of N mr.InverseDynamics      vs one Robot.rnea((N, 7) ×3)
  - the same single calls through poe_py.mr (the drop-in module: same arguments as MR), with
    the chain (M, Slist) or (Mlist, Glist, Slist) passed on every call as MR users do:
    FKinSpace, InverseDynamics, IKinSpace, and (no target) FKinBody, JacobianSpace,
    JacobianBody, MassMatrix, ForwardDynamics
  - IKinSpace: 64 reachable targets T = FK(θ*) with seeds θ* + U(−0.1, 0.1) rad, MR's docstring
    tolerances eomg = 0.01, ev = 0.001, the same targets and seeds for both; the success counts
    are printed too (MR's 20-iteration cap vs poe's damped Newton)
Also checks that the results agree (max |poe − MR|). Targets (issue 7): single-call FK and RNEA
≥ 100× faster than MR's, batch FK of 10 000 configurations ≥ 1000× faster than the MR loop;
(issue 20) poe_py.mr.FKinSpace ≥ 100×, poe_py.mr.InverseDynamics ≥ 300×, poe_py.mr.IKinSpace
≥ 100× modern_robotics per single call.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np

try:
    import modern_robotics as mr
except ImportError:  # pragma: no cover
    sys.exit("modern_robotics is not installed: pip install modern-robotics")

import poe_py
import poe_py.mr as pm


def cpu_model() -> str:
    """The CPU model (/proc/cpuinfo's "model name", as `lscpu | grep 'Model name'`)."""
    try:
        for line in open("/proc/cpuinfo", encoding="utf-8"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def best_of(fn, repeat: int, inner: int) -> float:
    """Best wall-clock time per call of `fn(i)` over `repeat` runs of `inner` calls [s]."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for i in range(inner):
            fn(i)
        best = min(best, (time.perf_counter() - t0) / inner)
    return best


def fmt(t: float) -> str:
    if t < 1e-6:
        return f"{t * 1e9:8.1f} ns"
    if t < 1e-3:
        return f"{t * 1e6:8.2f} µs"
    if t < 1.0:
        return f"{t * 1e3:8.2f} ms"
    return f"{t:8.3f} s "


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=10_000, help="configurations in the batch rows (10 000)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per timing; the best is kept (5)")
    ap.add_argument("--seed", type=int, default=42)
    args = ap.parse_args()

    robot = poe_py.Robot.sawyer()
    Mlist, Glist, Slist = robot.to_mr()
    M = robot.home_pose
    lim = robot.joint_limits
    rng = np.random.default_rng(args.seed)
    K = 256
    q = rng.uniform(lim["lower"], lim["upper"], size=(K, 7))
    qd = rng.uniform(-1, 1, size=(K, 7))
    qdd = rng.uniform(-1, 1, size=(K, 7))
    g = np.array([0.0, 0.0, -9.81])
    F = np.zeros(6)
    N = args.batch
    qb = rng.uniform(lim["lower"], lim["upper"], size=(N, 7))
    qdb = rng.uniform(-1, 1, size=(N, 7))
    qddb = rng.uniform(-1, 1, size=(N, 7))

    # Agreement first.
    err_fk = max(float(np.max(np.abs(robot.fk_space(q[i]) - mr.FKinSpace(M, Slist, q[i])))) for i in range(K))
    err_id = max(
        float(np.max(np.abs(robot.rnea(q[i], qd[i], qdd[i]) - mr.InverseDynamics(q[i], qd[i], qdd[i], g, F, Mlist, Glist, Slist))))
        for i in range(K)
    )

    err_pm = max(float(np.max(np.abs(pm.FKinSpace(M, Slist, q[i]) - mr.FKinSpace(M, Slist, q[i])))) for i in range(K))
    err_pm_id = max(
        float(np.max(np.abs(pm.InverseDynamics(q[i], qd[i], qdd[i], g, F, Mlist, Glist, Slist) - mr.InverseDynamics(q[i], qd[i], qdd[i], g, F, Mlist, Glist, Slist))))
        for i in range(K)
    )

    r = args.repeat
    rows = []
    t_mr = best_of(lambda i: mr.FKinSpace(M, Slist, q[i % K]), r, K)
    t_poe = best_of(lambda i: robot.fk_space(q[i % K]), r, 20 * K)
    rows.append(("FK single call", t_mr, t_poe, 100))
    t_mr_id = best_of(lambda i: mr.InverseDynamics(q[i % K], qd[i % K], qdd[i % K], g, F, Mlist, Glist, Slist), r, K // 4)
    t_poe_id = best_of(lambda i: robot.rnea(q[i % K], qd[i % K], qdd[i % K]), r, 20 * K)
    rows.append(("RNEA single call", t_mr_id, t_poe_id, 100))
    # Batch: MR's loop is timed on a slice and scaled (it is linear in N and takes seconds).
    n_loop = min(N, 1000)
    t0 = time.perf_counter()
    for i in range(n_loop):
        mr.FKinSpace(M, Slist, qb[i])
    t_mr_b = (time.perf_counter() - t0) * N / n_loop
    t_poe_b = best_of(lambda i: robot.fk_space(qb), r, 3)
    rows.append((f"FK batch of {N}", t_mr_b, t_poe_b, 1000))
    n_loop_id = min(N, 200)
    t0 = time.perf_counter()
    for i in range(n_loop_id):
        mr.InverseDynamics(qb[i], qdb[i], qddb[i], g, F, Mlist, Glist, Slist)
    t_mr_bid = (time.perf_counter() - t0) * N / n_loop_id
    t_poe_bid = best_of(lambda i: robot.rnea(qb, qdb, qddb), r, 3)
    rows.append((f"RNEA batch of {N}", t_mr_bid, t_poe_bid, None))
    t_pm = best_of(lambda i: pm.FKinSpace(M, Slist, q[i % K]), r, 20 * K)
    rows.append(("poe_py.mr.FKinSpace (drop-in)", t_mr, t_pm, 100))
    t_pm_id = best_of(lambda i: pm.InverseDynamics(q[i % K], qd[i % K], qdd[i % K], g, F, Mlist, Glist, Slist), r, 20 * K)
    rows.append(("poe_py.mr.InverseDynamics (drop-in)", t_mr_id, t_pm_id, 300))
    # IK: the same reachable targets and seeds for both, MR's tolerances.
    KI = 64
    targets = [mr.FKinSpace(M, Slist, q[i]) for i in range(KI)]
    seeds = [q[i] + rng.uniform(-0.1, 0.1, size=7) for i in range(KI)]
    ok_mr = sum(bool(mr.IKinSpace(Slist, M, targets[i], seeds[i], 0.01, 0.001)[1]) for i in range(KI))
    ok_pm = sum(bool(pm.IKinSpace(Slist, M, targets[i], seeds[i], 0.01, 0.001)[1]) for i in range(KI))
    t_mr_ik = best_of(lambda i: mr.IKinSpace(Slist, M, targets[i % KI], seeds[i % KI], 0.01, 0.001), r, KI)
    t_pm_ik = best_of(lambda i: pm.IKinSpace(Slist, M, targets[i % KI], seeds[i % KI], 0.01, 0.001), r, 4 * KI)
    rows.append(("poe_py.mr.IKinSpace (drop-in)", t_mr_ik, t_pm_ik, 100))
    # Other drop-in functions (no target), each against its MR counterpart.
    Blist = mr.Adjoint(mr.TransInv(M)) @ Slist
    tau = rng.uniform(-5, 5, size=(K, 7))
    extra = [
        ("FKinBody", lambda i: mr.FKinBody(M, Blist, q[i % K]), lambda i: pm.FKinBody(M, Blist, q[i % K])),
        ("JacobianSpace", lambda i: mr.JacobianSpace(Slist, q[i % K]), lambda i: pm.JacobianSpace(Slist, q[i % K])),
        ("JacobianBody", lambda i: mr.JacobianBody(Blist, q[i % K]), lambda i: pm.JacobianBody(Blist, q[i % K])),
        ("MassMatrix", lambda i: mr.MassMatrix(q[i % K], Mlist, Glist, Slist), lambda i: pm.MassMatrix(q[i % K], Mlist, Glist, Slist)),
        (
            "ForwardDynamics",
            lambda i: mr.ForwardDynamics(q[i % K], qd[i % K], tau[i % K], g, F, Mlist, Glist, Slist),
            lambda i: pm.ForwardDynamics(q[i % K], qd[i % K], tau[i % K], g, F, Mlist, Glist, Slist),
        ),
    ]
    for name, f_mr, f_pm in extra:
        heavy = name in ("MassMatrix", "ForwardDynamics")
        rows.append((f"poe_py.mr.{name} (drop-in)", best_of(f_mr, r, K // 16 if heavy else K // 2), best_of(f_pm, r, 8 * K), None))

    print(f"poe_py {poe_py.__version__} vs modern_robotics 1.1.1 — Sawyer (7 DoF)")
    print(
        f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, "
        f"{os.cpu_count()} logical CPUs ({cpu_model()}); best of {r} runs"
    )
    print(f"agreement: max |ΔT| FK = {err_fk:.1e}, max |Δτ| RNEA = {err_id:.1e} N·m")
    print(f"agreement poe_py.mr: max |ΔT| FKinSpace = {err_pm:.1e}, max |Δτ| InverseDynamics = {err_pm_id:.1e} N·m")
    print(f"IKinSpace successes (eomg 0.01, ev 0.001, {KI} targets): modern_robotics {ok_mr}, poe_py.mr {ok_pm}\n")
    print(f"{'':38} {'modern_robotics':>15} {'poe_py':>12} {'ratio':>10}  target")
    ok = True
    for name, a, b, target in rows:
        ratio = a / b
        verdict = ""
        if target is not None:
            met = ratio >= target
            ok &= met
            verdict = f"≥ {target}×: {'met' if met else 'NOT met'}"
        print(f"{name:38} {fmt(a):>15} {fmt(b):>12} {ratio:9.0f}×  {verdict}")
    print("\nall targets met" if ok else "\nsome targets NOT met")


if __name__ == "__main__":
    main()
