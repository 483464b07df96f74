"""Pinocchio's side of the zoo test (tests/zoo/test_zoo.py): the manifest, the package's robots/
directory, the reduced Pinocchio model of one chain, and its results in poe's conventions.

Conventions bridged here (poe: twist (ω, v), results in the chain's base frame {b}; Pinocchio:
motion (v, ω), results in its world frame {w}, the URDF's root link):
- a pose in {b}: T_b,tip = T_w,b⁻¹ T_w,tip;
- the space Jacobian in {b}: J_s = Ad(T_w,b⁻¹) J_w (MR Def. 3.20, Eq. 5.11-5.12 for the change of
  frame of a twist), rows swapped to (ω, v); the body Jacobian of the tip is frame-independent
  (Pinocchio's LOCAL Jacobian at the tip frame), rows swapped;
- gravity: Pinocchio's g_w = (0, 0, −9.81) is g_b = R_w,bᵀ g_w in {b}, which poe is given;
- joints: matched by name, Pinocchio's columns permuted into poe's order; a continuous joint is
  (cos θ, sin θ) in Pinocchio's q.

The oracle is Pinocchio's own model of the URDF, never poe's numbers. Where the chain carries
mimic joints (manifest `mimic = true`) it is `buildModelFromUrdf(..., mimic=True)`: Pinocchio 4
models a `<mimic>` joint as a JointModelMimic that moves with its master; a mimic joint whose
master is on the chain stays in the model. Elsewhere it is the plain parser (Pinocchio's mimic
parser refuses romeo and talos_full_v2 with "The parent joint of the mimic joint is not in the
kinematic tree" although every master exists, and alex_psyonic_hands, whose mimics name joints
that do not exist). Then `buildReducedModel` locks every joint off the chain at the reference
configuration q_ref: neutral, with the manifest's `lock` values, and each locked mimic joint at
multiplier·q_master + offset (the URDF's relation, as MoveIt keeps it), as
`pinocchio.buildReducedModel` users expect. Pinocchio's ABA refuses mimic joints, so for a mimic
model the forward-dynamics oracle is M(q)⁻¹ (τ − h(q, q̇)) from Pinocchio's CRBA and RNEA.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import os
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - older Pythons get the backport from pip
    import tomli as tomllib  # type: ignore[no-redef]

HERE = Path(__file__).resolve().parent
MANIFEST = HERE / "zoo.toml"
G_WORLD = np.array([0.0, 0.0, -9.81])
# Seeded configurations per entry (θ within limits, θ̇ and θ̈ in [-1, 1]).
N_CONFIGS = 8


@dataclasses.dataclass(frozen=True)
class Entry:
    name: str
    urdf: str
    base: str
    tip: str
    dof: int
    mimic: bool
    lock: dict[str, float]
    default_chain: bool
    dynamics_refused: str
    comment: str


def load_manifest(path: Path = MANIFEST) -> list[Entry]:
    with open(path, "rb") as f:
        data = tomllib.load(f)
    known = {f.name for f in dataclasses.fields(Entry)}
    out = []
    for raw in data["robot"]:
        extra = set(raw) - known
        if extra:
            raise ValueError(f"zoo.toml entry {raw.get('name')!r}: unknown keys {sorted(extra)}")
        out.append(
            Entry(
                name=raw["name"],
                urdf=raw["urdf"],
                base=raw["base"],
                tip=raw["tip"],
                dof=int(raw["dof"]),
                mimic=bool(raw["mimic"]),
                lock={k: float(v) for k, v in raw.get("lock", {}).items()},
                default_chain=bool(raw.get("default_chain", False)),
                dynamics_refused=str(raw.get("dynamics_refused", "")),
                comment=raw.get("comment", ""),
            )
        )
    names = [e.name for e in out]
    if len(set(names)) != len(names):
        raise ValueError("zoo.toml: duplicate entry names")
    return out


def robots_dir() -> Path:
    """example-robot-data's robots/ directory, from the installed distribution (cmeel layout:
    <site-packages>/cmeel.prefix/share/example-robot-data/robots). EXAMPLE_ROBOT_DATA_ROBOTS
    overrides it."""
    env = os.environ.get("EXAMPLE_ROBOT_DATA_ROBOTS")
    if env:
        return Path(env)
    dist = importlib.metadata.distribution("example-robot-data")
    d = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not d.is_dir():
        raise FileNotFoundError(f"example-robot-data {dist.version} has no robots/ at {d}")
    return d


def _read_urdf(path: Path) -> tuple[str, dict[str, tuple[str, float, float]]]:
    """The URDF's text for Pinocchio and its movable mimic joints {name: (master, multiplier,
    offset)} (a `<mimic>` inside a fixed joint, as talos_reduced has, means nothing). A fixed
    joint named like a link is renamed (`<name>__fixed`): Pinocchio makes a frame of both and its
    buildReducedModel then stops on the ambiguous name (z1's `gripperStator`); a fixed joint's
    name changes no number."""
    root = ET.parse(path).getroot()
    links = {link.get("name") for link in root.findall("link")}
    mimics = {}
    for j in root.findall("joint"):
        if j.get("type") == "fixed":
            if j.get("name") in links:
                j.set("name", j.get("name") + "__fixed")
            continue
        m = j.find("mimic")
        if m is not None:
            mimics[j.get("name")] = (
                m.get("joint"),
                float(m.get("multiplier", "1")),
                float(m.get("offset", "0")),
            )
    # A <mimic> naming no movable joint of the file (alex_psyonic_hands: 'index_q1' for
    # 'Left_index_q1') couples to nothing: the joint is an ordinary one, as Pinocchio's plain
    # parser reads it.
    movable = {j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"}
    mimics = {n: v for n, v in mimics.items() if v[0] in movable}
    return ET.tostring(root, encoding="unicode"), mimics


class Oracle:
    """Pinocchio's reduced model of one manifest entry, evaluated in poe's base frame.

    `mode` is "plain" (no mimic joint left in the model), "pin-mimic" (Pinocchio's mimic=True
    model) or "coupled": the files Pinocchio's mimic parser refuses (talos_full_v2) are loaded with the plain parser, the mimic joints kept as ordinary
    joints, and the coupled system formed by hand: q_mimic = multiplier·θ_master + offset, so
    q̇ = G θ̇ and q̈ = G θ̈ with the constant G (n_full × DoF) and J = J_full G, τ = Gᵀ τ_full,
    M = Gᵀ M_full G. test_zoo checks "coupled" against "pin-mimic" on the files both load.
    """

    def __init__(self, entry: Entry, urdf_path: Path, force_coupled: bool = False):
        self.entry = entry
        text, mimics = _read_urdf(urdf_path)
        self.mode = "plain"
        full = None
        if entry.mimic and not force_coupled:
            try:
                full = pin.buildModelFromXML(text, mimic=True)
                self.mode = "pin-mimic"
            except ValueError:
                full = None
        if full is None:
            full = pin.buildModelFromXML(text)
            if entry.mimic:
                self.mode = "coupled"
        body = pin.FrameType.BODY
        for link in (entry.base, entry.tip):
            if not full.existFrame(link, body):
                raise ValueError(f"{entry.name}: no link {link!r} in {urdf_path}")
        tip_joint = full.frames[full.getFrameId(entry.tip, body)].parentJoint
        base_joint = full.frames[full.getFrameId(entry.base, body)].parentJoint
        if base_joint not in full.supports[tip_joint]:
            raise ValueError(f"{entry.name}: {entry.tip!r} does not descend from {entry.base!r}")
        above_base = set(full.supports[base_joint])
        chain = [j for j in full.supports[tip_joint] if j != 0 and j not in above_base]
        chain_names = {full.names[j] for j in chain}
        # Keep the chain and every mimic joint whose master is on it; lock the rest.
        followers = sorted(n for n, (master, _, _) in mimics.items() if master in chain_names)
        if followers and not entry.mimic:
            raise ValueError(f"{entry.name}: mimic joints {followers} follow a chain joint: set mimic = true")
        keep = chain_names | set(followers)
        lock_ids = [j for j in range(1, full.njoints) if full.names[j] not in keep]
        values = {}
        for name, value in entry.lock.items():
            if not full.existJointName(name):
                raise ValueError(f"{entry.name}: lock names no joint {name!r}")
            if name in keep:
                raise ValueError(f"{entry.name}: lock names {name!r}, which is on the chain")
            values[name] = value
        for name, (master, mult, offset) in mimics.items():
            if name not in values and name not in keep:
                values[name] = mult * values.get(master, 0.0) + offset
        q_ref = pin.neutral(full)
        for name, value in values.items():
            if full.existJointName(name):
                _put(full, q_ref, name, value)
        self.model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
        m = self.model
        # Mimic joints present in the reduced model {name: (master, multiplier, offset)}.
        self.followers = {n: mimics[n] for n in followers if m.existJointName(n)}
        self.has_mimic = bool(self.followers)
        # The chain's degrees of freedom: its movable, non-mimic joints, root to tip.
        self.dof_names = [
            m.names[j] for j in range(1, m.njoints) if m.names[j] not in mimics and m.joints[j].nv == 1
        ]
        self.base_id = m.getFrameId(entry.base, body)
        self.tip_id = m.getFrameId(entry.tip, body)
        self.poe_names: list[str] = []
        self.G = np.zeros((m.nv, 0))

    # ---- configurations -----------------------------------------------------------------------
    def set_poe_order(self, poe_names: list[str]) -> None:
        """poe's DoF order: column c of every result is joint poe_names[c]; builds G."""
        m = self.model
        for n in poe_names:
            if n not in self.dof_names:
                raise AssertionError(f"{self.entry.name}: poe's joint {n!r} is not a DoF of Pinocchio's model {self.dof_names}")
        self.poe_names = list(poe_names)
        col = {n: c for c, n in enumerate(poe_names)}
        G = np.zeros((m.nv, len(poe_names)))
        for n, c in col.items():
            G[m.joints[m.getJointId(n)].idx_v, c] = 1.0
        if self.mode == "coupled":
            for n, (master, mult, _) in self.followers.items():
                G[m.joints[m.getJointId(n)].idx_v, col[master]] = mult
        self.G = G

    def sample(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Seeded configuration k: θ (0 for k = 0, else uniform within the joint's limits clipped
        to [-π, π], or [-π, π] without limits), θ̇ and θ̈ uniform in [-1, 1]; poe's order."""
        rng = np.random.default_rng(zlib.crc32(f"{self.entry.name}/{k}".encode()))
        m = self.model
        theta = np.zeros(len(self.poe_names))
        for c, name in enumerate(self.poe_names):
            jm = m.joints[m.getJointId(name)]
            lo, hi = -np.pi, np.pi
            if jm.nq == 1:
                low, up = m.lowerPositionLimit[jm.idx_q], m.upperPositionLimit[jm.idx_q]
                if np.isfinite(low) and np.isfinite(up) and up > low:
                    lo, hi = max(low, -np.pi), min(up, np.pi)
            draw = rng.uniform(lo, hi)
            theta[c] = draw if k > 0 else 0.0
        return theta, rng.uniform(-1, 1, theta.size), rng.uniform(-1, 1, theta.size)

    def _q(self, theta: np.ndarray) -> np.ndarray:
        m = self.model
        q = pin.neutral(m)
        for c, name in enumerate(self.poe_names):
            _put(m, q, name, theta[c])
        if self.mode == "coupled":
            col = {n: c for c, n in enumerate(self.poe_names)}
            for n, (master, mult, offset) in self.followers.items():
                _put(m, q, n, mult * theta[col[master]] + offset)
        return q

    # ---- results in poe's conventions ---------------------------------------------------------
    def evaluate(self, theta, thetad, thetadd, tau) -> dict[str, Any]:
        # A fresh Data each time: Pinocchio 4.1.0's crba on a reused Data of a mimic model keeps
        # stale entries (found by the mimic-core work, crates/poe-core/tests/golden).
        m, G = self.model, self.G
        d = m.createData()
        q, v, a = self._q(theta), G @ thetad, G @ thetadd
        pin.framesForwardKinematics(m, d, q)
        pin.computeJointJacobians(m, d, q)
        t_wb = d.oMf[self.base_id].homogeneous
        t_wt = d.oMf[self.tip_id].homogeneous
        t_bw = np.linalg.inv(t_wb)
        r_bw, p_bw = t_bw[:3, :3], t_bw[:3, 3]
        ad_vw = np.zeros((6, 6))  # Ad(T_bw) in Pinocchio's (v, ω) order
        ad_vw[:3, :3] = r_bw
        ad_vw[:3, 3:] = _hat(p_bw) @ r_bw
        ad_vw[3:, 3:] = r_bw
        j_world = pin.getFrameJacobian(m, d, self.tip_id, pin.ReferenceFrame.WORLD)
        j_local = pin.getFrameJacobian(m, d, self.tip_id, pin.ReferenceFrame.LOCAL)
        swap = np.r_[3:6, 0:3]
        m.gravity.linear = G_WORLD
        g_b = t_wb[:3, :3].T @ G_WORLD
        tau_id = G.T @ pin.rnea(m, d, q, v, a)
        mass_full = pin.crba(m, d, q)
        mass_full = np.triu(mass_full) + np.triu(mass_full, 1).T
        mass = G.T @ mass_full @ G
        if self.mode == "plain":
            acc = G.T @ pin.aba(m, d, q, v, G @ tau)  # G is a permutation here
        else:  # Pinocchio's ABA refuses mimic joints: M⁻¹ (τ − h)
            h = G.T @ pin.rnea(m, d, q, v, np.zeros(m.nv))
            acc = np.linalg.solve(mass, tau - h)
        return {
            "fk": t_bw @ t_wt,
            "J_s": (ad_vw @ j_world)[swap] @ G,
            "J_b": j_local[swap] @ G,
            "rnea": tau_id,
            "crba": mass,
            "aba": acc,
            "gravity_b": g_b,
        }


def _put(model: pin.Model, q: np.ndarray, name: str, value: float) -> None:
    """Sets joint `name` to angle/offset `value` in q ((cos, sin) for a continuous joint; a
    Pinocchio mimic joint, nq = 0, takes its value from its master)."""
    jm = model.joints[model.getJointId(name)]
    if jm.nq == 1:
        q[jm.idx_q] = value
    elif jm.nq == 2:
        q[jm.idx_q : jm.idx_q + 2] = (np.cos(value), np.sin(value))
    elif jm.nq != 0:
        raise ValueError(f"cannot set joint {name!r} ({jm.shortname()}) to one value")


def _hat(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """The zoo's relative error: max|a − b| / max(1, max|b|) (entrywise; b is Pinocchio's)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return float("inf")
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


# Rows of the summary table, filled by test_zoo.py and printed by conftest.py.
RESULTS: list[dict[str, Any]] = []
