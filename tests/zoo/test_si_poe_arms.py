"""SI-PoE on real arms of example-robot-data, checked by coal on Pinocchio's geometry (issue #16,
item 3).

Each scenario: a cubic Bézier tool path (10 s, 101 waypoints, position only: orientation free)
from an in-limit start posture, sweeping the tool round the base's z axis so that the elbow
travels; spheres placed where the plain NR plan's links are: at NR sample k the support point of
`link`'s collision geometry in the direction +z (Pinocchio's meshes, coal_oracle.support_point),
the sphere's centre (radius − penetration) beyond it, so the NR plan's link is inside it. The
scenario is asserted meaningful before SI-PoE runs: the start posture is clear of every sphere by
more than the margin, free of self-collision, and the NR plan penetrates a sphere (coal).

Then SI-PoE plans with the robot's own collision shapes (the URDF's meshes through
`package_paths`, the SRDF's allowed pairs) and coal_oracle checks every sample: each robot
collision object vs each sphere ≥ margin − TOL, every active self pair not in collision, and the
tool path error by Pinocchio's FK within the planner's reported maximum. poe's own minimum
clearance is of convex hulls that contain the meshes, so it must be ≤ coal's (the gap is printed
in the summary table).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import poe_py
import pytest

import coal_oracle as co
import zoo_oracle as zo

# Slack on "coal distance ≥ margin" and "poe ≤ coal" [m]: coal's GJK/EPA and parry's distances
# agree to ~1e-9 on convex pairs; 1e-6 m leaves room for the mesh–sphere BVH traversal only.
TOL = 1e-6
WAYPOINTS = 101
# Interior points checked on each straight joint-space segment between samples (SI-PoE's swept
# check guarantees the continuous segment, README "SI-PoE…": "Continuous safety"); self pairs
# are checked (collide) at the samples and the segments' midpoints.
SUBSTEPS = 3


@dataclasses.dataclass(frozen=True)
class Arm:
    name: str
    urdf: str  # relative to example-robot-data's robots/
    srdf: str | None  # None: the robot ships no SRDF that disables a pair (the fallback rule)
    base: str
    tip: str
    start: tuple[float, ...]  # θ at t = 0, within limits [rad]
    sweep_deg: tuple[float, float, float]  # control points 2–4: p0 turned about {s}'s z by these
    dz: tuple[float, float, float]  # … and raised by these [m]
    picks: tuple[tuple[int, str], ...]  # (NR sample, link) per sphere
    radius: float = 0.05
    penetration: float = 0.015  # how far the NR plan's link support point is inside the sphere
    margin: float = 0.02
    sigma_r: float = 0.0  # SI-PoE's orientation weight (0: orientation free)
    self_margin: float = 0.01  # SI-PoE's self margin [m] (its default)
    duration: float = 10.0  # [s], 101 waypoints whatever the duration
    lock: dict[str, float] = dataclasses.field(default_factory=dict)  # joints off the chain [rad or m]
    seed: int = 1


ARMS = [
    # The issue's case: the Panda to its TCP, three spheres, 101 waypoints.
    Arm(
        "panda",
        "panda_description/urdf/panda.urdf",
        "panda_description/srdf/panda.srdf",
        "panda_link0",
        "panda_hand_tcp",
        (0.0, 0.3, 0.0, -1.9, 0.0, 2.2, np.pi / 4),
        (35.0, 70.0, 100.0),
        (0.0, 0.0, 0.0),
        ((40, "panda_link4"), (60, "panda_link4"), (80, "panda_link4")),
    ),
    Arm(
        "ur5",
        "ur_description/urdf/ur5_robot.urdf",
        "ur_description/srdf/ur5.srdf",
        "world",
        "tool0",
        (0.0, -1.3, 1.6, -1.87, -1.57, 0.0),
        (35.0, 70.0, 100.0),
        (0.0, 0.0, 0.0),
        ((60, "forearm_link"),),
        # ur5.srdf does not disable wrist_2_link–ee_link (ee_link's 1 cm box rides on wrist_3),
        # 19.8 mm apart at the start: with the 1 cm default self margin SI-PoE finds no posture
        # at waypoint 3; 5 mm plans (coal still requires > 0).
        self_margin=0.005,
    ),
    Arm(
        "kinova_j2s6s200",
        "kinova_description/robots/kinova.urdf",
        None,  # kinova.srdf disables no pair
        "base",
        "j2s6s200_end_effector",
        (4.8, 2.9, 1.0, 4.2, 1.4, 0.0),
        (35.0, 70.0, 100.0),
        (0.0, 0.0, 0.0),
        ((70, "j2s6s200_link_3"),),
        duration=20.0,  # its joints are slow (0.63–0.84 rad/s)
    ),
    Arm(
        "xarm7",
        "xarm_description/urdf/xarm7.urdf",
        "xarm_description/srdf/xarm7.srdf",
        "world",
        "link_eef",
        (0.0, 0.3, 0.0, 1.3, 0.0, 1.0, 0.0),
        (35.0, 70.0, 100.0),
        (0.0, 0.0, 0.0),
        ((50, "link4"), (80, "link4")),
    ),
    Arm(
        "ur10",
        "ur_description/urdf/ur10_robot.urdf",
        None,  # no SRDF for the UR10
        "world",
        "tool0",
        (0.0, -1.3, 1.6, -1.87, -1.57, 0.0),
        (35.0, 70.0, 100.0),
        (0.0, 0.0, 0.0),
        ((60, "forearm_link"),),
        radius=0.08,
        # As the UR5 (no SRDF here; wrist_2_link–ee_link is not adjacent): 5 mm self margin.
        self_margin=0.005,
    ),
    Arm(
        "baxter_left",
        "baxter_description/urdf/baxter.urdf",
        "baxter_description/srdf/baxter_manipulation.srdf",
        "base",
        "left_gripper",
        (0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0),
        (35.0, 70.0, 100.0),
        (0.0, 0.0, 0.0),
        ((60, "left_lower_elbow"),),
    ),
]

# One row per arm for the summary printed at the end of the session.
RESULTS: list[dict] = []


def _rz(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


def path_toml(start: np.ndarray, control_points: list[np.ndarray], duration: float) -> str:
    pts = "".join(f"  [{', '.join(repr(float(x)) for x in c)}],\n" for c in control_points)
    return (
        f"duration = {duration!r}\ndt = {duration / (WAYPOINTS - 1)!r}\n"
        f"start_joints = [{', '.join(repr(float(x)) for x in start)}]\n"
        'orientation = "free"\n[bezier]\ncontrol_points = [\n' + pts + "]\n"
    )


def load(arm: Arm, geometry: bool) -> tuple[poe_py.Robot, Path, Path | None]:
    robots = zo.robots_dir()
    urdf = robots / arm.urdf
    srdf = robots / arm.srdf if arm.srdf else None
    if geometry:
        # The robot's own shapes: package:// meshes from example-robot-data's share/ directory
        # (the package is named "example-robot-data"), its SRDF's allowed pairs.
        robot = poe_py.Robot.from_urdf(
            urdf, base=arm.base, tip=arm.tip, lock=arm.lock or None, package_paths=[robots.parent.parent], srdf=srdf
        )
    else:
        robot = poe_py.Robot.from_urdf(urdf, base=arm.base, tip=arm.tip, lock=arm.lock or None)
    return robot, urdf, srdf


def si_poe_options(arm: Arm) -> poe_py.SiPoeOptions:
    """SI-PoE's default mode (self-collision avoidance on: the default for URDF robots, README
    "Self-collision"), the arm's self margin and orientation weight."""
    return poe_py.SiPoeOptions(self_margin=arm.self_margin, sigma_r=arm.sigma_r)


@dataclasses.dataclass
class Scenario:
    arm: Arm
    robot: poe_py.Robot
    oracle: co.CoalOracle
    path: Path
    obstacles: Path
    spheres: list[co.Sphere]
    nr_clearance: float
    start_clearance: float


def build(arm: Arm, tmp: Path) -> Scenario:
    robot, urdf, srdf = load(arm, geometry=True)
    oracle = co.CoalOracle(urdf, zo.robots_dir().parent.parent, arm.base, robot.joint_names, robot.locked, srdf)
    start = np.array(arm.start)
    assert robot.within_limits(start), f"{arm.name}: start posture out of limits"
    p0 = robot.fk_space(start)[:3, 3]
    cps = [p0] + [_rz(a) @ p0 + np.array([0.0, 0.0, dz]) for a, dz in zip(arm.sweep_deg, arm.dz)]
    path = tmp / f"{arm.name}_path.toml"
    path.write_text(path_toml(start, cps, arm.duration))
    nr = poe_py.plan(robot, "nr", path=path)
    spheres = []
    for k, link in arm.picks:
        top = oracle.support_point(nr.q[k], link, np.array([0.0, 0.0, 1.0]))
        centre = top + np.array([0.0, 0.0, arm.radius - arm.penetration])
        spheres.append(co.Sphere(tuple(float(x) for x in np.round(centre, 4)), arm.radius))
    oracle.set_spheres(spheres)
    obstacles = tmp / f"{arm.name}_obstacles.toml"
    obstacles.write_text(co.obstacles_toml(spheres, arm.margin))
    start_check = oracle.check(start)
    nr_clear = min(oracle.check(q, self_pairs=False).obstacle_clearance for q in nr.q)
    return Scenario(arm, robot, oracle, path, obstacles, spheres, nr_clear, start_check.obstacle_clearance)


@pytest.fixture(scope="module", params=ARMS, ids=[a.name for a in ARMS])
def scenario(request, tmp_path_factory) -> Scenario:
    return build(request.param, tmp_path_factory.mktemp(request.param.name))


def test_scenario_is_meaningful(scenario: Scenario):
    """The start is clear (coal, by more than the margin) and self-collision-free; the plain NR
    plan's links penetrate a sphere — so SI-PoE has something to avoid."""
    arm, o = scenario.arm, scenario.oracle
    assert scenario.start_clearance > arm.margin, (
        f"{arm.name}: start posture only {scenario.start_clearance:.4f} m from a sphere"
    )
    hits = o.check(np.array(arm.start)).self_collisions
    assert not hits, f"{arm.name}: start posture self-collides {hits}"
    assert scenario.nr_clearance < 0.0, f"{arm.name}: the NR plan clears every sphere ({scenario.nr_clearance:.4f} m)"


def test_si_poe_clear_by_coal(scenario: Scenario):
    arm, o, robot = scenario.arm, scenario.oracle, scenario.robot
    opts = si_poe_options(arm)
    t0 = time.perf_counter()
    plan = poe_py.plan(robot, "si-poe", path=scenario.path, obstacles=scenario.obstacles, seed=arm.seed, options=opts)
    wall = time.perf_counter() - t0
    m = plan.metrics
    checks = [o.check(q) for q in plan.q]
    coal_clear = min(c.obstacle_clearance for c in checks)
    worst = min(range(len(checks)), key=lambda i: checks[i].obstacle_clearance)
    self_clear = min(c.self_clearance for c in checks)
    self_hits = [(i, c.self_collisions) for i, c in enumerate(checks) if c.self_collisions]
    sub_clear, sub_at = np.inf, None
    for i in range(1, len(plan.q)):
        for f in np.arange(1, SUBSTEPS + 1) / (SUBSTEPS + 1):
            mid = SUBSTEPS % 2 == 1 and abs(f - 0.5) < 1e-12
            c = o.check((1.0 - f) * plan.q[i - 1] + f * plan.q[i], self_distances=False, self_pairs=mid)
            if c.obstacle_clearance < sub_clear:
                sub_clear, sub_at = c.obstacle_clearance, (i - 1 + f, c.obstacle_at)
            if c.self_collisions:
                self_hits.append((i - 1 + f, c.self_collisions))
    # Tool path error by Pinocchio's FK (the tip link in poe's base frame) against the task.
    err = max(
        float(np.linalg.norm(o.frame_in_base(q, arm.tip)[:3, 3] - plan.desired_pose[i][:3, 3]))
        for i, q in enumerate(plan.q)
    )
    RESULTS.append(
        {
            "arm": arm.name,
            "dof": robot.dof,
            "spheres": len(scenario.spheres),
            "nr": scenario.nr_clearance,
            "poe": m["min_clearance_m"],
            "coal": coal_clear,
            "coal_sub": sub_clear,
            "self": self_clear,
            "poe_self": m.get("min_self_clearance_m"),
            "err": err,
            "time": wall,
            "rule": o.allowed_rule,
        }
    )
    assert coal_clear >= arm.margin - TOL, (
        f"{arm.name}: coal finds {checks[worst].obstacle_at} {coal_clear:.5f} m from sphere at sample {worst} "
        f"(margin {arm.margin}); poe reported {m['min_clearance_m']:.5f} m"
    )
    assert sub_clear >= arm.margin - TOL, (
        f"{arm.name}: between samples coal finds {sub_at[1]} {sub_clear:.5f} m from a sphere at sample {sub_at[0]:.2f}"
    )
    assert not self_hits, f"{arm.name}: self-collision by coal at samples {self_hits[:3]}"
    assert self_clear > 0.0
    # poe's shapes contain the meshes: its clearance can only be smaller.
    assert m["min_clearance_m"] <= coal_clear + TOL, (
        f"{arm.name}: poe's clearance {m['min_clearance_m']:.5f} m exceeds the meshes' {coal_clear:.5f} m"
    )
    assert m["min_clearance_m"] >= arm.margin - TOL
    assert err <= m["max_position_error_m"] + 1e-9, f"{arm.name}: Pinocchio's tool error {err:.3e} m > reported"
    assert abs(err - m["max_position_error_m"]) <= 1e-9 + 1e-6 * m["max_position_error_m"]
    assert m["max_position_error_m"] <= 1e-4  # SI-PoE's refinement target (README: ≤ 0.1 mm)


@pytest.fixture(scope="session", autouse=True)
def _summary(request):
    yield
    if not RESULTS:
        return
    tr = request.config.pluginmanager.get_plugin("terminalreporter")
    if tr is None:
        return
    tr.section("SI-PoE on real arms: clearance by poe (its shapes) and by coal (the meshes) [mm]")
    tr.write_line(f"{'arm':16} {'dof':>3} {'sph':>3} {'NR coal':>8} {'poe':>7} {'coal':>7} {'between':>7} {'gap':>6} {'self':>6} {'poe self':>8} {'tool err':>9} {'time s':>7}  allowed pairs")
    for r in RESULTS:
        tr.write_line(
            f"{r['arm']:16} {r['dof']:>3} {r['spheres']:>3} {1e3 * r['nr']:8.1f} {1e3 * r['poe']:7.1f} {1e3 * r['coal']:7.1f} {1e3 * r['coal_sub']:7.1f} "
            f"{1e3 * (r['coal'] - r['poe']):6.1f} {1e3 * r['self']:6.1f} {1e3 * (r['poe_self'] if r['poe_self'] is not None else np.nan):8.1f} {r['err']:9.2e} {r['time']:7.3f}  {r['rule']}"
        )


def test_oracle_against_closed_forms():
    """The oracle itself: a sphere beside a box primitive (the Panda's finger pads) at a distance
    known in closed form; a small sphere at the centroid of a closed link mesh is inside (signed
    distance < 0, the winding-number rule); a far sphere's mesh distance is bounded by its nearest
    vertex (≤) and that minus the longest edge (≥)."""
    robot, urdf, srdf = load(ARMS[0], geometry=False)
    o = co.CoalOracle(urdf, zo.robots_dir().parent.parent, "panda_link0", robot.joint_names, robot.locked, srdf)
    theta = np.array(ARMS[0].start)
    o.place(theta)
    gos = o.geom.geometryObjects
    box = next(i for i, g in enumerate(gos) if type(g.geometry).__name__ == "Box")
    M = o.gdata.oMg[box]
    half = np.asarray(gos[box].geometry.halfSide)
    mesh = next(i for i, g in enumerate(gos) if g.name.startswith("panda_link4"))
    Mm = o.gdata.oMg[mesh]
    verts, tris = o._tris[mesh]
    com = verts.mean(axis=0)
    far = Mm.translation + np.array([0.0, 0.0, 2.0])
    edges = max(np.linalg.norm(verts[tris[:, a]] - verts[tris[:, b]], axis=1).max() for a, b in ((0, 1), (1, 2), (2, 0)))
    gap, r = 0.037, 0.01
    c_box = M.translation + M.rotation[:, 0] * (half[0] + gap + r)
    inv = np.linalg.inv(o.T_wb)
    to_s = lambda p: tuple((inv @ np.r_[p, 1.0])[:3])  # noqa: E731
    o.set_spheres([co.Sphere(to_s(c_box), r), co.Sphere(to_s(Mm.rotation @ com + Mm.translation), 1e-3), co.Sphere(to_s(far), r)])
    assert abs(o.object_sphere_distance(box, 0) - gap) < 1e-9
    assert o.object_sphere_distance(mesh, 1) < 0.0
    d_far = o.object_sphere_distance(mesh, 2)
    nearest = np.min(np.linalg.norm((Mm.rotation @ verts.T).T + Mm.translation - far, axis=1)) - r
    assert nearest - edges - 1e-9 <= d_far <= nearest + 1e-9
