"""poe's IK beside roboticstoolbox-python's `ik_LM` on the same real arms, targets and seeds
(issue #16, item 4).

    python benches/ik_vs_rtb.py [--count N] [--only NAME,NAME]

Needs, in one venv: poe_py (the wheel), roboticstoolbox-python (1.5.0 measured),
example-robot-data 6.0.0. For each arm (the list of benches/src/bin/ik_arms.rs):

- the URDF is loaded by poe (`poe_py.Robot.from_urdf(path, base, tip)`) and by rtb
  (`rtb.Robot.URDF` on a copy without <visual>/<collision>, whose package:// mesh URIs rtb's
  xacro step cannot resolve; kinematics are unchanged). rtb's `ets(start=base, end=tip)` (what `ik_LM`
  solves on) has poe's joints in poe's order, and both FKs are checked equal (1e-9) at a random θ before any
  timing: the two solve the same problem;
- N joint vectors uniform within the limits (±π where there are none; NumPy, seeded per arm) give
  the targets (poe's FK) and N more the seeds;
- poe: `Robot.ik(target, seed)` with its defaults (ε_ω = ε_v = 1e-6, 100 iterations per attempt,
  20 random restarts, limits on), one call per target (Python call overhead included), and
  `Robot.ik_batch(targets, seeds)` (all cores);
- rtb: `robot.ik_LM(Tep, end=tip, start=base, q0=seed, ilimit=30, slimit=100, tol=1e-6,
  joint_limits=True)` (the issue's settings; rtb's defaults otherwise: method "chan", k = 1);
- one success criterion for both: the solution is within the URDF limits and poe's FK of it is
  within 0.1 mm and 1e-3 rad of the target. For rtb also: the fraction its own `success` flag
  claims (`rtb_flag`) and the fraction flagged successful that is within the limits
  (`rtb_in_limits`).

Prints one line per arm and library: success rate, mean time per target (µs).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import re
import tempfile
import time
import warnings
import zlib
from pathlib import Path

import numpy as np

import poe_py

POS_TOL, ROT_TOL = 1e-4, 1e-3
# name, URDF under robots/, base, tip: the one list in benches/arms.tsv (also ik_arms.rs's)
ARMS = [
    tuple(line.split("\t"))
    for line in (Path(__file__).resolve().parent / "arms.tsv").read_text().splitlines()
    if line and not line.startswith("#")
]


def robots_dir() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def rtb_robot(path: Path):
    import roboticstoolbox as rtb

    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", path.read_text(), flags=re.S)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rtb.Robot.URDF(f.name)


def rot_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--only", default="")
    args = ap.parse_args()
    only = set(filter(None, args.only.split(",")))
    root = robots_dir()
    import roboticstoolbox

    print(f"targets {args.count}; poe_py, roboticstoolbox-python {roboticstoolbox.__version__}")
    print(f"{'arm':20} {'lib':>4} {'success':>8} {'rtb_flag':>8} {'mean_us':>9} {'batch_us':>9} {'rtb_in_limits':>13}")
    for name, urdf, base, tip in ARMS:
        if only and name not in only:
            continue
        path = root / urdf
        poe = poe_py.Robot.from_urdf(path, base=base, tip=tip)
        rr = rtb_robot(path)
        ets = rr.ets(start=base, end=tip)  # what ik_LM solves on: q in chain order, root to tip
        assert ets.n == poe.dof, (name, ets.n, poe.dof)
        lim = poe.joint_limits
        lower, upper = np.asarray(lim["lower"]), np.asarray(lim["upper"])
        lo, hi = np.where(np.isfinite(lower), lower, -np.pi), np.where(np.isfinite(upper), upper, np.pi)
        rng = np.random.default_rng(zlib.crc32(f"ik_vs_rtb/{name}".encode()))

        probe = rng.uniform(lo, hi)
        diff = np.abs(np.asarray(ets.fkine(probe).A) - poe.fk_space(probe)).max()
        assert diff < 1e-9, f"{name}: rtb and poe FK differ by {diff}"
        thetas = rng.uniform(lo, hi, (args.count, poe.dof))
        seeds = rng.uniform(lo, hi, (args.count, poe.dof))
        targets = np.stack([poe.fk_space(t) for t in thetas])

        def ok(theta: np.ndarray, k: int) -> bool:
            if not np.all((theta >= lower) & (theta <= upper)):
                return False
            t = poe.fk_space(theta)
            return np.linalg.norm(t[:3, 3] - targets[k][:3, 3]) <= POS_TOL and rot_err(t, targets[k]) <= ROT_TOL

        # poe, one call per target, then the batch.
        t0 = time.perf_counter()
        sols = [poe.ik(targets[k], seeds[k], raise_on_failure=False) for k in range(args.count)]
        poe_us = (time.perf_counter() - t0) / args.count * 1e6
        t0 = time.perf_counter()
        batch = poe.ik_batch(targets, seeds)
        batch_us = (time.perf_counter() - t0) / args.count * 1e6
        poe_ok = np.mean([s.converged and ok(np.asarray(s.joints), k) for k, s in enumerate(sols)])
        assert np.array_equal(np.asarray(batch.joints), np.stack([s.joints for s in sols]))
        print(f"{name:20} {'poe':>4} {poe_ok:8.4f} {'-':>8} {poe_us:9.1f} {batch_us:9.1f}", flush=True)

        # rtb ik_LM, the settings.
        rtb_ok, rtb_flag, rtb_inside = 0, 0, 0
        t_rtb = 0.0
        for k in range(args.count):
            t0 = time.perf_counter()
            s = rr.ik_LM(
                targets[k], end=tip, start=base, q0=seeds[k], ilimit=30, slimit=100, tol=1e-6, joint_limits=True
            )
            t_rtb += time.perf_counter() - t0
            rtb_flag += bool(s.success)
            rtb_ok += bool(s.success) and ok(np.asarray(s.q), k)
            rtb_inside += bool(s.success) and bool(np.all((s.q >= lower) & (s.q <= upper)))
        n = args.count
        print(f"{name:20} {'rtb':>4} {rtb_ok / n:8.4f} {rtb_flag / n:8.4f} {t_rtb / n * 1e6:9.1f} {'-':>9} {rtb_inside / n:8.4f}", flush=True)


if __name__ == "__main__":
    main()
