"""URDF collision meshes on the example-robot-data zoo (issue #16, item 1).

For every chain of tests/zoo/zoo.toml, loaded with its meshes by poe
(`poe_py.Robot.from_urdf(path, base=, tip=, lock=)`, hull cache in a temporary directory):

- no capsule fallback for a mesh file that exists (a fallback's URI, resolved under the
  package's share/ directory, must name a missing file);
- against an independent loader: Pinocchio's geometry model of the same URDF
  (`buildGeomFromUrdfString(..., pin.COLLISION, package_dirs=[share])`, meshes read by assimp
  into coal BVH models, scale applied), placed at the reference configuration (θ = 0, the entry's
  locks, mimic joints at their offsets) and expressed in poe's base frame: every vertex of coal's
  meshes of a link lies inside one of poe's hulls of that link (max over the hull's face planes of
  n·x − d ≤ 1e-6 m), and every poe hull vertex is within 1e-6 m of a coal vertex of that link
  (the hull is not larger than the mesh's own hull).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import zoo_oracle as zo

import poe_py

ENTRIES = zo.load_manifest()
TOL = 1e-6


# Meshes read into a hull cache of their own (conftest.py).
pytestmark = pytest.mark.usefixtures("hull_cache")


def _share() -> "zo.Path":
    # robots/ is share/example-robot-data/robots: package://example-robot-data/... resolves
    # under share/.
    return zo.robots_dir().parent.parent


def _exists(uri: str, share) -> bool:
    if uri.startswith("package://"):
        return (share / uri[len("package://") :]).is_file()
    if uri.startswith("file://"):
        return zo.Path(uri[len("file://") :]).is_file()
    return False


def _coal_vertices(entry, urdf_path):
    """{link name: (N, 3) coal mesh vertices in poe's base frame at the reference configuration}."""
    text, mimics = zo._read_urdf(urdf_path)
    model = pin.buildModelFromXML(text)
    geom = pin.buildGeomFromUrdfString(model, text, pin.COLLISION, package_dirs=[str(_share())])
    q = pin.neutral(model)
    for name, value in entry.lock.items():
        zo._put(model, q, name, value)
    for name, (master, mult, off) in mimics.items():
        if model.existJointName(name):
            master_value = entry.lock.get(master, 0.0)
            zo._put(model, q, name, mult * master_value + off)
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    base_inv = data.oMf[model.getFrameId(entry.base)].inverse()
    out: dict[str, list[np.ndarray]] = {}
    for i, go in enumerate(geom.geometryObjects):
        if hasattr(go.geometry, "vertices"):
            v = np.asarray(go.geometry.vertices())  # a BVH mesh
        elif hasattr(go.geometry, "points"):
            v = np.asarray(go.geometry.points())  # Pinocchio's Convex of a mesh
        else:
            continue  # a primitive: poe reads those exactly
        m = base_inv * gdata.oMg[i]
        out.setdefault(model.frames[go.parentFrame].name, []).append(v @ m.rotation.T + m.translation)
    return {k: np.vstack(v) for k, v in out.items()}


def _nearest(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For each row of a, the distance to the nearest row of b (0 for a row that b holds to
    1e-9 m, found by hashing: poe's hull vertices are mesh vertices; brute force for the rest)."""
    keys = {tuple(k) for k in np.round(b / 1e-9).astype(np.int64)}
    out = np.zeros(len(a))
    rest = [i for i, k in enumerate(np.round(a / 1e-9).astype(np.int64)) if tuple(k) not in keys]
    for s in range(0, len(rest), 64):
        idx = rest[s : s + 64]
        d = ((a[idx, None, :] - b[None, :, :]) ** 2).sum(-1)
        out[idx] = np.sqrt(d.min(1))
    return out


# Entries sharing a URDF, lock and chain share their links' checks: (urdf, lock, link) done.
CHECKED: set = set()


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.name for e in ENTRIES])
def test_meshes_load_and_contain_coals(entry):
    path = zo.robots_dir() / entry.urdf
    robot = poe_py.Robot.from_urdf(path, base=entry.base, tip=entry.tip, lock=entry.lock or None)
    share = _share()
    shapes = robot.shapes()
    bad = [s for s in shapes if s["fallback"] and _exists(s["mesh"], share)]
    assert not bad, f"capsule fallbacks for existing files: {bad}; notes: {robot.notes}"
    hulls: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for i, s in enumerate(shapes):
        if s["kind"] == "convex-hull":
            hulls.setdefault(s["link"], []).append(robot.shape_hull(i))
    key = (entry.urdf, tuple(sorted(entry.lock.items())), entry.base)
    hulls = {k: v for k, v in hulls.items() if (key, k, len(v)) not in CHECKED}
    if not hulls:
        return
    coal = _coal_vertices(entry, path)
    for link, parts in hulls.items():
        CHECKED.add((key, link, len(parts)))
        assert link in coal, f"{link}: poe has hulls, coal no mesh"
        p = coal[link]
        # Inside: for each coal vertex, the smallest (over poe's hulls) largest plane excess.
        excess = np.full(len(p), np.inf)
        for v, planes in parts:
            excess = np.minimum(excess, (p @ planes[:, :3].T - planes[:, 3]).max(1))
        worst = excess.max()
        assert worst <= TOL, f"{link}: a coal vertex is {worst:.3e} m outside poe's hulls"
        allv = np.vstack([v for v, _ in parts])
        far = _nearest(allv, p).max()
        assert far <= TOL, f"{link}: a poe hull vertex is {far:.3e} m from every coal vertex"
