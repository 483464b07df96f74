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

**Speed.** The kinematics, IK and dynamics functions are compiled (poe's Rust extension): a
call converts its arrays, checks their shapes and calls the library once, with nothing built
in Python. The chain's validated model is kept for the next call with the same arrays (compared
bit for bit, the last ``_poe.MR_CACHE_CAPACITY`` chains; ``clear_cache()`` empties it), so a
loop over configurations of one robot pays the validation once (≈ 10 µs) and then ≈ 1–2 µs
per call for a 7-joint arm.

MR functions without a counterpart here (no poe function to call): ``NearZero``, ``Normalize``,
``AxisAng3``, ``AxisAng6``, ``ScrewToAxis``, ``DistanceToSO3``, ``DistanceToSE3``, ``TestIfSO3``,
``TestIfSE3`` and ``SimulateControl``.
"""

from __future__ import annotations

from typing import List, Tuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _poe

# Computed in Rust (crates/poe-py/src/mr/): validation, the chain's model (cached by the exact
# bits of its arrays, see ``clear_cache``) and the library call, with no Python per call.
from ._poe import (
    ComputedTorque,
    EndEffectorForces,
    FKinBody,
    FKinSpace,
    ForwardDynamics,
    GravityForces,
    IKinBody,
    IKinSpace,
    InverseDynamics,
    InverseDynamicsTrajectory,
    JacobianBody,
    JacobianSpace,
    MassMatrix,
    VelQuadraticForces,
)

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


def _f64(x: ArrayLike, name: str) -> Array:
    a = np.asarray(x)
    if a.dtype.kind not in "biuf":
        raise TypeError(f"{name}: expected an array of real numbers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float64)


def clear_cache() -> int:
    """Forgets the validated chains kept for the functions above (poe extension, not in MR) and
    returns how many there were. A call with (Slist, M) or (Mlist, Glist, Slist) arrays identical
    bit for bit to those of a recent call reuses that call's validated model; any other arrays
    are validated and built anew (≈ 10 µs for 7 joints), and up to ``_poe.MR_CACHE_CAPACITY``
    chains are kept. Clearing is never needed for correctness."""
    return int(_poe.mr_clear_cache())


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


# ------------------------------------------------------------------------------- kinematics, dynamics
#
# FKinSpace, FKinBody, JacobianSpace, JacobianBody, IKinSpace, IKinBody, InverseDynamics,
# MassMatrix, VelQuadraticForces, GravityForces, EndEffectorForces, ForwardDynamics,
# InverseDynamicsTrajectory and ComputedTorque are the compiled functions imported above (their
# docstrings say what poe computes and where it differs from MR).


def EulerStep(thetalist: ArrayLike, dthetalist: ArrayLike, ddthetalist: ArrayLike, dt: float) -> Tuple[Array, Array]:
    """One explicit Euler step (θ + dt·θ̇, θ̇ + dt·θ̈), as MR. poe's own integrators
    (``Robot.rk4_step``) are fourth-order; this two-line update is kept only so that MR code
    runs unchanged."""
    q = _f64(thetalist, "thetalist")
    return q + dt * _f64(dthetalist, "dthetalist"), _f64(dthetalist, "dthetalist") + dt * _f64(ddthetalist, "ddthetalist")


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
