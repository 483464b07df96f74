"""The hand-written stub python/poe_py/_poe.pyi matches the compiled module (mypy stubtest), and
the package type-checks under mypy --strict."""

from __future__ import annotations

import importlib.util
import pathlib
import subprocess
import sys

import pytest

import poe_py

PKG = pathlib.Path(poe_py.__file__).resolve().parent

needs_mypy = pytest.mark.skipif(importlib.util.find_spec("mypy") is None, reason="mypy is not installed")


@needs_mypy
def test_stubtest():
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "poe_py._poe"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


USER_CODE = """
import numpy as np
import poe_py
import poe_py.mr as mr

r = poe_py.Robot.sawyer()
T = r.fk_space(np.zeros(7))
res = r.ik(T)
q: np.ndarray = res.joints
ok: bool = res.converged
p = poe_py.plan(r, to=(0.8, 0.2, 0.5))
m: dict[str, object] = p.metrics
c = poe_py.plan(r, method="csa", path="path.toml", solver="q", seed=1)
d = poe_py.plan(r, method="dqn", path="path.toml", faithful=True, seed=2)
hist = d.metrics["action_histogram"]
tau = mr.InverseDynamics(q, q, q, [0, 0, -9.8], np.zeros(6), *r.to_mr())
"""


@needs_mypy
def test_package_is_typed_and_strict_clean(tmp_path):
    """py.typed and the stub ship with the package; mypy --strict passes on the package itself
    (checked as an installed PEP 561 package) and on user code calling it."""
    assert (PKG / "py.typed").exists() and (PKG / "_poe.pyi").exists()
    user = tmp_path / "use_poe.py"
    user.write_text(USER_CODE)
    for args in (["-p", "poe_py"], [str(user)]):
        r = subprocess.run(
            [sys.executable, "-m", "mypy", "--strict", "--no-incremental", *args],
            capture_output=True,
            text=True,
            cwd=tmp_path,
        )
        assert r.returncode == 0, r.stdout + r.stderr
