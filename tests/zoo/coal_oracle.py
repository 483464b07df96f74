"""coal on Pinocchio's geometry model: the independent collision oracle of
tests/zoo/test_si_poe_arms.py (issue #16, item 3).

The oracle never uses poe's geometry. It is Pinocchio's full model of the URDF
(`pin.buildModelFromUrdf`, every joint, none reduced) with the file's own `<collision>` elements as
Pinocchio loads them (`pin.buildGeomFromUrdf(..., pin.COLLISION, package_dirs=[share])`: meshes as
coal BVH triangle models through assimp, with their scale and origin; primitives as coal shapes),
the self pairs `addAllCollisionPairs()` less the SRDF's `<disable_collisions>`
(`pin.removeCollisionPairs`), and the obstacles as coal spheres in Pinocchio's world.

Conventions bridged:
- frames: poe's {s} is the chain's base link frame, Pinocchio's world {w} the URDF root, so an
  obstacle at c_s in {s} is at c_w = T_w,b c_s (T_w,b = Pinocchio's placement of the base link at
  the locked configuration; the base link is above every chain joint, so T_w,b is constant);
- joints: poe's DoF are matched by name into Pinocchio's q; a joint poe locked is set to its lock
  value (`Robot.locked`: value and the mimic relation already applied by poe); every other joint
  of the file (off the chain, never moved) stays at Pinocchio's neutral; a continuous joint is
  (cos θ, sin θ).

Distances: coal's mesh–sphere `distance` is signed (negative = penetration depth, measured here
on the Panda: a 1 m sphere round a link gives −0.896 m, so a mesh wholly inside a sphere counts as
penetration). The one case a triangle soup cannot see — a sphere wholly inside a closed mesh,
touching no triangle — is checked separately by the generalized winding number of the sphere's
centre (Jacobson et al. 2013, Eq. 3: w(p) = Σ Ω_t(p) / 4π, 1 inside a closed mesh, 0 outside),
which makes that distance −radius.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Sequence

import coal
import numpy as np
import pinocchio as pin


@dataclasses.dataclass(frozen=True)
class Sphere:
    """A sphere obstacle in poe's base frame {s} [m]."""

    center: tuple[float, float, float]
    radius: float


def obstacles_toml(spheres: Sequence[Sphere], margin: float) -> str:
    """poe's obstacle file (README "SI-PoE…") for the spheres, in {s}."""
    lines = [f"margin = {margin!r}"]
    for s in spheres:
        c = ", ".join(repr(float(x)) for x in s.center)
        lines += ["[[obstacle]]", 'shape = "sphere"', f"center = [{c}]", f"radius = {float(s.radius)!r}"]
    return "\n".join(lines) + "\n"


def _winding_number(p: np.ndarray, verts: np.ndarray, tris: np.ndarray) -> float:
    """Generalized winding number of point p for a triangle mesh (Van Oosterom–Strackee solid
    angle per triangle, summed / 4π): ≈ 1 inside a closed, consistently oriented mesh, ≈ 0
    outside (sign depends on orientation, so |w| is used)."""
    a = verts[tris[:, 0]] - p
    b = verts[tris[:, 1]] - p
    c = verts[tris[:, 2]] - p
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (
        la * lb * lc
        + np.einsum("ij,ij->i", a, b) * lc
        + np.einsum("ij,ij->i", b, c) * la
        + np.einsum("ij,ij->i", c, a) * lb
    )
    return float(np.sum(2.0 * np.arctan2(det, den)) / (4.0 * np.pi))


@dataclasses.dataclass
class SampleCheck:
    """The oracle's answer for one configuration."""

    obstacle_clearance: float  # min over robot objects × spheres of the signed distance [m]
    obstacle_at: tuple[str, int]  # (geometry object, sphere index) of that minimum
    self_clearance: float  # min signed distance over the active self pairs [m] (inf without pairs)
    self_at: tuple[str, str]
    self_collisions: list[tuple[str, str]]  # active pairs in collision (coal collide)


class CoalOracle:
    """Pinocchio's full model + collision geometry of one URDF, queried with poe's θ."""

    def __init__(
        self,
        urdf: Path,
        share_dir: Path,
        base_link: str,
        joint_names: Sequence[str],
        locked: Sequence[tuple[str, float]],
        srdf: Path | None,
    ):
        urdf = Path(urdf)
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.geom = pin.buildGeomFromUrdf(self.model, str(urdf), pin.GeometryType.COLLISION, package_dirs=[str(share_dir)])
        if len(self.geom.geometryObjects) == 0:
            raise ValueError(f"{urdf}: Pinocchio found no collision geometry")
        self.geom.addAllCollisionPairs()
        self.n_all_pairs = len(self.geom.collisionPairs)
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.geom)
        m = self.model
        if srdf is not None and srdf_disabled_pairs(srdf):
            pin.removeCollisionPairs(m, self.geom, str(srdf))
            self.allowed_rule = f"SRDF {Path(srdf).name}"
        else:
            self._remove_adjacent_and_touching()
            self.allowed_rule = "adjacent links + pairs in contact at Pinocchio's neutral q"
        self.pairs = [(cp.first, cp.second) for cp in self.geom.collisionPairs]
        for n in joint_names:
            if not m.existJointName(n):
                raise ValueError(f"{urdf}: poe's joint {n!r} is not in Pinocchio's model")
        self.joint_names = list(joint_names)
        self.q_ref = pin.neutral(m)
        for name, value in locked:
            if m.existJointName(name):
                self._put(self.q_ref, name, value)
        pin.framesForwardKinematics(m, self.data, self.q_ref)
        if not m.existFrame(base_link, pin.FrameType.BODY):
            raise ValueError(f"{urdf}: no link {base_link!r}")
        self.base_frame = m.getFrameId(base_link, pin.FrameType.BODY)
        self.T_wb = self.data.oMf[self.base_frame].homogeneous.copy()
        # Triangle meshes for the winding-number test, in each object's local frame.
        self._tris: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for i, go in enumerate(self.geom.geometryObjects):
            g = go.geometry
            if isinstance(g, coal.BVHModelOBBRSS) and g.num_tris > 0:
                verts = np.array([g.vertex(k) for k in range(g.num_vertices)])
                tris = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(k) for k in range(g.num_tris))])
                self._tris[i] = (verts, tris)
        self.spheres_w: list[tuple[coal.Sphere, coal.Transform3s, np.ndarray, float]] = []

    def _remove_adjacent_and_touching(self) -> None:
        """Without an SRDF that disables any pair (kinova.srdf has none), MoveIt's setup-assistant
        rule: pairs on adjacent bodies (the same joint, or joints in a parent–child relation) and
        pairs in collision at the reference configuration (Pinocchio's neutral q) are never
        checked."""
        m, g = self.model, self.geom
        self.place_q(pin.neutral(m))
        keep = []
        for cp in g.collisionPairs:
            ja, jb = g.geometryObjects[cp.first].parentJoint, g.geometryObjects[cp.second].parentJoint
            if ja == jb or m.parents[ja] == jb or m.parents[jb] == ja:
                continue
            res = coal.CollisionResult()
            coal.collide(
                g.geometryObjects[cp.first].geometry,
                self._tf(cp.first),
                g.geometryObjects[cp.second].geometry,
                self._tf(cp.second),
                coal.CollisionRequest(),
                res,
            )
            if res.isCollision():
                continue
            keep.append(cp)
        g.removeAllCollisionPairs()
        for cp in keep:
            g.addCollisionPair(cp)
        self.gdata = pin.GeometryData(g)

    # ---- configuration ------------------------------------------------------------------------
    def _put(self, q: np.ndarray, name: str, value: float) -> None:
        jm = self.model.joints[self.model.getJointId(name)]
        if jm.nq == 1:
            q[jm.idx_q] = value
        elif jm.nq == 2:
            q[jm.idx_q : jm.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            raise ValueError(f"cannot set joint {name!r} ({jm.shortname()}) to one value")

    def q(self, theta: np.ndarray) -> np.ndarray:
        q = self.q_ref.copy()
        for c, name in enumerate(self.joint_names):
            self._put(q, name, float(theta[c]))
        return q

    def place(self, theta: np.ndarray) -> None:
        self.place_q(self.q(theta))

    def place_q(self, q: np.ndarray) -> None:
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, q)
        self._tfs = [coal.Transform3s(M.rotation, M.translation) for M in self.gdata.oMg]

    def frame_in_base(self, theta: np.ndarray, frame: str) -> np.ndarray:
        """T_b,frame by Pinocchio's FK (poe's {s} = the base link)."""
        pin.framesForwardKinematics(self.model, self.data, self.q(theta))
        fid = self.model.getFrameId(frame, pin.FrameType.BODY)
        return np.linalg.inv(self.T_wb) @ self.data.oMf[fid].homogeneous

    # ---- obstacles ----------------------------------------------------------------------------
    def set_spheres(self, spheres: Sequence[Sphere]) -> None:
        self.spheres_w = []
        for s in spheres:
            c_w = (self.T_wb @ np.r_[np.asarray(s.center, float), 1.0])[:3]
            self.spheres_w.append((coal.Sphere(float(s.radius)), coal.Transform3s(np.eye(3), c_w), c_w, float(s.radius)))

    def _tf(self, i: int) -> coal.Transform3s:
        """Object i's placement as coal's transform (cached by place())."""
        return self._tfs[i]

    def object_sphere_distance(self, i: int, k: int) -> float:
        """Signed distance between robot object i (placed) and sphere k [m]."""
        sph, tf_s, c_w, r = self.spheres_w[k]
        go = self.geom.geometryObjects[i]
        res = coal.DistanceResult()
        d = coal.distance(go.geometry, self._tf(i), sph, tf_s, coal.DistanceRequest(), res)
        if d > 0.0 and i in self._tris:
            verts, tris = self._tris[i]
            M = self.gdata.oMg[i]
            p_local = M.rotation.T @ (c_w - M.translation)
            inside_box = np.all(p_local >= verts.min(axis=0)) and np.all(p_local <= verts.max(axis=0))
            if inside_box and abs(_winding_number(p_local, verts, tris)) > 0.5:
                d = -r  # the sphere's centre is inside the closed mesh
        return float(d)

    def support_point(self, theta: np.ndarray, link: str, direction_s: np.ndarray) -> np.ndarray:
        """The point of `link`'s collision geometry farthest along direction_s, in {s}: the
        vertices of its meshes (or the placement origin of a primitive) at θ."""
        self.place(theta)
        d_w = self.T_wb[:3, :3] @ (np.asarray(direction_s, float) / np.linalg.norm(direction_s))
        best, best_p = -np.inf, None
        for i, go in enumerate(self.geom.geometryObjects):
            if self.model.frames[go.parentFrame].name != link:
                continue
            M = self.gdata.oMg[i]
            pts = (M.rotation @ self._tris[i][0].T).T + M.translation if i in self._tris else M.translation[None, :]
            j = int(np.argmax(pts @ d_w))
            if pts[j] @ d_w > best:
                best, best_p = pts[j] @ d_w, pts[j]
        if best_p is None:
            raise ValueError(f"no collision geometry on link {link!r}")
        return (np.linalg.inv(self.T_wb) @ np.r_[best_p, 1.0])[:3]

    # ---- the check ----------------------------------------------------------------------------
    def check(self, theta: np.ndarray, self_distances: bool = True, self_pairs: bool = True) -> SampleCheck:
        """Obstacle clearance; with self_pairs, coal's collide on every active self pair, and with
        self_distances their signed distances too (the costly part: mesh–mesh BVH distance)."""
        self.place(theta)
        names = [go.name for go in self.geom.geometryObjects]
        best, at = np.inf, ("", -1)
        for i in range(len(names)):
            for k in range(len(self.spheres_w)):
                d = self.object_sphere_distance(i, k)
                if d < best:
                    best, at = d, (names[i], k)
        s_best, s_at, hits = np.inf, ("", ""), []
        for a, b in self.pairs if self_pairs else []:
            ga, gb = self.geom.geometryObjects[a], self.geom.geometryObjects[b]
            cres = coal.CollisionResult()
            coal.collide(ga.geometry, self._tf(a), gb.geometry, self._tf(b), coal.CollisionRequest(), cres)
            if cres.isCollision():
                hits.append((names[a], names[b]))
            if self_distances:
                d = coal.distance(ga.geometry, self._tf(a), gb.geometry, self._tf(b), coal.DistanceRequest(), coal.DistanceResult())
                if cres.isCollision():
                    d = min(d, 0.0)
                if d < s_best:
                    s_best, s_at = d, (names[a], names[b])
        return SampleCheck(float(best), at, float(s_best), s_at, hits)


def srdf_disabled_pairs(srdf: Path) -> set[frozenset[str]]:
    """The SRDF's `<disable_collisions>` link pairs (for reporting)."""
    root = ET.parse(srdf).getroot()
    return {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}
