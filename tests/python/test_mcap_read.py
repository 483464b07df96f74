"""Reads plan files written by the real `poe` binary (layout `poe-mcap/1`, see
crates/poe-io/src/mcap.rs) with the Python `mcap` and `mcap-ros2-support` packages, as a
Foxglove or ROS 2 user's script would, and checks schemas, message counts, timestamps, joint names,
the URDF attachment and the metadata, and that the joint positions reproduce the planned tool path
through an independent numpy PoE FK of the Sawyer (Eq. 1.13-1.15).

Two files, each planned once per session:
- `poe plan -o FILE.mcap`: no task arguments, so the default SI-PoE scenario (the thesis's three
  spheres, assets/scenarios), 101 waypoints;
- `poe plan --path assets/paths/bezier_demo.toml -o FILE.mcap`: Newton-Raphson IK, 1001 samples,
  no obstacles.
$POE_DEMO_MCAP, if set, adds a third file to check (e.g. one written by hand with `poe plan -o`;
its robot must be the Sawyer).

The binary is $POE_BIN (test.sh sets it to target/debug/poe, which `cargo test` builds for the
CLI's end-to-end tests), else the newer of target/release/poe and target/debug/poe, else one built
here with `cargo build --profile test -p poe-cli` (opt-level 1, much faster than plain debug).

    pip install mcap mcap-ros2-support numpy pytest
    POE_BIN=target/debug/poe python3 -m pytest tests/python/test_mcap_read.py
"""

import json
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

REPO = Path(__file__).resolve().parents[2]
JOINTS = [f"right_j{i}" for i in range(7)]

# The files to check: the poe arguments, and what the file must hold (None: not checked).
CASES = {
    "default-si-poe": {
        "args": ["plan"],
        "method": "si-poe",
        "samples": 101,
        "obstacles": ["sphere 1", "sphere 2", "sphere 3"],
        "options": {"command": "plan", "method": "si-poe", "robot": "sawyer"},
    },
    "nr-bezier-demo": {
        "args": ["plan", "--path", str(REPO / "assets/paths/bezier_demo.toml")],
        "method": "nr",
        "samples": 1001,
        "obstacles": None,
        "options": {
            "command": "plan",
            "method": "nr",
            "robot": "sawyer",
            "path": str(REPO / "assets/paths/bezier_demo.toml"),
        },
    },
    # #18: the demo Bézier retimed under the limits — its own clock, about the task's sample count.
    "nr-bezier-optimal": {
        "args": ["plan", "--path", str(REPO / "assets/paths/bezier_demo.toml"), "--timing", "optimal"],
        "method": "nr",
        "samples": None,
        "obstacles": None,
        "options": {
            "command": "plan",
            "method": "nr",
            "robot": "sawyer",
            "path": str(REPO / "assets/paths/bezier_demo.toml"),
            "timing": "optimal",
        },
    },
}

# How close FK of the planned positions must come to the desired tool path, per method [m]:
# NR converges every sample to eps_v = 1e-6 m (poe_ik::ik defaults); SI-PoE's default mode refines
# each waypoint to eps_position = 0.1 mm (poe_ik::planners::si_poe::SiPoeOptions), bounded here with a
# factor 10 of slack for a waypoint whose refinement keeps its last iterate. Besides, every sample
# must be within the plan's own recorded max_position_error_m (+ 1e-9 m).
TOOL_PATH_TOLERANCE_M = {"nr": 1e-5, "si-poe": 1e-3}

PER_SAMPLE = {
    "/joint_states": ("sensor_msgs/msg/JointState", "ros2msg", "cdr"),
    "/tf": ("foxglove.FrameTransforms", "jsonschema", "json"),
    "/tool_pose": ("foxglove.PoseInFrame", "jsonschema", "json"),
}
ONCE = {
    "/joint_trajectory": ("trajectory_msgs/msg/JointTrajectory", "ros2msg", "cdr"),
    "/robot_description": ("std_msgs/msg/String", "ros2msg", "cdr"),
    "/desired_path": ("foxglove.PosesInFrame", "jsonschema", "json"),
    "/obstacles": ("foxglove.SceneUpdate", "jsonschema", "json"),
    "/robot_geometry": ("foxglove.SceneUpdate", "jsonschema", "json"),
}
# Per sample, only with obstacles (#19): the clearance and its closest pair.
WITH_SCENE = {
    "/clearance": ("poe.Clearance", "jsonschema", "json"),
    "/closest_pair": ("foxglove.SceneUpdate", "jsonschema", "json"),
}

# Sawyer space screw axes (omega, v), Eq. 1.13-1.14, and tool home pose M, Eq. 1.15.
S = np.array(
    [
        [0, 0, 1, 0, 0, 0],
        [0, 1, 0, -0.317, 0, 0.081],
        [1, 0, 0, 0, 0.317, -0.1925],
        [0, 1, 0, -0.317, 0, 0.481],
        [1, 0, 0, 0, 0.317, -0.024],
        [0, 1, 0, -0.317, 0, 0.881],
        [1, 0, 0, 0, 0.317, -0.1603],
    ],
    dtype=float,
)
M = np.array([[0, 0, 1, 0.9860], [0, -1, 0, 0.1517], [1, 0, 0, 0.3170], [0, 0, 0, 1]], dtype=float)


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def exp6(s, theta):
    """exp([S] theta) for a unit revolute screw (Rodrigues, MR Prop. 3.25)."""
    w, v = s[:3], s[3:]
    W = skew(w)
    c, sn = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + sn * W + (1 - c) * W @ W
    T[:3, 3] = (np.eye(3) * theta + (1 - c) * W + (theta - sn) * W @ W) @ v
    return T


def fk(q):
    T = np.eye(4)
    for s, th in zip(S, q):
        T = T @ exp6(s, th)
    return T @ M


def quat_to_matrix(q):
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def pose(position, orientation):
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(orientation)
    T[:3, 3] = [position["x"], position["y"], position["z"]]
    return T


def stamp_ns(t):
    """Nanoseconds of a Foxglove JSON time {sec, nsec} (ROS's builtin_interfaces/Time is {sec, nanosec})."""
    return t["sec"] * 1_000_000_000 + t["nsec"]


def poe_binary():
    """$POE_BIN, else the newer of target/{release,debug}/poe, else built with cargo."""
    given = os.environ.get("POE_BIN")
    if given:
        assert Path(given).is_file(), f"POE_BIN={given} does not exist"
        return Path(given)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = "poe.exe" if os.name == "nt" else "poe"
    built = [p for p in (target / "release" / exe, target / "debug" / exe) if p.is_file()]
    if built:
        return max(built, key=lambda p: p.stat().st_mtime)
    cargo = shutil.which("cargo")
    assert cargo, "no poe binary: build it (cargo build -p poe-cli) or set POE_BIN"
    run = subprocess.run(
        [cargo, "build", "--quiet", "--profile", "test", "-p", "poe-cli", "--bin", "poe"],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    return target / "debug" / exe


CASE_IDS = list(CASES) + (["POE_DEMO_MCAP"] if os.environ.get("POE_DEMO_MCAP") else [])


@pytest.fixture(scope="session", params=CASE_IDS)
def planned(request, tmp_path_factory):
    """(path of the MCAP file, its case, the CLI's --json output or None for $POE_DEMO_MCAP)."""
    if request.param == "POE_DEMO_MCAP":
        return Path(os.environ["POE_DEMO_MCAP"]), {}, None
    case = CASES[request.param]
    out = tmp_path_factory.mktemp("mcap") / f"{request.param}.mcap"
    run = subprocess.run(
        [str(poe_binary())] + case["args"] + ["-o", str(out), "--json", "-q"],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    cli = json.loads(run.stdout)
    assert cli["outputs"]["mcap"] == str(out)
    assert cli["outputs"]["mcap_bytes"] == out.stat().st_size
    return out, case, cli


@pytest.fixture(scope="session")
def content(planned):
    """Everything in the file, read once: header, summary, metadata, attachments, and every
    message in file order (JSON parsed, CDR decoded by mcap-ros2-support); with the case and the
    CLI's JSON output."""
    mcap_path, case, cli = planned
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: a for a in reader.iter_attachments()}
        raw = [(c.topic, m) for _, c, m in reader.iter_messages(log_time_order=False)]
        decoded = {}
        ros_topics = ["/joint_states", "/joint_trajectory", "/robot_description"]
        for _, c, m, d in reader.iter_decoded_messages(topics=ros_topics):
            decoded.setdefault(c.topic, []).append((m, d))
    by_topic = {}
    for topic, m in raw:
        by_topic.setdefault(topic, []).append(m)
    return {
        "case": case,
        "cli": cli,
        "header": header,
        "summary": summary,
        "metadata": metadata,
        "attachments": attachments,
        "raw": raw,
        "by_topic": by_topic,
        "decoded": decoded,
        "json": {
            t: [json.loads(m.data) for m in ms]
            for t, ms in by_topic.items()
            if t in ("/tf", "/tool_pose", "/desired_path", "/obstacles")
        },
    }


def samples(content):
    return int(content["metadata"]["poe"]["samples"])


def test_header_and_channels_have_the_documented_schemas(content):
    assert content["header"].profile == ""
    assert content["header"].library  # poe-cli/<version>, poe_py/<version>, …
    summary = content["summary"]
    channels = {c.topic: c for c in summary.channels.values()}
    expected = dict(PER_SAMPLE, **ONCE, **WITH_SCENE)
    if json.loads(content["metadata"]["poe"]["obstacles"]) is None:
        for topic in ["/obstacles", *WITH_SCENE]:
            expected.pop(topic)
    assert set(channels) == set(expected)
    for topic, (name, schema_encoding, encoding) in expected.items():
        c = channels[topic]
        s = summary.schemas[c.schema_id]
        assert (s.name, s.encoding, c.message_encoding) == (name, schema_encoding, encoding), topic
        if schema_encoding == "jsonschema":
            js = json.loads(s.data)
            assert js["title"] == name and js["type"] == "object"
    assert all(ci.compression == "zstd" for ci in summary.chunk_indexes)


def test_message_counts(content):
    n = samples(content)
    counts = content["summary"].statistics.channel_message_counts
    ids = {c.topic: i for i, c in content["summary"].channels.items()}
    for topic in PER_SAMPLE:
        assert counts[ids[topic]] == n == len(content["by_topic"][topic]), topic
    for topic in ONCE:
        if topic in ids:
            assert counts[ids[topic]] == 1 == len(content["by_topic"][topic]), topic
    for topic in WITH_SCENE:
        if topic in ids:
            assert counts[ids[topic]] == n == len(content["by_topic"][topic]), topic
    if content["case"] and content["case"]["samples"] is not None:
        assert n == content["case"]["samples"]


def test_timestamps_are_trajectory_time_and_monotonic(content):
    logs = [m.log_time for _, m in content["raw"]]
    assert logs == sorted(logs), "file order is log-time order"
    traj = content["decoded"]["/joint_trajectory"][0][1]
    t0 = content["by_topic"]["/joint_trajectory"][0].log_time
    times = [t0 + p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec for p in traj.points]
    assert all(a < b for a, b in zip(times, times[1:]))
    # The last point is at the plan's duration (a retimed plan: its own, not the task's).
    last = traj.points[-1].time_from_start
    if content["cli"] is not None:
        assert abs(last.sec + last.nanosec * 1e-9 - content["cli"]["duration_s"]) <= 1e-9
    t0_s = json.loads(content["metadata"]["poe"]["t0_s"])
    assert t0 == round(t0_s * 1e9)
    for topic in PER_SAMPLE:
        ms = content["by_topic"][topic]
        assert [m.log_time for m in ms] == times, topic
        assert all(m.publish_time == m.log_time for m in ms), topic
    for topic in ONCE:
        for m in content["by_topic"].get(topic, []):
            assert m.log_time == t0, topic
    for m, d in content["decoded"]["/joint_states"]:
        assert d.header.stamp.sec * 1_000_000_000 + d.header.stamp.nanosec == m.log_time
    for m, v in zip(content["by_topic"]["/tf"], content["json"]["/tf"]):
        assert all(stamp_ns(tr["timestamp"]) == m.log_time for tr in v["transforms"])
    for m, v in zip(content["by_topic"]["/tool_pose"], content["json"]["/tool_pose"]):
        assert stamp_ns(v["timestamp"]) == m.log_time
    assert stamp_ns(content["json"]["/desired_path"][0]["timestamp"]) == t0
    duration = json.loads(content["metadata"]["poe"]["duration_s"])
    assert abs((times[-1] - times[0]) * 1e-9 - duration) < 1e-9


def test_joint_names_and_states(content):
    assert json.loads(content["metadata"]["poe"]["joint_names"]) == JOINTS
    traj = content["decoded"]["/joint_trajectory"][0][1]
    assert list(traj.joint_names) == JOINTS
    states = content["decoded"]["/joint_states"]
    assert len(traj.points) == len(states)
    for (_, d), p in zip(states, traj.points):
        assert list(d.name) == JOINTS
        assert len(d.position) == len(d.velocity) == len(d.effort) == 7
        # The per-sample states and the replayable trajectory carry the same numbers, exactly.
        assert list(d.position) == list(p.positions)
        assert list(d.velocity) == list(p.velocities)
        assert list(d.effort) == list(p.effort)
        assert len(p.accelerations) == 7


def test_positions_reproduce_the_tool_path_through_fk(content):
    states = content["decoded"]["/joint_states"]
    tool = content["json"]["/tool_pose"]
    desired = content["json"]["/desired_path"][0]["poses"]
    assert len(desired) == len(states) == len(tool)
    worst = 0.0
    for k, ((_, d), tp) in enumerate(zip(states, tool)):
        T = fk(np.array(d.position))
        reached = pose(tp["pose"]["position"], tp["pose"]["orientation"])
        assert tp["frame_id"] == "base"
        np.testing.assert_allclose(T[:3, 3], reached[:3, 3], atol=1e-12, err_msg=f"sample {k}")
        np.testing.assert_allclose(T[:3, :3], reached[:3, :3], atol=1e-12, err_msg=f"sample {k}")
        want = desired[k]["position"]
        worst = max(worst, float(np.linalg.norm(T[:3, 3] - [want["x"], want["y"], want["z"]])))
    # The file agrees with itself: the recorded max error is the one FK of its positions gives...
    recorded = json.loads(content["metadata"]["metrics"]["max_position_error_m"])
    assert abs(worst - recorded) < 1e-12, (worst, recorded)
    assert worst <= recorded + 1e-9
    if content["cli"] is not None:
        assert recorded == content["cli"]["max_position_error_m"]
    # ...and the planner met its method's tolerance.
    method = content["metadata"]["poe"]["method"]
    assert method in TOOL_PATH_TOLERANCE_M, f"no tool-path tolerance for method {method!r}"
    assert worst <= TOOL_PATH_TOLERANCE_M[method], (method, worst)


def test_tf_tree_gives_the_tool_pose(content):
    tool_frame = content["metadata"]["poe"]["tool_frame"]
    for k in range(0, samples(content), 20):
        parent = {}
        for tr in content["json"]["/tf"][k]["transforms"]:
            parent[tr["child_frame_id"]] = (tr["parent_frame_id"], pose(tr["translation"], tr["rotation"]))
        assert parent["base"][0] == "world"
        frame, T, chain = tool_frame, np.eye(4), []
        while frame != "world":
            p, rel = parent[frame]
            T = rel @ T
            chain.append(frame)
            frame = p
        assert chain[::-1] == ["base"] + [f"right_l{i}" for i in range(7)] + [tool_frame]
        tp = content["json"]["/tool_pose"][k]["pose"]
        np.testing.assert_allclose(T, pose(tp["position"], tp["orientation"]), atol=1e-12)


def test_urdf_attachment_and_robot_description(content):
    a = content["attachments"]["robot.urdf"]
    assert a.media_type == "application/xml"
    text = a.data.decode()
    root = ET.fromstring(text)
    assert root.tag == "robot" and root.get("name") == content["metadata"]["poe"]["robot"]
    joints = root.findall("joint")
    movable = [j.get("name") for j in joints if j.get("type") != "fixed"]
    assert movable == JOINTS
    assert {l.get("name") for l in root.findall("link")} >= {"base", "right_l0", "right_l6"}
    rd = content["decoded"]["/robot_description"][0][1]
    assert rd.data == text


def test_metadata_and_obstacles(content):
    poe = content["metadata"]["poe"]
    assert poe["layout"] == "poe-mcap/1"
    assert poe["library"] == content["header"].library
    assert int(poe["dof"]) == 7
    metrics = {k: json.loads(v) for k, v in content["metadata"]["metrics"].items()}
    for key in ("samples", "duration_s", "max_position_error_m", "peak_torque", "within_limits", "compute_time_s"):
        assert key in metrics
    assert metrics["samples"] == samples(content)
    assert len(metrics["peak_torque"]) == 7
    if "/obstacles" in content["json"]:
        entities = content["json"]["/obstacles"][0]["entities"]
        assert len(entities) == json.loads(poe["obstacles"])
        for e in entities:
            assert e["frame_id"] == "base"
            assert e["spheres"] or e["cubes"] or e["cylinders"]
    case = content["case"]
    if case:
        assert poe["method"] == case["method"]
        assert json.loads(poe["options"]) == case["options"], "the flags as given, no others"
        # The library request itself (poe_ik::planner::PlanRequest), replayable as it is.
        request = json.loads(poe["request"])
        assert request["schema_version"] == 1 and request["method"]["name"] == case["method"]
        if request["timing"]["kind"] == "fixed":
            assert len(request["task"]["times"]) == int(poe["samples"])
        else:
            # Retimed: its own samples, about the task's count, on its own clock.
            assert request["timing"]["kind"] == "optimal"
            assert abs(int(poe["samples"]) - len(request["task"]["times"])) < 0.1 * len(request["task"]["times"])
        # SI-PoE is seeded (a default seed when --seed is not given); NR is deterministic.
        assert (json.loads(poe["seed"]) is not None) == (case["method"] == "si-poe")
        if case["obstacles"] is None:
            assert "/obstacles" not in content["json"] and json.loads(poe["obstacles"]) is None
        else:
            assert [e["id"] for e in content["json"]["/obstacles"][0]["entities"]] == case["obstacles"]
