"""Shared fixtures: the Sawyer (native and in Modern Robotics' form), MR's 3-link docstring arm,
seeded random chains, and the comparison tolerance.

Tolerance: every comparison with the `modern_robotics` package asserts
max |poe − MR| ≤ 1e-9 · max(1, max |MR|), i.e. 1e-9 absolute for values of order 1 and
relative for larger ones (torques of tens of N·m). Both sides compute the same formulas in
float64, so they agree to ~1e-14; 1e-9 leaves room for MR's arccos-based logarithm.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import poe_py

REPO = pathlib.Path(__file__).resolve().parents[3]
ASSETS = REPO / "assets"

TOL = 1e-9


def close(a, b, tol: float = TOL) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"shapes differ: {a.shape} vs {b.shape}"
    scale = max(1.0, float(np.max(np.abs(b))) if b.size else 1.0)
    err = float(np.max(np.abs(a - b))) if a.size else 0.0
    assert err <= tol * scale, f"max |a − b| = {err:.3e} > {tol:.0e} · {scale:.3g}"
    return True


def rot(rng: np.random.Generator, max_angle: float = np.pi) -> np.ndarray:
    """A random rotation (axis uniform, angle uniform in [0, max_angle))."""
    w = rng.normal(size=3)
    w *= rng.uniform(0.0, max_angle) / np.linalg.norm(w)
    return poe_py.exp3(w)


def pose(rng: np.random.Generator, scale: float = 0.3, max_angle: float = np.pi) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot(rng, max_angle)
    T[:3, 3] = rng.uniform(-scale, scale, size=3)
    return T


def random_chain(n: int, seed: int, prismatic: tuple[int, ...] = ()):
    """A random chain in MR form (Mlist (n+1,4,4), Glist (n,6,6), Slist (6,n)): CG frames
    0.1–0.3 m apart with random orientations, unit revolute axes through a point of each CG
    frame (prismatic ones for the indices in `prismatic`), solid-ellipsoid inertias."""
    rng = np.random.default_rng(seed)
    Mlist = [pose(rng, 0.2, 1.5) for _ in range(n + 1)]
    for m in Mlist:
        m[:3, 3] += np.sign(m[:3, 3]) * 0.1
    T = np.eye(4)
    Slist = np.zeros((6, n))
    Glist = []
    for i in range(n):
        T = T @ Mlist[i]
        w = T[:3, :3] @ (rng.normal(size=3))
        w /= np.linalg.norm(w)
        if i in prismatic:
            Slist[3:, i] = w
        else:
            q = T[:3, 3] + T[:3, :3] @ rng.uniform(-0.05, 0.05, size=3)
            Slist[:3, i] = w
            Slist[3:, i] = -np.cross(w, q)
        m = rng.uniform(0.5, 5.0)
        a, b, c = rng.uniform(0.02, 0.15, size=3)
        I = m / 5.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        R = rot(rng)
        G = np.zeros((6, 6))
        G[:3, :3] = R @ I @ R.T
        G[3:, 3:] = m * np.eye(3)
        Glist.append(G)
    return np.array(Mlist), np.array(Glist), Slist


def home_of(Mlist) -> np.ndarray:
    T = np.eye(4)
    for m in Mlist:
        T = T @ m
    return T


@pytest.fixture(scope="session")
def sawyer():
    return poe_py.Robot.sawyer()


@pytest.fixture(scope="session")
def sawyer_mr(sawyer):
    Mlist, Glist, Slist = sawyer.to_mr()
    return Mlist, Glist, Slist


@pytest.fixture(scope="session")
def chains():
    """Random chains in MR form: 3, 6 (one prismatic), 7 and 12 joints."""
    return [
        random_chain(3, 1),
        random_chain(6, 2, prismatic=(2,)),
        random_chain(7, 3),
        random_chain(12, 4, prismatic=(0, 7)),
    ]


# Modern Robotics' 3-link docstring arm (InverseDynamics, MassMatrix, …).
MR3_M = np.array(
    [
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.089159], [0, 0, 0, 1]],
        [[0, 0, 1, 0.28], [0, 1, 0, 0.13585], [-1, 0, 0, 0], [0, 0, 0, 1]],
        [[1, 0, 0, 0], [0, 1, 0, -0.1197], [0, 0, 1, 0.395], [0, 0, 0, 1]],
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.14225], [0, 0, 0, 1]],
    ],
    dtype=float,
)
MR3_G = np.array(
    [
        np.diag([0.010267, 0.010267, 0.00666, 3.7, 3.7, 3.7]),
        np.diag([0.22689, 0.22689, 0.0151074, 8.393, 8.393, 8.393]),
        np.diag([0.0494433, 0.0494433, 0.004095, 2.275, 2.275, 2.275]),
    ]
)
MR3_S = np.array([[1, 0, 1, 0, 1, 0], [0, 1, 0, -0.089, 0, 0], [0, 1, 0, -0.089, 0, 0.425]], dtype=float).T
