"""strict_limits=True and saturate=True (#17 items 3 and 4): a plan outside the joint limits is
refused with LimitsExceededError whose attributes are the metrics' "first_limit_violation" of the
same plan without the option; saturated actuators apply at most the effort limits and change
nothing (bit for bit) when the torque stays within them."""

from __future__ import annotations

import numpy as np
import pytest

import poe_py

BENT = (0, -0.3, 0, 0.6, 0, -0.3, 0)
# The README's line from a bent start; over 0.5 s it is too fast for the Sawyer, over 4 s not.
LINE = dict(to=(0.6, 0.3, 0.6), start_joints=BENT, dt=0.01)
FIELDS = ("sample", "t", "joint", "joint_name", "quantity", "value", "limit", "unit")


@pytest.fixture(scope="module")
def sawyer():
    return poe_py.Robot.sawyer()


def attributes(e):
    return {k: getattr(e, k) for k in FIELDS}


def test_strict_limits_refuses_an_over_limit_plan_naming_the_first_violation(sawyer):
    loose = poe_py.plan(sawyer, method="nr", duration=0.5, **LINE)
    v = loose.metrics["first_limit_violation"]
    assert loose.metrics["within_limits"] is False and v is not None
    assert v["quantity"] == "velocity" and v["unit"] == "rad/s" and v["value"] > v["limit"]
    # The fields are the plan's own numbers.
    k, i = v["sample"], v["joint"] - 1
    assert v["value"] == abs(loose.qd[k, i]) and v["limit"] == sawyer.joint_limits["velocity"][i]
    assert v["t"] == loose.t[k] and v["joint_name"] == sawyer.joint_names[i]
    assert np.all(np.abs(loose.qd[:k]) <= sawyer.joint_limits["velocity"]), "an earlier sample is over"
    with pytest.raises(poe_py.LimitsExceededError) as info:
        poe_py.plan(sawyer, method="nr", duration=0.5, strict_limits=True, **LINE)
    e = info.value
    assert isinstance(e, poe_py.InfeasiblePlanError) and isinstance(e, poe_py.PoeError)
    assert attributes(e) == v
    assert (e.waypoint, e.reason) == (v["sample"], "limits_exceeded")
    # partial is the whole refused plan: the same trajectory as without strict_limits.
    assert np.array_equal(e.partial["q"], loose.q) and np.array_equal(e.partial["qd"], loose.qd)
    msg = str(e)
    assert msg.startswith("strict_limits=True: the plan is not executable as is: "), msg
    for part in (f"joint {v['joint']} ({v['joint_name']}) velocity", f"(sample {k})", f"t = {v['t']} s", "rad/s"):
        assert part in msg, (part, msg)


def test_strict_limits_changes_nothing_within_the_limits(sawyer):
    loose = poe_py.plan(sawyer, method="nr", duration=4.0, **LINE)
    strict = poe_py.plan(sawyer, method="nr", duration=4.0, strict_limits=True, **LINE)
    assert loose.metrics["within_limits"] is True
    assert loose.metrics["first_limit_violation"] is None and strict.metrics["first_limit_violation"] is None
    for a, b in ((loose.q, strict.q), (loose.qd, strict.qd), (loose.qdd, strict.qdd), (loose.tau, strict.tau)):
        assert np.array_equal(a, b)


def test_simulate_strict_limits_refuses_an_over_limit_reference(sawyer):
    loose = poe_py.simulate(sawyer, "ctc", duration=0.5, **LINE)
    v = loose.metrics["reference_first_limit_violation"]
    assert v is not None and loose.reference is not None
    assert loose.reference.metrics["within_limits"] is False
    with pytest.raises(poe_py.LimitsExceededError) as info:
        poe_py.simulate(sawyer, "ctc", duration=0.5, strict_limits=True, **LINE)
    assert attributes(info.value) == v
    assert str(info.value).startswith("strict_limits=True: the reference plan is not executable as is: joint ")
    within = poe_py.simulate(sawyer, "ctc", duration=4.0, strict_limits=True, **LINE)
    assert within.metrics["reference_first_limit_violation"] is None


def test_saturation_clips_the_applied_torque_to_the_effort_limits(sawyer):
    effort = sawyer.joint_limits["effort"]
    free = poe_py.simulate(sawyer, "ctc", duration=0.3, **LINE)
    clipped = poe_py.simulate(sawyer, "ctc", duration=0.3, saturate=True, **LINE)
    assert free.metrics["max_torque_ratio"] > 1.2 and np.any(np.abs(free.tau) > effort)
    assert np.all(np.abs(clipped.tau) <= effort), "the applied torque is over an effort limit"
    m = clipped.metrics
    assert m["saturate"] is True and free.metrics["saturate"] is False
    assert m["max_torque_ratio"] <= 1.0 and m["saturated_samples"] > 0
    commanded = np.asarray(m["max_commanded_torque"])
    np.testing.assert_array_equal(np.asarray(m["max_torque"]), np.abs(clipped.tau).max(axis=0))
    assert list(m["saturated_joints"]) == [i + 1 for i in range(7) if commanded[i] > effort[i]]
    assert free.metrics["saturated_samples"] == 0 and len(free.metrics["saturated_joints"]) == 0
    np.testing.assert_array_equal(free.metrics["max_commanded_torque"], free.metrics["max_torque"])
    # The clipped arm falls behind.
    assert m["max_position_error_m"] > 2 * free.metrics["max_position_error_m"]


def test_saturation_within_the_limits_changes_nothing(sawyer):
    free = poe_py.simulate(sawyer, "ctc", duration=3.0, **LINE)
    clipped = poe_py.simulate(sawyer, "ctc", duration=3.0, saturate=True, **LINE)
    assert free.metrics["max_torque_ratio"] < 1.0 and clipped.metrics["saturated_samples"] == 0
    for a, b in ((free.q, clipped.q), (free.qd, clipped.qd), (free.tau, clipped.tau)):
        assert np.array_equal(a, b)
    for k in ("max_joint_error_deg", "max_position_error_m", "max_torque", "final_joints"):
        assert np.array_equal(np.asarray(free.metrics[k]), np.asarray(clipped.metrics[k])), k


def test_saturation_needs_the_ctc_controller(sawyer):
    with pytest.raises(poe_py.InvalidInputError, match="saturate: applies to controller ctc only"):
        poe_py.simulate(sawyer, "none", duration=1.0, dt=0.01, saturate=True)


def test_a_misspelt_keyword_suggests_the_option(sawyer):
    with pytest.raises(TypeError, match="did you mean 'strict_limits'"):
        poe_py.plan(sawyer, duration=0.5, strict_limit=True, **LINE)
    with pytest.raises(TypeError, match="did you mean 'saturate'"):
        poe_py.simulate(sawyer, "ctc", duration=0.5, saturated=True, **LINE)
