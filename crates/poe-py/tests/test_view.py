"""Plan.to_html and poe_py.view (#19): the self-contained page of a plan, made from its MCAP file.

What the page draws is checked here through its POE_DATA object against the plan itself (the
joint samples, the tool path from FK, the obstacles, the clearance); the page is run in a real
browser by tests/browser (./test.sh). Errors: a file that is not a plan file is
InvalidInputError, an unwritable or missing path OSError, and nothing is left behind.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import poe_py

ROOT = Path(__file__).resolve().parents[3]
SCENE_PATH = str(ROOT / "assets" / "scenarios" / "thesis_path.toml")
SPHERES = str(ROOT / "assets" / "scenarios" / "thesis_spheres.toml")
LINE = dict(to=(0.8, 0.25, 0.5), start_joints=[0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0])


def page_data(path):
    html = path.read_text()
    start = html.index("const POE_DATA = ") + len("const POE_DATA = ")
    return json.loads(html[start : html.index(";\n", start)].replace("<\\/", "</"))


@pytest.fixture(scope="module")
def sawyer():
    return poe_py.Robot.sawyer()


def test_the_page_holds_the_plan_it_was_made_from(sawyer, tmp_path):
    plan = poe_py.plan(sawyer, method="nr", duration=2.0, dt=0.01, **LINE)
    size = plan.to_html(tmp_path / "p.html")
    assert size == (tmp_path / "p.html").stat().st_size
    html = (tmp_path / "p.html").read_text()
    # Nothing is fetched (three.js names its authors' pages in comments, which is fine).
    for needle in ("<script src", "<link ", 'src="http', 'href="http', "url(http", "@import"):
        assert needle not in html, needle
    d = page_data(tmp_path / "p.html")
    assert d["format"] == "poe-view/1" and d["samples"] == len(plan) == 201 == len(d["t"])
    assert d["joint_names"] == sawyer.joint_names
    np.testing.assert_allclose(d["q"], plan.q, atol=1e-6)
    np.testing.assert_allclose(d["tau"], plan.tau, atol=1e-6)
    # The tool path is the tool position reached: FK of the plan's joints.
    tool = np.array([sawyer.fk_space(q)[:3, 3] for q in plan.q])
    np.testing.assert_allclose(d["tool_path"], tool, atol=2e-6)
    # The tool frame's pose per frame is the same point.
    k = d["frames"].index(d["tool_frame"])
    np.testing.assert_allclose([p[k][:3] for p in d["poses"]], tool, atol=2e-6)
    # The limits come from the file's URDF: the Sawyer's.
    assert all(v is not None and v > 0 for v in d["limits"]["velocity"])
    assert len(d["shapes"]) + len(d["base_shapes"]) >= 13 and d["clearance"] is None and d["obstacles"] == []


def test_obstacles_and_clearance_reach_the_page(sawyer, tmp_path):
    plan = poe_py.plan(sawyer, method="si-poe", path=SCENE_PATH, obstacles=SPHERES, seed=1)  # the thesis's spheres
    plan.to_mcap(tmp_path / "p.mcap")
    poe_py.view(tmp_path / "p.mcap", tmp_path / "p.html")
    d = page_data(tmp_path / "p.html")
    assert len(d["obstacles"]) == 3 and all(o["type"] == "sphere" for o in d["obstacles"])
    assert len(d["clearance"]) == len(d["t"]) == len(plan)
    assert min(d["clearance"]) >= plan.metrics["min_clearance_m"] - 1e-6
    assert d["margin_m"] == pytest.approx(0.02)


def test_long_plans_are_decimated_to_the_cap(sawyer, tmp_path):
    plan = poe_py.plan(sawyer, method="nr", duration=10.0, dt=0.005, **LINE)  # 2001 samples
    plan.to_html(tmp_path / "p.html")
    d = page_data(tmp_path / "p.html")
    assert d["samples"] == 2001 and len(d["t"]) == d["max_frames"] == 600
    assert d["t"][0] == 0 and d["t"][-1] == pytest.approx(10.0)


def test_bad_files_and_paths_raise_and_leave_nothing(sawyer, tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(poe_py.InvalidInputError, match="junk.mcap"):
        poe_py.view(junk, tmp_path / "a.html")
    with pytest.raises(OSError, match="missing.mcap"):
        poe_py.view(tmp_path / "missing.mcap", tmp_path / "b.html")
    plan = poe_py.plan(sawyer, method="nr", duration=1.0, **LINE)
    with pytest.raises(OSError, match="no_such_dir"):
        plan.to_html(tmp_path / "no_such_dir" / "p.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.mcap"]
