"""poe_py.mr against the modern_robotics package itself: MR's own docstring examples, the Sawyer
in MR form, and seeded random chains and inputs. Tolerance: see conftest.close (≤ 1e-9).

MR's kinematics docstring examples (FKinSpace, FKinBody, IKin*, Jacobian*) contain pitched screw
joints (ω·v ≠ 0), which poe cannot represent: for those the test checks that InvalidModelError is
raised, then compares on the same example with each axis projected to zero pitch.
"""

from __future__ import annotations

import numpy as np
import pytest

import modern_robotics as mr

import poe_py
import poe_py.mr as pm
from conftest import MR3_G, MR3_M, MR3_S, close, home_of, pose, rot

TESTED: set[str] = set()


def tested(*names: str) -> None:
    TESTED.update(names)


def zero_pitch(slist: np.ndarray) -> np.ndarray:
    """Each revolute column's v made orthogonal to its (unit-normalised) ω."""
    s = np.array(slist, dtype=float)
    for i in range(s.shape[1]):
        w = s[:3, i]
        nw = np.linalg.norm(w)
        if nw > 1e-6:
            u = w / nw
            s[3:, i] -= (s[3:, i] @ u) * u
    return s


# ----------------------------------------------------------------------------- docstring examples

DOC_M = np.array([[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]], dtype=float)
DOC_BLIST = np.array([[0, 0, -1, 2, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0.1]], dtype=float).T
DOC_SLIST = np.array([[0, 0, 1, 4, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, -1, -6, 0, -0.1]], dtype=float).T
DOC_THETA = np.array([np.pi / 2.0, 3, np.pi])
DOC_J = np.array([[0, 0, 1, 0, 0.2, 0.2], [1, 0, 0, 2, 0, 3], [0, 1, 0, 0, 2, 1], [1, 0, 0, 0.2, 0.3, 0.4]], dtype=float).T
DOC_JTHETA = np.array([0.2, 1.1, 0.1, 1.2])
DOC_IK_T = np.array([[0, 1, 0, -5], [1, 0, 0, 4], [0, 0, -1, 1.6858], [0, 0, 0, 1]], dtype=float)
SO3 = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], dtype=float)
SKEW = np.array([[0, -3, 2], [3, 0, -1], [-2, 1, 0]], dtype=float)
T_DOC = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 3], [0, 0, 0, 1]], dtype=float)


def test_docstring_so3_se3():
    close(pm.RotInv(SO3), mr.RotInv(SO3))
    close(pm.VecToso3([1, 2, 3]), mr.VecToso3(np.array([1, 2, 3])))
    close(pm.so3ToVec(SKEW), mr.so3ToVec(SKEW))
    close(pm.MatrixExp3(SKEW), mr.MatrixExp3(SKEW))
    close(pm.MatrixLog3(SO3), mr.MatrixLog3(SO3))
    R = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)
    close(pm.RpToTrans(R, [1, 2, 5]), mr.RpToTrans(R, np.array([1, 2, 5])))
    for a, b in zip(pm.TransToRp(T_DOC), mr.TransToRp(T_DOC)):
        close(a, b)
    close(pm.TransInv(T_DOC), mr.TransInv(T_DOC))
    V = np.array([1, 2, 3, 4, 5, 6], dtype=float)
    close(pm.VecTose3(V), mr.VecTose3(V))
    se3 = np.array([[0, -3, 2, 4], [3, 0, -1, 5], [-2, 1, 0, 6], [0, 0, 0, 0]], dtype=float)
    close(pm.se3ToVec(se3), mr.se3ToVec(se3))
    close(pm.Adjoint(T_DOC), mr.Adjoint(T_DOC))
    exp = np.array([[0, 0, 0, 0], [0, 0, -1.57079632, 2.35619449], [0, 1.57079632, 0, 2.35619449], [0, 0, 0, 0]])
    close(pm.MatrixExp6(exp), mr.MatrixExp6(exp))
    close(pm.MatrixLog6(T_DOC), mr.MatrixLog6(T_DOC))
    close(pm.ad(V), mr.ad(V))
    m = np.array([[0.675, 0.150, 0.720], [0.370, 0.771, -0.511], [-0.630, 0.619, 0.472]])
    close(pm.ProjectToSO3(m), mr.ProjectToSO3(m))
    m4 = np.array([[0.675, 0.150, 0.720, 1.2], [0.370, 0.771, -0.511, 5.4], [-0.630, 0.619, 0.472, 3.6], [0.003, 0.002, 0.010, 0.9]])
    close(pm.ProjectToSE3(m4), mr.ProjectToSE3(m4))
    tested(
        "RotInv", "VecToso3", "so3ToVec", "MatrixExp3", "MatrixLog3", "RpToTrans", "TransToRp", "TransInv",
        "VecTose3", "se3ToVec", "Adjoint", "MatrixExp6", "MatrixLog6", "ad", "ProjectToSO3", "ProjectToSE3",
    )


def test_docstring_kinematics_pitched_joints_are_refused_then_match_at_zero_pitch():
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        pm.FKinSpace(DOC_M, DOC_SLIST, DOC_THETA)
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        pm.FKinBody(DOC_M, DOC_BLIST, DOC_THETA)
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        pm.JacobianSpace(DOC_J, DOC_JTHETA)
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        pm.JacobianBody(DOC_J, DOC_JTHETA)
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        pm.IKinSpace(DOC_SLIST, DOC_M, DOC_IK_T, [1.5, 2.5, 3], 0.01, 0.001)
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        pm.IKinBody(DOC_BLIST, DOC_M, DOC_IK_T, [1.5, 2.5, 3], 0.01, 0.001)
    s, b, j = zero_pitch(DOC_SLIST), zero_pitch(DOC_BLIST), zero_pitch(DOC_J)
    close(pm.FKinSpace(DOC_M, s, DOC_THETA), mr.FKinSpace(DOC_M, s, DOC_THETA))
    close(pm.FKinBody(DOC_M, b, DOC_THETA), mr.FKinBody(DOC_M, b, DOC_THETA))
    close(pm.JacobianSpace(j, DOC_JTHETA), mr.JacobianSpace(j, DOC_JTHETA))
    close(pm.JacobianBody(j, DOC_JTHETA), mr.JacobianBody(j, DOC_JTHETA))
    # IK on the zero-pitch example: a reachable target, tight tolerances, both from MR's seed.
    for ik_poe, ik_mr, lst, fk in [
        (pm.IKinSpace, mr.IKinSpace, s, mr.FKinSpace),
        (pm.IKinBody, mr.IKinBody, b, mr.FKinBody),
    ]:
        target = fk(DOC_M, lst, np.array([1.6, 2.4, 3.05]))
        th_p, ok_p = ik_poe(lst, DOC_M, target, np.array([1.5, 2.5, 3.0]), 1e-11, 1e-11)
        th_m, ok_m = ik_mr(lst, DOC_M, target, np.array([1.5, 2.5, 3.0]), 1e-11, 1e-11)
        assert ok_p and ok_m
        close(th_p, th_m)
    tested("FKinSpace", "FKinBody", "JacobianSpace", "JacobianBody", "IKinSpace", "IKinBody")


def test_docstring_dynamics_three_link_arm():
    th, dth, ddth = np.array([0.1, 0.1, 0.1]), np.array([0.1, 0.2, 0.3]), np.array([2, 1.5, 1])
    g, F = np.array([0, 0, -9.8]), np.ones(6)
    args = (MR3_M, MR3_G, MR3_S)
    close(pm.InverseDynamics(th, dth, ddth, g, F, *args), mr.InverseDynamics(th, dth, ddth, g, F, *args))
    # The printed golden value too (MR's docstring).
    close(pm.InverseDynamics(th, dth, ddth, g, F, *args), [74.69616155, -33.06766016, -3.23057314], tol=1e-8)
    close(pm.MassMatrix(th, *args), mr.MassMatrix(th, *args))
    close(pm.VelQuadraticForces(th, dth, *args), mr.VelQuadraticForces(th, dth, *args))
    close(pm.GravityForces(th, g, *args), mr.GravityForces(th, g, *args))
    close(pm.EndEffectorForces(th, F, *args), mr.EndEffectorForces(th, F, *args))
    tau = np.array([0.5, 0.6, 0.7])
    close(pm.ForwardDynamics(th, dth, tau, g, F, *args), mr.ForwardDynamics(th, dth, tau, g, F, *args))
    for a, b in zip(pm.EulerStep(th, dth, ddth, 0.1), mr.EulerStep(th, dth, ddth, 0.1)):
        close(a, b)
    eint = np.array([0.2, 0.2, 0.2])
    ref = (np.array([1.0, 1.0, 1.0]), np.array([2, 1.2, 2]), np.array([0.1, 0.1, 0.1]))
    close(
        pm.ComputedTorque(th, dth, eint, g, *args, *ref, 1.3, 1.2, 1.1),
        mr.ComputedTorque(th, dth, eint, g, *args, *ref, 1.3, 1.2, 1.1),
    )
    tested(
        "InverseDynamics", "MassMatrix", "VelQuadraticForces", "GravityForces", "EndEffectorForces",
        "ForwardDynamics", "EulerStep", "ComputedTorque",
    )


def test_docstring_dynamics_trajectories():
    args = (MR3_M, MR3_G, MR3_S)
    N, Tf = 1000, 3
    traj = mr.JointTrajectory(np.zeros(3), np.array([np.pi / 2] * 3), Tf, N, 5)
    thetamat = np.array(traj).copy()
    dthetamat, ddthetamat = np.zeros((N, 3)), np.zeros((N, 3))
    dt = Tf / (N - 1.0)
    for i in range(N - 1):
        dthetamat[i + 1] = (thetamat[i + 1] - thetamat[i]) / dt
        ddthetamat[i + 1] = (dthetamat[i + 1] - dthetamat[i]) / dt
    g, Ftipmat = np.array([0, 0, -9.8]), np.ones((N, 6))
    ours = pm.InverseDynamicsTrajectory(thetamat, dthetamat, ddthetamat, g, Ftipmat, *args)
    theirs = mr.InverseDynamicsTrajectory(thetamat, dthetamat, ddthetamat, g, Ftipmat, *args)
    # MR's NearZero: where ‖ω_i‖θ_i < 1e-6, MR's MatrixExp6 drops the rotation (an error of order
    # 1e-6 rad, 1e-4 N·m here, in the first few samples). Compare the other rows exactly, and the
    # first ones only to MR's own error bound.
    near_zero = np.any(np.abs(thetamat) * np.linalg.norm(MR3_S[:3], axis=0) < 1e-6, axis=1)
    assert 0 < near_zero.sum() < 10
    close(ours[~near_zero], theirs[~near_zero])
    close(ours[near_zero], theirs[near_zero], tol=1e-5)
    for i in np.flatnonzero(near_zero):
        close(ours[i], pm.InverseDynamics(thetamat[i], dthetamat[i], ddthetamat[i], g, Ftipmat[i], *args))
    taumat = np.array(
        [[3.63, -6.58, -5.57], [3.74, -5.55, -5.5], [4.31, -0.68, -5.19], [5.18, 5.63, -4.31], [5.85, 8.17, -2.59],
         [5.78, 2.79, -1.7], [4.99, -5.3, -1.19], [4.08, -9.41, 0.07], [3.56, -10.1, 0.97], [3.49, -9.41, 1.23]]
    )
    th, dth = np.array([0.1, 0.1, 0.1]), np.array([0.1, 0.2, 0.3])
    ft = np.ones((taumat.shape[0], 6))
    for a, b in zip(
        pm.ForwardDynamicsTrajectory(th, dth, taumat, g, ft, *args, 0.1, 8),
        mr.ForwardDynamicsTrajectory(th, dth, taumat, g, ft, *args, 0.1, 8),
    ):
        close(a, b)
    tested("InverseDynamicsTrajectory", "ForwardDynamicsTrajectory")


def test_docstring_trajectories():
    close(pm.CubicTimeScaling(2, 0.6), mr.CubicTimeScaling(2, 0.6))
    close(pm.QuinticTimeScaling(2, 0.6), mr.QuinticTimeScaling(2, 0.6))
    a = np.array([1, 0, 0, 1, 1, 0.2, 0, 1], dtype=float)
    b = np.array([1.2, 0.5, 0.6, 1.1, 2, 2, 0.9, 1])
    close(pm.JointTrajectory(a, b, 4, 6, 3), mr.JointTrajectory(a, b, 4, 6, 3))
    Xs = np.array([[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]], dtype=float)
    Xe = np.array([[0, 0, 1, 0.1], [1, 0, 0, 0], [0, 1, 0, 4.1], [0, 0, 0, 1]], dtype=float)
    ours, theirs = pm.ScrewTrajectory(Xs, Xe, 5, 4, 3), mr.ScrewTrajectory(Xs, Xe, 5, 4, 3)
    assert isinstance(ours, list) and len(ours) == len(theirs) == 4
    close(np.array(ours), np.array(theirs))
    ours, theirs = pm.CartesianTrajectory(Xs, Xe, 5, 4, 5), mr.CartesianTrajectory(Xs, Xe, 5, 4, 5)
    close(np.array(ours), np.array(theirs))
    tested("CubicTimeScaling", "QuinticTimeScaling", "JointTrajectory", "ScrewTrajectory", "CartesianTrajectory")


# ----------------------------------------------------------------------------- seeded random inputs


def test_random_so3_se3():
    rng = np.random.default_rng(7)
    for _ in range(200):
        w = rng.normal(size=3) * rng.uniform(0.01, 3.0)
        V = rng.normal(size=6)
        R = rot(rng, 3.0)
        T = pose(rng, 2.0, 3.0)
        close(pm.VecToso3(w), mr.VecToso3(w))
        close(pm.so3ToVec(mr.VecToso3(w)), w)
        close(pm.MatrixExp3(mr.VecToso3(w)), mr.MatrixExp3(mr.VecToso3(w)))
        close(pm.MatrixLog3(R), mr.MatrixLog3(R))
        close(pm.MatrixExp6(mr.VecTose3(V)), mr.MatrixExp6(mr.VecTose3(V)))
        close(pm.MatrixLog6(T), mr.MatrixLog6(T))
        close(pm.Adjoint(T), mr.Adjoint(T))
        close(pm.TransInv(T), mr.TransInv(T))
        close(pm.ad(V), mr.ad(V))
        close(pm.RotInv(R), mr.RotInv(R))


def test_log_near_pi_is_finite_where_mr_is_not():
    """MR's MatrixLog3 (arccos of the trace) fails at and near θ = π; poe does not."""
    rng = np.random.default_rng(11)
    worst = 0.0
    for k in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = pm.MatrixExp3(mr.VecToso3(axis * (np.pi - 10.0 ** -(k % 12))))
        L = pm.MatrixLog3(R)
        assert np.all(np.isfinite(L))
        worst = max(worst, float(np.max(np.abs(mr.MatrixExp3(L) - R))))
    assert worst < 1e-12
    # θ = π exactly, about a skewed axis: MR's arccos path divides by sin θ = 0 → inf/NaN or a
    # wrong rotation; poe's log is exact.
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    R = 2.0 * np.outer(axis, axis) - np.eye(3)
    L = pm.MatrixLog3(R)
    close(pm.MatrixExp3(L), R, tol=1e-14)
    close(np.linalg.norm(pm.so3ToVec(L)), np.pi, tol=1e-14)


def test_random_chains_kinematics(chains, sawyer, sawyer_mr):
    rng = np.random.default_rng(5)
    cases = [(home_of(Ml), Sl) for Ml, _, Sl in chains] + [(sawyer.home_pose, sawyer_mr[2])]
    for M, Slist in cases:
        n = Slist.shape[1]
        Blist = mr.Adjoint(mr.TransInv(M)) @ Slist
        for _ in range(20):
            th = rng.uniform(-np.pi, np.pi, size=n)
            close(pm.FKinSpace(M, Slist, th), mr.FKinSpace(M, Slist, th))
            close(pm.FKinBody(M, Blist, th), mr.FKinBody(M, Blist, th))
            close(pm.JacobianSpace(Slist, th), mr.JacobianSpace(Slist, th))
            close(pm.JacobianBody(Blist, th), mr.JacobianBody(Blist, th))


def test_random_chains_ik_near_the_seed_match_mr(chains, sawyer, sawyer_mr):
    """From a seed 0.05 rad from a solution, with tight tolerances, poe and MR converge to the same
    θ; poe also succeeds where MR's 20-iteration cap or undamped step fails."""
    rng = np.random.default_rng(9)
    cases = [(home_of(Ml), Sl) for Ml, _, Sl in chains[:3]] + [(sawyer.home_pose, sawyer_mr[2])]
    compared = 0
    for M, Slist in cases:
        n = Slist.shape[1]
        Blist = mr.Adjoint(mr.TransInv(M)) @ Slist
        for _ in range(10):
            th = rng.uniform(-2.0, 2.0, size=n)
            seed = th + rng.uniform(-0.05, 0.05, size=n)
            T = mr.FKinSpace(M, Slist, th)
            for ours, theirs, lst in [(pm.IKinSpace, mr.IKinSpace, Slist), (pm.IKinBody, mr.IKinBody, Blist)]:
                th_p, ok_p = ours(lst, M, T, seed, 1e-11, 1e-11)
                assert ok_p
                close(mr.FKinSpace(M, Slist, th_p), T, tol=1e-9)
                th_m, ok_m = theirs(lst, M, T, seed, 1e-11, 1e-11)
                if ok_m and n <= 6:
                    # Non-redundant chains: the solution near the seed is isolated.
                    close(th_p, th_m, tol=1e-8)
                    compared += 1
    assert compared > 10


def test_random_chains_dynamics(chains, sawyer_mr):
    rng = np.random.default_rng(3)
    for Mlist, Glist, Slist in list(chains) + [sawyer_mr]:
        n = Slist.shape[1]
        args = (Mlist, Glist, Slist)
        for _ in range(10):
            th, dth, ddth, tau = (rng.uniform(-2, 2, size=n) for _ in range(4))
            g = rng.normal(size=3) * 5
            F = rng.normal(size=6)
            close(pm.InverseDynamics(th, dth, ddth, g, F, *args), mr.InverseDynamics(th, dth, ddth, g, F, *args))
            close(pm.MassMatrix(th, *args), mr.MassMatrix(th, *args))
            close(pm.VelQuadraticForces(th, dth, *args), mr.VelQuadraticForces(th, dth, *args))
            close(pm.GravityForces(th, g, *args), mr.GravityForces(th, g, *args))
            close(pm.EndEffectorForces(th, F, *args), mr.EndEffectorForces(th, F, *args))
            close(pm.ForwardDynamics(th, dth, tau, g, F, *args), mr.ForwardDynamics(th, dth, tau, g, F, *args))
            kp, ki, kd = rng.uniform(0, 20, size=3)
            ref = tuple(rng.uniform(-1, 1, size=n) for _ in range(3))
            e = rng.uniform(-0.1, 0.1, size=n)
            close(
                pm.ComputedTorque(th, dth, e, g, *args, *ref, kp, ki, kd),
                mr.ComputedTorque(th, dth, e, g, *args, *ref, kp, ki, kd),
            )


def test_non_unit_axes_are_rescaled_exactly():
    """MR allows ‖ω‖ ≠ 1 (its own InverseDynamics example has ω = (1, 0, 1)); poe scales θ by ‖ω‖."""
    rng = np.random.default_rng(4)
    S = MR3_S.copy()
    S[:, 1] *= 2.5
    S[:, 2] *= 0.3
    args = (MR3_M, MR3_G, S)
    for _ in range(10):
        th, dth, ddth, tau = (rng.uniform(-1, 1, size=3) for _ in range(4))
        g, F = np.array([0, 0, -9.8]), rng.normal(size=6)
        close(pm.InverseDynamics(th, dth, ddth, g, F, *args), mr.InverseDynamics(th, dth, ddth, g, F, *args))
        close(pm.MassMatrix(th, *args), mr.MassMatrix(th, *args))
        close(pm.ForwardDynamics(th, dth, tau, g, F, *args), mr.ForwardDynamics(th, dth, tau, g, F, *args))
        close(pm.FKinSpace(home_of(MR3_M), S, th), mr.FKinSpace(home_of(MR3_M), S, th))
        close(pm.JacobianSpace(S, th), mr.JacobianSpace(S, th))
        close(pm.JacobianBody(S, th), mr.JacobianBody(S, th))


def test_random_trajectories():
    rng = np.random.default_rng(12)
    for _ in range(20):
        Tf = rng.uniform(0.5, 5)
        t = rng.uniform(0, Tf)
        close(pm.CubicTimeScaling(Tf, t), mr.CubicTimeScaling(Tf, t))
        close(pm.QuinticTimeScaling(Tf, t), mr.QuinticTimeScaling(Tf, t))
        n, N, method = int(rng.integers(1, 9)), int(rng.integers(2, 30)), int(rng.choice([3, 5]))
        a, b = rng.uniform(-3, 3, size=n), rng.uniform(-3, 3, size=n)
        close(pm.JointTrajectory(a, b, Tf, N, method), mr.JointTrajectory(a, b, Tf, N, method))
        Xs, Xe = pose(rng, 1.0, 2.5), pose(rng, 1.0, 2.5)
        close(np.array(pm.ScrewTrajectory(Xs, Xe, Tf, N, method)), np.array(mr.ScrewTrajectory(Xs, Xe, Tf, N, method)))
        close(
            np.array(pm.CartesianTrajectory(Xs, Xe, Tf, N, method)),
            np.array(mr.CartesianTrajectory(Xs, Xe, Tf, N, method)),
        )


def test_lists_are_accepted_like_mr():
    th = [0.1, 0.1, 0.1]
    close(
        pm.InverseDynamics(th, [0.1, 0.2, 0.3], [2, 1.5, 1], [0, 0, -9.8], [1] * 6, MR3_M.tolist(), MR3_G.tolist(), MR3_S.tolist()),
        mr.InverseDynamics(th, [0.1, 0.2, 0.3], [2, 1.5, 1], [0, 0, -9.8], [1] * 6, MR3_M, MR3_G, MR3_S),
    )


def test_every_mr_function_is_tested():
    """Runs last in this file (pytest keeps file order): every name in poe_py.mr.__all__ was
    compared with modern_robotics above."""
    missing = set(pm.__all__) - TESTED
    assert not missing, f"untested poe_py.mr functions: {sorted(missing)}"
    for name in pm.__all__:
        assert hasattr(mr, name), f"{name} is not a modern_robotics function"
