"""plan(method="csa") and plan(method="dqn"): the learners of chapters 4 and 6 through the wheel.

Every accuracy claim is recomputed here from the returned joints (FK, an independent Bézier and
quintic time scaling), not read back from the plan's own metrics, and the metrics are checked
against those recomputations. Modern Robotics' FKinSpace is used for the millimetre-level DQN-IK
bounds only: its MatrixExp6 treats |θ| < 1e-6 as zero (NearZero), so it is exact to ~1e-6 m, not
to the sub-micrometre errors of an NR-tracked plan; those are checked with poe_py's FK.
"""

from __future__ import annotations

import importlib.util
import json
import math
import warnings

import numpy as np
import pytest

import modern_robotics as mr

import poe_py
from conftest import ASSETS, close, home_of, random_chain

DEMO = ASSETS / "paths" / "bezier_demo.toml"
BENT = (0, -0.3, 0, 0.6, 0, -0.3, 0)


def bezier_demo_points(robot) -> np.ndarray:
    """The demo path's control points as the reader uses them: the first is FK of the start
    joints (the file's value is checked to 1 mm, then replaced by the exact position)."""
    pts = np.array([[0.950269, 0.1517, 0.317], [0.85, 0.30, 0.45], [0.70, 0.25, 0.60], [0.60, 0.10, 0.55]])
    p0 = robot.fk_space(np.array(BENT, dtype=float))[:3, 3]
    assert np.linalg.norm(pts[0] - p0) < 1e-3
    pts[0] = p0
    return pts


def bezier(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """B(s) in Bernstein form, (len(s), 3)."""
    n = len(points) - 1
    s = np.asarray(s, dtype=float)[:, None]
    return sum(math.comb(n, i) * (1 - s) ** (n - i) * s**i * points[i] for i in range(n + 1))


def quintic(t: np.ndarray, tf: float) -> np.ndarray:
    tau = np.asarray(t) / tf
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5


def fk_mr(robot, q: np.ndarray) -> np.ndarray:
    """Tool poses by Modern Robotics' FKinSpace, (N, 4, 4)."""
    M, S = robot.home_pose, robot.screw_axes.T
    return np.array([mr.FKinSpace(M, S, qk) for qk in q])


def short_demo(tmp_path) -> str:
    """The demo path with dt = 0.5 s: 21 waypoints over its 10 s (DQN-IK stays under a second)."""
    text = DEMO.read_text()
    short = text.replace("dt = 0.01 ", "dt = 0.5  ")
    assert short != text
    path = tmp_path / "bezier_demo_21.toml"
    path.write_text(short)
    return str(path)


# ---------------------------------------------------------------------------------------------
# CSA (chapter 4)


@pytest.fixture(scope="module")
def sawyer_robot():
    return poe_py.Robot.sawyer()


@pytest.fixture(scope="module")
def csa_plan(sawyer_robot):
    return poe_py.plan(sawyer_robot, method="csa", path=DEMO)


def test_csa_fits_then_tracks_the_screw_not_the_bezier(csa_plan, sawyer_robot):
    p, r = csa_plan, sawyer_robot
    m = p.metrics
    N = len(p)
    assert N == 1001 and p.method == "csa" and m["method"] == "csa" and p.derivatives == "exact"
    # The fit: pso by default, three angles, E lowered from where the swarm started.
    assert m["solver"] == "pso"
    assert isinstance(m["csa_angles_rad"], np.ndarray) and m["csa_angles_rad"].shape == (3,)
    assert 0.0 < m["fitness"] <= m["start_fitness"]
    assert m["fitness_samples"] == 100 and m["iterations"] > 0 and m["evaluations"] >= m["iterations"]
    assert isinstance(m["converged"], bool) and 0.0 < m["fit_time_s"] <= m["compute_time_s"]

    # NR follows the CSA trajectory (the desired poses) to IK precision, FK recomputed.
    T = r.fk_space(p.q)
    close(T, p.tool_pose, tol=1e-12)
    close(fk_mr(r, p.q[::25]), T[::25], tol=1e-5)
    err = np.linalg.norm(T[:, :3, 3] - p.desired_pose[:, :3, 3], axis=1)
    assert err.max() < 1e-6 and m["max_position_error_m"] < 1e-6
    assert m["max_orientation_error_rad"] < 1e-6
    close(p.tau, r.rnea(p.q, p.qd, p.qdd))

    # The desired poses are one constant screw: log(T₀⁻¹T_d(t)) = s(t)·log(T₀⁻¹T₁), quintic s,
    # ending at the path's end point with a turned tool.
    T0 = p.desired_pose[0]
    close(T0, r.fk_space(np.array(BENT, dtype=float)), tol=1e-9)
    s = quintic(p.t, p.t[-1])
    xi_end = poe_py.log6(poe_py.pose_inverse(T0) @ p.desired_pose[-1])
    for k in range(0, N, 50):
        close(poe_py.log6(poe_py.pose_inverse(T0) @ p.desired_pose[k]), s[k] * xi_end, tol=1e-9)
    pts = bezier_demo_points(r)
    close(p.desired_pose[-1][:3, 3], pts[-1], tol=1e-9)
    assert np.linalg.norm(xi_end[:3]) > 0.1, "the fitted screw turns the tool"

    # Its distance from the Bézier path B(s(t)), recomputed: the metric, and clearly positive.
    dev = np.linalg.norm(T[:, :3, 3] - bezier(pts, s), axis=1).max()
    assert abs(dev - m["max_bezier_deviation_m"]) < 1e-9
    assert m["max_bezier_deviation_m"] > 1e-3


def test_csa_solvers_and_seeds(csa_plan, sawyer_robot):
    r = sawyer_robot
    pso = csa_plan.metrics["fitness"]
    q = poe_py.plan(r, method="csa", path=DEMO, solver="q")
    mq = q.metrics
    assert mq["solver"] == "q-learning" and mq["fitness"] <= mq["start_fitness"]
    assert abs(mq["fitness"] - pso) <= 0.05 * pso, f"Q-learning E = {mq['fitness']} vs PSO {pso}"
    assert q.metrics["max_position_error_m"] < 1e-6
    d = poe_py.plan(r, method="csa", path=DEMO, solver="dqn", seed=2)
    md = d.metrics
    assert md["solver"] == "dqn" and md["fitness"] <= md["start_fitness"] and md["max_position_error_m"] < 1e-6
    # Same seed, same plan bit for bit; the seed reaches the solver (Q-learning draws its start).
    again = poe_py.plan(r, method="csa", path=DEMO, solver="q")
    assert np.array_equal(again.q, q.q) and again.metrics["fitness"] == mq["fitness"]
    other = poe_py.plan(r, method="csa", path=DEMO, solver="q", seed=5)
    assert other.metrics["start_fitness"] != mq["start_fitness"]
    # derivatives="bezier" applies to the screw's NR plan as for method="nr".
    b = poe_py.plan(r, method="csa", path=DEMO, derivatives="bezier", bezier_order=7)
    assert b.derivatives == "bezier" and b.metrics["bezier_maape"].shape == (7,)
    # The fitted curves are the stored positions (#17 item 1), near the screw's NR positions.
    assert b.metrics["rates"]["source"] == "bezier"
    gap = np.max(np.abs(b.q - csa_plan.q))
    assert 1e-6 < gap < 0.05 and b.metrics["max_position_error_m"] < 5e-3, gap


def test_csa_refuses_what_it_cannot_fit(sawyer_robot, tmp_path):
    r = sawyer_robot
    with pytest.raises(poe_py.InvalidInputError, match="straight line") as e:
        poe_py.plan(r, method="csa", to=(0.8, 0.25, 0.5), start_joints=BENT, duration=2.0, dt=0.1)
    assert isinstance(e.value, ValueError)
    with pytest.raises(ValueError, match="solver"):
        poe_py.plan(r, method="csa", path=DEMO, solver="ga")
    with pytest.raises(ValueError, match="solver: applies to method csa only"):
        poe_py.plan(r, method="nr", path=DEMO, solver="pso")
    with pytest.raises(ValueError, match="faithful"):
        poe_py.plan(r, method="csa", path=DEMO, faithful=True)
    with pytest.raises(TypeError, match="CsaOptions"):
        poe_py.plan(r, method="csa", path=DEMO, options=poe_py.SiPoeOptions(particles=10))
    with pytest.raises(TypeError, match="unexpected keyword argument 'particles'.*solver, fit, tracking"):
        poe_py.CsaOptions(particles=10)
    # Obstacles are kept with the plan but not avoided, as for NR.
    scene = tmp_path / "scene.toml"
    scene.write_text('[[obstacle]]\nshape = "sphere"\ncenter = [0.2, -0.5, 0.3]\nradius = 0.05\n')
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        p = poe_py.plan(r, method="csa", path=DEMO, obstacles=scene)
    assert p.has_obstacles and any("method='csa') does not avoid obstacles" in str(x.message) for x in w)


# ---------------------------------------------------------------------------------------------
# DQN-IK (chapter 6)


@pytest.fixture(scope="module")
def dqn_plans(sawyer_robot, tmp_path_factory):
    path = short_demo(tmp_path_factory.mktemp("dqn"))
    return path, {seed: poe_py.plan(sawyer_robot, method="dqn", path=path, seed=seed) for seed in (0, 1)}


def test_dqn_meets_the_goal_at_every_waypoint(dqn_plans, sawyer_robot):
    r = sawyer_robot
    _, plans = dqn_plans
    pts = bezier_demo_points(r)
    R0 = r.fk_space(np.array(BENT, dtype=float))[:3, :3]
    for seed, p in plans.items():
        m = p.metrics
        assert len(p) == 21 and p.method == "dqn" and p.derivatives == "finite-difference"
        assert m["mode"] == "default" and m["goal_fitness"] == 0.005
        close(p.q[0], BENT, tol=0.0)
        # Recomputed from the returned joints against the Bézier path evaluated here: within
        # 5 mm by Modern Robotics' FK, and within the goal fitness ‖log(T⁻¹T_d)‖ ≤ 0.005.
        desired = np.tile(np.eye(4), (len(p), 1, 1))
        desired[:, :3, :3] = R0
        desired[:, :3, 3] = bezier(pts, quintic(p.t, 10.0))
        T_mr = fk_mr(r, p.q)
        err_mr = np.linalg.norm(T_mr[:, :3, 3] - desired[:, :3, 3], axis=1)
        assert err_mr.max() <= 0.005, f"seed {seed}: tool error {err_mr.max():.4g} m over 5 mm"
        T = r.fk_space(p.q)
        close(T_mr, T, tol=1e-5)
        close(T, p.tool_pose, tol=1e-12)
        err = np.linalg.norm(T[:, :3, 3] - desired[:, :3, 3], axis=1)
        assert err.max() <= 0.005
        fit = [np.linalg.norm(poe_py.log6(poe_py.pose_inverse(Tk) @ Dk)) for Tk, Dk in zip(T, desired)]
        assert max(fit) <= 0.005 + 1e-12
        assert abs(max(fit) - m["max_fitness"]) < 1e-9
        assert abs(err.max() - m["max_position_error_m"]) < 1e-9
        close(p.desired_pose, desired, tol=1e-9)
        close(p.tau, r.rnea(p.q, p.qd, p.qdd))
        # θ̇, θ̈: the plan's consistent-rates stage (#17 item 1) replaces DQN-IK's finite
        # differences at 0.5 s by a clamped cubic spline through θ. Checked by the spline's own
        # identities, with uniform knots h: m_{k-1} + 4 m_k + m_{k+1} = 3 (θ_{k+1} − θ_{k-1}) / h
        # inside, and the second derivative at both ends of every interval from its Hermite cubic.
        assert m["rates"]["source"] == "spline"
        h, qd, q = 0.5, p.qd, p.q
        close(qd[:-2] + 4 * qd[1:-1] + qd[2:], 3 * (q[2:] - q[:-2]) / h, tol=1e-9)
        dy = (q[1:] - q[:-1]) / h
        close(p.qdd[:-1], (6 * dy - 4 * qd[:-1] - 2 * qd[1:]) / h, tol=1e-9)
        close(p.qdd[1:], (-6 * dy + 2 * qd[:-1] + 4 * qd[1:]) / h, tol=1e-9)
        lim = r.joint_limits
        assert np.all(p.q >= lim["lower"]) and np.all(p.q <= lim["upper"])


def test_dqn_seeds_and_action_bookkeeping(dqn_plans, sawyer_robot):
    path, plans = dqn_plans
    a, b = plans[0], plans[1]
    widest = np.max(np.abs(a.q - b.q))
    assert widest > 1e-3, f"two seeds, joint trajectories within {widest} rad"
    again = poe_py.plan(sawyer_robot, method="dqn", path=path, seed=1)
    assert np.array_equal(again.q, b.q) and again.metrics["actions"] == b.metrics["actions"]
    n = 7
    for p in (a, b):
        m = p.metrics
        actions = m["actions"]
        hist = p.action_histogram
        assert isinstance(actions, int) and actions > 0
        assert hist.dtype == np.int64 and hist.shape == (3**n,) and int(hist.sum()) == actions
        assert 0 <= m["greedy_improving_actions"] <= m["greedy_actions"] <= actions
        assert 0 < m["gradient_steps"] <= actions
        # Per-joint −/hold/+ counts are the histogram's marginals over base-3 digits.
        counts = m["joint_action_counts"]
        assert counts.dtype == np.int64 and counts.shape == (n, 3)
        digits = (np.arange(3**n)[:, None] // 3 ** np.arange(n)) % 3
        for j in range(n):
            assert [int(hist[digits[:, j] == d].sum()) for d in range(3)] == counts[j].tolist()
        top = m["top_actions"]
        assert 0 < len(top) <= 10
        assert [t["count"] for t in top] == sorted((t["count"] for t in top), reverse=True)
        assert top[0]["count"] == int(hist.max())
        for t in top:
            assert t["count"] == hist[t["action"]]
            assert t["signs"].tolist() == (digits[t["action"]] - 1).tolist()


def test_faithful_dqn_steps_by_a_fixed_quarter_hundredth_degree(sawyer_robot):
    """Table 6.1: every action moves each joint by exactly −δθ, 0 or +δθ, δθ = 0.0025°, so over
    one waypoint θ₁ − θ₀ = (increases − decreases)·δθ per joint. The practical setting's adaptive
    step is not on that grid."""
    r = sawyer_robot
    q0 = np.array(BENT, dtype=float)
    to = tuple(r.fk_space(q0)[:3, 3] + [0.00502, 0.0, 0.0])  # just beyond the goal: a few actions
    step = np.deg2rad(0.0025)
    runs = {}
    for faithful in (True, False):
        p = poe_py.plan(r, method="dqn", faithful=faithful, to=to, start_joints=q0, duration=1.0, dt=1.0, seed=1)
        m = p.metrics
        c = m["joint_action_counts"]
        assert len(p) == 2 and m["actions"] > 0 and m["max_fitness"] <= 0.005
        runs[faithful] = np.max(np.abs((p.q[1] - p.q[0]) - (c[:, 2] - c[:, 0]) * step))
        assert m["mode"] == ("faithful" if faithful else "default")
    assert runs[True] < 1e-12 and runs[False] > 1e-6


def test_dqn_errors(sawyer_robot, tmp_path):
    r = sawyer_robot
    with pytest.raises(ValueError, match="do not apply to method dqn"):
        poe_py.plan(r, method="dqn", path=DEMO, derivatives="bezier")
    with pytest.raises(TypeError, match="DqnIkOptions"):
        poe_py.plan(r, method="dqn", path=DEMO, options=poe_py.NrOptions())
    with pytest.raises(TypeError, match="unexpected keyword argument 'eps_omega'"):
        poe_py.DqnIkOptions(eps_omega=1e-3)
    with pytest.raises(ValueError, match="faithful"):
        poe_py.plan(r, method="nr", path=DEMO, faithful=True)
    # 3¹⁰ actions: more joints than DQN-IK takes, a bad input.
    M, G, S = random_chain(10, 5)
    r10 = poe_py.Robot.from_screws(S.T, home_of(M), Mlist=M, Glist=G)
    with pytest.raises(poe_py.InvalidInputError, match="1..=9 joints"):
        poe_py.plan(r10, method="dqn", to=tuple(r10.home_pose[:3, 3] + 0.01), duration=1.0, dt=0.5)
    # A 3-joint arm cannot move its tool along a line and keep its orientation: the action
    # budget runs out at a waypoint, which is named with the waypoints solved before it.
    M3, G3, S3 = random_chain(3, 1)
    r3 = poe_py.Robot.from_screws(S3.T, home_of(M3), Mlist=M3, Glist=G3)
    q0 = np.full(3, 0.3)
    to = tuple(r3.fk_space(q0)[:3, 3] + [0.05, 0.0, 0.0])
    with pytest.raises(poe_py.InfeasiblePlanError) as e:
        poe_py.plan(r3, method="dqn", to=to, start_joints=q0, duration=1.0, dt=0.1)
    err = e.value
    assert err.reason == "not_converged" and err.waypoint >= 1 and f"waypoint {err.waypoint}" in str(err)
    assert err.partial["q"].shape == (err.waypoint, 3) and err.partial["t"].shape == (err.waypoint,)
    close(err.partial["q"][0], q0, tol=0.0)
    assert 0.0 < err.t <= 1.0


def test_faithful_is_si_poe_mode_faithful(sawyer_robot):
    """faithful=True means the published algorithm for SI-PoE too (as `poe plan --faithful`)."""
    r = sawyer_robot
    q0 = (0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0)
    to = tuple(r.fk_space(q0)[:3, 3] + [-0.1, 0.1, 0.1])
    kw = dict(method="si-poe", to=to, start_joints=q0, duration=2.0, dt=0.1, seed=3)
    a = poe_py.plan(r, faithful=True, **kw)
    b = poe_py.plan(r, options=poe_py.SiPoeOptions(mode="faithful"), **kw)
    c = poe_py.plan(r, **kw)
    assert a.metrics["mode"] == "faithful" and c.metrics["mode"] == "default"
    assert np.array_equal(a.q, b.q) and not np.array_equal(a.q, c.q)
    with pytest.raises(ValueError, match="not both"):
        poe_py.plan(r, faithful=True, options=poe_py.SiPoeOptions(), **kw)


# ---------------------------------------------------------------------------------------------
# MCAP


def read_mcap(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        summary = reader.get_summary()
        counts = {summary.channels[k].topic: v for k, v in summary.statistics.channel_message_counts.items()}
    return meta, counts


needs_mcap = pytest.mark.skipif(importlib.util.find_spec("mcap") is None, reason="the mcap package is not installed")


@needs_mcap
def test_csa_mcap_round_trip(csa_plan, tmp_path):
    path = tmp_path / "csa.mcap"
    nbytes, _ = csa_plan.to_mcap(path)
    assert path.stat().st_size == nbytes
    meta, counts = read_mcap(path)
    assert counts["/joint_states"] == len(csa_plan)
    poe, metrics = meta["poe"], {k: json.loads(v) for k, v in meta["metrics"].items()}
    assert poe["method"] == "csa" and json.loads(poe["seed"]) == 0
    assert json.loads(poe["options"])["method"] == "csa"
    m = csa_plan.metrics
    for k in ("solver", "fitness", "start_fitness", "fitness_samples", "iterations", "evaluations", "converged",
              "fit_time_s", "max_bezier_deviation_m", "max_position_error_m"):
        assert metrics[k] == m[k], k
    assert metrics["csa_angles_rad"] == m["csa_angles_rad"].tolist()


@needs_mcap
def test_dqn_mcap_round_trip(dqn_plans, tmp_path):
    _, plans = dqn_plans
    p = plans[1]
    path = tmp_path / "dqn.mcap"
    p.to_mcap(path)
    meta, counts = read_mcap(path)
    assert counts["/joint_states"] == len(p) == 21
    poe, metrics = meta["poe"], {k: json.loads(v) for k, v in meta["metrics"].items()}
    assert poe["method"] == "dqn" and json.loads(poe["seed"]) == 1
    m = p.metrics
    for k in ("mode", "actions", "gradient_steps", "greedy_actions", "greedy_improving_actions", "max_fitness",
              "goal_fitness", "final_epsilon"):
        assert metrics[k] == m[k], k
    assert metrics["action_histogram"] == p.action_histogram.tolist() and len(metrics["action_histogram"]) == 3**7
    assert sum(metrics["action_histogram"]) == m["actions"]
    assert metrics["joint_action_counts"] == m["joint_action_counts"].tolist()
    assert [(t["action"], t["signs"], t["count"]) for t in metrics["top_actions"]] == [
        (t["action"], t["signs"].tolist(), t["count"]) for t in m["top_actions"]
    ]
