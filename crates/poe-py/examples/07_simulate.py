"""Step 7: simulating computed-torque control of a plan.

Teaches: poe_py.simulate, the pipeline of `poe simulate`: the task is planned by NR, then the plant
(the robot's forward dynamics, RK4, §3.1) tracks it under computed torque
τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e + K_d ė) + h̃ (Eq. 3.22–3.23), here with the dissertation's ±2 % model
uncertainty (§3.2.5), against a zero-torque run of the same arm. The result is a Plan of the
simulated motion; .reference is the NR plan it tracked.
Checks: the controller keeps the tool within a few mm of the path while the free arm falls away.

Run: python crates/poe-py/examples/07_simulate.py
"""

import numpy as np
import poe_py

robot = poe_py.Robot.sawyer()
task = dict(to=(0.85, 0.25, 0.45), start_joints=np.array([0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0]),
            duration=2.0, dt=0.01)
tracked = poe_py.simulate(robot, "ctc", uncertainty=0.02, seed=4, **task)
free = poe_py.simulate(robot, "none", **task)
for name, s in [("computed torque, ±2 % model", tracked), ("zero torque", free)]:
    m = s.metrics
    print(f"{name:28}: max joint error {m['max_joint_error_deg']:8.4f}°, "
          f"max tool error {m['max_position_error_m'] * 1e3:8.2f} mm, max |tau| {max(m['max_torque']):.1f} N·m")

# Checks: the controller holds the path to millimetres, the free arm does not.
e_ctc, e_free = tracked.metrics["max_position_error_m"], free.metrics["max_position_error_m"]
if not (e_ctc < 5e-3 and e_free > 10 * e_ctc):
    raise SystemExit(f"FAILED: tool errors {e_ctc} m (ctc) and {e_free} m (none)")
if tracked.reference is None or tracked.reference.method != "nr":
    raise SystemExit("FAILED: the simulation has no NR reference")
print(f"ok: computed torque tracks to {e_ctc * 1e3:.2f} mm; without control the tool drifts {e_free * 1e3:.0f} mm")
