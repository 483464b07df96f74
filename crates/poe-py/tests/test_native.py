"""The native API: finite differences and cross-identities, batch = loop, threads = serial, and
the exception types of bad inputs (never a PanicException)."""

from __future__ import annotations

import concurrent.futures as cf
import threading

import numpy as np
import pytest

import poe_py
from conftest import ASSETS, close, home_of, random_chain


def robots():
    out = [poe_py.Robot.sawyer(), poe_py.Robot.from_urdf(ASSETS / "sawyer.urdf")]
    for n, seed, pri in [(3, 21, ()), (6, 22, (1,)), (12, 23, (4,))]:
        Ml, Gl, Sl = random_chain(n, seed, pri)
        out.append(poe_py.Robot.from_screws(Sl.T, home_of(Ml), Mlist=Ml, Glist=Gl))
    return out


ROBOTS = robots()
IDS = ["sawyer", "sawyer_urdf", "chain3", "chain6", "chain12"]


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    n = robot.dof
    return (rng.uniform(-2, 2, size=(count, n)), rng.uniform(-1, 1, size=(count, n)), rng.uniform(-1, 1, size=(count, n)))


# ----------------------------------------------------------------------------- finite differences


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_jacobians_against_central_differences(robot):
    """J_s col i = log(T(θ+h e_i) T(θ−h e_i)⁻¹)/2h and J_b col i = log(T(θ−h e_i)⁻¹ T(θ+h e_i))/2h;
    h = 1e-6: truncation O(h²) = 1e-12, rounding ε/h ≈ 1e-10, so 1e-7 is a safe bound."""
    q, _, _ = states(robot, 5, 1)
    h = 1e-6
    for x in q:
        js, jb = robot.jacobian_space(x), robot.jacobian_body(x)
        for i in range(robot.dof):
            e = np.zeros(robot.dof)
            e[i] = h
            tp, tm = robot.fk_space(x + e), robot.fk_space(x - e)
            close(poe_py.log6(tp @ poe_py.pose_inverse(tm)) / (2 * h), js[:, i], tol=1e-7)
            close(poe_py.log6(poe_py.pose_inverse(tm) @ tp) / (2 * h), jb[:, i], tol=1e-7)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_jacobian_dot_against_differences(robot):
    """J̇ = dJ/dθ · θ̇, by a central difference along θ̇ (h = 1e-6, bound 1e-6)."""
    q, qd, _ = states(robot, 3, 2)
    h = 1e-6
    for x, v in zip(q, qd):
        fd_s = (robot.jacobian_space(x + h * v) - robot.jacobian_space(x - h * v)) / (2 * h)
        fd_b = (robot.jacobian_body(x + h * v) - robot.jacobian_body(x - h * v)) / (2 * h)
        close(robot.jacobian_dot_space(x, v), fd_s, tol=1e-6)
        close(robot.jacobian_dot_body(x, v), fd_b, tol=1e-6)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_mass_matrix_is_the_derivative_of_rnea(robot):
    """RNEA is linear in θ̈ with slope M(θ): (τ(θ̈ + h e_i) − τ(θ̈ − h e_i))/2h = M e_i (exact up to
    rounding: h = 1e-3, bound 1e-8 relative)."""
    q, qd, qdd = states(robot, 3, 3)
    for x, v, a in zip(q, qd, qdd):
        m = robot.mass_matrix(x)
        for i in range(robot.dof):
            e = np.zeros(robot.dof)
            e[i] = 1e-3
            col = (robot.rnea(x, v, a + e) - robot.rnea(x, v, a - e)) / 2e-3
            close(col, m[:, i], tol=1e-8)


# ----------------------------------------------------------------------------- cross-identities


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_cross_identities(robot):
    q, qd, qdd = states(robot, 10, 4)
    rng = np.random.default_rng(4)
    g = np.array([0.3, -0.2, -9.81])
    for x, v, a in zip(q, qd, qdd):
        F = rng.normal(size=6)
        T = robot.fk_space(x)
        close(robot.fk_body(x), T)
        js, jb = robot.jacobian_space(x), robot.jacobian_body(x)
        close(js, poe_py.adjoint(T) @ jb)
        m = robot.mass_matrix(x)
        close(m, m.T, tol=1e-12)
        assert np.all(np.linalg.eigvalsh(m) > 0)
        tau = robot.rnea(x, v, a, gravity=g, f_tip=F, friction=0.1)
        close(tau, m @ a + robot.bias(x, v, gravity=g, f_tip=F, friction=0.1))
        close(
            robot.bias(x, v, gravity=g, f_tip=F, friction=0.1),
            robot.velocity_torques(x, v) + robot.gravity_torques(x, g) + robot.tip_torques(x, F) + 0.1 * v,
        )
        close(robot.tip_torques(x, F), jb.T @ F)
        close(robot.gravity_torques(x, g), robot.rnea(x, np.zeros_like(x), np.zeros_like(x), gravity=g))
        close(robot.forward_dynamics(x, v, tau, gravity=g, f_tip=F, friction=0.1), a, tol=1e-8)
        frames = robot.fk_all(x)
        assert frames.shape == (len(robot.frame_names), 4, 4)
        # The link-CG frames move with their links: frame i = T_s,i(θ) M_si at home.
        close(robot.fk_all(np.zeros(robot.dof))[: robot.dof], robot.cg_home_poses)


def test_rk4_step_conserves_energy_without_gravity(sawyer):
    """Free motion, no gravity, no friction: the kinetic energy ½θ̇ᵀMθ̇ stays put under RK4."""
    q, qd = np.array([0.1, -0.4, 0.2, 0.8, -0.3, 0.5, 0.1]), np.array([0.3, -0.2, 0.1, 0.2, -0.4, 0.3, 0.5])
    e0 = 0.5 * qd @ sawyer.mass_matrix(q) @ qd
    for _ in range(200):
        q, qd = sawyer.rk4_step(q, qd, np.zeros(7), 1e-3, gravity=np.zeros(3))
    e1 = 0.5 * qd @ sawyer.mass_matrix(q) @ qd
    assert abs(e1 - e0) < 1e-9 * max(1.0, e0)


def test_ik_round_trip_and_options(sawyer):
    rng = np.random.default_rng(8)
    lim = sawyer.joint_limits
    for _ in range(10):
        q = rng.uniform(lim["lower"], lim["upper"])
        T = sawyer.fk_space(q)
        for frame in ("space", "body"):
            r = sawyer.ik(T, frame=frame)
            assert r.converged and r.error_omega <= 1e-6 and r.error_v <= 1e-6 and r.iterations >= 1
            close(sawyer.fk_space(r.joints), T, tol=1e-5)
            assert sawyer.within_limits(r.joints)
    r = sawyer.ik(T, task="position_only")
    close(sawyer.fk_space(r.joints)[:3, 3], T[:3, 3], tol=1e-5)
    r = sawyer.ik(T, nullspace="mid_range")
    assert r.converged
    r = sawyer.ik(T, task="weighted", orientation_weight=0.5)
    assert r.converged


def test_ik_not_converged_carries_the_best_iterate(sawyer):
    T = sawyer.fk_space(np.zeros(7))
    T[0, 3] += 3.0  # out of reach
    with pytest.raises(poe_py.NotConvergedError) as e:
        sawyer.ik(T, restarts=2)
    err = e.value
    assert isinstance(err, poe_py.PoeError)
    assert err.joints.shape == (7,) and err.iterations > 0
    eo, ev = err.residual
    assert ev > 1.0 and err.result.converged is False
    r = sawyer.ik(T, restarts=2, raise_on_failure=False)
    assert not r.converged and r.error_v == pytest.approx(ev)


# ----------------------------------------------------------------------------- batch = loop


def assert_rows_close(a, b, rel=1e-14):
    """Each row of `a` within `rel` of the largest entry of that row of `b` (same shapes)."""
    assert a.shape == b.shape
    for k in range(len(b)):
        scale = max(np.abs(b[k]).max(), 1e-300)
        assert np.abs(a[k] - b[k]).max() <= rel * scale, (k, np.abs(a[k] - b[k]).max() / scale)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_batch_equals_loop(robot):
    q, qd, qdd = states(robot, 300, 5)  # > 64 rows: several rayon tasks
    rng = np.random.default_rng(6)
    F = rng.normal(size=(300, 6))
    g = np.array([0.0, 0.1, -9.8])

    def loop(f, *args, **kw):
        return np.array([f(*[a[k] for a in args], **kw) for k in range(len(args[0]))])

    for name in ("fk_space", "fk_body", "fk_all", "jacobian_space", "jacobian_body"):
        f = getattr(robot, name)
        assert np.array_equal(f(q), loop(f, q)), name
    # The (N, n) mass matrix comes from the lane kernels' body-frame CRBA, the single call from
    # the {s}-frame one: equal to the contract of poe_core::batch, 1e-14 of the largest entry.
    assert_rows_close(robot.mass_matrix(q), loop(robot.mass_matrix, q))
    for name in ("velocity_torques", "jacobian_dot_space", "jacobian_dot_body"):
        f = getattr(robot, name)
        assert np.array_equal(f(q, qd), loop(f, q, qd)), name
    assert np.array_equal(robot.gravity_torques(q, g), loop(robot.gravity_torques, q, gravity=g))
    assert np.array_equal(robot.tip_torques(q, F), loop(robot.tip_torques, q, F))
    assert np.array_equal(
        robot.rnea(q, qd, qdd, gravity=g, f_tip=F, friction=0.2),
        np.array([robot.rnea(q[k], qd[k], qdd[k], gravity=g, f_tip=F[k], friction=0.2) for k in range(300)]),
    )
    # A (n,) argument next to (N, n) ones is shared by every row.
    assert np.array_equal(robot.rnea(q, qd[0], qdd[0]), loop(lambda x: robot.rnea(x, qd[0], qdd[0]), q))
    assert np.array_equal(robot.bias(q, qd, f_tip=F[0]), loop(lambda x, v: robot.bias(x, v, f_tip=F[0]), q, qd))
    # One f_tip for all rows: the lane kernels of poe_core::batch (8 configurations per lane set,
    # 256 rows per task: 300 rows make a full task and a partial one), bit for bit the scalar call.
    assert np.array_equal(
        robot.rnea(q, qd, qdd, gravity=g, f_tip=F[0], friction=0.2),
        loop(lambda a, b, c: robot.rnea(a, b, c, gravity=g, f_tip=F[0], friction=0.2), q, qd, qdd),
    )
    for rows in (1, 3, 5, 257):  # single rows and partial lane sets
        assert np.array_equal(robot.fk_space(q[:rows]), loop(robot.fk_space, q[:rows])), rows
        assert_rows_close(robot.mass_matrix(q[:rows]), loop(robot.mass_matrix, q[:rows]))
    tau = robot.rnea(q, qd, qdd)
    assert np.array_equal(robot.forward_dynamics(q, qd, tau), loop(robot.forward_dynamics, q, qd, tau))
    assert robot.fk_space(np.zeros((0, robot.dof))).shape == (0, 4, 4)


def test_ik_batch_equals_loop(sawyer):
    rng = np.random.default_rng(10)
    lim = sawyer.joint_limits
    q = rng.uniform(lim["lower"], lim["upper"], size=(40, 7))
    T = sawyer.fk_space(q)
    b = sawyer.ik_batch(T)
    assert len(b) == 40 and b.joints.shape == (40, 7) and b.converged.dtype == np.bool_
    for k in range(40):
        r = sawyer.ik(T[k], raise_on_failure=False)
        assert np.array_equal(b.joints[k], r.joints) and b.converged[k] == r.converged
        assert b.iterations[k] == r.iterations and b[k].error_v == r.error_v
    seeds = q + 0.01
    b2 = sawyer.ik_batch(T, seeds)
    assert np.array_equal(b2.joints[3], sawyer.ik(T[3], seeds[3]).joints)


# ----------------------------------------------------------------------------- threads


def test_threads_give_the_same_results_as_serial(sawyer):
    q, qd, qdd = states(sawyer, 2000, 7)
    serial_fk = sawyer.fk_space(q)
    serial_tau = sawyer.rnea(q, qd, qdd)
    serial_single = [sawyer.fk_space(x) for x in q[:200]]
    T = serial_fk[:30]
    serial_ik = [sawyer.ik(t, raise_on_failure=False).joints for t in T]

    def work(k):
        if k % 3 == 0:
            return ("fk", sawyer.fk_space(q))
        if k % 3 == 1:
            return ("tau", sawyer.rnea(q, qd, qdd))
        return ("single", [sawyer.fk_space(x) for x in q[:200]], [sawyer.ik(t, raise_on_failure=False).joints for t in T])

    with cf.ThreadPoolExecutor(max_workers=4) as ex:
        results = list(ex.map(work, range(12)))
    for r in results:
        if r[0] == "fk":
            assert np.array_equal(r[1], serial_fk)
        elif r[0] == "tau":
            assert np.array_equal(r[1], serial_tau)
        else:
            assert all(np.array_equal(a, b) for a, b in zip(r[1], serial_single))
            assert all(np.array_equal(a, b) for a, b in zip(r[2], serial_ik))


def test_batch_calls_release_the_gil(sawyer):
    """While a long batch runs in one thread, another Python thread keeps running."""
    q = np.random.default_rng(1).uniform(-2, 2, size=(200_000, 7))
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)

    t = threading.Thread(target=ticker)
    t.start()
    try:
        before = len(ticks)
        for _ in range(3):
            sawyer.mass_matrix(q)
        during = len(ticks) - before
    finally:
        stop.set()
        t.join()
    assert during > 100


# ----------------------------------------------------------------------------- bad inputs


def test_shapes_and_dtypes_raise_builtin_errors(sawyer):
    with pytest.raises(ValueError) as e:
        sawyer.fk_space(np.zeros(6))
    assert type(e.value) is ValueError and "(7,)" in str(e.value)
    with pytest.raises(ValueError):
        sawyer.fk_space(np.zeros((2, 3, 7)))
    with pytest.raises(ValueError):
        sawyer.rnea(np.zeros((4, 7)), np.zeros((5, 7)), np.zeros(7))
    with pytest.raises(ValueError):
        sawyer.ik(np.eye(3))
    with pytest.raises(TypeError):
        sawyer.fk_space(np.zeros(7, dtype=complex))
    with pytest.raises(TypeError):
        sawyer.fk_space(["a"] * 7)
    with pytest.raises(TypeError):
        sawyer.fk_space(None)
    with pytest.raises(TypeError):
        poe_py.plan(sawyer, to=(0.6, 0.3, 0.6), not_an_option=1)
    # Lists, ints, float32 and non-contiguous views are converted, not refused.
    ref = sawyer.fk_space(np.arange(7) * 0.1)
    close(sawyer.fk_space([0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]), ref)
    close(sawyer.fk_space(np.arange(14, dtype=float)[::2] * 0.05), ref)
    assert sawyer.fk_space(np.zeros(7, dtype=np.int32)).dtype == np.float64
    qq = np.asfortranarray(np.random.default_rng(0).uniform(size=(5, 7)))
    assert np.array_equal(sawyer.fk_space(qq), sawyer.fk_space(np.ascontiguousarray(qq)))


def test_bad_values_raise_invalid_input(sawyer):
    q = np.zeros(7)
    q[3] = np.nan
    for f in (sawyer.fk_space, sawyer.jacobian_space, sawyer.mass_matrix):
        with pytest.raises(poe_py.InvalidInputError) as e:
            f(q)
        assert isinstance(e.value, ValueError) and isinstance(e.value, poe_py.PoeError)
    batch = np.zeros((100, 7))
    batch[70, 2] = np.inf
    with pytest.raises(poe_py.InvalidInputError, match="row 70"):
        sawyer.fk_space(batch)
    with pytest.raises(poe_py.InvalidInputError):
        sawyer.rnea(np.zeros(7), np.zeros(7), np.zeros(7), gravity=[0, np.nan, 0])
    with pytest.raises(poe_py.InvalidInputError):
        sawyer.ik(2 * np.eye(4))
    with pytest.raises(poe_py.InvalidInputError):
        sawyer.ik(np.eye(4), eps_v=-1.0)
    with pytest.raises(ValueError):
        sawyer.ik(np.eye(4), frame="world")
    with pytest.raises(poe_py.InvalidInputError):
        poe_py.log3(np.ones((3, 3)))
    with pytest.raises(poe_py.InvalidInputError):
        poe_py.exp6([np.nan] * 6)
    with pytest.raises(poe_py.InvalidInputError):
        poe_py.sample_times(-1.0, 0.1)


def test_bad_files_and_models(tmp_path, sawyer):
    with pytest.raises(poe_py.InvalidInputError, match="cannot read"):
        poe_py.Robot.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint")
    with pytest.raises(poe_py.InvalidInputError):
        poe_py.Robot.from_urdf(bad)
    with pytest.raises(poe_py.InvalidInputError, match="did you mean"):
        poe_py.Robot.from_urdf(ASSETS / "sawyer.urdf", tip="right_hnd")
    S = np.array([[0, 0, 2, 0, 0, 0]], dtype=float)
    with pytest.raises(poe_py.InvalidModelError, match="unit"):
        poe_py.Robot.from_screws(S, np.eye(4))
    with pytest.raises(poe_py.InvalidModelError, match="pitch"):
        poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0.1]], np.eye(4))
    with pytest.raises(poe_py.InvalidModelError, match="SE\\(3\\)"):
        poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], 2 * np.eye(4))
    with pytest.raises(poe_py.InvalidModelError):
        poe_py.Robot.from_screws(np.zeros((17, 6)) + [0, 0, 1, 0, 0, 0], np.eye(4))
    G = np.diag([1.0, 1.0, 1.0, 2.0, 2.0, 3.0])
    with pytest.raises(poe_py.InvalidModelError, match="CG frame"):
        poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], None, Mlist=[np.eye(4)] * 2, Glist=[G])
    with pytest.raises(poe_py.InvalidModelError, match="product"):
        poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], np.eye(4) + _shift(1.0), Mlist=[np.eye(4)] * 2, Glist=[np.eye(6)])
    with pytest.raises(ValueError):
        poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], np.eye(4), Mlist=[np.eye(4)] * 2)
    # A massless chain has a singular mass matrix: forward dynamics refuses it.
    massless = poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], None, Mlist=[np.eye(4)] * 2, Glist=[np.zeros((6, 6))])
    with pytest.raises(poe_py.InvalidModelError, match="positive definite"):
        massless.forward_dynamics([0.0], [0.0], [1.0])


def _shift(x: float) -> np.ndarray:
    m = np.zeros((4, 4))
    m[0, 3] = x
    return m


def test_no_panic_escapes_on_garbage():
    """Every entry point, fed garbage, raises an Exception subclass (PanicException derives from
    BaseException only, so it would escape `pytest.raises(Exception)`)."""
    r = poe_py.Robot.sawyer()
    garbage = [np.zeros(0), np.zeros((0, 7)), np.full(7, 1e308), np.full((3, 7), -1e308), np.full((4, 4), np.inf), "x", 3, [[1, 2], [3]]]
    calls = [
        r.fk_space, r.fk_body, r.fk_all, r.jacobian_space, r.jacobian_body, r.mass_matrix, r.ik,
        lambda x: r.rnea(x, x, x), lambda x: r.forward_dynamics(x, x, x), lambda x: r.ik_batch(x),
        poe_py.log6, poe_py.log3, poe_py.exp6, poe_py.adjoint, poe_py.pose_inverse, poe_py.exp3,
        lambda x: poe_py.Robot.from_screws(x, x), lambda x: poe_py.time_scaling(x, 1.0),
        lambda x: poe_py.joint_line(x, x, 0.5, 1.0), lambda x: poe_py.cartesian_trajectory(x, x, [0.5], 1.0),
    ]
    for f in calls:
        for g in garbage:
            try:
                out = f(g)
            except Exception:
                continue
            assert out is not None
    # Huge but finite joint values are computed, not refused (sin/cos of 1e308 are finite).
    assert np.all(np.isfinite(r.fk_space(np.full(7, 1e308))))


def test_properties(sawyer):
    n = sawyer.dof
    assert n == 7 and len(sawyer.joint_names) == 7 and sawyer.joint_kinds == ["revolute"] * 7
    assert sawyer.screw_axes.shape == (7, 6) and sawyer.body_screw_axes.shape == (7, 6)
    assert sawyer.home_pose.shape == (4, 4) and sawyer.masses.shape == (7,) and sawyer.inertias.shape == (7, 3, 3)
    assert sawyer.spatial_inertias.shape == (7, 6, 6) and sawyer.cg_home_poses.shape == (7, 4, 4)
    assert set(sawyer.joint_limits) == {"lower", "upper", "velocity", "effort"}
    close(sawyer.masses.sum(), sawyer.total_mass)
    close(sawyer.screw_axes[1], [0, 1, 0, -0.317, 0, 0.081])
    # B_i = Ad_{M⁻¹} S_i.
    close(sawyer.body_screw_axes, (poe_py.adjoint(poe_py.pose_inverse(sawyer.home_pose)) @ sawyer.screw_axes.T).T)
    Ml, Gl, Sl = sawyer.to_mr()
    again = poe_py.Robot.from_screws(Sl.T, sawyer.home_pose, Mlist=Ml, Glist=Gl)
    q = np.linspace(-1, 1, 7)
    close(again.rnea(q, q, q), sawyer.rnea(q, q, q))
    u = poe_py.Robot.from_urdf_str(sawyer.to_urdf())
    close(u.fk_space(q), sawyer.fk_space(q))
    kin = poe_py.Robot.from_screws(Sl.T, sawyer.home_pose)
    close(kin.masses, np.ones(7))
    assert "Robot(" in repr(sawyer)
    urdf = poe_py.Robot.from_urdf(ASSETS / "sawyer.urdf")
    assert urdf.base_link and urdf.tip_link and urdf.source.startswith("urdf:")


def test_lie_functions():
    rng = np.random.default_rng(2)
    for _ in range(50):
        w = rng.normal(size=3)
        V = rng.normal(size=6)
        R = poe_py.exp3(w)
        close(poe_py.exp3(poe_py.log3(R)), R, tol=1e-12)
        T = poe_py.exp6(V)
        close(poe_py.exp6(poe_py.log6(T)), T, tol=1e-12)
        close(poe_py.vee(poe_py.hat(w)), w)
        close(poe_py.vee6(poe_py.hat6(V)), V)
        close(poe_py.pose_inverse(T) @ T, np.eye(4), tol=1e-12)
        close(poe_py.hat6(poe_py.ad(V) @ V), np.zeros((4, 4)))
        r, p, y = poe_py.rotation_to_rpy(R)
        close(poe_py.rpy_to_rotation(r, p, y), R, tol=1e-12)
        assert 0 <= poe_py.rotation_angle(R) <= np.pi
    close(poe_py.exp6([0, 0, 1, 0, 0, 0], np.pi / 2)[:3, :3], poe_py.rpy_to_rotation(0, 0, np.pi / 2))
    s, sd, sdd, sddd = poe_py.time_scaling(np.array([0.0, 1.0, 2.0]), 2.0)
    close(s, [0, 0.5, 1])
    close(sd, [0, 15 / 16, 0])
    assert isinstance(poe_py.time_scaling(1.0, 2.0)[0], float)
    close(poe_py.sample_times(1.0, 0.25), [0, 0.25, 0.5, 0.75, 1.0])
