"""Step 3: numerical inverse kinematics of the built-in Sawyer.

Teaches: Robot.ik, Newton–Raphson on SE(3) (Eq. 3.18–3.19): each step takes the error twist
V_s = Ad_{T_sb} log(T_sb⁻¹ T_sd) and moves θ by the damped pseudo-inverse J_s† V_s, within the
joint limits, with random restarts if an attempt stalls. Keywords set the tolerances (default
eps_omega = eps_v = 1e-6 rad, m). A target out of reach raises poe_py.NotConvergedError, which
carries the best iterate found (.joints, .residual, .iterations).
Checks: the solution's residuals are below the tolerances and its FK is the target.

Run: python crates/poe-py/examples/03_ik.py
"""

import numpy as np
import poe_py

np.set_printoptions(precision=4, suppress=True, linewidth=120)
robot = poe_py.Robot.sawyer()
eps = 1e-6  # the default tolerances, passed explicitly to show the keywords

# A reachable target: the tool pose of a known posture.
q_known = np.array([0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5])
t_sd = robot.fk_space(q_known)
print(f"target T_sd = FK({q_known}), p_d = {t_sd[:3, 3]} m")

# Solve from the home posture θ = 0.
sol = robot.ik(t_sd, np.zeros(7), eps_omega=eps, eps_v=eps)
print(f"converged: {sol.converged} after {sol.iterations} iterations ({sol.attempts} attempt(s))")
print(f"residuals: rotation {sol.error_omega:.2e} rad, position {sol.error_v:.2e} m")
print(f"theta = {sol.joints} rad")
print("(a 7-joint arm has many solutions per pose: theta need not equal the posture above)")

# Check: residuals below the tolerances, FK of the answer is the target, limits respected.
gap = np.abs(robot.fk_space(sol.joints) - t_sd).max()
print(f"|FK(theta) - T_sd|_max = {gap:.1e}")
if not (sol.converged and sol.error_omega <= eps and sol.error_v <= eps and gap < 1e-5):
    raise SystemExit(f"FAILED: IK residuals {sol.error_omega}, {sol.error_v}, FK gap {gap}")
if not robot.within_limits(sol.joints):
    raise SystemExit("FAILED: IK solution outside the joint limits")

# An unreachable target: the same orientation 2 m from the base (the arm reaches about 1.3 m).
t_far = t_sd.copy()
t_far[:3, 3] = [2.0, 0.0, 0.5]
try:
    robot.ik(t_far, np.zeros(7), restarts=3)
except poe_py.NotConvergedError as e:
    error_omega, error_v = e.residual
    print(f"unreachable target -> {type(e).__name__}: {e}")
    print(f"  the best iterate found stops {error_v:.3f} m short of it")
else:
    raise SystemExit("FAILED: an unreachable target was 'reached'")
print("ok: IK reached the target and reported the unreachable one as an error")
