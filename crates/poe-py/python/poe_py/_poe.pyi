"""Type stubs of the native module poe_py._poe (checked with `python -m mypy.stubtest poe_py._poe`).

Arrays are float64 NumPy arrays; shapes are in the docstrings of the compiled module. Twists and
screw axes are (ω, v), wrenches (m, f); poses are (4, 4) [[R, p], [0, 0, 0, 1]].
"""

import os
from typing import Any, Literal, Mapping, Optional, Sequence, Tuple, Union, final


import numpy as np
from numpy.typing import ArrayLike, NDArray

_F64 = NDArray[np.float64]
_Path = Union[str, "os.PathLike[str]"]

__all__ = [
    "ComputedTorque",
    "EndEffectorForces",
    "FKinBody",
    "FKinSpace",
    "ForwardDynamics",
    "GravityForces",
    "IKinBody",
    "IKinSpace",
    "InverseDynamics",
    "InverseDynamicsTrajectory",
    "JacobianBody",
    "JacobianSpace",
    "BatchSession",
    "generate_task_lines",
    "plan_chunk_json",
    "read_task_file",
    "MR_CACHE_CAPACITY",
    "MassMatrix",
    "VelQuadraticForces",
    "mr_clear_cache",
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
    "retime",
    "view",
    "pose_inverse",
    "project_to_so3",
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

MAX_DOF: int
MAX_BATCH_ROWS: int
MAX_BATCH_BYTES: int
__version__: str

class PoeError(Exception): ...
class InvalidModelError(PoeError): ...

class NotConvergedError(PoeError):
    joints: Any
    residual: Any
    iterations: int
    result: Any

class InfeasiblePlanError(PoeError):
    waypoint: int
    t: float
    reason: str
    partial: Any

class LimitsExceededError(InfeasiblePlanError):
    sample: int
    joint: int
    joint_name: str
    quantity: str
    value: float
    limit: float
    unit: str

class InvalidInputError(PoeError, ValueError): ...

@final
class IkResult:
    @property
    def joints(self) -> _F64: ...
    @property
    def converged(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def attempts(self) -> int: ...
    @property
    def error_omega(self) -> float: ...
    @property
    def error_v(self) -> float: ...

@final
class IkBatchResult:
    @property
    def joints(self) -> _F64: ...
    @property
    def converged(self) -> NDArray[np.bool_]: ...
    @property
    def iterations(self) -> NDArray[np.int64]: ...
    @property
    def attempts(self) -> NDArray[np.int64]: ...
    @property
    def error_omega(self) -> _F64: ...
    @property
    def error_v(self) -> _F64: ...
    def __len__(self) -> int: ...
    def __getitem__(self, k: int, /) -> IkResult: ...

@final
class Robot:
    @staticmethod
    def sawyer() -> Robot: ...
    @staticmethod
    def from_urdf(
        path: _Path,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        lock: Optional[dict[str, float]] = None,
        package_paths: Optional[list[_Path]] = None,
        srdf: Optional[_Path] = None,
    ) -> Robot: ...
    @staticmethod
    def from_urdf_str(
        text: str,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        lock: Optional[dict[str, float]] = None,
        package_paths: Optional[list[_Path]] = None,
        srdf: Optional[_Path] = None,
    ) -> Robot: ...
    @staticmethod
    def from_screws(
        S: ArrayLike,
        M: Optional[ArrayLike] = None,
        Mlist: Optional[ArrayLike] = None,
        Glist: Optional[ArrayLike] = None,
        joint_limits: Optional[ArrayLike] = None,
        joint_names: Optional[Sequence[str]] = None,
        name: str = "robot",
    ) -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_kinds(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def frame_names(self) -> list[str]: ...
    @property
    def base_link(self) -> Optional[str]: ...
    @property
    def tip_link(self) -> Optional[str]: ...
    @property
    def notes(self) -> list[str]: ...
    @property
    def locked(self) -> list[tuple[str, float]]: ...
    def shapes(self) -> list[dict[str, Any]]: ...
    def shape_hull(self, i: int) -> Optional[tuple[_F64, _F64]]: ...
    @property
    def screw_axes(self) -> _F64: ...
    @property
    def body_screw_axes(self) -> _F64: ...
    @property
    def home_pose(self) -> _F64: ...
    @property
    def joint_limits(self) -> dict[str, _F64]: ...
    @property
    def masses(self) -> _F64: ...
    @property
    def inertias(self) -> _F64: ...
    @property
    def cg_home_poses(self) -> _F64: ...
    @property
    def spatial_inertias(self) -> _F64: ...
    @property
    def total_mass(self) -> float: ...
    def to_mr(self) -> Tuple[_F64, _F64, _F64]: ...
    def to_urdf(self, robot_name: Optional[str] = None) -> str: ...
    @property
    def all_joint_names(self) -> list[str]: ...
    @property
    def mimic_joints(self) -> list[tuple[str, str, float, float]]: ...
    def expand_positions(self, q: ArrayLike) -> _F64: ...
    def within_limits(self, q: ArrayLike) -> bool: ...
    def fk_space(self, q: ArrayLike) -> _F64: ...
    def fk_body(self, q: ArrayLike) -> _F64: ...
    def fk_all(self, q: ArrayLike) -> _F64: ...
    def jacobian_space(self, q: ArrayLike) -> _F64: ...
    def jacobian_body(self, q: ArrayLike) -> _F64: ...
    def jacobian_dot_space(self, q: ArrayLike, qd: ArrayLike) -> _F64: ...
    def jacobian_dot_body(self, q: ArrayLike, qd: ArrayLike) -> _F64: ...
    def rnea(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        *,
        gravity: Optional[ArrayLike] = None,
        f_tip: Optional[ArrayLike] = None,
        friction: float = 0.0,
    ) -> _F64: ...
    def mass_matrix(self, q: ArrayLike) -> _F64: ...
    def bias(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        *,
        gravity: Optional[ArrayLike] = None,
        f_tip: Optional[ArrayLike] = None,
        friction: float = 0.0,
    ) -> _F64: ...
    def gravity_torques(self, q: ArrayLike, gravity: Optional[ArrayLike] = None) -> _F64: ...
    def velocity_torques(self, q: ArrayLike, qd: ArrayLike) -> _F64: ...
    def tip_torques(self, q: ArrayLike, f_tip: ArrayLike) -> _F64: ...
    def forward_dynamics(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        *,
        gravity: Optional[ArrayLike] = None,
        f_tip: Optional[ArrayLike] = None,
        friction: float = 0.0,
    ) -> _F64: ...
    def rk4_step(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        dt: float,
        *,
        gravity: Optional[ArrayLike] = None,
        f_tip: Optional[ArrayLike] = None,
        friction: float = 0.0,
    ) -> Tuple[_F64, _F64]: ...
    def ik(
        self,
        target: ArrayLike,
        seed: Optional[ArrayLike] = None,
        *,
        eps_omega: Optional[float] = None,
        eps_v: Optional[float] = None,
        max_iterations: Optional[int] = None,
        damping: Optional[float] = None,
        error_damping: Optional[float] = None,
        max_step: Optional[float] = None,
        restarts: Optional[int] = None,
        rng_seed: Optional[int] = None,
        frame: Optional[str] = None,
        task: Optional[str] = None,
        orientation_weight: Optional[float] = None,
        respect_limits: Optional[bool] = None,
        nullspace: Union[None, str, ArrayLike] = None,
        nullspace_gain: Optional[float] = None,
        raise_on_failure: bool = True,
    ) -> IkResult: ...
    def ik_batch(
        self,
        targets: ArrayLike,
        seeds: Optional[ArrayLike] = None,
        *,
        eps_omega: Optional[float] = None,
        eps_v: Optional[float] = None,
        max_iterations: Optional[int] = None,
        damping: Optional[float] = None,
        error_damping: Optional[float] = None,
        max_step: Optional[float] = None,
        restarts: Optional[int] = None,
        rng_seed: Optional[int] = None,
        frame: Optional[str] = None,
        task: Optional[str] = None,
        orientation_weight: Optional[float] = None,
        respect_limits: Optional[bool] = None,
        nullspace: Union[None, str, ArrayLike] = None,
        nullspace_gain: Optional[float] = None,
    ) -> IkBatchResult: ...

@final
class Plan:
    @property
    def t(self) -> _F64: ...
    @property
    def q(self) -> _F64: ...
    @property
    def qd(self) -> _F64: ...
    @property
    def qdd(self) -> _F64: ...
    @property
    def tau(self) -> _F64: ...
    @property
    def tool_pose(self) -> _F64: ...
    @property
    def desired_pose(self) -> _F64: ...
    @property
    def method(self) -> str: ...
    @property
    def derivatives(self) -> str: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def has_obstacles(self) -> bool: ...
    @property
    def metrics(self) -> dict[str, Any]: ...
    @property
    def action_histogram(self) -> Optional[NDArray[np.int64]]: ...
    @property
    def clearance(self) -> Optional[_F64]: ...
    @property
    def reference(self) -> Optional[Plan]: ...
    def to_csv(self, path: _Path) -> None: ...
    def to_mcap(self, path: _Path) -> Tuple[int, int]: ...
    def to_html(self, path: _Path) -> int: ...
    def __len__(self) -> int: ...

@final
class NrOptions:
    def __new__(
        cls,
        *,
        ik: Mapping[str, Any] = ...,
        max_joint_step: float = ...,
        rate_damping: float = ...,
    ) -> NrOptions: ...
    @staticmethod
    def names() -> list[str]: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class SiPoeOptions:
    def __new__(
        cls,
        *,
        mode: Literal["default", "faithful"] = ...,
        init: Literal["structured", "random"] = ...,
        particles: Optional[int] = ...,
        structured_offset: float = ...,
        random_offset: float = ...,
        initial_velocity: float = ...,
        inertia: float = ...,
        c1: float = ...,
        c2: float = ...,
        constriction: Optional[float] = ...,
        random_per_joint: bool = ...,
        max_iterations: int = ...,
        fitness_goal: float = ...,
        sigma_p: float = ...,
        sigma_r: float = ...,
        sigma_j: Optional[Sequence[float]] = ...,
        joint_reference: Optional[Literal["previous", "predictor"]] = ...,
        seed: int = ...,
        margin: Optional[float] = ...,
        self_collision: Optional[bool] = ...,
        self_margin: float = ...,
        collision_penalty: float = ...,
        clearance_weight: float = ...,
        interpolation: int = ...,
        filter_window: Optional[int] = ...,
        refine: bool = ...,
        warm_start: bool = ...,
        refine_candidates: int = ...,
        refine_max_iterations: int = ...,
        eps_position: float = ...,
        eps_orientation: float = ...,
        clearance_buffer: float = ...,
        refine_damping: float = ...,
        nullspace_gain: float = ...,
        push_distance: float = ...,
        push_gain: float = ...,
        limit_buffer: float = ...,
        max_step: float = ...,
        max_travel: float = ...,
        velocity_limits: bool = ...,
        swept_retries: int = ...,
        backtracks: int = ...,
        backtrack_window: int = ...,
        smoothing_window: float = ...,
        rate_damping: float = ...,
        parallel: bool = ...,
        parallel_min_particles: int = ...,
    ) -> SiPoeOptions: ...
    @staticmethod
    def names() -> list[str]: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class CsaOptions:
    def __new__(
        cls,
        *,
        solver: Literal["pso", "q-learning", "q", "dqn"] = ...,
        fit: Mapping[str, Any] = ...,
        tracking: Mapping[str, Any] = ...,
    ) -> CsaOptions: ...
    @staticmethod
    def names() -> list[str]: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class DqnIkOptions:
    def __new__(
        cls,
        *,
        faithful: bool = ...,
        fitness: Mapping[str, Any] = ...,
        goal_fitness: float = ...,
        magnification: float = ...,
        step: Mapping[str, Any] = ...,
        exploration: Mapping[str, Any] = ...,
        observe_error: bool = ...,
        max_steps_per_waypoint: int = ...,
        smooth_window: int = ...,
        dqn: Mapping[str, Any] = ...,
        seed: int = ...,
    ) -> DqnIkOptions: ...
    @staticmethod
    def names() -> list[str]: ...
    def to_dict(self) -> dict[str, Any]: ...

def plan(
    robot: Robot,
    method: Literal["nr", "si-poe", "csa", "dqn"] = "nr",
    path: Optional[_Path] = None,
    to: Optional[Sequence[float]] = None,
    obstacles: Optional[_Path] = None,
    seed: int = 0,
    duration: Optional[float] = None,
    dt: Optional[float] = None,
    start_joints: Optional[ArrayLike] = None,
    derivatives: Literal["exact", "bezier"] = "exact",
    *,
    bezier_order: Optional[int] = None,
    solver: Optional[Literal["pso", "q", "dqn"]] = None,
    faithful: bool = False,
    options: Union[NrOptions, SiPoeOptions, CsaOptions, DqnIkOptions, None] = None,
    gravity: Optional[ArrayLike] = None,
    friction: float = 0.0,
    strict_limits: bool = False,
    max_samples: Optional[int] = None,
    max_obstacles: Optional[int] = None,
    max_control_points: Optional[int] = None,
    timing: Literal["fixed", "optimal"] = "fixed",
    max_acceleration: Union[float, ArrayLike, None] = None,
    velocity_scale: Optional[float] = None,
    acceleration_scale: Optional[float] = None,
    effort_scale: Optional[float] = None,
    effort_limits: Optional[bool] = None,
    grid_points: Optional[int] = None,
    max_jerk: Optional[float] = None,
) -> Plan: ...
def view(mcap_path: _Path, html_path: _Path) -> int: ...
def retime(
    robot: Robot,
    q_path: ArrayLike,
    times: Optional[ArrayLike] = None,
    *,
    max_acceleration: Union[float, ArrayLike, None] = None,
    velocity_scale: Optional[float] = None,
    acceleration_scale: Optional[float] = None,
    effort_scale: Optional[float] = None,
    effort_limits: Optional[bool] = None,
    grid_points: Optional[int] = None,
    max_jerk: Optional[float] = None,
    gravity: Optional[ArrayLike] = None,
    friction: float = 0.0,
    strict_limits: bool = False,
    max_samples: Optional[int] = None,
) -> Plan: ...
def simulate(
    robot: Robot,
    controller: Literal["ctc", "none"],
    path: Optional[_Path] = None,
    to: Optional[Sequence[float]] = None,
    duration: Optional[float] = None,
    dt: Optional[float] = None,
    start_joints: Optional[ArrayLike] = None,
    derivatives: Literal["exact", "bezier"] = "exact",
    *,
    bezier_order: Optional[int] = None,
    uncertainty: float = 0.0,
    seed: int = 1,
    uncertainty_model: Literal["per-link", "chained"] = "per-link",
    integral_start: Literal["settled", "zero"] = "settled",
    friction: Optional[float] = None,
    substeps: int = 2,
    control_period: Optional[float] = None,
    saturate: bool = False,
    strict_limits: bool = False,
    max_samples: Optional[int] = None,
    max_control_points: Optional[int] = None,
) -> Plan: ...

# SO(3) / SE(3)
def hat(omega: ArrayLike) -> _F64: ...
def vee(m: ArrayLike) -> _F64: ...
def exp3(omega: ArrayLike) -> _F64: ...
def log3(r: ArrayLike) -> _F64: ...
def rotation_angle(r: ArrayLike) -> float: ...
def rpy_to_rotation(roll: float, pitch: float, yaw: float) -> _F64: ...
def rotation_to_rpy(r: ArrayLike) -> Tuple[float, float, float]: ...
def hat6(v: ArrayLike) -> _F64: ...
def vee6(m: ArrayLike) -> _F64: ...
def exp6(s: ArrayLike, theta: float = 1.0) -> _F64: ...
def log6(t: ArrayLike) -> _F64: ...
def adjoint(t: ArrayLike) -> _F64: ...
def ad(v: ArrayLike) -> _F64: ...
def pose_inverse(t: ArrayLike) -> _F64: ...
def project_to_so3(m: ArrayLike) -> _F64: ...

# time scaling and trajectories
def time_scaling(t: Union[float, ArrayLike], duration: float, scaling: str = "quintic") -> Tuple[Any, Any, Any, Any]: ...
def sample_times(duration: float, dt: float) -> _F64: ...
def set_max_input_mib(mib: int) -> None: ...
def joint_line(
    start: ArrayLike, end: ArrayLike, t: Union[float, ArrayLike], duration: float, scaling: str = "quintic"
) -> Tuple[_F64, _F64, _F64]: ...
def cartesian_trajectory(
    start: ArrayLike,
    end: ArrayLike,
    t: Union[float, ArrayLike],
    duration: float,
    scaling: str = "quintic",
    path: str = "line",
) -> Tuple[_F64, _F64, _F64]: ...

# Modern Robotics' functions (re-exported and documented by poe_py.mr; src/mr/ in the crate).
MR_CACHE_CAPACITY: int
def mr_clear_cache() -> int: ...
def FKinSpace(M: ArrayLike, Slist: ArrayLike, thetalist: ArrayLike) -> _F64: ...
def FKinBody(M: ArrayLike, Blist: ArrayLike, thetalist: ArrayLike) -> _F64: ...
def JacobianSpace(Slist: ArrayLike, thetalist: ArrayLike) -> _F64: ...
def JacobianBody(Blist: ArrayLike, thetalist: ArrayLike) -> _F64: ...
def IKinSpace(
    Slist: ArrayLike, M: ArrayLike, T: ArrayLike, thetalist0: ArrayLike, eomg: float, ev: float
) -> Tuple[_F64, bool]: ...
def IKinBody(
    Blist: ArrayLike, M: ArrayLike, T: ArrayLike, thetalist0: ArrayLike, eomg: float, ev: float
) -> Tuple[_F64, bool]: ...
def InverseDynamics(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    ddthetalist: ArrayLike,
    g: ArrayLike,
    Ftip: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
) -> _F64: ...
def MassMatrix(thetalist: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike) -> _F64: ...
def VelQuadraticForces(
    thetalist: ArrayLike, dthetalist: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike
) -> _F64: ...
def GravityForces(thetalist: ArrayLike, g: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike) -> _F64: ...
def EndEffectorForces(
    thetalist: ArrayLike, Ftip: ArrayLike, Mlist: ArrayLike, Glist: ArrayLike, Slist: ArrayLike
) -> _F64: ...
def ForwardDynamics(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    taulist: ArrayLike,
    g: ArrayLike,
    Ftip: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
) -> _F64: ...
def InverseDynamicsTrajectory(
    thetamat: ArrayLike,
    dthetamat: ArrayLike,
    ddthetamat: ArrayLike,
    g: ArrayLike,
    Ftipmat: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
) -> _F64: ...
def ComputedTorque(
    thetalist: ArrayLike,
    dthetalist: ArrayLike,
    eint: ArrayLike,
    g: ArrayLike,
    Mlist: ArrayLike,
    Glist: ArrayLike,
    Slist: ArrayLike,
    thetalistd: ArrayLike,
    dthetalistd: ArrayLike,
    ddthetalistd: ArrayLike,
    Kp: float,
    Ki: float,
    Kd: float,
) -> _F64: ...

# ---- batches (#21): the native half of poe_py.batch ---------------------------------------------
@final
class BatchSession:
    def __new__(
        cls,
        text: str,
        origin: str,
        base_dir: _Path,
        outdir: Optional[_Path] = None,
        jobs: int = 0,
        task_timeout: Optional[float] = None,
        mcap: bool = True,
    ) -> "BatchSession": ...
    @property
    def total(self) -> int: ...
    @property
    def done(self) -> int: ...
    @property
    def pending(self) -> int: ...
    def chunks(self, size: int) -> list[str]: ...
    def run_local(self) -> None: ...
    def accept(self, outputs: list[dict[str, Any]]) -> None: ...
    def finish(self) -> Tuple[list[dict[str, Any]], dict[str, int]]: ...

def plan_chunk_json(chunk: str, jobs: int = 1) -> list[dict[str, Any]]: ...
def read_task_file(path: _Path) -> str: ...
def generate_task_lines(
    count: int,
    seed: int = 0,
    obstacles: int = 0,
    methods: Sequence[str] = ...,
    duration_range: Tuple[float, float] = ...,
    dt: float = 0.05,
    infeasible: float = 0.0,
    margin: float = 0.02,
    urdf: Optional[_Path] = None,
    base: Optional[str] = None,
    tip: Optional[str] = None,
    lock: Optional[Mapping[str, float]] = None,
    srdf: Optional[_Path] = None,
    package_paths: Optional[Sequence[_Path]] = None,
) -> list[str]: ...
