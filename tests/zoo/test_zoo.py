"""The example-robot-data zoo against Pinocchio (issue #15, item 4).

For every chain of tests/zoo/zoo.toml, poe (`poe_py.Robot.from_urdf(path, base=, tip=, lock=)`)
and Pinocchio's reduced model of the same chain (tests/zoo/zoo_oracle.py) are evaluated at
N_CONFIGS seeded configurations (θ = 0 and random θ within limits; random θ̇, θ̈, τ) and must
agree on: the tip's pose (FK), the space Jacobian in the base frame and the tip's body Jacobian,
RNEA with gravity, the CRBA mass matrix and forward dynamics, each to

    max|poe − pin| ≤ 1e-9 · max(1, max|pin|)      (entrywise, per quantity and configuration).

A robot poe refuses is a failure, not a skip. Run (from the repository root, with poe_py, pin
4.1.0 and example-robot-data 6.0.0 installed):

    python -m pytest -q tests/zoo

The summary table (entry, DoF, worst relative error per quantity) is printed at the end.
"""

from __future__ import annotations

import numpy as np
import pytest

import poe_py
import zoo_oracle as zo

TOL = 1e-9
QUANTITIES = ("fk", "J_s", "J_b", "rnea", "crba", "aba")
ENTRIES = zo.load_manifest()


def test_manifest_is_the_zoo():
    """The manifest is the suite the issue asks for: at least 20 chains, every URDF present in
    the installed package, one name per entry."""
    assert len(ENTRIES) >= 20
    root = zo.robots_dir()
    missing = [e.urdf for e in ENTRIES if not (root / e.urdf).is_file()]
    assert not missing, f"not in example-robot-data: {missing}"


def test_coupled_oracle_is_pinocchios_mimic_model():
    """The hand-coupled mimic oracle (used where Pinocchio's mimic parser refuses the file) gives
    Pinocchio's own mimic model's numbers on every mimic entry that parser loads."""
    checked = 0
    for entry in (e for e in ENTRIES if e.mimic):
        path = zo.robots_dir() / entry.urdf
        ref = zo.Oracle(entry, path)
        if ref.mode != "pin-mimic":
            continue
        coupled = zo.Oracle(entry, path, force_coupled=True)
        assert coupled.mode == "coupled" and coupled.dof_names == ref.dof_names
        ref.set_poe_order(ref.dof_names)
        coupled.set_poe_order(ref.dof_names)
        for k in range(zo.N_CONFIGS):
            theta, thetad, thetadd = ref.sample(k)
            tau = np.random.default_rng(k).uniform(-10.0, 10.0, entry.dof)
            a = ref.evaluate(theta, thetad, thetadd, tau)
            b = coupled.evaluate(theta, thetad, thetadd, tau)
            for qn in QUANTITIES:
                assert zo.rel_err(b[qn], a[qn]) <= 1e-12, (entry.name, qn, k)
        checked += 1
    assert checked >= 3


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.name for e in ENTRIES])
def test_oracle_mass_matrix_is_its_own_rnea(entry: zo.Entry):
    """The oracle's CRBA column i equals its RNEA with θ̇ = 0, θ̈ = e_i, no gravity (a guard
    against Pinocchio 4.1.0's stale-entry CRBA on reused Data of mimic models), and its forward
    dynamics inverts its RNEA."""
    oracle = zo.Oracle(entry, zo.robots_dir() / entry.urdf)
    oracle.set_poe_order(oracle.dof_names)
    theta, thetad, thetadd = oracle.sample(1)
    zero, eye = np.zeros(entry.dof), np.eye(entry.dof)
    mass = oracle.evaluate(theta, zero, zero, zero)["crba"]
    g0 = oracle.evaluate(theta, zero, zero, zero)["rnea"]
    cols = np.column_stack([oracle.evaluate(theta, zero, eye[i], zero)["rnea"] - g0 for i in range(entry.dof)])
    assert zo.rel_err(cols, mass) <= 1e-12
    tau = oracle.evaluate(theta, thetad, thetadd, zero)["rnea"]
    acc = oracle.evaluate(theta, thetad, zero, tau)["aba"]
    assert zo.rel_err(acc, thetadd) <= 1e-9


def _load_poe(entry: zo.Entry, path):
    kwargs = {}
    if not entry.default_chain:
        kwargs.update(base=entry.base, tip=entry.tip)
    if entry.lock:
        kwargs["lock"] = dict(entry.lock)
    return poe_py.Robot.from_urdf(str(path), **kwargs)


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.name for e in ENTRIES])
def test_zoo_entry_agrees_with_pinocchio(entry: zo.Entry):
    path = zo.robots_dir() / entry.urdf
    row = {"name": entry.name, "dof": entry.dof, "status": "FAIL"}
    zo.RESULTS.append(row)
    oracle = zo.Oracle(entry, path)
    assert len(oracle.dof_names) == entry.dof, (
        f"manifest says {entry.dof} DoF, Pinocchio's reduced model has {oracle.dof_names}"
    )
    assert oracle.has_mimic == entry.mimic, (
        f"manifest says mimic = {entry.mimic}, Pinocchio's reduced model "
        f"{'has' if oracle.has_mimic else 'has no'} mimic joint"
    )
    try:
        robot = _load_poe(entry, path)
    except Exception as e:  # a refusal is a failure, reported with poe's message
        row["status"] = f"refused: {type(e).__name__}"
        pytest.fail(f"poe refused {entry.urdf} ({entry.base} → {entry.tip}): {type(e).__name__}: {e}")
    if entry.default_chain:
        assert (robot.base_link, robot.tip_link) == (entry.base, entry.tip), (
            f"default chain is {robot.base_link} → {robot.tip_link}"
        )
    assert robot.dof == entry.dof, (
        f"poe has {robot.dof} DoF {robot.joint_names}, expected {entry.dof} {oracle.dof_names}"
    )
    names = list(robot.joint_names)
    if len(names) != robot.dof:  # joint count ≠ DoF (mimic joints listed): keep the DoF joints
        names = [n for n in names if n in oracle.dof_names]
    assert sorted(names) == sorted(oracle.dof_names), f"poe {names} vs Pinocchio {oracle.dof_names}"
    oracle.set_poe_order(names)

    if entry.dynamics_refused:
        # A physically impossible inertia: kinematics must agree, dynamics must be refused
        # naming the link (issue #15: "dynamics refuse it naming the link").
        theta, thetad, thetadd = oracle.sample(1)
        for call in (
            lambda: robot.rnea(theta, thetad, thetadd),
            lambda: robot.mass_matrix(theta),
            lambda: robot.forward_dynamics(theta, thetad, np.zeros(entry.dof)),
        ):
            with pytest.raises(poe_py.InvalidModelError, match=entry.dynamics_refused):
                call()
    quantities = QUANTITIES[:3] if entry.dynamics_refused else QUANTITIES
    worst = dict.fromkeys(quantities, 0.0)
    for k in range(zo.N_CONFIGS):
        theta, thetad, thetadd = oracle.sample(k)
        tau = np.random.default_rng(k).uniform(-10.0, 10.0, entry.dof)
        pin_r = oracle.evaluate(theta, thetad, thetadd, tau)
        g = pin_r["gravity_b"]
        ours = {
            "fk": robot.fk_space(theta),
            "J_s": robot.jacobian_space(theta),
            "J_b": robot.jacobian_body(theta),
        }
        if not entry.dynamics_refused:
            try:
                ours["rnea"] = robot.rnea(theta, thetad, thetadd, gravity=g)
                ours["crba"] = robot.mass_matrix(theta)
                ours["aba"] = robot.forward_dynamics(theta, thetad, tau, gravity=g)
            except poe_py.PoeError as e:  # a refusal of the dynamics is a failure too
                row["status"] = f"dynamics refused: {type(e).__name__}"
                pytest.fail(f"poe refused the dynamics of {entry.name}: {type(e).__name__}: {e}")
        for qn in quantities:
            worst[qn] = max(worst[qn], zo.rel_err(ours[qn], pin_r[qn]))
    row.update(worst)
    bad = {q: e for q, e in worst.items() if not e <= TOL}
    row["status"] = ("ok" if not bad else "FAIL " + ",".join(bad)) + (
        f" (kinematics; dynamics refused: {entry.dynamics_refused})" if entry.dynamics_refused else ""
    )
    assert not bad, (
        f"{entry.name}: poe and Pinocchio disagree beyond {TOL:g} relative: "
        + ", ".join(f"{q} {e:.2e}" for q, e in bad.items())
    )


def test_oracle_gives_the_issues_tiago_number():
    """Anchor of the oracle itself: issue #15 measured Pinocchio's gravity force on TIAGo's torso
    lift (tiago_no_hand, θ = 0) as 178.59 N; poe then gave 163.80 N (the head dropped)."""
    entry = next(e for e in ENTRIES if e.name == "tiago_no_hand")
    oracle = zo.Oracle(entry, zo.robots_dir() / entry.urdf)
    oracle.set_poe_order(oracle.dof_names)
    assert oracle.dof_names[0] == "torso_lift_joint"
    zero = np.zeros(entry.dof)
    tau = oracle.evaluate(zero, zero, zero, zero)["rnea"]
    assert abs(tau[0] - 178.59) < 5e-3, tau[0]


CLI_ENTRIES = ["tiago_no_hand", "pr2_right_arm", "panda_default"]


@pytest.mark.parametrize("name", CLI_ENTRIES)
def test_cli_dynamics_agrees_with_pinocchio(name):
    """`poe dynamics --urdf … --json` (the CLI face, POE_BIN) against the same oracle: τ, M(θ)
    and g(θ) to 1e-9 relative at one seeded configuration."""
    import json
    import os
    import subprocess

    poe_bin = os.environ.get("POE_BIN")
    assert poe_bin and os.path.exists(poe_bin), "POE_BIN must name the poe binary (test.sh sets it)"
    entry = next(e for e in ENTRIES if e.name == name)
    path = zo.robots_dir() / entry.urdf
    oracle = zo.Oracle(entry, path)
    robot = _load_poe(entry, path)  # poe's joint order, as the CLI uses it
    names = [n for n in robot.joint_names if n in oracle.dof_names]
    oracle.set_poe_order(names)
    theta, thetad, thetadd = oracle.sample(1)
    zero = np.zeros(entry.dof)
    ref = oracle.evaluate(theta, thetad, thetadd, zero)
    ref_g = oracle.evaluate(theta, zero, zero, zero)["rnea"]

    def csv(x):
        return ",".join(repr(float(v)) for v in x)

    cmd = [poe_bin, "dynamics", "--urdf", str(path), "--json"]
    if not entry.default_chain:
        cmd += ["--base", entry.base, "--tip", entry.tip]
    for joint, value in entry.lock.items():
        cmd += ["--lock", f"{joint}={value!r}"]
    cmd += ["--joints", csv(theta), "--velocities", csv(thetad), "--accelerations", csv(thetadd)]
    cmd += ["--gravity", csv(ref["gravity_b"])]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, f"{' '.join(cmd)}\n{run.stderr}"
    out = json.loads(run.stdout)
    errs = {
        "tau": zo.rel_err(out["tau"], ref["rnea"]),
        "mass_matrix": zo.rel_err(out["mass_matrix"], ref["crba"]),
        "gravity": zo.rel_err(out["gravity"], ref_g),
    }
    bad = {k: e for k, e in errs.items() if not e <= TOL}
    assert not bad, f"poe dynamics and Pinocchio disagree beyond {TOL:g} relative: {bad}"
