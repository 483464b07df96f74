"""Step 6: a robot from a URDF file, checked against the built-in Sawyer.

Teaches: Robot.from_urdf(path, base=None, tip=None) turns a URDF chain into the same kind of
Robot the earlier steps used: for each movable joint the space screw S_i = (Ra, −Ra × p) from its
frame at θ = 0 (MR §4.1.3; the PoE form of Eq. 1.7, 1.13–1.14), fixed joints folded in, the tip
link as the tool. assets/sawyer.urdf is the built-in model written out by poe, so the two must
agree: screw axes, tool home pose M (Eq. 1.15), masses, limits, and hence FK and RNEA (Eq. 1.1).
(For another URDF of the Sawyer, e.g. the official one with its right_hand flange as the tip, the
tool frames differ: see the README.)
Checks: that agreement, at a bent posture.

Run (from any directory): python crates/poe-py/examples/06_urdf.py
"""

from pathlib import Path

import numpy as np
import poe_py

np.set_printoptions(precision=4, suppress=True, linewidth=120)
# The path from this file (crates/poe-py/examples/), not from the current directory.
path = Path(__file__).resolve().parents[3] / "assets" / "sawyer.urdf"
urdf = poe_py.Robot.from_urdf(path)  # base=None, tip=None: root link to the end of the longest chain
print(f"{path}: robot '{urdf.name}', base '{urdf.base_link}', tip '{urdf.tip_link}', {urdf.dof} joints")
lim = urdf.joint_limits
for i, (name, kind) in enumerate(zip(urdf.joint_names, urdf.joint_kinds)):
    print(
        f"  {name}: {kind}, [{lim['lower'][i]:+.4f}, {lim['upper'][i]:+.4f}] rad, "
        f"|qd| <= {lim['velocity'][i]} rad/s, |tau| <= {lim['effort'][i]} N m"
    )
print(f"links: {urdf.link_names}\nframes: {urdf.frame_names}\nnotes: {urdf.notes}")

# FK of the tool and of every link CG frame, on both models.
sawyer = poe_py.Robot.sawyer()
q = np.array([0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5])
t_sb = urdf.fk_space(q)
print(f"T_sb of the URDF model at q = {q}:\n{t_sb}")
gap_fk = np.abs(t_sb - sawyer.fk_space(q)).max()
# The first dof frames are the link CG frames in both; the URDF model adds one per URDF link after them.
n = urdf.dof
gap_fk = max(gap_fk, np.abs(urdf.fk_all(q)[:n] - sawyer.fk_all(q)[:n]).max())

# What crates/poe-io/tests/urdf.rs compares: screws, M, masses, limits, and RNEA.
gap_screw = np.abs(urdf.screw_axes - sawyer.screw_axes).max()
gap_m = np.abs(urdf.home_pose - sawyer.home_pose).max()
gap_mass = np.abs(urdf.masses - sawyer.masses).max()
same_limits = all(np.array_equal(lim[k], sawyer.joint_limits[k]) for k in lim)
qd = np.array([0.5, -0.2, 0.3, 0.1, -0.4, 0.25, 0.6])
qdd = np.array([1.0, 0.5, -0.8, 0.3, 2.0, -1.5, 0.7])
gap_tau = np.abs(urdf.rnea(q, qd, qdd) - sawyer.rnea(q, qd, qdd)).max()
print(
    f"URDF vs built-in: FK {gap_fk:.1e}, screws {gap_screw:.1e}, M {gap_m:.1e}, masses {gap_mass:.1e} kg, "
    f"limits equal: {same_limits}, RNEA {gap_tau:.1e} N m"
)

if not (max(gap_fk, gap_screw, gap_m, gap_mass) < 1e-12 and same_limits and gap_tau < 1e-10):
    raise SystemExit("FAILED: the URDF model differs from the built-in Sawyer")
print("ok: the URDF model is the built-in Sawyer")
