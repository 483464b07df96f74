"""Step 4: a straight-line plan.

Teaches: poe_py.plan, the same planner façade as `poe plan` (poe_ik::planner::plan): the tool
moves from its pose at a bent start to a point over `duration` with quintic time scaling
(Eq. 3.10–3.15), Newton–Raphson IK solves every sample (Eq. 3.18–3.19), θ̇ and θ̈ come exactly
from the task's twist and τ = RNEA(θ, θ̇, θ̈) (Eq. 1.1). Plan.metrics are the keys of
`poe plan --json`; options=poe_py.NrOptions(...) tunes the IK (a misspelt option is a TypeError).
Checks: the tool follows the line to IK precision, and τ is RNEA of the planned motion.

Run: python crates/poe-py/examples/04_line_plan.py
"""

import numpy as np
import poe_py

robot = poe_py.Robot.sawyer()
start = np.array([0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0])
plan = poe_py.plan(robot, to=(0.85, 0.25, 0.45), start_joints=start, duration=2.0, dt=0.02,
                   options=poe_py.NrOptions(max_joint_step=0.2))
m = plan.metrics
print(f"method {m['method']}: {m['samples']} samples over {m['duration_s']} s (schema {m['schema_version']})")
print(f"max position error {m['max_position_error_m']:.2e} m, within limits: {m['within_limits']}")
print(f"peak |tau| per joint = {np.round(m['peak_torque'], 3)} N·m")
print(f"q: {plan.q.shape}, tau: {plan.tau.shape}, tool poses: {plan.tool_pose.shape}")

# Checks: IK precision along the path, and the torques are inverse dynamics of the motion.
if not m["max_position_error_m"] < 1e-6:
    raise SystemExit(f"FAILED: the tool left the line by {m['max_position_error_m']} m")
gap = np.abs(robot.rnea(plan.q, plan.qd, plan.qdd) - plan.tau).max()
if not gap < 1e-10:
    raise SystemExit(f"FAILED: tau is not RNEA of the plan ({gap})")
try:
    poe_py.NrOptions(max_joint_stp=0.2)
except TypeError as e:
    print(f"a misspelt option -> TypeError: {e}")
else:
    raise SystemExit("FAILED: a misspelt option was accepted")
print(f"ok: the line is followed to {m['max_position_error_m']:.1e} m and tau = RNEA(q, qd, qdd)")
