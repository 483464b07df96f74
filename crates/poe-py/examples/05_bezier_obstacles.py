"""Step 5: a Bézier path round obstacles with SI-PoE.

Teaches: method="si-poe", particle-swarm IK per waypoint (Eq. 5.6–5.13) on the robot's collision
geometry (the Sawyer's URDF primitives), refined to 0.1 mm, with swept checks between waypoints
(chapter 5); a path file and an obstacle file (TOML, the formats `poe plan --path/--obstacles`
read); options=poe_py.SiPoeOptions(...) for the swarm. Plan.clearance is the distance of the arm to
the nearest sphere per sample.
Checks: SI-PoE keeps the margin over the whole motion; the same seed gives the same plan.

Run: python crates/poe-py/examples/05_bezier_obstacles.py
"""

import pathlib

import numpy as np
import poe_py

scenarios = pathlib.Path(__file__).resolve().parents[3] / "assets" / "scenarios"
robot = poe_py.Robot.sawyer()
kw = dict(path=scenarios / "thesis_path.toml", obstacles=scenarios / "thesis_spheres.toml", seed=7)
plan = poe_py.plan(robot, method="si-poe", **kw)
m = plan.metrics
print(f"si-poe ({m['mode']} mode): {m['samples']} waypoints, max position error {m['max_position_error_m']:.2e} m")
print(f"min clearance to the spheres {m['min_clearance_m']:.4f} m (margin {m['margin_m']} m), "
      f"{m['total_iterations']} swarm iterations")
print(f"clearance per sample: min {plan.clearance.min():.4f} m, max {plan.clearance.max():.4f} m")

# Checks: collision-free with the margin, and reproducible.
if not m["min_clearance_m"] >= m["margin_m"]:
    raise SystemExit(f"FAILED: SI-PoE came within {m['min_clearance_m']} m of an obstacle")
again = poe_py.plan(robot, method="si-poe", **kw)
if not np.array_equal(again.q, plan.q):
    raise SystemExit("FAILED: the same seed gave another plan")
print(f"ok: the path avoids the spheres by {m['min_clearance_m']:.4f} m, reproducibly")
