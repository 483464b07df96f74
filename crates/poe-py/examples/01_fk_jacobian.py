"""Step 1: forward kinematics and Jacobians of the built-in Sawyer.

Teaches: a poe_py.Robot; the tool pose by the space product of exponentials
T_sb = e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M (Eq. 1.7) and by the body form M e^{[B_1]θ_1}⋯e^{[B_n]θ_n}
(Eq. 1.8); the pose of one link frame (Eq. 5.9); the space Jacobian J_s (Eq. 1.11) and the body
Jacobian J_b = Ad_{T_sb⁻¹} J_s. Poses are 4×4 float64 arrays, Jacobian rows (ω, v).
Checks: J_s θ̇ equals the space twist of a finite difference of FK, and J_b = Ad_{T_sb⁻¹} J_s.

Run: python crates/poe-py/examples/01_fk_jacobian.py
"""

import numpy as np
import poe_py

np.set_printoptions(precision=4, suppress=True, linewidth=120)
robot = poe_py.Robot.sawyer()
# A bent posture [rad]: every joint away from 0, the elbow (θ4) well bent.
q = np.array([0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5])

# Tool pose, two algorithms for the same product (Eq. 1.7 and 1.8).
t_sb = robot.fk_space(q)
t_sb_body = robot.fk_body(q)
print(f"T_sb (space PoE) at q = {q}:\n{t_sb}")
fk_gap = np.abs(t_sb - t_sb_body).max()
print(f"|space PoE - body PoE|_max = {fk_gap:.1e}")

# One link frame: the CG frame of right_l3, the link joint 4 moves. fk_all gives every frame of
# robot.frame_names (the link CG frames first).
k = robot.frame_names.index("right_l3_cg")
t_s_l3 = robot.fk_all(q)[k]
print(f"frame 'right_l3_cg' at p = {t_s_l3[:3, 3]} m")

# Jacobians: (6, 7), rows (ω, v).
j_s = robot.jacobian_space(q)
j_b = robot.jacobian_body(q)
print(f"J_s (rows ω, v in {{s}}):\n{j_s}")
print(f"J_b (rows ω, v in the tool frame):\n{j_b}")

# Check 1: V_s = J_s θ̇ against a central difference of FK along θ̇:
# T(θ + hθ̇) ≈ e^{[V_s]2h} T(θ − hθ̇), so V_s ≈ log(T(θ + hθ̇) T(θ − hθ̇)⁻¹) / 2h.
qd = np.array([0.5, -0.2, 0.3, 0.1, -0.4, 0.25, 0.6])
h = 1e-6
t_plus, t_minus = robot.fk_space(np.stack([q + h * qd, q - h * qd]))  # a batch of two postures
v_s_fd = poe_py.log6(t_plus @ poe_py.pose_inverse(t_minus)) / (2 * h)
v_s = j_s @ qd
err_twist = np.linalg.norm(v_s - v_s_fd)
print(f"V_s = J_s qd = {v_s}")
print(f"|J_s qd - finite difference of FK| = {err_twist:.1e}")

# Check 2: J_b = Ad_{T_sb⁻¹} J_s (the adjoint maps twists from {s} to the tool frame).
err_ad = np.abs(poe_py.adjoint(poe_py.pose_inverse(t_sb)) @ j_s - j_b).max()
print(f"|Ad(T_sb^-1) J_s - J_b|_max = {err_ad:.1e}")

if not (fk_gap < 1e-12 and err_twist < 1e-7 and err_ad < 1e-12):
    raise SystemExit(f"FAILED: FK gap {fk_gap}, twist error {err_twist}, adjoint error {err_ad}")
print("ok: FK and both Jacobians check out")
