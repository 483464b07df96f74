"""Time-optimal retiming from Python (issue #18): plan(timing="optimal") and retime(robot,
q_path) checked by independent means — velocities and accelerations from the stored samples,
torques by modern_robotics.InverseDynamics on the robot's MR form, the accelerations against
central differences of the stored velocities — and the errors each documented argument raises.
"""

import modern_robotics as mr
import numpy as np
import pytest

import poe_py

BENT = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0]
LINE = dict(method="nr", to=(0.6, 0.3, 0.6), start_joints=BENT, duration=10.0, dt=0.01)


@pytest.fixture(scope="module")
def sawyer():
    return poe_py.Robot.sawyer()


@pytest.fixture(scope="module")
def optimal(sawyer):
    return poe_py.plan(sawyer, timing="optimal", **LINE)


def mr_torques(robot, p):
    Mlist, Glist, Slist = robot.to_mr()
    g = np.array([0.0, 0.0, -9.81])
    return np.array(
        [mr.InverseDynamics(q, qd, qdd, g, np.zeros(6), Mlist, Glist, Slist) for q, qd, qdd in zip(p.q, p.qd, p.qdd)]
    )


def assert_within_used_limits(robot, p):
    used = p.metrics["retiming"]["limits"]
    v, a = np.array(used["velocity"]), np.array(used["acceleration"])
    assert np.all(np.abs(p.qd) <= v * (1 + 1e-9))
    assert np.all(np.abs(p.qdd) <= a * (1 + 1e-9))
    # MR treats |θ_i| < 1e-6 as zero in MatrixExp6 (NearZero): its torques are exact to ~1e-6.
    tau = mr_torques(robot, p)
    np.testing.assert_allclose(tau, p.tau, rtol=0, atol=1e-6 * max(1.0, np.abs(tau).max()))
    if used["effort"] is not None:
        assert np.all(np.abs(tau) <= np.array(used["effort"]) * (1 + 1e-6))
        assert np.all(np.abs(p.tau) <= np.array(used["effort"]) * (1 + 1e-9))


def test_an_optimal_plan_is_faster_within_every_limit(sawyer, optimal):
    fixed = poe_py.plan(sawyer, **LINE)
    m, r = optimal.metrics, optimal.metrics["retiming"]
    assert m["timing"] == "optimal" and fixed.metrics["timing"] == "fixed" and fixed.metrics["retiming"] is None
    assert m["duration_s"] == pytest.approx(r["duration_s"], abs=1e-12)
    assert r["optimal_duration_s"] < m["duration_s"] < 0.2 * fixed.metrics["duration_s"]
    assert r["slowdown"] == pytest.approx(m["duration_s"] / r["optimal_duration_s"] - 1, abs=1e-12)
    assert_within_used_limits(sawyer, optimal)
    # Some limit is reached: time-optimal means at least one ratio is at 1.
    assert max(r["peak_ratios"]["velocity"], r["peak_ratios"]["acceleration"], r["peak_ratios"]["effort"]) > 0.999
    # The same geometric path: the ends and the tool's track.
    np.testing.assert_array_equal(optimal.q[0], fixed.q[0])
    np.testing.assert_allclose(optimal.q[-1], fixed.q[-1], atol=1e-12)
    assert m["max_position_error_m"] < 1e-5
    # θ̈ are the derivatives of the stored θ̇ (central differences, to the sampling's order).
    t, qd, qdd = optimal.t, optimal.qd, optimal.qdd
    fd = (qd[2:] - qd[:-2]) / (t[2:] - t[:-2])[:, None]
    assert np.abs(fd - qdd[1:-1]).max() < 0.02 * np.abs(qdd).max()


def test_the_binding_constraints_cover_the_path(sawyer, optimal):
    runs = optimal.metrics["retiming"]["active"]
    assert runs[0]["s_from"] == 0.0 and runs[-1]["s_to"] == 1.0
    assert all(a["s_to"] == b["s_from"] for a, b in zip(runs, runs[1:]))
    for run in runs:
        assert run["quantity"] in {"velocity", "acceleration", "effort", "controllability"}
        if run["joint"] is not None:
            assert run["joint_name"] == sawyer.joint_names[run["joint"] - 1]


def test_a_jerk_bound_and_the_scales(sawyer, optimal):
    bound = optimal.metrics["retiming"]["peak_jerk"] / 3
    p = poe_py.plan(sawyer, timing="optimal", max_jerk=bound, **LINE)
    assert p.metrics["retiming"]["peak_jerk"] <= bound and p.metrics["retiming"]["max_jerk"] == bound
    slow = poe_py.plan(sawyer, timing="optimal", velocity_scale=0.5, acceleration_scale=0.5, **LINE)
    assert slow.metrics["duration_s"] > 1.3 * optimal.metrics["duration_s"]
    assert_within_used_limits(sawyer, slow)
    per = poe_py.plan(sawyer, timing="optimal", max_acceleration=np.arange(2.0, 9.0), **LINE)
    np.testing.assert_array_equal(per.metrics["retiming"]["limits"]["acceleration"], np.arange(2.0, 9.0))
    one = poe_py.plan(sawyer, timing="optimal", max_acceleration=4.0, **LINE)
    np.testing.assert_array_equal(one.metrics["retiming"]["limits"]["acceleration"], [4.0] * 7)
    free = poe_py.plan(sawyer, timing="optimal", effort_limits=False, **LINE)
    assert free.metrics["retiming"]["limits"]["effort"] is None
    assert free.metrics["retiming"]["peak_ratios"]["effort"] is None


def test_retime_a_joint_path(sawyer, optimal):
    # The fixed plan's positions retimed as a joint path: the same optimum as the plan's.
    fixed = poe_py.plan(sawyer, **LINE)
    p = poe_py.retime(sawyer, fixed.q, fixed.t)
    assert p.method == "retime" and p.metrics["timing"] == "optimal"
    assert p.metrics["retiming"]["optimal_duration_s"] == pytest.approx(
        optimal.metrics["retiming"]["optimal_duration_s"], rel=1e-12
    )
    assert p.metrics["retiming"]["input_duration_s"] == pytest.approx(10.0)
    assert_within_used_limits(sawyer, p)
    # Without times: the same motion, no input duration.
    q = poe_py.retime(sawyer, fixed.q)
    np.testing.assert_array_equal(q.q, p.q)
    assert q.metrics["retiming"]["input_duration_s"] is None


def test_infeasible_limits_raise_with_where_and_which_joint(sawyer):
    with pytest.raises(poe_py.InfeasiblePlanError) as e:
        poe_py.plan(sawyer, timing="optimal", effort_scale=0.05, **LINE)
    err = e.value
    assert err.reason == "retime_infeasible" and err.quantity == "effort"
    assert 0.0 <= err.t <= 10.0 and 0.0 <= err.s <= 1.0
    assert err.joint_name == sawyer.joint_names[err.joint - 1]
    assert err.joint_name in str(err) and "s of the input" in str(err)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(timing="optimal", velocity_scale=0.0), "velocity_scale: must be in (0, 1]"),
        (dict(timing="optimal", acceleration_scale=2.0), "acceleration_scale: must be in (0, 1]"),
        (dict(timing="optimal", max_acceleration=[1.0, 2.0]), "max_acceleration: expected one value or 7"),
        (dict(timing="optimal", max_acceleration=-1.0), "max_acceleration: must be positive"),
        (dict(timing="optimal", grid_points=1), "grid_points: must be from 2"),
        (dict(timing="optimal", max_jerk=float("nan")), "max_jerk: must be positive and finite"),
        (dict(max_jerk=10.0), "max_jerk: needs timing 'optimal'"),
        (dict(timing="fast"), "timing: expected 'fixed' or 'optimal'"),
    ],
)
def test_bad_options_raise_value_error_naming_them(sawyer, kwargs, words):
    with pytest.raises(ValueError) as e:
        poe_py.plan(sawyer, **{**LINE, **kwargs})
    assert words in str(e.value), str(e.value)


def test_bad_joint_paths(sawyer):
    q = np.tile(BENT, (5, 1)) + np.linspace(0, 0.5, 5)[:, None]
    with pytest.raises(ValueError, match=r"q_path: expected an array of shape \(N, 7\)"):
        poe_py.retime(sawyer, q[:, :6])
    with pytest.raises(ValueError, match=r"times: expected an array of shape \(5,\)"):
        poe_py.retime(sawyer, q, [0.0, 1.0])
    with pytest.raises(ValueError, match="times: must be finite and increasing"):
        poe_py.retime(sawyer, q, [0.0, 1.0, 1.0, 2.0, 3.0])
    bad = q.copy()
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match="not a finite number"):
        poe_py.retime(sawyer, bad)
    with pytest.raises(ValueError, match="does not move"):
        poe_py.retime(sawyer, np.tile(BENT, (3, 1)))
    with pytest.raises(TypeError, match="did you mean 'max_jerk'"):
        poe_py.retime(sawyer, q, max_jerks=3.0)
