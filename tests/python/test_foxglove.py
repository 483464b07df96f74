"""Foxglove reads everything in poe's plan files (#19 item 1), checked on files the real `poe`
binary writes, for the built-in Sawyer and for a URDF arm with its own visuals
(tests/support/visual_arm.urdf), from `poe plan -o`, `poe plan --path … -o` and
`poe simulate … -o`:

- every JSON channel embeds the official Foxglove schema byte for byte (the files of
  crates/poe-io/schemas/foxglove, copied from foxglove/foxglove-sdk) or poe's own
  `poe.Clearance` (crates/poe-io/schemas/poe), and every message validates against it
  (jsonschema, Draft 2020-12);
- every embedded schema goes through a port of the open-source reader's `parseJsonSchema`
  (tests/python/foxglove_reader.py), which throws where the reader throws — it rejects the
  cut-down SceneUpdate schema poe embedded before #19 (arrays without `items`);
- the tf tree is sound (one root `world`, each parent before its child, no frame twice per
  message), and every frame `/robot_geometry` and `/robot_description` name is in it;
- the robot description draws the arm: the built-in Sawyer's collision primitives as visuals,
  and a URDF arm's own visual and collision elements (the mesh by its URI, colours kept), each at
  the place the user's URDF puts it — checked by an independent numpy FK of both URDFs;
- `/clearance` agrees with the geometry: |p_link − p_obstacle| = |d|, the point on a sphere
  obstacle is on its surface, and the minimum is at least the plan's min_clearance_m;
- the Foxglove layout assets/foxglove/poe-plan.json names only topics and fields the files have.

    POE_BIN=target/release/poe python3 -m pytest tests/python/test_foxglove.py
"""

import json
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

from foxglove_reader import SchemaError, parse_json_schema
from urdf_fk import urdf_shapes

REPO = Path(__file__).resolve().parents[2]
SCHEMAS = REPO / "crates/poe-io/schemas"
ARM = REPO / "tests/support/visual_arm.urdf"
ARM_OBSTACLES = """margin = 0.01
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.05
center = [0.45, 0.12, 0.45]
"""
ARM_TASK = ["--to", "0.430142,0.294276,0.334791", "--start-joints", "0.1,0.2,0.3"]

CASES = {
    "sawyer-plan-default": ["plan"],
    "sawyer-plan-path": ["plan", "--path", str(REPO / "assets/paths/bezier_demo.toml")],
    "sawyer-simulate": ["simulate", "--controller", "ctc", "--obstacles",
                        str(REPO / "assets/scenarios/thesis_spheres.toml")],
    "arm-plan": ["plan", "--urdf", str(ARM), "--method", "si-poe", *ARM_TASK, "--obstacles", "{obstacles}"],
    "arm-plan-path": ["plan", "--urdf", str(ARM), "--method", "si-poe", *ARM_TASK],
    "arm-simulate": ["simulate", "--urdf", str(ARM), "--controller", "none", "--start-joints", "0.3,0.4,0.5",
                     "--obstacles", "{obstacles}"],
}


def poe_bin():
    env = os.environ.get("POE_BIN")
    if env:
        return env
    found = [p for p in (REPO / "target/release/poe", REPO / "target/debug/poe") if p.exists()]
    if not found:
        pytest.skip("no poe binary: set POE_BIN")
    return str(max(found, key=lambda p: p.stat().st_mtime))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("foxglove")
    obstacles = d / "arm_obstacles.toml"
    obstacles.write_text(ARM_OBSTACLES)
    out = {}
    for name, args in CASES.items():
        path = d / f"{name}.mcap"
        argv = [poe_bin(), "-q", *[a.replace("{obstacles}", str(obstacles)) for a in args], "-o", str(path)]
        subprocess.run(argv, check=True, capture_output=True, text=True)
        out[name] = read(path)
    return out


def read(path):
    """Channels {topic: (schema name, encoding, schema bytes)}, JSON messages {topic: [dict]},
    the URDF attachment, the metadata."""
    with open(path, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        channels = {}
        for ch in summary.channels.values():
            s = summary.schemas[ch.schema_id]
            channels[ch.topic] = (s.name, s.encoding, s.data)
        messages = {}
        for schema, ch, msg in r.iter_messages():
            if schema.encoding == "jsonschema":
                messages.setdefault(ch.topic, []).append(json.loads(msg.data))
        f.seek(0)
        urdf = next(a.data.decode() for a in make_reader(f).iter_attachments() if a.name == "robot.urdf")
        f.seek(0)
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    return {"channels": channels, "messages": messages, "urdf": urdf, "metadata": metadata}


def official(name):
    short = name.split(".", 1)[1]
    folder = "foxglove" if name.startswith("foxglove.") else "poe"
    return (SCHEMAS / folder / f"{short}.json").read_bytes()


@pytest.mark.parametrize("case", list(CASES))
def test_every_json_channel_embeds_the_official_schema_and_every_message_validates(files, case):
    f = files[case]
    json_channels = {t: c for t, c in f["channels"].items() if c[1] == "jsonschema"}
    expected = {"/tf", "/tool_pose", "/desired_path", "/robot_geometry"}
    if "--obstacles" in CASES[case] or case == "sawyer-plan-default":
        expected |= {"/obstacles", "/clearance", "/closest_pair"}
    assert expected <= set(json_channels), sorted(json_channels)
    for topic, (name, _, data) in json_channels.items():
        assert data == official(name), f"{topic}: the embedded {name} schema is not the official file"
        validator = jsonschema.Draft202012Validator(json.loads(data))
        msgs = f["messages"].get(topic, [])
        assert msgs, topic
        for k, m in enumerate(msgs):
            errors = sorted(validator.iter_errors(m), key=lambda e: list(e.path))
            assert not errors, f"{topic} message {k}: {errors[0].message} at {list(errors[0].path)}"


@pytest.mark.parametrize("case", list(CASES))
def test_the_readers_schema_parser_accepts_every_embedded_schema(files, case):
    for topic, (name, encoding, data) in files[case]["channels"].items():
        if encoding == "jsonschema":
            datatypes = parse_json_schema(json.loads(data), name)
            assert name in datatypes, topic


def test_the_parser_port_rejects_what_the_reader_rejects():
    # The shape of the SceneUpdate schema poe embedded before #19: arrays without "items".
    cut_down = {"title": "foxglove.SceneUpdate", "type": "object", "properties": {
        "deletions": {"type": "array"},
        "entities": {"type": "array", "items": {"type": "object", "properties": {"lines": {"type": "array"}}}}}}
    with pytest.raises(SchemaError, match="reading 'type'"):
        parse_json_schema(cut_down, "foxglove.SceneUpdate")
    with pytest.raises(SchemaError, match='Expected "type": "object"'):
        parse_json_schema({"type": "array", "items": {"type": "number"}}, "x")
    with pytest.raises(SchemaError, match="Unsupported type"):
        parse_json_schema({"type": "object", "properties": {"v": {"type": ["number", "null"]}}}, "x")
    ok = parse_json_schema(json.loads(official("foxglove.SceneUpdate")), "foxglove.SceneUpdate")
    assert "foxglove.SceneUpdate.entities.triangles" in ok


def tf_frames(message):
    """Checks one FrameTransforms message's tree; returns {child: parent}."""
    parents = {}
    known = {"world"}
    for t in message["transforms"]:
        parent, child = t["parent_frame_id"], t["child_frame_id"]
        assert parent in known, f"{child}: parent {parent} not yet defined"
        assert child not in known, f"{child} twice"
        known.add(child)
        parents[child] = parent
        q = t["rotation"]
        assert abs(np.linalg.norm([q["x"], q["y"], q["z"], q["w"]]) - 1) < 1e-9
    return parents


@pytest.mark.parametrize("case", list(CASES))
def test_the_tf_tree_is_sound_and_holds_every_drawn_frame(files, case):
    f = files[case]
    first = tf_frames(f["messages"]["/tf"][0])
    for m in f["messages"]["/tf"]:
        assert tf_frames(m) == first
    frames = set(first) | {"world"}
    for entity in f["messages"]["/robot_geometry"][0]["entities"]:
        assert entity["frame_id"] in frames and entity["frame_locked"], entity["id"]
    links = {link.get("name") for link in ET.fromstring(f["urdf"]).iter("link")}
    assert links <= frames, links - frames


def same_shape(a, b):
    if a["kind"] != b["kind"]:
        return False
    for k, v in a["attrs"].items():
        w = b["attrs"].get(k)
        if k == "filename":
            if v != w:
                return False
        elif not np.allclose([float(x) for x in v.split()], [float(x) for x in w.split()], atol=1e-12):
            return False
    return True


def test_a_urdf_arms_own_shapes_are_drawn_where_its_urdf_puts_them(files):
    written = files["arm-plan"]["urdf"]
    original = ARM.read_text()
    # The user's URDF: the base cylinder was on base_link, named base in poe's tree.
    q = {"j1": 0.4, "j2": -0.7, "j3": 1.1}
    theirs, ours = urdf_shapes(original, q), urdf_shapes(written, q)
    assert len(ours) == len(theirs) == 9  # 4 visuals, 5 collisions
    for tag in ("visual", "collision"):
        a = [s for s in theirs if s["tag"] == tag]
        b = [s for s in ours if s["tag"] == tag]
        assert len(a) == len(b)
        for s in a:
            match = [t for t in b if same_shape(s, t) and np.allclose(s["pose"], t["pose"], atol=1e-9)]
            assert match, f"{tag} {s['kind']} {s['attrs']} not at its place in the written URDF"
            if tag == "visual" and s["color"]:
                assert any(np.allclose([float(x) for x in s["color"].split()],
                                       [float(x) for x in t["color"].split()]) for t in match)
    assert 'filename="package://visual_arm/meshes/forearm.stl"' in written


def test_the_sawyer_description_draws_its_collision_primitives_as_visuals(files):
    urdf = ET.fromstring(files["sawyer-plan-path"]["urdf"])
    visuals = list(urdf.iter("visual"))
    collisions = list(urdf.iter("collision"))
    assert len(visuals) == len(collisions) == 13
    for v, c in zip(visuals, collisions):
        gv, gc = v.find("geometry")[0], c.find("geometry")[0]
        assert (gv.tag, gv.attrib, v.find("origin").attrib) == (gc.tag, gc.attrib, c.find("origin").attrib)
        assert v.find("material/color") is not None
    # The same primitives as /robot_geometry, one entity per link of the 8 bodies.
    entities = files["sawyer-plan-path"]["messages"]["/robot_geometry"][0]["entities"]
    assert len(entities) == 8
    count = sum(len(e["spheres"]) + len(e["cylinders"]) + len(e["cubes"]) + len(e["triangles"]) for e in entities)
    kinds = [v.find("geometry")[0].tag for v in visuals]
    # A capsule is drawn as a cylinder and two spheres.
    assert count == len(kinds) + 2 * kinds.count("capsule")


@pytest.mark.parametrize("case", ["sawyer-plan-default", "sawyer-simulate", "arm-plan", "arm-simulate"])
def test_clearance_agrees_with_its_closest_pair_and_the_plan(files, case):
    f = files[case]
    clearance = f["messages"]["/clearance"]
    samples = int(f["metadata"]["poe"]["samples"])
    assert len(clearance) == samples == len(f["messages"]["/closest_pair"])
    spheres = {}
    for e in f["messages"]["/obstacles"][0]["entities"]:
        for s in e["spheres"]:
            p = s["pose"]["position"]
            spheres[e["id"]] = (np.array([p["x"], p["y"], p["z"]]), s["size"]["x"] / 2)
    for c in clearance:
        a = np.array([c["point_on_link"][k] for k in "xyz"])
        b = np.array([c["point_on_obstacle"][k] for k in "xyz"])
        assert abs(np.linalg.norm(a - b) - abs(c["distance_m"])) < 1e-6
        assert c["clear"] == (c["distance_m"] >= c["margin_m"])
        if c["obstacle"] in spheres:
            centre, radius = spheres[c["obstacle"]]
            assert abs(np.linalg.norm(b - centre) - radius) < 1e-6
    reported = json.loads(f["metadata"]["metrics"].get("min_clearance_m", "null"))
    if reported is not None:
        assert min(c["distance_m"] for c in clearance) >= reported - 1e-9


def test_the_foxglove_layout_names_only_what_the_files_hold(files):
    layout = json.loads((REPO / "assets/foxglove/poe-plan.json").read_text())
    f = files["sawyer-plan-default"]
    panels = layout["configById"]
    assert any(k.startswith("3D!") for k in panels)
    plotted = set()
    for key, cfg in panels.items():
        if key.startswith("3D!"):
            for topic in cfg["topics"]:
                assert topic in f["channels"], topic
            for layer in cfg["layers"].values():
                if layer.get("sourceType") == "topic":
                    assert layer["topic"] in f["channels"]
        if key.startswith("Plot!"):
            for p in cfg["paths"]:
                topic, field = p["value"].split(".", 1)
                assert topic in f["channels"], topic
                plotted.add(p["value"])
                if topic == "/clearance":
                    assert field in f["messages"]["/clearance"][0], field
    for field in ("position", "velocity", "effort"):
        assert f"/joint_states.{field}[6]" in plotted
    assert "/clearance.distance_m" in plotted

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
