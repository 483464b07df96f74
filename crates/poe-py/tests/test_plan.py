"""plan(): shapes, consistency with the native calls, CSV round trip, MCAP, and failures."""

from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest

import poe_py
from conftest import ASSETS, close

BENT = (0, -0.3, 0, 0.6, 0, -0.3, 0)


@pytest.fixture(scope="module")
def line_plan():
    r = poe_py.Robot.sawyer()
    return poe_py.plan(r, to=(0.8, 0.25, 0.5), start_joints=BENT, duration=2.0, dt=0.02)


def test_line_plan_is_consistent_with_the_native_calls(line_plan):
    p = line_plan
    r = p.robot
    N = len(p)
    assert N == 101 and p.t.shape == (N,) and p.t[-1] == 2.0
    for a in (p.q, p.qd, p.qdd, p.tau):
        assert a.shape == (N, 7) and a.dtype == np.float64
    assert p.tool_pose.shape == (N, 4, 4) and p.desired_pose.shape == (N, 4, 4)
    close(p.tool_pose, r.fk_space(p.q))
    close(p.tau, r.rnea(p.q, p.qd, p.qdd))
    close(p.q[0], BENT)
    close(p.tool_pose[-1][:3, 3], [0.8, 0.25, 0.5], tol=1e-6)
    # θ̇ is the derivative of θ (exact rates): central differences agree to O(dt²).
    fd = (p.q[2:] - p.q[:-2]) / (2 * 0.02)
    assert np.max(np.abs(fd - p.qd[1:-1])) < 1e-3
    m = p.metrics
    assert m["samples"] == N and m["method"] == "nr" and m["derivatives"] == "exact"
    assert m["max_position_error_m"] < 1e-6 and m["within_limits"] in (True, False)
    assert m["peak_torque"].shape == (7,) and m["max_orientation_error_rad"] < 1e-6
    assert p.method == "nr" and p.joint_names == r.joint_names and not p.has_obstacles
    assert "Plan(" in repr(p)


def test_csv_round_trip(line_plan, tmp_path):
    path = tmp_path / "plan.csv"
    line_plan.to_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "q1"] and header[-3:] == ["x", "y", "z"] and len(header) == 1 + 4 * 7 + 3
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (len(line_plan), len(header))
    # Shortest round-trip decimal form: the numbers come back bit for bit.
    assert np.array_equal(data[:, 0], line_plan.t)
    assert np.array_equal(data[:, 1:8], line_plan.q)
    assert np.array_equal(data[:, 8:15], line_plan.qd)
    assert np.array_equal(data[:, 15:22], line_plan.qdd)
    assert np.array_equal(data[:, 22:29], line_plan.tau)
    assert np.array_equal(data[:, 29:32], line_plan.tool_pose[:, :3, 3])


def test_mcap_round_trip(line_plan, tmp_path):
    """Plan.to_mcap read back with the `mcap` package: every sample on /joint_states and /tool_pose,
    the poses equal to Plan.tool_pose, the metadata, and the URDF attachment loads back into the
    same kinematics."""
    path = tmp_path / "plan.mcap"
    nbytes, messages = line_plan.to_mcap(path)
    assert path.stat().st_size == nbytes and messages > len(line_plan)
    if importlib.util.find_spec("mcap") is None:
        pytest.skip("the mcap package is not installed")
    import json

    from mcap.reader import make_reader

    N = len(line_plan)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = {summary.channels[k].topic: v for k, v in summary.statistics.channel_message_counts.items()}
        assert counts["/joint_states"] == N and counts["/tool_pose"] == N and counts["/tf"] == N
        assert counts["/joint_trajectory"] == 1 and counts["/desired_path"] == 1
        poses, times = [], []
        for _, channel, msg in reader.iter_messages(topics=["/tool_pose"]):
            d = json.loads(msg.data)
            poses.append([d["pose"]["position"][k] for k in ("x", "y", "z")])
            times.append(msg.log_time)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        urdf = [a for a in reader.iter_attachments() if a.name == "robot.urdf"]
    assert np.array_equal(np.array(times), np.round(line_plan.t * 1e9).astype(np.int64))
    close(np.array(poses), line_plan.tool_pose[:, :3, 3], tol=1e-12)
    assert meta["poe"]["robot"] == "sawyer" and meta["poe"]["method"] == "nr"
    assert json.loads(meta["poe"]["options"])["to"] == [0.8, 0.25, 0.5]
    assert float(meta["metrics"]["max_position_error_m"]) == line_plan.metrics["max_position_error_m"]
    assert len(urdf) == 1
    again = poe_py.Robot.from_urdf_str(urdf[0].data.decode())
    close(again.fk_space(line_plan.q[::10]), line_plan.tool_pose[::10], tol=1e-9)


def test_si_poe_plan_avoids_obstacles(tmp_path):
    r = poe_py.Robot.sawyer()
    q0 = (0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0)
    start = r.fk_space(q0)[:3, 3]
    to = tuple(start + [-0.1, 0.1, 0.1])
    scene = tmp_path / "scene.toml"
    scene.write_text(
        "margin = 0.02\n[[obstacle]]\nshape = \"sphere\"\nname = \"ball\"\n"
        f"center = [{start[0] - 0.05}, {start[1] + 0.25}, {start[2] + 0.05}]\nradius = 0.08\n"
    )
    p = poe_py.plan(r, method="si-poe", to=to, start_joints=q0, duration=2.0, dt=0.1, obstacles=scene, seed=3)
    m = p.metrics
    assert p.method == "si-poe" and len(p) == 21 and p.has_obstacles
    assert m["max_position_error_m"] <= 1e-4 and m["min_clearance_m"] >= 0.02 and m["mode"] == "default"
    close(p.tool_pose, r.fk_space(p.q))
    close(p.tau, r.rnea(p.q, p.qd, p.qdd))
    again = poe_py.plan(r, method="si-poe", to=to, start_joints=q0, duration=2.0, dt=0.1, obstacles=scene, seed=3)
    assert np.array_equal(again.q, p.q)
    p.to_mcap(tmp_path / "si.mcap")
    with pytest.raises(TypeError, match="unexpected keyword argument 'eps_omega'.*particles"):
        poe_py.SiPoeOptions(eps_omega=1e-3)
    with pytest.raises(TypeError, match="SiPoeOptions"):
        poe_py.plan(r, method="si-poe", to=to, start_joints=q0, options=poe_py.NrOptions())
    # A waypoint inside an obstacle is refused up front, naming it.
    scene.write_text(f"[[obstacle]]\nshape = \"sphere\"\ncenter = [{to[0]}, {to[1]}, {to[2]}]\nradius = 0.05\n")
    with pytest.raises(poe_py.InfeasiblePlanError) as e:
        poe_py.plan(r, method="si-poe", to=to, start_joints=q0, duration=2.0, dt=0.1, obstacles=scene)
    assert e.value.reason == "waypoint_in_obstacle"


def test_path_file_and_bezier_rates():
    r = poe_py.Robot.sawyer()
    p = poe_py.plan(r, path=ASSETS / "paths" / "bezier_demo.toml")
    assert len(p) == 1001 and p.metrics["max_position_error_m"] < 1e-6
    pb = poe_py.plan(r, path=ASSETS / "paths" / "bezier_demo.toml", derivatives="bezier", bezier_order=7)
    assert pb.derivatives == "bezier" and pb.metrics["bezier_maape"].shape == (7,)
    # #17 item 1: the fitted curves are stored as the positions, so the rates are their
    # derivatives (central differences of θ agree to O(Δt²)); they stay near the IK solutions.
    assert pb.metrics["rates"]["source"] == "bezier"
    gap = np.max(np.abs(pb.q - p.q))
    assert 1e-6 < gap < 0.05 and pb.metrics["max_position_error_m"] < 5e-3, gap
    dt = p.t[1] - p.t[0]
    close(pb.qd[1:-1], (pb.q[2:] - pb.q[:-2]) / (2 * dt), tol=1e-5)


def test_infeasible_plan_names_the_waypoint():
    r = poe_py.Robot.sawyer()
    with pytest.raises(poe_py.InfeasiblePlanError) as e:
        poe_py.plan(r, to=(2.5, 0.0, 0.5), start_joints=BENT, duration=1.0, dt=0.05)
    err = e.value
    assert isinstance(err, poe_py.PoeError) and err.waypoint > 0 and err.reason in ("ik", "jump", "singular", "non_finite")
    assert err.partial["q"].shape == (err.waypoint, 7) and err.partial["t"].shape == (err.waypoint,)
    assert f"sample {err.waypoint}" in str(err)
    assert 0.0 < err.t <= 1.0


def test_plan_argument_errors(tmp_path):
    r = poe_py.Robot.sawyer()
    with pytest.raises(ValueError):
        poe_py.plan(r)
    with pytest.raises(ValueError):
        poe_py.plan(r, to=(0.6, 0.3))
    with pytest.raises(ValueError):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), path=ASSETS / "paths" / "bezier_demo.toml")
    with pytest.raises(ValueError):
        poe_py.plan(r, path=ASSETS / "paths" / "bezier_demo.toml", duration=3.0)
    with pytest.raises(ValueError):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), method="astar")
    with pytest.raises(ValueError):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), derivatives="numeric")
    with pytest.raises(ValueError):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), start_joints=np.zeros(6))
    with pytest.raises(poe_py.InvalidInputError, match="Bézier path"):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), method="csa")
    with pytest.raises(poe_py.InvalidInputError, match="cannot read"):
        poe_py.plan(r, path=tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = 1.0\ndt = 0.1\n[line]\nto = [0.5, 0.1]\n")
    with pytest.raises(poe_py.InvalidInputError):
        poe_py.plan(r, path=bad)
    with pytest.raises(poe_py.InvalidInputError):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), dt=-0.1)
    with pytest.raises(poe_py.InvalidInputError, match="max_joint_step"):
        poe_py.plan(r, to=(0.6, 0.3, 0.6), options=poe_py.NrOptions(max_joint_step=0.0))
    with pytest.raises(poe_py.InvalidInputError, match="max_iterations"):
        poe_py.NrOptions(ik={"max_iterations": "many"})
    scene = tmp_path / "scene.toml"
    scene.write_text('[[obstacle]]\nshape = "sphere"\ncenter = [0.5, 0.0, 0.35]\nradius = 0.1\n')
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        p = poe_py.plan(r, to=(0.8, 0.25, 0.5), start_joints=BENT, duration=1.0, dt=0.05, obstacles=scene)
    assert p.has_obstacles and any("does not avoid obstacles" in str(x.message) for x in w)
    scene.write_text('[[obstacle]]\nshape = "sphre"\ncenter = [0.5, 0.0, 0.35]\nradius = 0.1\n')
    with pytest.raises(poe_py.InvalidInputError, match="did you mean"):
        poe_py.plan(r, to=(0.8, 0.25, 0.5), obstacles=scene)


def test_input_size_cap_is_settable(tmp_path):
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(3 << 20)  # sparse: costs no disk
    sawyer = poe_py.Robot.sawyer()
    try:
        poe_py.set_max_input_mib(1)
        with pytest.raises(poe_py.InvalidInputError, match="is 3145728 bytes, more than the limit of 1048576 bytes"):
            poe_py.plan(sawyer, path=big)
    finally:
        poe_py.set_max_input_mib(64)
    # Within the default cap the file is read (and refused as TOML, not for its size).
    with pytest.raises(poe_py.InvalidInputError) as e:
        poe_py.plan(sawyer, path=big)
    assert "limit" not in str(e.value)
    with pytest.raises(ValueError, match="max_input_mib"):
        poe_py.set_max_input_mib(0)
