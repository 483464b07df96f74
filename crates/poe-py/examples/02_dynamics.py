"""Step 2: dynamics of the built-in Sawyer.

Teaches: inverse dynamics τ = M(θ)θ̈ + h(θ, θ̇) by the recursive Newton–Euler algorithm (RNEA,
Eq. 1.1, §3.1.1); the mass matrix M(θ) (Eq. 3.1; computed by CRBA); the bias torques
h(θ, θ̇) = RNEA(θ, θ̇, 0) (Eq. 3.2: Coriolis, centripetal, gravity); forward dynamics
θ̈ = M⁻¹(τ − h) (Eq. 1.2–1.3). Gravity defaults to (0, 0, −9.81) m/s² (keyword `gravity=`).
Checks: M(θ)θ̈ + h = τ, and forward dynamics of RNEA's τ gives back θ̈.

Run: python crates/poe-py/examples/02_dynamics.py
"""

import numpy as np
import poe_py

np.set_printoptions(precision=4, suppress=True, linewidth=120)
robot = poe_py.Robot.sawyer()
print(f"Sawyer: {robot.dof} joints, total mass {robot.total_mass:.2f} kg")

# A state: positions [rad], velocities [rad/s], accelerations [rad/s²].
q = np.array([0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5])
qd = np.array([0.5, -0.2, 0.3, 0.1, -0.4, 0.25, 0.6])
qdd = np.array([1.0, 0.5, -0.8, 0.3, 2.0, -1.5, 0.7])

tau = robot.rnea(q, qd, qdd)
print(f"tau = RNEA(q, qd, qdd)        = {tau} N m")
print(f"tau to hold q still (gravity) = {robot.gravity_torques(q)} N m")

# Mass matrix (symmetric positive definite) and bias torques.
m = robot.mass_matrix(q)
h = robot.bias(q, qd)
eig = np.linalg.eigvalsh(m)
print(f"M(q):\n{m}")
print(f"eigenvalues of M: min {eig.min():.2e}, max {eig.max():.3f} kg m^2")
print(f"h(q, qd) = {h} N m")

# Check 1: M θ̈ + h = τ.
err_tau = np.abs(m @ qdd + h - tau).max()
print(f"|M qdd + h - tau|_max = {err_tau:.1e} N m")

# Check 2: forward dynamics of RNEA's τ returns θ̈.
qdd_fd = robot.forward_dynamics(q, qd, tau)
err_qdd = np.abs(qdd_fd - qdd).max()
print(f"forward_dynamics(q, qd, tau)  = {qdd_fd} rad/s^2")
print(f"|forward_dynamics - qdd|_max = {err_qdd:.1e} rad/s^2")

spd = np.abs(m - m.T).max() < 1e-12 and eig.min() > 0
if not (spd and err_tau < 1e-10 and err_qdd < 1e-9):
    raise SystemExit(f"FAILED: M SPD {spd}, tau error {err_tau}, qdd error {err_qdd}")
print("ok: RNEA, M(q) and forward dynamics agree")
