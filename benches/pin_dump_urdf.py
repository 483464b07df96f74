#!/usr/bin/env python3
"""Load a URDF with Pinocchio's own URDF parser and write the joint tree as a `pinmodel 1` text
file for benches/cpp/pin_timer.cpp (format in that file's header).

    python pin_dump_urdf.py URDF TOOL_FRAME OUT [--reduce]

With --reduce, every joint that does not move the tool frame (a gripper's fingers, a second arm,
a head) is locked at Pinocchio's neutral configuration by `pinocchio.buildReducedModel`, which
merges the inertia it carries onto the body it hangs from: the model poe builds from the same
URDF with that tip (off-chain joints locked at 0, subtrees merged), checked against it to 1e-9.

Why a text file rather than calling the parser from the timer: the timer is compiled header-only
with -march=native, which changes Eigen's alignment, while the wheel's libpinocchio_parsers.so
is built without it; handing a pinocchio::Model across that boundary is undefined behaviour.
Here the wheel's parser runs in its own process and only numbers cross (printed with 17
significant digits, so the rebuilt model is bit-identical).
"""

import sys

import numpy as np
import pinocchio as pin


def fmt(xs):
    return " ".join(f"{float(x):.17e}" for x in np.asarray(xs).ravel())


def frame_id(model, name):
    """The URDF link `name`: its BODY frame (a joint may carry the same name, as in the Z1)."""
    if model.existFrame(name, pin.FrameType.BODY):
        return model.getFrameId(name, pin.FrameType.BODY)
    return model.getFrameId(name)


def main():
    if len(sys.argv) not in (4, 5) or (len(sys.argv) == 5 and sys.argv[4] != "--reduce"):
        sys.exit(__doc__)
    urdf, tool, out = sys.argv[1:4]
    model = pin.buildModelFromUrdf(urdf)
    if len(sys.argv) == 5:
        if not model.existFrame(tool):
            sys.exit(f"pin_dump_urdf: no frame named {tool!r} in {urdf}")
        j = model.frames[frame_id(model, tool)].parentJoint
        chain = set()
        while j > 0:
            chain.add(j)
            j = model.parents[j]
        lock = [j for j in range(1, model.njoints) if j not in chain]
        if lock:
            print(
                f"pin_dump_urdf: locking {', '.join(model.names[j] for j in lock)} at neutral",
                file=sys.stderr,
            )
            model = pin.buildReducedModel(model, lock, pin.neutral(model))
    lines = ["pinmodel 1"]
    for j in range(1, model.njoints):
        jm = model.joints[j]
        short = jm.shortname()
        # The joint's axis from its motion subspace S = (v, ω) at q = 0.
        jd = jm.createData()
        jm.calc(jd, pin.neutral(model)[jm.idx_q : jm.idx_q + jm.nq])
        s = np.asarray(jd.S).ravel()
        if short in ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"):
            kind, axis = "R", s[3:]
        elif short in ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ"):
            # A URDF "continuous" joint: q is (cos θ, sin θ). Kinematically and dynamically the
            # same as a revolute joint, which is what poe models and what the timer builds.
            print(f"pin_dump_urdf: {model.names[j]}: continuous joint timed as revolute", file=sys.stderr)
            kind, axis = "R", s[3:]
        elif short in ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"):
            kind, axis = "P", s[:3]
        else:
            sys.exit(f"pin_dump_urdf: joint {model.names[j]} has unsupported type {short}")
        unit = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}
        ty = kind + unit.get(tuple(float(a) for a in axis), "U")
        m = model.jointPlacements[j]
        inertia = model.inertias[j]
        lines.append(
            f"joint {ty} {fmt(axis)} {model.parents[j]} {fmt(m.rotation)} {fmt(m.translation)} "
            f"{fmt([inertia.mass])} {fmt(inertia.lever)} {fmt(inertia.inertia)}"
        )
    if not model.existFrame(tool):
        names = ", ".join(f.name for f in model.frames)
        sys.exit(f"pin_dump_urdf: no frame named {tool!r} in {urdf}; frames: {names}")
    f = model.frames[frame_id(model, tool)]
    lines.append(f"frame {tool} {f.parentJoint} {fmt(f.placement.rotation)} {fmt(f.placement.translation)}")
    with open(out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(
        f"pin_dump_urdf: {urdf}: {model.njoints - 1} joints "
        f"({', '.join(model.joints[j].shortname() for j in range(1, model.njoints))}), "
        f"tool frame {tool!r} on joint {f.parentJoint}",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
