"""poe_py.mr's compiled functions (crates/poe-py/src/mr/): the model cache never returns a stale
or unvalidated chain, every input form MR users write gives MR's answer, and bad chains raise
the documented typed errors on every call. Oracle: the modern_robotics package."""

from __future__ import annotations

import numpy as np
import pytest

import modern_robotics as mr

import poe_py
import poe_py.mr as pm
from conftest import MR3_G, MR3_M, MR3_S, close, home_of

IIE, IME = poe_py.InvalidInputError, poe_py.InvalidModelError
TH, DTH, DDTH = np.array([0.1, 0.1, 0.1]), np.array([0.1, 0.2, 0.3]), np.array([2, 1.5, 1.0])
G, F = np.array([0, 0, -9.8]), np.ones(6)
M3 = home_of(MR3_M)


def test_functions_are_compiled():
    """The kinematics, IK and dynamics functions are the extension's own, not Python wrappers."""
    for name in [
        "FKinSpace", "FKinBody", "JacobianSpace", "JacobianBody", "IKinSpace", "IKinBody", "InverseDynamics",
        "MassMatrix", "VelQuadraticForces", "GravityForces", "EndEffectorForces", "ForwardDynamics",
        "InverseDynamicsTrajectory", "ComputedTorque",
    ]:
        f = getattr(pm, name)
        assert f is getattr(poe_py._poe, name)
        assert type(f).__name__ == "builtin_function_or_method"
        assert f.__doc__ and ("poe" in f.__doc__ or "RNEA" in f.__doc__)


def test_cache_is_keyed_on_every_bit():
    """Changing any entry of Slist, M, Mlist or Glist, even by one ulp, gives the new chain's
    answer (MR's), never the cached one's."""
    pm.clear_cache()
    base = pm.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M, MR3_G, MR3_S)
    close(base, mr.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M, MR3_G, MR3_S))
    def edits():
        S, Ml, Gl = MR3_S.copy(), MR3_M.copy(), MR3_G.copy()
        S[5, 2] += 0.25  # v_z of the third axis (still zero pitch: ω = y)
        yield S, MR3_M, MR3_G
        Ml[1, 0, 3] += 0.25  # a link offset
        yield MR3_S, Ml, MR3_G
        Gl = MR3_G.copy()
        Gl[2, 3:, 3:] *= 1.5  # a mass
        yield MR3_S, MR3_M, Gl
        Gl = MR3_G.copy()
        Gl[0, :3, :3] *= 1.3  # a rotational inertia
        yield MR3_S, MR3_M, Gl

    for S, Ml, Gl in edits():
        ours = pm.InverseDynamics(TH, DTH, DDTH, G, F, Ml, Gl, S)
        close(ours, mr.InverseDynamics(TH, DTH, DDTH, G, F, Ml, Gl, S))
        assert np.max(np.abs(ours - base)) > 1e-6
    # One ulp in M: a different chain (a fresh model), still the right pose.
    M2 = M3.copy()
    M2[0, 3] = np.nextafter(M2[0, 3], np.inf)
    for M in (M3, M2, M3):
        close(pm.FKinSpace(M, MR3_S, TH), mr.FKinSpace(M, MR3_S, TH))
    assert pm.clear_cache() >= 3


def test_cache_keeps_the_last_chains_and_stays_bounded():
    pm.clear_cache()
    rng = np.random.default_rng(1)
    cap = poe_py._poe.MR_CACHE_CAPACITY
    for k in range(cap + 5):
        S = MR3_S.copy()
        S[3:, 0] += rng.normal(size=3) * 0.01
        S[3:, 0] -= (S[3:, 0] @ S[:3, 0]) / (S[:3, 0] @ S[:3, 0]) * S[:3, 0]  # zero pitch
        close(pm.FKinSpace(M3, S, TH), mr.FKinSpace(M3, S, TH))
    assert pm.clear_cache() == cap


def test_a_bad_chain_raises_on_every_call():
    """A failed validation is not cached: the second call raises the same error."""
    pitched = MR3_S.copy()
    pitched[5, 0] = 0.3  # ω = (1, 0, 1)/√2 · √2, v·ω ≠ 0
    for _ in range(2):
        with pytest.raises(IME, match="pitch"):
            pm.FKinSpace(M3, pitched, TH)
        with pytest.raises(IME, match="pitch"):
            pm.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M, MR3_G, pitched)


def test_input_forms_give_mr_answers():
    """Lists, tuples, transposed (Fortran-order) arrays, float32 and int arrays, as MR users
    write them, give MR's values."""
    S_rows = MR3_S.T.copy()
    forms = [
        (M3, MR3_S, TH),
        (M3.tolist(), MR3_S.tolist(), TH.tolist()),
        (M3, S_rows.T, tuple(TH)),  # a transpose view, as np.array([...]).T
        (np.asfortranarray(M3), np.asfortranarray(MR3_S), TH[::-1].copy()[::-1]),
        (M3.astype(np.float32).astype(float), MR3_S, TH.astype(np.float32)),
    ]
    for M, S, th in forms:
        ref_th = np.asarray(th, dtype=float)
        close(pm.FKinSpace(M, S, th), mr.FKinSpace(np.asarray(M, float), np.asarray(S, float), ref_th))
        close(pm.JacobianSpace(S, th), mr.JacobianSpace(np.asarray(S, float), ref_th))
    ints = np.array([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]]).T  # int dtype, revolute about z
    close(pm.FKinSpace(np.eye(4), ints, [1, 2]), mr.FKinSpace(np.eye(4), ints.astype(float), np.array([1.0, 2.0])))
    args = (MR3_M.tolist(), [g.tolist() for g in MR3_G], MR3_S.T.tolist())
    with pytest.raises(ValueError, match="Slist"):  # (n, 6) rows instead of MR's (6, n) columns
        pm.InverseDynamics(TH, DTH, DDTH, G, F, *args)
    close(
        pm.InverseDynamics(list(TH), tuple(DTH), DDTH.tolist(), [0, 0, -9.8], [1] * 6, MR3_M.tolist(), MR3_G.tolist(), MR3_S.T.T),
        mr.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M, MR3_G, MR3_S),
    )


def test_one_axis_as_a_vector():
    """A single screw axis may be given as a (6,) vector (MR's one-joint chains)."""
    S = np.array([0, 0, 1, 0, -1, 0], dtype=float)
    close(pm.FKinSpace(M3, S, [0.7]), mr.FKinSpace(M3, S.reshape(6, 1), np.array([0.7])))


@pytest.mark.parametrize(
    "call, cls, words",
    [
        (lambda: pm.FKinSpace(M3, np.zeros((5, 3)), TH), ValueError, ["Slist", "(6, n)", "(5, 3)"]),
        (lambda: pm.FKinSpace(M3[:3], MR3_S, TH), ValueError, ["M", "(4, 4)"]),
        (lambda: pm.FKinSpace(M3, MR3_S, TH[:2]), ValueError, ["thetalist", "(3,)", "(2,)"]),
        (lambda: pm.FKinSpace(2 * M3, MR3_S, TH), IME, ["M", "SE(3)"]),
        (lambda: pm.FKinSpace(M3, np.where(MR3_S == 1, np.nan, MR3_S), TH), IIE, ["Slist", "not a finite number"]),
        (lambda: pm.FKinSpace(M3, np.zeros((6, 3)), TH), ValueError, ["Slist", "screw axis 0 is zero"]),
        (lambda: pm.FKinSpace(M3, np.zeros((6, 0)), []), IME, ["Slist", "1 to"]),
        (lambda: pm.JacobianBody(MR3_S, [0.1, np.inf, 0]), IIE, ["thetalist", "entry 1"]),
        (lambda: pm.IKinSpace(MR3_S, M3, 2 * M3, TH, 0.01, 0.001), IIE, ["T", "SE(3)"]),
        (lambda: pm.IKinSpace(MR3_S, M3, M3, TH, 0.0, 0.001), IIE, ["eps_omega"]),
        (lambda: pm.IKinBody(MR3_S, M3, M3, TH[:1], 0.01, 0.001), ValueError, ["thetalist0"]),
        (lambda: pm.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M[:3], MR3_G, MR3_S), ValueError, ["Mlist", "(4, 4, 4)"]),
        (lambda: pm.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M, MR3_G[:, :5], MR3_S), ValueError, ["Glist", "(3, 6, 6)"]),
        (lambda: pm.InverseDynamics(TH, DTH, DDTH, [0, 0], F, MR3_M, MR3_G, MR3_S), ValueError, ["g"]),
        (lambda: pm.InverseDynamics(TH, DTH, DDTH, [0, 0, np.nan], F, MR3_M, MR3_G, MR3_S), IIE, ["g", "finite"]),
        (lambda: pm.InverseDynamics(TH, DTH, DDTH, G, F[:5], MR3_M, MR3_G, MR3_S), ValueError, ["Ftip"]),
        (lambda: pm.InverseDynamics(TH, DTH, [1, 2], G, F, MR3_M, MR3_G, MR3_S), ValueError, ["ddthetalist"]),
        (lambda: pm.MassMatrix(TH, MR3_M * np.array([1, 1, 1, 1.0]), _scaled_g(-1.0), MR3_S), IME, ["link", "mass"]),
        (lambda: pm.MassMatrix(TH, MR3_M, _off_diagonal_g(), MR3_S), IME, ["Glist[1]", "diag(I_b, m·1)"]),
        (lambda: pm.MassMatrix(TH, MR3_M, _indefinite_g(), MR3_S), IME, ["positive"]),
        (lambda: pm.MassMatrix(TH, _bent_mlist(), MR3_G, MR3_S), IME, ["Mlist[2]", "SE(3)"]),
        (lambda: pm.MassMatrix(TH, MR3_M, np.where(MR3_G > 0.5, np.nan, MR3_G), MR3_S), IIE, ["Glist", "finite"]),
        (
            lambda: pm.InverseDynamicsTrajectory(np.zeros((4, 3)), np.zeros((5, 3)), np.zeros((4, 3)), G, np.zeros((4, 6)), MR3_M, MR3_G, MR3_S),
            ValueError,
            ["dthetamat", "5 rows"],
        ),
        (lambda: pm.ComputedTorque(TH, DTH, TH, G, MR3_M, MR3_G, MR3_S, TH, DTH, DDTH, np.nan, 1, 1), IIE, ["Kp"]),
    ],
)
def test_bad_inputs_raise_typed_errors_naming_the_problem(call, cls, words):
    with pytest.raises(Exception) as e:
        call()
    assert isinstance(e.value, cls), f"{type(e.value).__name__}: {e.value}"
    for w in words:
        assert w in str(e.value), f"{w!r} not in {e.value}"


def _scaled_g(mass: float) -> np.ndarray:
    g = MR3_G.copy()
    g[1, 3:, 3:] = np.eye(3) * mass
    return g


def _off_diagonal_g() -> np.ndarray:
    g = MR3_G.copy()
    g[1, 0, 4] = g[1, 4, 0] = 0.1
    return g


def _indefinite_g() -> np.ndarray:
    g = MR3_G.copy()
    g[2, :3, :3] = np.diag([1.0, 1.0, -1.0])
    return g


def _bent_mlist() -> np.ndarray:
    m = MR3_M.copy()
    m[2, :3, :3] *= 1.01
    return m


def test_inverse_dynamics_trajectory_shares_single_rows_and_matches_mr():
    rng = np.random.default_rng(8)
    N = 7
    th, dth, ddth = (rng.uniform(-1, 1, size=(N, 3)) for _ in range(3))
    ftip = rng.normal(size=(N, 6))
    ours = pm.InverseDynamicsTrajectory(th, dth, ddth, G, ftip, MR3_M, MR3_G, MR3_S)
    close(ours, mr.InverseDynamicsTrajectory(th, dth, ddth, G, ftip, MR3_M, MR3_G, MR3_S))
    # A (6,) Ftip is shared by every row.
    shared = pm.InverseDynamicsTrajectory(th, dth, ddth, G, F, MR3_M, MR3_G, MR3_S)
    close(shared, mr.InverseDynamicsTrajectory(th, dth, ddth, G, np.tile(F, (N, 1)), MR3_M, MR3_G, MR3_S))
    empty = pm.InverseDynamicsTrajectory(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), G, np.zeros((0, 6)), MR3_M, MR3_G, MR3_S)
    assert empty.shape == (0, 3)


def test_ik_body_and_space_return_mr_types():
    target = mr.FKinSpace(M3, MR3_S, np.array([0.3, -0.4, 0.5]))
    for f in (pm.IKinSpace, pm.IKinBody):
        lst = MR3_S if f is pm.IKinSpace else mr.Adjoint(mr.TransInv(M3)) @ MR3_S
        th, ok = f(lst, M3, target, [0.25, -0.35, 0.45], 1e-10, 1e-10)
        assert isinstance(ok, bool) and ok and th.shape == (3,) and th.dtype == np.float64
        close(mr.FKinSpace(M3, MR3_S, th), target)
    # Unreachable: (θ, False), never an exception (MR's contract).
    far = M3.copy()
    far[:3, 3] = [10.0, 10.0, 10.0]
    th, ok = pm.IKinSpace(MR3_S, M3, far, TH, 0.01, 0.001)
    assert ok is False and np.all(np.isfinite(th))


def test_keywords_are_mr_names():
    close(
        pm.FKinSpace(M=M3, Slist=MR3_S, thetalist=TH),
        mr.FKinSpace(M3, MR3_S, TH),
    )
    close(
        pm.InverseDynamics(
            thetalist=TH, dthetalist=DTH, ddthetalist=DDTH, g=G, Ftip=F, Mlist=MR3_M, Glist=MR3_G, Slist=MR3_S
        ),
        mr.InverseDynamics(TH, DTH, DDTH, G, F, MR3_M, MR3_G, MR3_S),
    )
