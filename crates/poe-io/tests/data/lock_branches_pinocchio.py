"""Golden numbers of tests/urdf_lock.rs: Pinocchio's reduced model of lock_branches.urdf.

Run with Pinocchio 4 (pip install pin), e.g. /work/zoo-venv/bin/python lock_branches_pinocchio.py;
the test itself needs no Pinocchio. Joints off the chain base -> tool are locked with
pinocchio.buildReducedModel at the reference values below (the others of q_ref at 0), then
gravity torques g(q) and the mass matrix M(q) are printed at q for the chain (lift, arm_1, arm_2).
"""
import numpy as np
import pinocchio as pin
import os

here = os.path.dirname(os.path.abspath(__file__))
model = pin.buildModelFromUrdf(os.path.join(here, "lock_branches.urdf"))
q_chain = np.array([0.1, 0.4, -0.7])
for case, locks in [("default", {}), ("head_1=0.5,head_2=-0.4,finger=0.7", {"head_1_joint": 0.5, "head_2_joint": -0.4, "finger_joint": 0.7})]:
    q_ref = pin.neutral(model)
    for name, v in locks.items():
        j = model.getJointId(name)
        q_ref[model.joints[j].idx_q] = v
    lock = [model.getJointId(n) for n in ("wheel_left_joint", "wheel_right_joint", "head_1_joint", "head_2_joint", "finger_joint")]
    red = pin.buildReducedModel(model, lock, q_ref)
    assert [red.names[i] for i in range(1, red.njoints)] == ["lift", "arm_1_joint", "arm_2_joint"]
    data = red.createData()
    g = pin.computeGeneralizedGravity(red, data, q_chain)
    M = pin.crba(red, data, q_chain)
    M = np.triu(M) + np.triu(M, 1).T
    np.set_printoptions(precision=17)
    print(case)
    print("gravity", repr(g.tolist()))
    print("mass_matrix", repr(M.tolist()))
    print("mass_total", sum(red.inertias[i].mass for i in range(1, red.njoints)))
