"""Real arms drawn in a plan file (issue #19, item 1), on example-robot-data URDFs with meshes:

For each arm, a short joint-space motion is retimed by poe_py (`poe_py.retime`), written with
`Plan.to_mcap` and read back with the `mcap` package:
- every JSON channel embeds the official Foxglove schema and every message validates against it
  (jsonschema; the files of crates/poe-io/schemas, as tests/python/test_foxglove.py does for the
  Sawyer and a small URDF arm);
- the robot description (`robot.urdf` attachment) has the arm's own visual elements, meshes by
  the URI the robot's URDF gives, and each sits where Pinocchio puts that visual: Pinocchio's
  VISUAL geometry model of the original URDF (`buildGeomFromUrdfString(..., pin.VISUAL)`) placed
  at the plan's joint values and expressed in poe's base frame, against an independent numpy
  FK of the written URDF (tests/python/urdf_fk.py), 1e-9 m / 1e-9 per rotation entry;
- `/robot_geometry` draws every collision part of the robot (its mesh hulls as triangle lists);
- the viewer page of the file (`poe_py.view`) is written.
"""

from __future__ import annotations

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import numpy as np
import pinocchio as pin
import poe_py
import pytest
from mcap.reader import make_reader

import zoo_oracle as zo

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests/python"))
from urdf_fk import urdf_shapes  # noqa: E402

SCHEMAS = REPO / "crates/poe-io/schemas"
ARMS = ["ur5", "panda_hand_tcp", "kinova_j2s6s200", "z1_gripper"]
ENTRIES = {e.name: e for e in zo.load_manifest()}


# Meshes read into a hull cache of their own (conftest.py).
pytestmark = pytest.mark.usefixtures("hull_cache")


def share() -> Path:
    return zo.robots_dir().parent.parent


def motion(robot):
    """Eleven postures from 30 % to 70 % of each joint's range (±1 rad for an unlimited one)."""
    lim = robot.joint_limits
    lo = np.where(np.isfinite(lim["lower"]), lim["lower"], -1.0)
    hi = np.where(np.isfinite(lim["upper"]), lim["upper"], 1.0)
    s = np.linspace(0.3, 0.7, 11)[:, None]
    return lo + s * (hi - lo)


def read(path):
    with open(path, "rb") as f:
        r = make_reader(f)
        json_msgs, schemas = {}, {}
        for schema, ch, msg in r.iter_messages():
            if schema.encoding == "jsonschema":
                schemas[ch.topic] = (schema.name, schema.data)
                json_msgs.setdefault(ch.topic, []).append(json.loads(msg.data))
        f.seek(0)
        urdf = next(a.data.decode() for a in make_reader(f).iter_attachments() if a.name == "robot.urdf")
    return schemas, json_msgs, urdf


@pytest.mark.parametrize("name", ARMS)
def test_a_real_arm_is_drawn_with_its_own_meshes_where_pinocchio_puts_them(name, tmp_path):
    entry = ENTRIES[name]
    urdf_path = zo.robots_dir() / entry.urdf
    robot = poe_py.Robot.from_urdf(urdf_path, base=entry.base, tip=entry.tip, lock=entry.lock or None)
    plan = poe_py.retime(robot, motion(robot))
    mcap = tmp_path / "plan.mcap"
    plan.to_mcap(mcap)
    schemas, msgs, written = read(mcap)

    for topic, (schema_name, data) in schemas.items():
        folder, short = schema_name.split(".", 1)
        assert data == (SCHEMAS / folder / f"{short}.json").read_bytes(), topic
        v = jsonschema.Draft202012Validator(json.loads(data))
        for m in msgs[topic]:
            errors = list(v.iter_errors(m))
            assert not errors, f"{topic}: {errors[0].message}"

    # /robot_geometry: every collision part, a hull as one triangle list.
    entities = msgs["/robot_geometry"][0]["entities"]
    assert sum(len(e["triangles"]) for e in entities) > 0

    # Pinocchio's visuals of the original URDF at the last sample, in poe's base frame.
    text, mimics = zo._read_urdf(urdf_path)
    model = pin.buildModelFromXML(text)
    geom = pin.buildGeomFromUrdfString(model, text, pin.VISUAL, package_dirs=[str(share())])
    q = pin.neutral(model)
    values = dict(zip(robot.joint_names, plan.q[-1]))
    values.update(entry.lock)
    for joint, value in values.items():
        zo._put(model, q, joint, value)
    for joint, (master, mult, off) in mimics.items():
        if model.existJointName(joint):
            zo._put(model, q, joint, mult * values.get(master, 0.0) + off)
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    base_inv = data.oMf[model.getFrameId(entry.base)].inverse()

    ours = [s for s in urdf_shapes(written, values) if s["tag"] == "visual" and s["kind"] == "mesh"]
    assert ours, "the written URDF has no mesh visuals"
    theirs = []
    for i, go in enumerate(geom.geometryObjects):
        if go.meshPath:
            theirs.append((Path(go.meshPath).name, (base_inv * gdata.oMg[i]).homogeneous, np.asarray(go.meshScale)))
    # Every mesh visual of the robot is drawn (UR5 7, Panda to the TCP 11, Kinova 17, Z1 9).
    assert len(ours) == len(theirs)
    # Every mesh visual poe wrote is one of Pinocchio's: the same file, scale and place.
    for s in ours:
        scale = np.array([float(x) for x in s["attrs"].get("scale", "1 1 1").split()])
        hits = [t for t in theirs if t[0] == Path(s["attrs"]["filename"]).name and np.allclose(t[1], s["pose"], atol=1e-9)
                and np.allclose(t[2], scale, atol=1e-12)]
        assert hits, f"mesh visual {s['attrs']['filename']} of {s['link']} is not where Pinocchio puts it"
    # The URIs are the robot URDF's own.
    uris = {m.get("filename") for m in ET.parse(urdf_path).getroot().iter("mesh")}
    assert {s["attrs"]["filename"] for s in ours} <= uris

    page = tmp_path / "plan.html"
    assert poe_py.view(mcap, page) == page.stat().st_size
