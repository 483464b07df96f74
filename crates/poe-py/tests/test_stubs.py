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
hist = d.action_histogram
o = poe_py.plan(r, method="si-poe", to=(0.8, 0.2, 0.5), options=poe_py.SiPoeOptions(particles=40, margin=0.02))
n = poe_py.plan(r, to=(0.8, 0.2, 0.5), options=poe_py.NrOptions(max_joint_step=0.2, ik={"max_iterations": 50}))
s = poe_py.simulate(r, "ctc", to=(0.8, 0.2, 0.5), uncertainty=0.02, seed=3)
ref = s.reference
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


@needs_mypy
def test_a_misspelt_option_is_caught_by_the_type_checker(tmp_path):
    """The option classes' keywords are typed in the stub: mypy rejects a misspelt one before the
    code runs (at run time it is a TypeError listing the valid names)."""
    user = tmp_path / "typo.py"
    user.write_text("import poe_py\nopts = poe_py.SiPoeOptions(partcles=40)\n")
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", str(user)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode != 0 and 'Unexpected keyword argument "partcles"' in r.stdout, r.stdout
    with pytest.raises(TypeError, match="unexpected keyword argument 'partcles'.*particles"):
        poe_py.SiPoeOptions(partcles=40)


@pytest.mark.parametrize("cls", ["NrOptions", "SiPoeOptions", "CsaOptions", "DqnIkOptions"])
def test_stub_keywords_are_the_library_option_names(cls):
    """The stub lists exactly the options the library's struct has (its serde field names), so
    the stub cannot drift from poe-ik: a field added there fails here until the stub has it."""
    import ast

    tree = ast.parse((PKG / "_poe.pyi").read_text())
    node = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls)
    new = next(f for f in node.body if isinstance(f, ast.FunctionDef) and f.name == "__new__")
    stub = [a.arg for a in new.args.kwonlyargs]
    extra = ["faithful"] if cls == "DqnIkOptions" else []
    assert stub == extra + getattr(poe_py, cls).names()
