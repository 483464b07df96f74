#!/usr/bin/env python3
"""Golden values for poe-core's tree / mimic-joint algorithms from Pinocchio's own mimic support.

Usage (from any directory), in a venv with `pip install pin` (Pinocchio 4, which has
`buildModelFromUrdf(path, mimic=True)`):

    python3 gen_mimic_golden.py          # (re)writes mimic_arm.json next to this script
    python3 gen_mimic_golden.py --check  # recomputes and compares with the file (1e-12 relative)

Source: mimic_arm.urdf beside this script (4 DoF, 6 joints: j3 mimics j2 on the tool's path,
finger2 mimics finger1 on a branch off it; see the URDF's comment). Pinocchio merges the fixed
`hand` into link4 and places `tool` on finger1's joint, rooted at `base_link` = poe's {s}.

mimic_arm.json holds
- "model": the tree as poe builds it, in Pinocchio's joint order (0-based; "parent" 0 = the base,
  p = the link of joint p - 1): per joint its kind, the space screw S = (w, v) at every joint = 0
  (mimic joints too, so from the URDF loaded without mimic=True) from Pinocchio's oMi and the
  URDF axis, and "mimic": [master, multiplier, offset] or null; per link
  (the body of that joint, fixed children merged by Pinocchio) mass, CG pose in {s} at q = 0
  ("cg_rotation" rows, "cg_translation") and the rotational inertia about the CG in those axes;
  "tool": its pose in {s} at q = 0 and its link;
- "cases": seeded (q, v, a, tau) with Pinocchio's results: "T" the tool pose (4x4), "Js" the
  space Jacobian (WORLD, reordered to rows (w, v)), "Jb" the body Jacobian (LOCAL of the tool),
  "rnea", "M" (crba, symmetrised), "aba" (forward dynamics M^-1 (tau - rnea(q, v, 0)) from
  Pinocchio's M and RNEA: pin.aba refuses mimic joints), "q_full" (every joint's value).
Gravity is Pinocchio's default (0, 0, -9.81), poe's default too.
"""
import json
import pathlib
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

HERE = pathlib.Path(__file__).resolve().parent
URDF = HERE / "mimic_arm.urdf"
OUT = HERE / "mimic_arm.json"
SEED = 15


def reorder(j6):
    """Pinocchio's (v, w) rows to poe's (w, v)."""
    return np.vstack([j6[3:], j6[:3]])


def build():
    model = pin.buildModelFromUrdf(str(URDF), mimic=True)
    data = model.createData()
    xml = {j.get("name"): j for j in ET.parse(URDF).getroot().iter("joint")}
    # poe's home is every joint at 0, mimic joints too (the mimic model's neutral puts them at
    # their offsets): the geometry comes from the same URDF without mimic coupling at q = 0.
    free = pin.buildModelFromUrdf(str(URDF))
    free_data = free.createData()
    pin.forwardKinematics(free, free_data, np.zeros(free.nq))
    pin.updateFramePlacements(free, free_data)
    assert list(free.names) == list(model.names)
    names = list(model.names)
    joints, links = [], []
    for i in range(1, model.njoints):
        x = xml[names[i]]
        kind = x.get("type")
        axis = np.array([float(a) for a in x.find("axis").get("xyz").split()])
        axis /= np.linalg.norm(axis)
        o = free_data.oMi[i]
        w = o.rotation @ axis
        if kind == "revolute":
            screw = np.concatenate([w, -np.cross(w, o.translation)])
        else:
            screw = np.concatenate([np.zeros(3), w])
        mimic = None
        mx = x.find("mimic")
        if mx is not None:
            jm = model.joints[i].extract()
            master = names.index(mx.get("joint")) - 1
            mimic = [master, float(jm.scaling), float(jm.offset)]
        joints.append({"name": names[i], "kind": kind, "screw": screw.tolist(),
                       "parent": int(model.parents[i]), "mimic": mimic})
        inert = model.inertias[i]
        links.append({"mass": float(inert.mass),
                      "cg_rotation": o.rotation.tolist(),
                      "cg_translation": (o.rotation @ inert.lever + o.translation).tolist(),
                      "inertia": np.asarray(inert.inertia).tolist()})
    fid = model.getFrameId("tool")
    home = free_data.oMf[free.getFrameId("tool")]
    tool = {"rotation": home.rotation.tolist(), "translation": home.translation.tolist(),
            "link": int(model.frames[fid].parentJoint)}
    rng = np.random.default_rng(SEED)
    cases = []
    for _ in range(3):
        q = rng.uniform(-1.0, 1.0, model.nq)
        v = rng.uniform(-1.0, 1.0, model.nv)
        a = rng.uniform(-1.0, 1.0, model.nv)
        tau = rng.uniform(-5.0, 5.0, model.nv)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        js = reorder(pin.getFrameJacobian(model, data, fid, pin.WORLD))
        jb = reorder(pin.getFrameJacobian(model, data, fid, pin.LOCAL))
        q_full = [float(model.joints[i].extract().scaling * q[model.joints[i].idx_q] + model.joints[i].extract().offset)
                  if model.joints[i].shortname() == "JointModelMimic" else float(q[model.joints[i].idx_q])
                  for i in range(1, model.njoints)]
        rnea = pin.rnea(model, data, q, v, a)
        # A fresh Data for crba: Pinocchio 4.1.0's crba on a reused Data of a mimic model keeps
        # stale entries from the previous call (measured: 0.23 off in M[0, 2] on case 1), so the
        # result is also checked against Pinocchio's own RNEA, whose θ̈-derivative is M.
        mm = pin.crba(model, model.createData(), q)
        mm = np.triu(mm) + np.triu(mm, 1).T
        b0 = pin.rnea(model, data, q, v, np.zeros(model.nv))
        m_rnea = np.column_stack([pin.rnea(model, data, q, v, e) - b0 for e in np.eye(model.nv)])
        assert np.abs(m_rnea - mm).max() < 1e-12, "Pinocchio's crba disagrees with its rnea"
        # pin.aba refuses mimic joints ("does not support Joint Mimic"): forward dynamics of the
        # coupled system from Pinocchio's own M and bias, a = M^-1 (tau - rnea(q, v, 0)).
        bias = pin.rnea(model, data, q, v, np.zeros(model.nv))
        aba = np.linalg.solve(mm, tau - bias)
        cases.append({"q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "tau": tau.tolist(),
                      "T": data.oMf[fid].homogeneous.tolist(), "Js": js.tolist(), "Jb": jb.tolist(),
                      "rnea": rnea.tolist(), "M": mm.tolist(), "aba": aba.tolist(), "q_full": q_full})
    return {"source": f"Pinocchio {pin.__version__}, buildModelFromUrdf(mimic_arm.urdf, mimic=True), seed {SEED}",
            "model": {"joints": joints, "links": links, "tool": tool}, "cases": cases}


def compare(a, b, path, bad):
    if isinstance(a, dict):
        if set(a) != set(b):
            bad.append(f"{path}: keys differ")
            return
        for k in a:
            compare(a[k], b[k], f"{path}.{k}", bad)
    elif isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            bad.append(f"{path}: shape differs")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare(x, y, f"{path}[{i}]", bad)
    elif isinstance(a, float):
        if abs(a - b) > 1e-12 * max(1.0, abs(a)):
            bad.append(f"{path}: {a} vs {b}")
    elif a != b and path != ".source":
        bad.append(f"{path}: {a} vs {b}")


if __name__ == "__main__":
    doc = build()
    if "--check" in sys.argv:
        bad = []
        compare(json.loads(OUT.read_text()), doc, "", bad)
        print("\n".join(bad) if bad else f"ok: {OUT.name} matches Pinocchio {pin.__version__}")
        sys.exit(1 if bad else 0)
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT}")
