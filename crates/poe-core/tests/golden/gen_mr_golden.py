#!/usr/bin/env python3
"""Golden values for poe-core from the independent oracle `modern_robotics` (MR).

Usage (from any directory):

    python3 gen_mr_golden.py          # (re)writes the golden JSON files next to this script
    python3 gen_mr_golden.py --check  # recomputes everything in memory and compares with the files

`--check` exits 0 with a one-line summary when every number matches to 1e-12 (relative above
magnitude 1: the last bits of a large forward-dynamics value depend on numpy's BLAS and CPU path)
and the keys and shapes are the same, and exits 1 listing every mismatch otherwise.

Requires `pip install modern-robotics numpy`. Everything is deterministic: each robot draws from
its own `np.random.default_rng([SEED, k])`, so adding a robot does not change the others.

Files (all numbers are MR's, written with full precision; matrices are lists of rows):

- `mr_sawyer.json`   the dissertation's 7-DoF Sawyer (= `poe_core::robots::sawyer()`).
- `mr_textbook.json` the MR docstring robots: the 3-link arm of InverseDynamics & co., the 3-joint
                     FKinSpace/FKinBody chain and the 4-joint JacobianSpace/JacobianBody chain,
                     each with its docstring's exact example ("docstring" entries).
- `mr_random6.json`  a random 6-joint revolute chain (non-Sawyer geometry, full inertias).
- `mr_se3.json`      MatrixExp6/MatrixLog6/MatrixExp3/MatrixLog3/Adjoint/ad cases + docstrings.

Robot entries: {"name", "notes", "model": {"Slist" 6xn, "Blist" 6xn, "M" 4x4, "Mlist" (n+1)x4x4,
"Glist" nx6x6, "source"...}, "cases": [...], "docstring": [...]}; a case holds its inputs
(thetalist, dthetalist, ddthetalist, g, Ftip, taulist) and one output per MR function, keyed by
the MR function's name. Blist = Ad(M^-1) Slist (mr.Adjoint(mr.TransInv(M)) @ Slist).
"""

import argparse
import json
import os
import sys

import numpy as np
import modern_robotics as mr

HERE = os.path.dirname(os.path.abspath(__file__))
SEED = 20261213
CHECK_TOL = 1e-12  # --check: max |diff| / max(1, |stored|) between recomputed and stored numbers
PRINTED_TOL = 1e-7  # docstring outputs are printed with 8 decimals (and some inputs truncated)
N_CASES = 20


def rng_for(k):
    return np.random.default_rng([SEED, k])


def f(x):
    """numpy/python number(s) -> nested lists of python floats."""
    return np.asarray(x, dtype=float).tolist()


# ----------------------------------------------------------------------------------------------
# Robots
# ----------------------------------------------------------------------------------------------

def model_from_space(slist, m, cg_homes, masses, inertias):
    """MR form (Slist, M, Mlist, Glist) from space-frame CG frames at home."""
    n = slist.shape[1]
    mlist = [cg_homes[0]]
    for i in range(1, n):
        mlist.append(mr.TransInv(cg_homes[i - 1]) @ cg_homes[i])
    mlist.append(mr.TransInv(cg_homes[n - 1]) @ m)
    glist = []
    for mass, inertia in zip(masses, inertias):
        g = np.zeros((6, 6))
        g[:3, :3] = inertia
        g[3:, 3:] = mass * np.eye(3)
        glist.append(g)
    return mlist, glist


def sawyer():
    s = np.array([
        [0, 0, 1, 0, 0, 0],
        [0, 1, 0, -0.317, 0, 0.081],
        [1, 0, 0, 0, 0.317, -0.1925],
        [0, 1, 0, -0.317, 0, 0.481],
        [1, 0, 0, 0, 0.317, -0.024],
        [0, 1, 0, -0.317, 0, 0.881],
        [1, 0, 0, 0, 0.317, -0.1603],
    ], dtype=float).T
    m = np.array([[0, 0, 1, 0.9860], [0, -1, 0, 0.1517], [1, 0, 0, 0.3170], [0, 0, 0, 1]],
                 dtype=float)
    r_a = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    r_b = [[0, -1, 0], [0, 0, 1], [-1, 0, 0]]
    r_c = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
    r_7 = [[0, 0, 1], [0, -1, 0], [1, 0, 0]]
    rots = [r_a, r_b, r_c, r_b, r_c, r_b, r_7]
    pos = [
        [0.0244, 0.0110, 0.2236],
        [0.1078, 0.1425, 0.3201],
        [0.3568, 0.1775, 0.3172],
        [0.5091, 0.0663, 0.3218],
        [0.7401, 0.0309, 0.3189],
        [0.9047, 0.1314, 0.3109],
        [0.9860, 0.1517, 0.3170],
    ]
    cg = [mr.RpToTrans(np.array(r, dtype=float), np.array(p)) for r, p in zip(rots, pos)]
    masses = [5.32, 4.51, 1.75, 2.51, 1.12, 1.56, 0.33]
    gm2 = [  # Ixx, Ixy, Ixz, Iyy, Iyz, Izz [g m^2]
        [53.31, 4.71, 11.73, 57.90, 8.02, 23.66],
        [22.40, -0.24, -0.29, 14.61, -6.09, 17.30],
        [25.51, 0.00, 0.01, 25.30, -3.32, 3.42],
        [10.16, -0.01, 0.27, 6.57, 3.03, 6.91],
        [13.56, 0.02, 0.14, 13.56, 1.06, 1.37],
        [4.73, 0.12, 0.05, 2.97, -1.16, 3.18],
        [0.31, 0.00, 0.00, 0.22, -0.01, 0.36],
    ]
    inertias = []
    for ixx, ixy, ixz, iyy, iyz, izz in gm2:
        inertias.append(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]) / 1000.0)
    mlist, glist = model_from_space(s, m, cg, masses, inertias)
    source = {"cg_home": f(cg), "masses": f(masses), "inertia": f(inertias)}
    return s, m, mlist, glist, source


# The 3-link arm of MR's InverseDynamics/MassMatrix/... docstrings, copied verbatim from the
# installed modern_robotics (1.1.1, __init__.py). Note its Slist as printed: the first screw axis
# is (1, 0, 1, 0, 1, 0), i.e. sqrt(2) times the unit zero-pitch screw (1, 0, 1, 0, 1, 0)/sqrt(2)
# (the textbook's UR5 has (0, 0, 1, 0, 0, 0) there). MR accepts any twist; the golden values are
# exactly what MR computes for the docstring's numbers.
ARM_M01 = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.089159], [0, 0, 0, 1]]
ARM_M12 = [[0, 0, 1, 0.28], [0, 1, 0, 0.13585], [-1, 0, 0, 0], [0, 0, 0, 1]]
ARM_M23 = [[1, 0, 0, 0], [0, 1, 0, -0.1197], [0, 0, 1, 0.395], [0, 0, 0, 1]]
ARM_M34 = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.14225], [0, 0, 0, 1]]
ARM_G1 = np.diag([0.010267, 0.010267, 0.00666, 3.7, 3.7, 3.7])
ARM_G2 = np.diag([0.22689, 0.22689, 0.0151074, 8.393, 8.393, 8.393])
ARM_G3 = np.diag([0.0494433, 0.0494433, 0.004095, 2.275, 2.275, 2.275])
ARM_SLIST = np.array([[1, 0, 1, 0, 1, 0],
                      [0, 1, 0, -0.089, 0, 0],
                      [0, 1, 0, -0.089, 0, 0.425]], dtype=float).T


def textbook_arm():
    mlist = [np.array(x, dtype=float) for x in (ARM_M01, ARM_M12, ARM_M23, ARM_M34)]
    glist = [ARM_G1, ARM_G2, ARM_G3]
    m = mlist[0] @ mlist[1] @ mlist[2] @ mlist[3]
    return ARM_SLIST.copy(), m, mlist, glist


# FKinSpace / FKinBody docstring chain (joint 2 prismatic, joint 3 a screw of pitch 0.1).
FK3_M = np.array([[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]], dtype=float)
FK3_SLIST = np.array([[0, 0, 1, 4, 0, 0],
                      [0, 0, 0, 0, 1, 0],
                      [0, 0, -1, -6, 0, -0.1]], dtype=float).T
FK3_BLIST_DOC = np.array([[0, 0, -1, 2, 0, 0],
                          [0, 0, 0, 0, 1, 0],
                          [0, 0, 1, 0, 0, 0.1]], dtype=float).T
FK3_THETA_DOC = np.array([np.pi / 2.0, 3, np.pi])
FK3_PRINTED = [[0, 1, 0, -5], [1, 0, 0, 4], [0, 0, -1, 1.68584073], [0, 0, 0, 1]]

# JacobianSpace / JacobianBody docstring chain (4 screw joints of non-zero pitch, no M). The
# JacobianBody docstring uses the same six numbers per joint, as body axes.
JAC4_LIST = np.array([[0, 0, 1, 0, 0.2, 0.2],
                      [1, 0, 0, 2, 0, 3],
                      [0, 1, 0, 0, 2, 1],
                      [1, 0, 0, 0.2, 0.3, 0.4]], dtype=float).T
JAC4_THETA_DOC = np.array([0.2, 1.1, 0.1, 1.2])
JAC4_JS_PRINTED = [[0, 0.98006658, -0.09011564, 0.95749426],
                   [0, 0.19866933, 0.4445544, 0.28487557],
                   [1, 0, 0.89120736, -0.04528405],
                   [0, 1.95218638, -2.21635216, -0.51161537],
                   [0.2, 0.43654132, -2.43712573, 2.77535713],
                   [0.2, 2.96026613, 3.23573065, 2.22512443]]
JAC4_JB_PRINTED = [[-0.04528405, 0.99500417, 0, 1],
                   [0.74359313, 0.09304865, 0.36235775, 0],
                   [-0.66709716, 0.03617541, -0.93203909, 0],
                   [2.32586047, 1.66809, 0.56410831, 0.2],
                   [-1.44321167, 2.94561275, 1.43306521, 0.3],
                   [-2.06639565, 1.82881722, -1.58868628, 0.4]]


def random_rotation(rng, max_angle=np.pi):
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0.0, max_angle)
    return mr.MatrixExp3(mr.VecToso3(axis * angle))


def random6():
    rng = rng_for(3)
    n = 6
    s = np.zeros((6, n))
    for i in range(n):
        w = rng.standard_normal(3)
        w /= np.linalg.norm(w)
        q = rng.uniform(-0.5, 0.5, 3)
        s[:3, i] = w
        s[3:, i] = np.cross(q, w)  # v = -w x q
    cg = [mr.RpToTrans(random_rotation(rng), rng.uniform(-0.6, 0.6, 3)) for _ in range(n)]
    m = mr.RpToTrans(random_rotation(rng), rng.uniform(-0.8, 0.8, 3))
    masses = rng.uniform(0.5, 5.0, n)
    inertias = []
    for mass in masses:
        # A solid box a x b x c about its centre: the principal moments satisfy the triangle
        # inequality by construction; then rotate the principal axes.
        a, b, c = rng.uniform(0.05, 0.4, 3)
        d = mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
        r = random_rotation(rng)
        i = r @ np.diag(d) @ r.T
        inertias.append(0.5 * (i + i.T))
    mlist, glist = model_from_space(s, m, cg, masses, inertias)
    source = {"cg_home": f(cg), "masses": f(masses), "inertia": f(inertias)}
    return s, m, mlist, glist, source


# ----------------------------------------------------------------------------------------------
# Cases
# ----------------------------------------------------------------------------------------------

def blist_of(slist, m):
    return mr.Adjoint(mr.TransInv(m)) @ slist


def kinematic_outputs(out, slist, blist, m, th):
    if m is not None:
        out["FKinSpace"] = f(mr.FKinSpace(m, slist, th))
        out["FKinBody"] = f(mr.FKinBody(m, blist, th))
    out["JacobianSpace"] = f(mr.JacobianSpace(slist, th))
    out["JacobianBody"] = f(mr.JacobianBody(blist, th))


def dynamic_outputs(out, c, slist, mlist, glist):
    th, dth, ddth = (np.array(c[k]) for k in ("thetalist", "dthetalist", "ddthetalist"))
    g, ftip, tau = (np.array(c[k]) for k in ("g", "Ftip", "taulist"))
    out["InverseDynamics"] = f(mr.InverseDynamics(th, dth, ddth, g, ftip, mlist, glist, slist))
    out["MassMatrix"] = f(mr.MassMatrix(th, mlist, glist, slist))
    out["VelQuadraticForces"] = f(mr.VelQuadraticForces(th, dth, mlist, glist, slist))
    out["GravityForces"] = f(mr.GravityForces(th, g, mlist, glist, slist))
    out["EndEffectorForces"] = f(mr.EndEffectorForces(th, ftip, mlist, glist, slist))
    out["ForwardDynamics"] = f(mr.ForwardDynamics(th, dth, tau, g, ftip, mlist, glist, slist))


def random_cases(rng, n, slist, blist, m, mlist=None, glist=None):
    """Case 0 is the home configuration; every 5th case (4, 9, ...) has a random gravity, every
    4th (0, 4, 8, ...) a zero tip wrench. All random numbers are drawn for every case."""
    cases = []
    for k in range(N_CASES):
        th = rng.uniform(-np.pi, np.pi, n)
        dth = rng.uniform(-2.0, 2.0, n)
        ddth = rng.uniform(-2.0, 2.0, n)
        g_rand = rng.uniform(-10.0, 10.0, 3)
        ftip = rng.uniform(-5.0, 5.0, 6)
        tau = rng.uniform(-20.0, 20.0, n)
        if k == 0:
            th = np.zeros(n)
        g = g_rand if k % 5 == 4 else np.array([0.0, 0.0, -9.81])
        if k % 4 == 0:
            ftip = np.zeros(6)
        c = {"index": k, "thetalist": f(th)}
        if mlist is not None:
            c.update({"dthetalist": f(dth), "ddthetalist": f(ddth), "g": f(g), "Ftip": f(ftip),
                      "taulist": f(tau)})
        kinematic_outputs(c, slist, blist, m, th)
        if mlist is not None:
            dynamic_outputs(c, c, slist, mlist, glist)
        cases.append(c)
    return cases


def model_entry(slist, blist, m, mlist=None, glist=None, source=None):
    e = {"n": int(slist.shape[1]), "Slist": f(slist), "Blist": f(blist)}
    if m is not None:
        e["M"] = f(m)
    if mlist is not None:
        e["Mlist"] = f(mlist)
        e["Glist"] = f(glist)
    if source is not None:
        e["source"] = source
    return e


def check_printed(name, mr_value, printed):
    d = np.max(np.abs(np.array(mr_value, dtype=float) - np.array(printed, dtype=float)))
    if not d <= PRINTED_TOL:
        raise SystemExit(f"docstring transcription error in {name}: |MR - printed| = {d}")


def doc(function, inputs, mr_value, printed, **extra):
    check_printed(function, mr_value, printed)
    d = {"function": function, "inputs": inputs, "mr": f(mr_value), "printed": f(printed)}
    d.update(extra)
    return d


def build_sawyer():
    s, m, mlist, glist, source = sawyer()
    b = blist_of(s, m)
    rng = rng_for(1)
    return {
        "oracle": oracle_info(),
        "robots": [{
            "name": "sawyer",
            "notes": "The dissertation's 7-DoF Sawyer (poe_core::robots::sawyer()). CG frames "
                     "M_si in {s} at home, inertias in kg m^2 about the CG in CG-frame axes; "
                     "M_78 = identity (the tool frame is CG frame 7).",
            "model": model_entry(s, b, m, mlist, glist, source),
            "cases": random_cases(rng, 7, s, b, m, mlist, glist),
            "docstring": [],
        }],
    }


def build_textbook():
    rng = rng_for(2)
    # (1) the 3-link arm.
    s, m, mlist, glist = textbook_arm()
    b = blist_of(s, m)
    arm_cases = random_cases(rng, 3, s, b, m, mlist, glist)
    th = np.array([0.1, 0.1, 0.1])
    dth = np.array([0.1, 0.2, 0.3])
    ddth = np.array([2, 1.5, 1.0])
    g = np.array([0, 0, -9.8])
    ftip = np.array([1, 1, 1, 1, 1, 1.0])
    tau = np.array([0.5, 0.6, 0.7])
    arm_doc = [
        doc("InverseDynamics",
            {"thetalist": f(th), "dthetalist": f(dth), "ddthetalist": f(ddth), "g": f(g),
             "Ftip": f(ftip)},
            mr.InverseDynamics(th, dth, ddth, g, ftip, mlist, glist, s),
            [74.69616155, -33.06766016, -3.23057314]),
        doc("MassMatrix", {"thetalist": f(th)}, mr.MassMatrix(th, mlist, glist, s),
            [[2.25433380e+01, -3.07146754e-01, -7.18426391e-03],
             [-3.07146754e-01, 1.96850717e+00, 4.32157368e-01],
             [-7.18426391e-03, 4.32157368e-01, 1.91630858e-01]]),
        doc("VelQuadraticForces", {"thetalist": f(th), "dthetalist": f(dth)},
            mr.VelQuadraticForces(th, dth, mlist, glist, s),
            [0.26453118, -0.05505157, -0.00689132]),
        doc("GravityForces", {"thetalist": f(th), "g": f(g)},
            mr.GravityForces(th, g, mlist, glist, s), [28.40331262, -37.64094817, -5.4415892]),
        doc("EndEffectorForces", {"thetalist": f(th), "Ftip": f(ftip)},
            mr.EndEffectorForces(th, ftip, mlist, glist, s), [1.40954608, 1.85771497, 1.392409]),
        doc("ForwardDynamics",
            {"thetalist": f(th), "dthetalist": f(dth), "taulist": f(tau), "g": f(g),
             "Ftip": f(ftip)},
            mr.ForwardDynamics(th, dth, tau, g, ftip, mlist, glist, s),
            [-0.97392907, 25.58466784, -32.91499212]),
    ]
    arm = {
        "name": "mr_3link_arm",
        "notes": "The 3-link arm of MR's InverseDynamics/MassMatrix/VelQuadraticForces/"
                 "GravityForces/EndEffectorForces/ForwardDynamics docstrings, verbatim. Its "
                 "first screw axis (1,0,1,0,1,0) has |omega| = sqrt(2): it is sqrt(2) times a "
                 "unit zero-pitch screw, i.e. joint 1 turns by sqrt(2)*theta_1 and its torque "
                 "is sqrt(2) times the unit-screw torque. M = M01 M12 M23 M34.",
        "model": model_entry(s, b, m, mlist, glist),
        "cases": arm_cases,
        "docstring": arm_doc,
    }
    # (2) the FKinSpace / FKinBody chain.
    b3 = blist_of(FK3_SLIST, FK3_M)
    if np.max(np.abs(b3 - FK3_BLIST_DOC)) > 1e-12:
        raise SystemExit("FKinBody docstring Blist is not Ad(M^-1) Slist")
    fk3_doc = [
        doc("FKinSpace", {"M": f(FK3_M), "Slist": f(FK3_SLIST), "thetalist": f(FK3_THETA_DOC)},
            mr.FKinSpace(FK3_M, FK3_SLIST, FK3_THETA_DOC), FK3_PRINTED),
        doc("FKinBody", {"M": f(FK3_M), "Blist": f(FK3_BLIST_DOC), "thetalist": f(FK3_THETA_DOC)},
            mr.FKinBody(FK3_M, FK3_BLIST_DOC, FK3_THETA_DOC), FK3_PRINTED),
    ]
    fk3 = {
        "name": "mr_fk_3joint",
        "notes": "The FKinSpace/FKinBody docstring chain: joint 1 revolute, joint 2 prismatic, "
                 "joint 3 a screw joint of pitch 0.1 (omega.v = 0.1). Kinematics only.",
        "model": model_entry(FK3_SLIST, b3, FK3_M),
        "cases": random_cases(rng, 3, FK3_SLIST, b3, FK3_M),
        "docstring": fk3_doc,
    }
    # (3) the JacobianSpace / JacobianBody chain: no M; the same numbers as Slist and as Blist.
    jac4_doc = [
        doc("JacobianSpace", {"Slist": f(JAC4_LIST), "thetalist": f(JAC4_THETA_DOC)},
            mr.JacobianSpace(JAC4_LIST, JAC4_THETA_DOC), JAC4_JS_PRINTED),
        doc("JacobianBody", {"Blist": f(JAC4_LIST), "thetalist": f(JAC4_THETA_DOC)},
            mr.JacobianBody(JAC4_LIST, JAC4_THETA_DOC), JAC4_JB_PRINTED),
    ]
    jac4 = {
        "name": "mr_jacobian_4joint",
        "notes": "The JacobianSpace/JacobianBody docstring chain: four screw joints of non-zero "
                 "pitch and no home pose; Blist holds the same numbers as Slist (as in the "
                 "JacobianBody docstring), so the two Jacobians belong to different chains.",
        "model": model_entry(JAC4_LIST, JAC4_LIST.copy(), None),
        "cases": random_cases(rng, 4, JAC4_LIST, JAC4_LIST, None),
        "docstring": jac4_doc,
    }
    return {"oracle": oracle_info(), "robots": [arm, fk3, jac4]}


def build_random6():
    s, m, mlist, glist, source = random6()
    b = blist_of(s, m)
    rng = rng_for(4)
    return {
        "oracle": oracle_info(),
        "robots": [{
            "name": "random6",
            "notes": "A random 6-joint revolute chain: unit axes through random points, random "
                     "SE(3) CG frames and tool pose, masses 0.5-5 kg, box-shaped inertias with "
                     "randomly rotated principal axes (seed [20261213, 3]).",
            "model": model_entry(s, b, m, mlist, glist, source),
            "cases": random_cases(rng, 6, s, b, m, mlist, glist),
            "docstring": [],
        }],
    }


def random_unit(rng):
    x = rng.standard_normal(3)
    return x / np.linalg.norm(x)


def build_se3():
    rng = rng_for(5)
    n = N_CASES
    exp6 = []
    for k in range(n):
        w = random_unit(rng) * rng.uniform(0.01, 6.0)
        v = rng.uniform(-2.0, 2.0, 3)
        if k % 5 == 0:
            w = np.zeros(3)  # pure translation (MR's exact branch)
        V = np.r_[w, v]
        exp6.append({"V": f(V), "T": f(mr.MatrixExp6(mr.VecTose3(V)))})
    log6 = []
    for k in range(n):
        w = random_unit(rng) * rng.uniform(0.05, 3.0)
        p = rng.uniform(-2.0, 2.0, 3)
        T = mr.RpToTrans(mr.MatrixExp3(mr.VecToso3(w)), p)
        if k == 0:
            T = mr.RpToTrans(np.eye(3), p)  # pure translation
        log6.append({"T": f(T), "V": f(mr.se3ToVec(mr.MatrixLog6(T)))})
    exp3 = []
    for k in range(n):
        w = random_unit(rng) * rng.uniform(0.01, 6.0)
        if k == 0:
            w = np.zeros(3)
        exp3.append({"omega": f(w), "R": f(mr.MatrixExp3(mr.VecToso3(w)))})
    log3 = []
    for k in range(n):
        w = random_unit(rng) * rng.uniform(0.05, 3.0)
        R = mr.MatrixExp3(mr.VecToso3(w))
        if k == 0:
            R = np.eye(3)
        log3.append({"R": f(R), "omega": f(mr.so3ToVec(mr.MatrixLog3(R)))})
    adj = []
    for k in range(n):
        T = mr.RpToTrans(random_rotation(rng), rng.uniform(-2.0, 2.0, 3))
        adj.append({"T": f(T), "AdT": f(mr.Adjoint(T))})
    adv = []
    for k in range(n):
        V = rng.uniform(-3.0, 3.0, 6)
        adv.append({"V": f(V), "adV": f(mr.ad(V))})

    se3mat = [[0, 0, 0, 0], [0, 0, -1.57079632, 2.35619449], [0, 1.57079632, 0, 2.35619449],
              [0, 0, 0, 0]]
    t_doc = [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 3], [0, 0, 0, 1]]
    so3mat = [[0, -3, 2], [3, 0, -1], [-2, 1, 0]]
    r_doc = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
    v_doc = [1, 2, 3, 4, 5, 6]
    docs = [
        doc("MatrixExp6", {"se3mat": f(se3mat)}, mr.MatrixExp6(np.array(se3mat, dtype=float)),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 3.0], [0, 0, 0, 1]]),
        doc("MatrixLog6", {"T": f(t_doc)}, mr.MatrixLog6(np.array(t_doc, dtype=float)),
            [[0, 0, 0, 0], [0, 0, -1.57079633, 2.35619449], [0, 1.57079633, 0, 2.35619449],
             [0, 0, 0, 0]]),
        doc("MatrixExp3", {"so3mat": f(so3mat)}, mr.MatrixExp3(np.array(so3mat, dtype=float)),
            [[-0.69492056, 0.71352099, 0.08929286], [-0.19200697, -0.30378504, 0.93319235],
             [0.69297817, 0.6313497, 0.34810748]]),
        doc("MatrixLog3", {"R": f(r_doc)}, mr.MatrixLog3(np.array(r_doc, dtype=float)),
            [[0, -1.20919958, 1.20919958], [1.20919958, 0, -1.20919958],
             [-1.20919958, 1.20919958, 0]]),
        doc("Adjoint", {"T": f(t_doc)}, mr.Adjoint(np.array(t_doc, dtype=float)),
            [[1, 0, 0, 0, 0, 0], [0, 0, -1, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 3, 1, 0, 0],
             [3, 0, 0, 0, 0, -1], [0, 0, 0, 0, 1, 0]]),
        doc("ad", {"V": f(v_doc)}, mr.ad(np.array(v_doc, dtype=float)),
            [[0, -3, 2, 0, 0, 0], [3, 0, -1, 0, 0, 0], [-2, 1, 0, 0, 0, 0],
             [0, -6, 5, 0, -3, 2], [6, 0, -4, 3, 0, -1], [-5, 4, 0, -2, 1, 0]]),
    ]
    return {
        "oracle": oracle_info(),
        "notes": "exp6: T = MatrixExp6(VecTose3(V)) (every 5th V has omega = 0); log6: V = "
                 "se3ToVec(MatrixLog6(T)), rotation angles in [0.05, 3.0] (MR's arccos log is "
                 "inaccurate near pi), T[0] a pure translation; exp3: R = MatrixExp3(VecToso3("
                 "omega)), |omega| in [0.01, 6]; log3: omega = so3ToVec(MatrixLog3(R)), angles in "
                 "[0.05, 3.0], R[0] = I; adjoint: AdT = Adjoint(T); ad: adV = ad(V). Docstring "
                 "outputs are matrices as MR prints them (se3/so3 matrices for the logs).",
        "exp6": exp6, "log6": log6, "exp3": exp3, "log3": log3, "adjoint": adj, "ad": adv,
        "docstring": docs,
    }


def oracle_info():
    try:
        from importlib.metadata import version
        mr_version = version("modern_robotics")
    except Exception:  # pragma: no cover
        mr_version = "unknown"
    return {"package": "modern_robotics", "version": mr_version,
            "generator": "crates/poe-core/tests/golden/gen_mr_golden.py", "seed": SEED}


def build_table31():
    """Table 3.1 of the dissertation: theta_i = sin t (odd joints) / cos t (even joints), with
    their exact derivatives, through MR's InverseDynamics on the Sawyer (the torques of
    Fig. 3.17), at t = 0, 0.1, ..., 10 s."""
    s, m, mlist, glist, source = sawyer()
    cases = []
    for k in range(101):
        t = 0.1 * k
        th = np.array([np.sin(t) if i % 2 == 0 else np.cos(t) for i in range(7)])
        dth = np.array([np.cos(t) if i % 2 == 0 else -np.sin(t) for i in range(7)])
        ddth = np.array([-np.sin(t) if i % 2 == 0 else -np.cos(t) for i in range(7)])
        g = np.array([0.0, 0.0, -9.81])
        tau = mr.InverseDynamics(th, dth, ddth, g, np.zeros(6), mlist, glist, s)
        cases.append({"t": t, "thetalist": f(th), "dthetalist": f(dth), "ddthetalist": f(ddth),
                      "g": f(g), "InverseDynamics": f(tau)})
    return {"oracle": oracle_info(), "robot": "sawyer", "cases": cases}


FILES = {
    "mr_table31.json": build_table31,
    "mr_sawyer.json": build_sawyer,
    "mr_textbook.json": build_textbook,
    "mr_random6.json": build_random6,
    "mr_se3.json": build_se3,
}


# ----------------------------------------------------------------------------------------------
# Output and comparison
# ----------------------------------------------------------------------------------------------

def is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def dumps(x, indent=0):
    """JSON with one line per vector / matrix row; floats via repr (round-trip exact)."""
    pad = " " * indent
    if isinstance(x, dict):
        if not x:
            return "{}"
        items = [f'{pad}  {json.dumps(k)}: {dumps(v, indent + 2)}' for k, v in x.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(x, list):
        if all(is_num(e) for e in x):
            return "[" + ", ".join(json.dumps(e) for e in x) + "]"
        if all(isinstance(e, list) and all(is_num(y) for y in e) for e in x):
            return "[" + (",\n" + pad + " ").join(dumps(e) for e in x) + "]"
        if not x:
            return "[]"
        items = [pad + "  " + dumps(e, indent + 2) for e in x]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(x)


def compare(path, want, got, problems, stats):
    if isinstance(want, dict):
        if not isinstance(got, dict):
            problems.append(f"{path}: expected an object, file has {type(got).__name__}")
            return
        if set(want) != set(got):
            problems.append(f"{path}: keys differ: missing {sorted(set(want) - set(got))}, "
                            f"extra {sorted(set(got) - set(want))}")
        for k in want:
            if k in got:
                compare(f"{path}.{k}", want[k], got[k], problems, stats)
    elif isinstance(want, list):
        if not isinstance(got, list) or len(want) != len(got):
            glen = len(got) if isinstance(got, list) else type(got).__name__
            problems.append(f"{path}: expected a list of {len(want)}, file has {glen}")
            return
        for i, (a, b) in enumerate(zip(want, got)):
            compare(f"{path}[{i}]", a, b, problems, stats)
    elif is_num(want):
        if not is_num(got):
            problems.append(f"{path}: expected number {want!r}, file has {got!r}")
            return
        d = abs(float(want) - float(got)) / max(1.0, abs(float(got)))
        stats["numbers"] += 1
        if not d <= CHECK_TOL:  # also catches NaN
            problems.append(f"{path}: recomputed {want!r}, file has {got!r} (relative diff {d:.3e})")
        elif d > stats["max"]:
            stats["max"] = d
    else:
        if want != got:
            problems.append(f"{path}: recomputed {want!r}, file has {got!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="recompute in memory and compare with the JSON files (no writing)")
    args = ap.parse_args()
    np.seterr(all="raise")
    # Round-trip every value through JSON so that the in-memory and on-disk forms compare alike.
    data = {name: json.loads(json.dumps(build())) for name, build in FILES.items()}
    if not args.check:
        for name, value in data.items():
            with open(os.path.join(HERE, name), "w") as fh:
                fh.write(dumps(value) + "\n")
        print(f"wrote {', '.join(data)} to {HERE}")
        return 0
    problems, stats = [], {"numbers": 0, "max": 0.0}
    for name, want in data.items():
        p = os.path.join(HERE, name)
        try:
            with open(p) as fh:
                got = json.load(fh)
        except (OSError, ValueError) as e:
            problems.append(f"{name}: cannot read: {e}")
            continue
        compare(name, want, got, problems, stats)
    if problems:
        for line in problems[:200]:
            print(line)
        if len(problems) > 200:
            print(f"... and {len(problems) - 200} more")
        print(f"gen_mr_golden --check: {len(problems)} mismatches "
              f"({stats['numbers']} numbers compared)")
        return 1
    print(f"gen_mr_golden --check: OK, {len(data)} files, {stats['numbers']} numbers match "
          f"(max |diff|/max(1, |value|) {stats['max']:.1e} <= {CHECK_TOL:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
