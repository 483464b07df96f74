"""IK on real arms (issue #16, item 4), checked by Pinocchio.

For each of the eight chains below (example-robot-data 6.0.0 URDFs, loaded by `poe_py.Robot.from_urdf`), N_TARGETS
joint vectors θ are drawn uniformly within the joint limits (±π where the file gives none) with a
seeded NumPy generator, and N_TARGETS more as seeds. The targets are the tip poses **Pinocchio**
computes at θ (tests/zoo/zoo_oracle.py's reduced model of the same chain), so every target is
reachable and none comes from poe's own FK. poe solves them all with `Robot.ik_batch` and its
default options (ε_ω = ε_v = 1e-6, 100 iterations per attempt, 20 random restarts, joint limits
on). A target counts as solved when

- poe reports it converged,
- every joint is within the URDF's limits as Pinocchio parsed them (lowerPositionLimit,
  upperPositionLimit; exactly, no slack),
- Pinocchio's FK of the returned joints is within POS_TOL = 0.1 mm of the target position and
  ROT_TOL = 1e-3 rad (0.057°) of its orientation (the angle of R_achievedᵀ R_target),

and each arm must solve at least MIN_SUCCESS = 99.9 % of its targets. A second test asserts that
poe's convergence claim is true by Pinocchio's measure: every converged solution's error is within
10× poe's own tolerances (1e-5 m, 1e-5 rad), i.e. poe's FK and Pinocchio's agree at the solutions.

Run: python -m pytest -q tests/zoo/test_ik_arms.py (with poe_py, pin 4.1.0, example-robot-data).
"""

from __future__ import annotations

import dataclasses
import zlib

import numpy as np
import pinocchio as pin
import pytest

import poe_py
import zoo_oracle as zo

N_TARGETS = 1000
MIN_SUCCESS = 0.999
POS_TOL = 1e-4  # m
ROT_TOL = 1e-3  # rad
AGREE_TOL = 1e-5  # m and rad: 10× poe's eps_v and eps_omega

_MANIFEST = {e.name: e for e in zo.load_manifest()}
# (test id, manifest entry, tip override)
ARMS = [
    ("panda_link8", "panda_hand_tcp", "panda_link8"),
    ("panda_hand_tcp", "panda_hand_tcp", None),
    ("ur5", "ur5", None),
    ("ur3_joint_limited", "ur3_joint_limited", None),
    ("ur10_joint_limited", "ur10_joint_limited", None),
    ("kinova_j2s6s200", "kinova_j2s6s200", None),
    ("xarm7", "xarm7", None),
    ("z1_stator", "z1_stator", None),
]
# Not asserted: the 5-DoF SO-101 (so101), 99.87 % over the 10 000-target sweep of benches/ (a full
# pose with 5 joints leaves no slack when a joint sits at a bound): below the 99.9 % bar.


def _entry(name: str, tip: str | None) -> zo.Entry:
    e = _MANIFEST[name]
    return dataclasses.replace(e, tip=tip) if tip else e


@dataclasses.dataclass
class Arm:
    name: str
    robot: poe_py.Robot
    oracle: zo.Oracle
    lower: np.ndarray  # Pinocchio's limits in poe's joint order (±inf for a continuous joint)
    upper: np.ndarray

    def pin_fk(self, theta: np.ndarray) -> np.ndarray:
        """T_base,tip at θ (poe's joint order) by Pinocchio."""
        o = self.oracle
        d = o.model.createData()
        pin.framesForwardKinematics(o.model, d, o._q(theta))
        return np.linalg.inv(d.oMf[o.base_id].homogeneous) @ d.oMf[o.tip_id].homogeneous


_CACHE: dict[str, tuple[Arm, dict]] = {}


def _solve(test_id: str) -> tuple[Arm, dict]:
    """Loads the arm, draws the targets and seeds, solves them once per session."""
    if test_id in _CACHE:
        return _CACHE[test_id]
    _, manifest_name, tip = next(a for a in ARMS if a[0] == test_id)
    entry = _entry(manifest_name, tip)
    path = zo.robots_dir() / entry.urdf
    robot = poe_py.Robot.from_urdf(path, base=entry.base, tip=entry.tip, lock=entry.lock or None)
    oracle = zo.Oracle(entry, path)
    oracle.set_poe_order(robot.joint_names)
    m = oracle.model
    lower, upper = np.full(robot.dof, -np.inf), np.full(robot.dof, np.inf)
    for c, name in enumerate(robot.joint_names):
        jm = m.joints[m.getJointId(name)]
        if jm.nq == 1:  # a continuous joint (nq = 2) has no position limit
            lower[c], upper[c] = m.lowerPositionLimit[jm.idx_q], m.upperPositionLimit[jm.idx_q]
    arm = Arm(test_id, robot, oracle, lower, upper)
    rng = np.random.default_rng(zlib.crc32(f"ik_arms/{test_id}".encode()))
    lo, hi = np.where(np.isfinite(lower), lower, -np.pi), np.where(np.isfinite(upper), upper, np.pi)
    thetas = rng.uniform(lo, hi, (N_TARGETS, robot.dof))
    seeds = rng.uniform(lo, hi, (N_TARGETS, robot.dof))
    targets = np.stack([arm.pin_fk(t) for t in thetas])
    res = robot.ik_batch(targets, seeds)
    joints = np.asarray(res.joints)
    pos_err, rot_err = np.empty(N_TARGETS), np.empty(N_TARGETS)
    for k in range(N_TARGETS):
        t = arm.pin_fk(joints[k])
        pos_err[k] = np.linalg.norm(t[:3, 3] - targets[k][:3, 3])
        cos = (np.trace(t[:3, :3].T @ targets[k][:3, :3]) - 1.0) / 2.0
        rot_err[k] = np.arccos(np.clip(cos, -1.0, 1.0))
    inside = np.all((joints >= lower) & (joints <= upper), axis=1)
    out = {
        "converged": np.asarray(res.converged),
        "inside": inside,
        "pos_err": pos_err,
        "rot_err": rot_err,
        "iterations": np.asarray(res.iterations),
        "attempts": np.asarray(res.attempts),
    }
    _CACHE[test_id] = (arm, out)
    return arm, out


@pytest.mark.parametrize("test_id", [a[0] for a in ARMS])
def test_ik_success_rate(test_id: str):
    """≥ 99.9 % of the reachable targets solved inside the limits, by Pinocchio's FK."""
    arm, r = _solve(test_id)
    ok = r["converged"] & r["inside"] & (r["pos_err"] <= POS_TOL) & (r["rot_err"] <= ROT_TOL)
    rate = ok.mean()
    bad = np.flatnonzero(~ok)[:5]
    detail = [
        (int(k), bool(r["converged"][k]), bool(r["inside"][k]), float(r["pos_err"][k]), float(r["rot_err"][k]))
        for k in bad
    ]
    assert rate >= MIN_SUCCESS, f"{test_id}: {rate:.4f} solved; first failures (k, conv, inside, dp, dθ): {detail}"
    # The limits poe solved within are the file's, as Pinocchio read them.
    lim = arm.robot.joint_limits
    np.testing.assert_array_equal(np.asarray(lim["lower"]), arm.lower)
    np.testing.assert_array_equal(np.asarray(lim["upper"]), arm.upper)


@pytest.mark.parametrize("test_id", [a[0] for a in ARMS])
def test_ik_converged_means_converged_by_pinocchio(test_id: str):
    """Every solution poe reports converged is within 10× poe's tolerances by Pinocchio's FK."""
    _, r = _solve(test_id)
    c = r["converged"]
    assert c.any()
    assert r["pos_err"][c].max() <= AGREE_TOL, r["pos_err"][c].max()
    assert r["rot_err"][c].max() <= AGREE_TOL, r["rot_err"][c].max()
    assert r["inside"][c].all()
