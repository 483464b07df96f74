"""Modern Robotics' functions, computed by poe.

The functions here have the names, arguments and return values of the ``modern_robotics``
package (Lynch & Park, *Modern Robotics*, 2017; PyPI ``modern-robotics`` 1.1.1), so that

    import modern_robotics as mr      →      import poe_py.mr as mr

is the only change a user makes. Arguments are MR's: ``Slist``/``Blist`` are (6, n) arrays whose
columns are screw axes (ω, v); ``Mlist`` holds the n + 1 relative link frames M_{i-1,i}
(M01, …, M_n,n+1); ``Glist`` the n spatial inertias G_i = diag(I_b, m·1) in those CG frames;
twists are (ω, v), wrenches (m, f). Every value comes from poe's Rust code (poe-core, poe-ik):
the MR formulas themselves are not re-implemented here.

Where poe differs from MR (each function's docstring repeats what applies to it):

* **Logarithms never return NaN.** MR's ``MatrixLog3``/``MatrixLog6`` take ``arccos`` of the trace,
  which loses precision near θ = 0 and returns NaN (or a wrong axis) near θ = π (MR issue #39);
  poe's ``log3`` uses atan2 of the skew and trace parts and reads the axis from the symmetric
  part near π, accurate to machine precision on all of [0, π].
* **Tolerances are named, not ``NearZero`` = 1e-6.** MR treats ‖ω‖ < 1e-6 as zero in
  ``MatrixExp3/6`` (an error of order 1e-6 there); poe switches to Taylor series below
  θ = 1.2e-4, where they are exact to machine precision.
* **IK.** ``IKinSpace``/``IKinBody`` run poe's damped Newton–Raphson (step clamp 0.5 rad,
  adaptive damping) with joint limits off, no restarts, and up to 100 iterations instead of
  MR's hard-coded 20. ``eomg``/``ev`` bound the rotation angle [rad] and the position error of
  the tool [m], not the norms of the error twist's parts (MR's ‖v_s‖ is the velocity of the
  point at the origin of {s}). A solution near the seed is the same one MR finds.
* **Joints.** poe models revolute joints (unit ω, zero pitch) and prismatic ones (ω = 0, unit
  v). A screw axis with ‖ω‖ ≠ 1 (e.g. MR's InverseDynamics example, ω = (1, 0, 1)) is handled
  exactly by scaling: S = k·Ŝ with k = ‖ω‖ (‖v‖ for prismatic), so e^{[S]θ} = e^{[Ŝ]kθ}, and
  joint rates, accelerations, torques, Jacobian columns and the mass matrix are scaled by k.
  A **pitched** screw joint (ω·v ≠ 0 after normalising, e.g. the third joint of MR's
  ``FKinSpace``/``FKinBody``/``IKin*`` examples and every joint of its ``Jacobian*`` examples)
  raises ``InvalidModelError``: poe-core has no screw joints.
* **Inputs are validated.** Poses must be in SE(3) and rotations in SO(3) to 1e-6
  (``InvalidInputError`` otherwise); NaN raises ``InvalidInputError``; ``Glist`` entries must be
  diag(I_b, m·1)-shaped and positive definite (``InvalidModelError``).
* **Time scalings clamp t** to [0, Tf] (MR evaluates the polynomial outside it).

MR functions without a counterpart here (no poe function to call): ``NearZero``, ``Normalize``,
``AxisAng3``, ``AxisAng6``, ``ScrewToAxis``, ``DistanceToSO3``, ``DistanceToSE3``, ``TestIfSO3``,
``TestIfSE3`` and ``SimulateControl``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, List, Tuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _poe

__all__ = [
    "RotInv",
    "VecToso3",
    "so3ToVec",
    "MatrixExp3",
    "MatrixLog3",
    "ProjectToSO3",
    "ProjectToSE3",
    "RpToTrans",
    "TransToRp",
    "TransInv",
    "VecTose3",
    "se3ToVec",
    "Adjoint",
    "MatrixExp6",
    "MatrixLog6",
    "ad",
    "FKinBody",
    "FKinSpace",
    "JacobianBody",
    "JacobianSpace",
    "IKinBody",
    "IKinSpace",
    "InverseDynamics",
    "MassMatrix",
    "VelQuadraticForces",
    "GravityForces",
    "EndEffectorForces",
    "ForwardDynamics",
    "EulerStep",
    "InverseDynamicsTrajectory",
    "ForwardDynamicsTrajectory",
    "CubicTimeScaling",
    "QuinticTimeScaling",
    "JointTrajectory",
    "ScrewTrajectory",
    "CartesianTrajectory",
    "ComputedTorque",
]

Array = NDArray[np.float64]

# ‖ω‖ at or below this makes a screw axis prismatic (MR's NearZero threshold, so that the same
# axes are prismatic for both).
_PRISMATIC_OMEGA = 1e-6


def _f64(x: ArrayLike, name: str) -> Array:
    a = np.asarray(x)
    if a.dtype.kind not in "biuf":
        raise TypeError(f"{name}: expected an array of real numbers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _screw_columns(slist: ArrayLike, name: str) -> Tuple[Array, Array]:
    """(S rows (n, 6) normalised, scale k (n,)) from MR's (6, n) screw-axis columns."""
    s = _f64(slist, name)
    if s.ndim == 1 and s.shape[0] == 6:
        s = s.reshape(6, 1)
    if s.ndim != 2 or s.shape[0] != 6:
        raise ValueError(f"{name}: expected shape (6, n), got {s.shape}")
    rows = np.ascontiguousarray(s.T)
    w = np.linalg.norm(rows[:, :3], axis=1)
    v = np.linalg.norm(rows[:, 3:], axis=1)
    k = np.where(w > _PRISMATIC_OMEGA, w, v)
    if np.any(k == 0.0):
        i = int(np.flatnonzero(k == 0.0)[0])
        raise ValueError(f"{name}: screw axis {i} is zero")
    return np.ascontiguousarray(rows / k[:, None]), np.ascontiguousarray(k)


@lru_cache(maxsize=64)
def _robot_cached(s: bytes, n: int, m: bytes, mlist: bytes, glist: bytes) -> _poe.Robot:
    S = np.frombuffer(s).reshape(n, 6)
    if mlist:
        ML = np.frombuffer(mlist).reshape(n + 1, 4, 4)
        GL = np.frombuffer(glist).reshape(n, 6, 6)
        return _poe.Robot.from_screws(S, None, Mlist=ML, Glist=GL)
    return _poe.Robot.from_screws(S, np.frombuffer(m).reshape(4, 4))


def _kinematic(s_rows: Array, M: ArrayLike) -> _poe.Robot:
    m = _f64(M, "M")
    if m.shape != (4, 4):
        raise ValueError(f"M: expected shape (4, 4), got {m.shape}")
    return _robot_cached(s_rows.tobytes(), s_rows.shape[0], m.tobytes(), b"", b"")


def _space(Slist: ArrayLike, M: ArrayLike) -> Tuple[_poe.Robot, Array]:
    s, k = _screw_columns(Slist, "Slist")
    return _kinematic(s, M), k


def _body(Blist: ArrayLike, M: ArrayLike) -> Tuple[_poe.Robot, Array]:
    """A model whose body screw axes are Blist: S_i = Ad_M B_i (a change of frame)."""
    b, k = _screw_columns(Blist, "Blist")
    s = b @ _poe.adjoint(_f64(M, "M")).T
    return _kinematic(np.ascontiguousarray(s), M), k


def _dynamic(Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike) -> Tuple[_poe.Robot, Array]:
    s, k = _screw_columns(Slist, "Slist")
    n = s.shape[0]
    ml = _f64(Mlist, "Mlist")
    gl = _f64(Glist, "Glist")
    if ml.shape != (n + 1, 4, 4):
        raise ValueError(f"Mlist: expected {n + 1} frames of shape (4, 4) for {n} joints, got shape {ml.shape}")
    if gl.shape != (n, 6, 6):
        raise ValueError(f"Glist: expected {n} inertias of shape (6, 6), got shape {gl.shape}")
    return _robot_cached(s.tobytes(), n, b"", ml.tobytes(), gl.tobytes()), k


def _joints(x: ArrayLike, n: int, name: str) -> Array:
    a = _f64(x, name)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {a.shape}")
    return a


# ------------------------------------------------------------------------------- SO(3), SE(3)


def RotInv(R: ArrayLike) -> Array:
    """Inverse of a rotation matrix: its transpose Rᵀ (3, 3)."""
    return np.ascontiguousarray(_f64(R, "R").T)


def VecToso3(omg: ArrayLike) -> Array:
    """[ω] (3, 3), the skew-symmetric matrix of ω (3,) (poe: ``hat``)."""
    return _poe.hat(omg)


def so3ToVec(so3mat: ArrayLike) -> Array:
    """ω (3,) of [ω] (poe: ``vee``). For a skew-symmetric matrix this equals MR's
    (m[2,1], m[0,2], m[1,0]); for any other matrix poe reads its skew part ½(m − mᵀ)."""
    return _poe.vee(so3mat)


def MatrixExp3(so3mat: ArrayLike) -> Array:
    """exp([ω̂]θ) ∈ SO(3) of an so(3) matrix (Rodrigues; poe: ``exp3``). MR treats ‖ω‖ < 1e-6 as
    zero (NearZero); poe uses a Taylor series below θ = 1.2e-4, exact to machine precision."""
    return _poe.exp3(_poe.vee(so3mat))


def MatrixLog3(R: ArrayLike) -> Array:
    """log(R) ∈ so(3), the matrix [ω̂]θ with θ ∈ [0, π] (poe: ``log3``). Unlike MR's arccos
    formula it is accurate near θ = 0 and never NaN near θ = π (MR issue #39). R must be in
    SO(3) to 1e-6 (InvalidInputError otherwise)."""
    return _poe.hat(_poe.log3(R))


def ProjectToSO3(mat: ArrayLike) -> Array:
    """The rotation nearest to a 3×3 matrix (SVD, det +1; poe: ``project_to_so3``). MR's
    det < 0 branch indexes the singular values as a matrix and fails; poe flips the last
    left singular vector instead."""
    return _poe.project_to_so3(mat)


def ProjectToSE3(mat: ArrayLike) -> Array:
    """The SE(3) matrix nearest to a 4×4 one: its rotation block projected to SO(3), its
    translation kept."""
    m = _f64(mat, "mat")
    if m.shape != (4, 4):
        raise ValueError(f"mat: expected shape (4, 4), got {m.shape}")
    return RpToTrans(ProjectToSO3(m[:3, :3]), m[:3, 3])


def RpToTrans(R: ArrayLike, p: ArrayLike) -> Array:
    """[[R, p], [0, 0, 0, 1]] (4, 4) from R (3, 3) and p (3,) (assembled as given, as MR)."""
    r = _f64(R, "R")
    pv = _f64(p, "p").reshape(-1)
    if r.shape != (3, 3) or pv.shape != (3,):
        raise ValueError(f"RpToTrans: expected R (3, 3) and p (3,), got {r.shape} and {pv.shape}")
    T = np.eye(4)
    T[:3, :3] = r
    T[:3, 3] = pv
    return T


def TransToRp(T: ArrayLike) -> Tuple[Array, Array]:
    """(R (3, 3), p (3,)) of a 4×4 transform."""
    t = _f64(T, "T")
    if t.shape != (4, 4):
        raise ValueError(f"T: expected shape (4, 4), got {t.shape}")
    return np.ascontiguousarray(t[:3, :3]), np.ascontiguousarray(t[:3, 3])


def TransInv(T: ArrayLike) -> Array:
    """T⁻¹ = [[Rᵀ, −Rᵀp], [0, 1]] (poe: ``pose_inverse``); T must be in SE(3) to 1e-6."""
    return _poe.pose_inverse(T)


def VecTose3(V: ArrayLike) -> Array:
    """[V] ∈ se(3) (4, 4) of a twist V = (ω, v) (6,) (poe: ``hat6``)."""
    return _poe.hat6(V)


def se3ToVec(se3mat: ArrayLike) -> Array:
    """V = (ω, v) (6,) of [V] (poe: ``vee6``; reads the same entries as MR)."""
    return _poe.vee6(se3mat)


def Adjoint(T: ArrayLike) -> Array:
    """Ad_T (6, 6) = [[R, 0], [[p]R, R]] (poe: ``adjoint``); T must be in SE(3) to 1e-6."""
    return _poe.adjoint(T)


def MatrixExp6(se3mat: ArrayLike) -> Array:
    """exp([S]θ) ∈ SE(3) of an se(3) matrix (poe: ``exp6``). MR treats ‖ω‖ < 1e-6 as a pure
    translation (NearZero); poe's series below θ = 1.2e-4 are exact to machine precision."""
    return _poe.exp6(_poe.vee6(se3mat))


def MatrixLog6(T: ArrayLike) -> Array:
    """log(T) ∈ se(3) (4, 4) (poe: ``log6``). Accurate near θ = 0 and never NaN near θ = π, where
    MR's arccos-based MatrixLog3 fails. T must be in SE(3) to 1e-6."""
    return _poe.hat6(_poe.log6(T))


def ad(V: ArrayLike) -> Array:
    """ad_V (6, 6) = [[[ω], 0], [[v], [ω]]] of a twist V = (ω, v) (poe: ``ad``)."""
    return _poe.ad(V)


# ------------------------------------------------------------------------------- kinematics


def FKinSpace(M: ArrayLike, Slist: ArrayLike, thetalist: ArrayLike) -> Array:
    """T = e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M (4, 4) (poe: ``Robot.fk_space``). Slist (6, n) columns
    (ω, v). Pitched screw joints raise InvalidModelError (poe has revolute and prismatic
    joints only); non-unit axes are handled by scaling θ."""
    robot, k = _space(Slist, M)
    return robot.fk_space(k * _joints(thetalist, k.shape[0], "thetalist"))


def FKinBody(M: ArrayLike, Blist: ArrayLike, thetalist: ArrayLike) -> Array:
    """T = M e^{[B_1]θ_1}⋯e^{[B_n]θ_n} (4, 4) (poe: ``Robot.fk_body``, with S_i = Ad_M B_i).
    Blist (6, n) columns (ω, v) in the end-effector frame. Pitched joints raise
    InvalidModelError."""
    robot, k = _body(Blist, M)
    return robot.fk_body(k * _joints(thetalist, k.shape[0], "thetalist"))


def JacobianSpace(Slist: ArrayLike, thetalist: ArrayLike) -> Array:
    """Space Jacobian J_s(θ) (6, n), rows (ω, v) (poe: ``Robot.jacobian_space``). Pitched
    joints raise InvalidModelError; non-unit axes scale their column."""
    robot, k = _space(Slist, np.eye(4))
    return robot.jacobian_space(k * _joints(thetalist, k.shape[0], "thetalist")) * k


def JacobianBody(Blist: ArrayLike, thetalist: ArrayLike) -> Array:
    """Body Jacobian J_b(θ) (6, n), rows (ω, v) (poe: ``Robot.jacobian_body``). Pitched joints
    raise InvalidModelError; non-unit axes scale their column."""
    robot, k = _space(Blist, np.eye(4))
    return robot.jacobian_body(k * _joints(thetalist, k.shape[0], "thetalist")) * k


def _ik(robot: _poe.Robot, k: Array, T: ArrayLike, thetalist0: ArrayLike, eomg: float, ev: float, frame: str) -> Tuple[Array, bool]:
    seed = k * _joints(thetalist0, k.shape[0], "thetalist0")
    r = robot.ik(
        T,
        seed,
        eps_omega=float(eomg),
        eps_v=float(ev),
        restarts=0,
        respect_limits=False,
        frame=frame,
        raise_on_failure=False,
    )
    return r.joints / k, bool(r.converged)


def IKinBody(
    Blist: ArrayLike, M: ArrayLike, T: ArrayLike, thetalist0: ArrayLike, eomg: float, ev: float
) -> Tuple[Array, bool]:
    """(θ, success) with M e^{[B_1]θ_1}⋯e^{[B_n]θ_n} = T, from the seed thetalist0 (poe:
    ``Robot.ik(frame="body")``).

    poe runs its own robust Newton–Raphson (damped least squares, step clamp, up to 100
    iterations, no restarts, joint limits off) instead of MR's undamped pseudo-inverse with
    ``maxiterations = 20`` hard-coded. success means the rotation angle of R_sbᵀR_sd is at most
    eomg [rad] and the tool position error at most ev [m]. Pitched joints raise
    InvalidModelError; T must be in SE(3) to 1e-6."""
    robot, k = _body(Blist, M)
    return _ik(robot, k, T, thetalist0, eomg, ev, "body")


def IKinSpace(
    Slist: ArrayLike, M: ArrayLike, T: ArrayLike, thetalist0: ArrayLike, eomg: float, ev: float
) -> Tuple[Array, bool]:
    """(θ, success) with e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M = T, from the seed thetalist0 (poe:
    ``Robot.ik(frame="space")``).

    poe runs its own robust Newton–Raphson (damped least squares, step clamp, up to 100
    iterations, no restarts, joint limits off) instead of MR's undamped pseudo-inverse with
    ``maxiterations = 20`` hard-coded. success means the rotation angle of R_sbᵀR_sd is at most
    eomg [rad] and the tool position error at most ev [m] (MR checks ‖ω_s‖ and ‖v_s‖ of the
    space error twist; ‖v_s‖ is not a position error). Pitched joints raise InvalidModelError."""
    robot, k = _space(Slist, M)
    return _ik(robot, k, T, thetalist0, eomg, ev, "space")


# ------------------------------------------------------------------------------- dynamics


def InverseDynamics(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    ddthetalist: ArrayLike,
    g: ArrayLike,
    Ftip: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
) -> Array:
    """τ = M(θ)θ̈ + c(θ, θ̇) + g(θ) + J_bᵀF_tip (n,) by recursive Newton–Euler (poe:
    ``Robot.rnea``). Ftip = (m, f) applied by the end effector, in its frame."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    n = k.shape[0]
    q = k * _joints(thetalist, n, "thetalist")
    qd = k * _joints(dthetalist, n, "dthetalist")
    qdd = k * _joints(ddthetalist, n, "ddthetalist")
    return robot.rnea(q, qd, qdd, gravity=g, f_tip=Ftip) * k


def MassMatrix(thetalist: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike) -> Array:
    """M(θ) (n, n), by the composite-rigid-body algorithm (poe: ``Robot.mass_matrix``; MR builds it
    from n RNEA calls; the results agree to rounding)."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    m = robot.mass_matrix(k * _joints(thetalist, k.shape[0], "thetalist"))
    return m * k[:, None] * k[None, :]


def VelQuadraticForces(
    thetalist: ArrayLike, dthetalist: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike
) -> Array:
    """c(θ, θ̇) (n,): Coriolis and centripetal torques (poe: ``Robot.velocity_torques``)."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    n = k.shape[0]
    return robot.velocity_torques(k * _joints(thetalist, n, "thetalist"), k * _joints(dthetalist, n, "dthetalist")) * k


def GravityForces(thetalist: ArrayLike, g: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike) -> Array:
    """g(θ) (n,): the torques that hold the arm against gravity g (3,) (poe:
    ``Robot.gravity_torques``)."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    return robot.gravity_torques(k * _joints(thetalist, k.shape[0], "thetalist"), g) * k


def EndEffectorForces(thetalist: ArrayLike, Ftip: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike) -> Array:
    """J_bᵀ(θ)F_tip (n,): the torques to apply the wrench Ftip = (m, f) at the end effector
    (poe: ``Robot.tip_torques``)."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    return robot.tip_torques(k * _joints(thetalist, k.shape[0], "thetalist"), Ftip) * k


def ForwardDynamics(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    taulist: ArrayLike,
    g: ArrayLike,
    Ftip: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
) -> Array:
    """θ̈ = M(θ)⁻¹(τ − h(θ, θ̇) − J_bᵀF_tip) (n,) (poe: ``Robot.forward_dynamics``, CRBA + Cholesky
    instead of MR's explicit inverse)."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    n = k.shape[0]
    q = k * _joints(thetalist, n, "thetalist")
    qd = k * _joints(dthetalist, n, "dthetalist")
    tau = _joints(taulist, n, "taulist") / k
    return robot.forward_dynamics(q, qd, tau, gravity=g, f_tip=Ftip) / k


def EulerStep(thetalist: ArrayLike, dthetalist: ArrayLike, ddthetalist: ArrayLike, dt: float) -> Tuple[Array, Array]:
    """One explicit Euler step (θ + dt·θ̇, θ̇ + dt·θ̈), as MR. poe's own integrators
    (``Robot.rk4_step``) are fourth-order; this two-line update is kept only so that MR code
    runs unchanged."""
    q = _f64(thetalist, "thetalist")
    return q + dt * _f64(dthetalist, "dthetalist"), _f64(dthetalist, "dthetalist") + dt * _f64(ddthetalist, "ddthetalist")


def InverseDynamicsTrajectory(
    thetamat: ArrayLike,
    dthetamat: ArrayLike,
    ddthetamat: ArrayLike,
    g: ArrayLike,
    Ftipmat: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
) -> Array:
    """τ (N, n) along a trajectory: one RNEA per row of thetamat, dthetamat, ddthetamat (N, n) and
    Ftipmat (N, 6) (poe: the batch form of ``Robot.rnea``, in parallel)."""
    robot, k = _dynamic(Mlist, Glist, Slist)
    q, qd, qdd = _f64(thetamat, "thetamat"), _f64(dthetamat, "dthetamat"), _f64(ddthetamat, "ddthetamat")
    return robot.rnea(q * k, qd * k, qdd * k, gravity=g, f_tip=_f64(Ftipmat, "Ftipmat")) * k


def ForwardDynamicsTrajectory(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    taumat: ArrayLike,
    g: ArrayLike,
    Ftipmat: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
    dt: float,
    intRes: int,
) -> Tuple[Array, Array]:
    """(thetamat, dthetamat) (N, n): MR's explicit-Euler simulation under the torques taumat
    (N, n), intRes Euler steps per dt, with poe's ``ForwardDynamics`` at each step. (poe's own
    simulations use RK4: ``Robot.rk4_step``.)"""
    tau = _f64(taumat, "taumat")
    ftip = _f64(Ftipmat, "Ftipmat")
    q, qd = _f64(thetalist, "thetalist"), _f64(dthetalist, "dthetalist")
    N = tau.shape[0]
    qs, qds = np.zeros((N, q.shape[0])), np.zeros((N, q.shape[0]))
    qs[0], qds[0] = q, qd
    h = 1.0 * dt / intRes
    for i in range(N - 1):
        for _ in range(intRes):
            qdd = ForwardDynamics(q, qd, tau[i], g, ftip[i], Mlist, Glist, Slist)
            q, qd = EulerStep(q, qd, qdd, h)
        qs[i + 1], qds[i + 1] = q, qd
    return qs, qds


# ------------------------------------------------------------------------------- trajectories


def CubicTimeScaling(Tf: float, t: float) -> float:
    """s(t) = 3(t/Tf)² − 2(t/Tf)³ (poe: ``time_scaling(t, Tf, "cubic")``; t is clamped to
    [0, Tf], where MR extrapolates the polynomial)."""
    return float(_poe.time_scaling(float(t), float(Tf), "cubic")[0])


def QuinticTimeScaling(Tf: float, t: float) -> float:
    """s(t) = 10(t/Tf)³ − 15(t/Tf)⁴ + 6(t/Tf)⁵ (poe: ``time_scaling(t, Tf, "quintic")``; t is
    clamped to [0, Tf])."""
    return float(_poe.time_scaling(float(t), float(Tf), "quintic")[0])


def _times(Tf: float, N: int, method: int) -> Tuple[Array, str]:
    N = int(N)
    if N < 2:
        raise ValueError(f"N: at least 2 points are needed, got {N}")
    return (Tf / (N - 1.0)) * np.arange(N, dtype=np.float64), ("cubic" if method == 3 else "quintic")


def JointTrajectory(thetastart: ArrayLike, thetaend: ArrayLike, Tf: float, N: int, method: int) -> Array:
    """(N, n) joint positions of the straight joint-space line from thetastart to thetaend over
    Tf, at N evenly spaced times, cubic (method 3) or quintic (otherwise) time scaling (poe:
    ``joint_line``)."""
    t, scaling = _times(Tf, N, method)
    return _poe.joint_line(thetastart, thetaend, t, float(Tf), scaling)[0]


def ScrewTrajectory(Xstart: ArrayLike, Xend: ArrayLike, Tf: float, N: int, method: int) -> List[Array]:
    """N poses (4, 4) along the constant screw X(s) = X_start exp(log(X_start⁻¹X_end)s) (poe:
    ``cartesian_trajectory(path="screw")``)."""
    t, scaling = _times(Tf, N, method)
    return list(_poe.cartesian_trajectory(Xstart, Xend, t, float(Tf), scaling, "screw")[0])


def CartesianTrajectory(Xstart: ArrayLike, Xend: ArrayLike, Tf: float, N: int, method: int) -> List[Array]:
    """N poses (4, 4): the origin on a straight line, the rotation R(s) = R_start
    exp(log(R_startᵀR_end)s) (poe: ``cartesian_trajectory(path="line")``)."""
    t, scaling = _times(Tf, N, method)
    return list(_poe.cartesian_trajectory(Xstart, Xend, t, float(Tf), scaling, "line")[0])


# ------------------------------------------------------------------------------- control


def ComputedTorque(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    eint: ArrayLike,
    g: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
    thetalistd: ArrayLike,
    dthetalistd: ArrayLike,
    ddthetalistd: ArrayLike,
    Kp: float,
    Ki: float,
    Kd: float,
) -> Array:
    """Computed-torque control (MR Eq. 11.35): τ = M(θ)(θ̈_d + K_p e + K_i(e_int + e) + K_d ė)
    + h(θ, θ̇), e = θ_d − θ, evaluated as one RNEA with θ̈ = θ̈_d + K_p e + K_i(e_int + e) + K_d ė
    (M θ̈ + h is exactly RNEA(θ, θ̇, θ̈)); no tip wrench."""
    th = _f64(thetalist, "thetalist")
    e = _f64(thetalistd, "thetalistd") - th
    cmd = (
        _f64(ddthetalistd, "ddthetalistd")
        + Kp * e
        + Ki * (_f64(eint, "eint") + e)
        + Kd * (_f64(dthetalistd, "dthetalistd") - _f64(dthetalist, "dthetalist"))
    )
    return InverseDynamics(th, dthetalist, cmd, g, np.zeros(6), Mlist, Glist, Slist)
