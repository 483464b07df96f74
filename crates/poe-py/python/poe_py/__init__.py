"""poe_py: Product-of-Exponentials kinematics, dynamics, inverse kinematics and trajectory
planning for serial robot arms, computed in Rust (poe-core, poe-ik).

Conventions (those of Modern Robotics): twists V = (ω, v) and screw axes S = (ω, v), angular part
first; wrenches F = (m, f); spatial inertias G = diag(I_b, m·1) in a CG frame; poses are 4×4
float64 arrays [[R, p], [0, 0, 0, 1]]; SI units (rad, m, kg, s, N, N·m). Every array goes in and
comes out as float64 NumPy; joint-vector arguments of shape (n,) also take a batch of shape
(N, n), computed in parallel in Rust with the GIL released.

>>> import numpy as np, poe_py
>>> robot = poe_py.Robot.sawyer()
>>> T = robot.fk_space(np.zeros(7))            # (4, 4)
>>> Ts = robot.fk_space(np.zeros((10, 7)))     # (10, 4, 4)
>>> tau = robot.rnea(np.zeros(7), np.zeros(7), np.zeros(7))

Modules: ``poe_py.mr`` has Modern Robotics' function names and arguments (``FKinSpace``,
``InverseDynamics``, …) on top of the same Rust code.

Errors: ``PoeError`` → ``InvalidModelError``, ``NotConvergedError``, ``InfeasiblePlanError``
(→ ``LimitsExceededError``), ``InvalidInputError`` (also a ``ValueError``); shapes and dtypes raise ``ValueError`` and
``TypeError``.
"""

from ._poe import (
    MAX_BATCH_BYTES,
    MAX_BATCH_ROWS,
    MAX_DOF,
    IkBatchResult,
    IkResult,
    InfeasiblePlanError,
    InvalidInputError,
    InvalidModelError,
    LimitsExceededError,
    NotConvergedError,
    CsaOptions,
    DqnIkOptions,
    NrOptions,
    Plan,
    PoeError,
    SiPoeOptions,
    Robot,
    __version__,
    ad,
    adjoint,
    cartesian_trajectory,
    exp3,
    exp6,
    hat,
    hat6,
    joint_line,
    log3,
    log6,
    plan,
    pose_inverse,
    project_to_so3,
    retime,
    view,
    rotation_angle,
    rotation_to_rpy,
    rpy_to_rotation,
    sample_times,
    set_max_input_mib,
    simulate,
    time_scaling,
    vee,
    vee6,
)

__all__ = [
    "MAX_BATCH_BYTES",
    "MAX_BATCH_ROWS",
    "MAX_DOF",
    "IkBatchResult",
    "IkResult",
    "InfeasiblePlanError",
    "InvalidInputError",
    "InvalidModelError",
    "LimitsExceededError",
    "NotConvergedError",
    "CsaOptions",
    "DqnIkOptions",
    "NrOptions",
    "Plan",
    "PoeError",
    "Robot",
    "SiPoeOptions",
    "__version__",
    "ad",
    "adjoint",
    "cartesian_trajectory",
    "exp3",
    "exp6",
    "hat",
    "hat6",
    "joint_line",
    "log3",
    "log6",
    "plan",
    "pose_inverse",
    "project_to_so3",
    "retime",
    "view",
    "rotation_angle",
    "rotation_to_rpy",
    "rpy_to_rotation",
    "sample_times",
    "set_max_input_mib",
    "simulate",
    "time_scaling",
    "vee",
    "vee6",
]
