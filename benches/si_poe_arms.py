"""SI-PoE on the Panda beside the built-in Sawyer, in the same run (issue #16's target: the Panda
round three spheres, 101 waypoints, in at most 3× the time of the Sawyer's default scenario).

    python benches/si_poe_arms.py [--repeats N]      # needs poe_py, pin, example-robot-data

- Sawyer: `poe plan`'s default scenario (assets/scenarios/thesis_path.toml with
  thesis_spheres.toml: three spheres, 101 waypoints, the official URDF's collision primitives).
- Panda: tests/zoo/test_si_poe_arms.py's "panda" scenario (panda_link0 → panda_hand_tcp, three
  spheres above the NR plan's elbow, 101 waypoints), the robot loaded with its own collision
  meshes and SRDF and planned with self-collision avoidance on, exactly as the test does. The scenario is built once (NR plan, coal) outside
  the timing.

Each repeat times one `poe_py.plan(..., method="si-poe")` call (wall clock, the GIL released
inside) and records the planner's own `compute_time_s`; the two robots alternate so that load on
the shared machine falls on both. Prints medians and the ratio; `--json` for a machine-readable
line.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import poe_py

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "zoo"))

import test_si_poe_arms as arms  # noqa: E402


def cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    return platform.processor() or "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    sawyer = poe_py.Robot.sawyer()
    sawyer_task = dict(
        path=ROOT / "assets/scenarios/thesis_path.toml", obstacles=ROOT / "assets/scenarios/thesis_spheres.toml"
    )
    panda_arm = next(a for a in arms.ARMS if a.name == "panda")
    with tempfile.TemporaryDirectory() as tmp:
        sc = arms.build(panda_arm, Path(tmp))
        panda_task = dict(
            path=sc.path, obstacles=sc.obstacles, seed=panda_arm.seed, options=arms.si_poe_options(panda_arm)
        )
        cases = {"sawyer": (sawyer, sawyer_task), "panda": (sc.robot, panda_task)}
        for robot, task in cases.values():  # warm-up (page faults, rayon pool)
            poe_py.plan(robot, "si-poe", **task)
        wall: dict[str, list[float]] = {k: [] for k in cases}
        compute: dict[str, list[float]] = {k: [] for k in cases}
        last = {}
        for _ in range(args.repeats):
            for name, (robot, task) in cases.items():
                t0 = time.perf_counter()
                plan = poe_py.plan(robot, "si-poe", **task)
                wall[name].append(time.perf_counter() - t0)
                compute[name].append(plan.metrics["compute_time_s"])
                last[name] = plan.metrics
    med = {k: statistics.median(v) for k, v in wall.items()}
    med_c = {k: statistics.median(v) for k, v in compute.items()}
    result = {
        "cpu": cpu_model(),
        "repeats": args.repeats,
        "median_wall_s": med,
        "median_compute_s": med_c,
        "ratio_wall": med["panda"] / med["sawyer"],
        "ratio_compute": med_c["panda"] / med_c["sawyer"],
        "samples": {k: last[k]["samples"] for k in last},
        "min_clearance_m": {k: last[k]["min_clearance_m"] for k in last},
        "panda_notes_capsules": sum("capsule" in n for n in sc.robot.notes),
    }
    if args.json:
        print(json.dumps(result))
        return
    print(f"CPU: {result['cpu']}; {args.repeats} repeats each, alternating; medians")
    print(f"{'case':8} {'samples':>7} {'wall ms':>8} {'compute ms':>10} {'min clearance mm':>17}")
    for k in cases:
        print(
            f"{k:8} {result['samples'][k]:>7} {1e3 * med[k]:8.2f} {1e3 * med_c[k]:10.2f} "
            f"{1e3 * result['min_clearance_m'][k]:17.2f}"
        )
    print(f"panda / sawyer: {result['ratio_wall']:.2f}× wall, {result['ratio_compute']:.2f}× compute (target ≤ 3×)")
    print(f"panda collision shapes that fell back to capsules: {result['panda_notes_capsules']}")


if __name__ == "__main__":
    main()
