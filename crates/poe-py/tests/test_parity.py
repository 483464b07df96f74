"""CLI = wheel: the same task and seed through `poe plan … --json --csv` (the real binary) and
through `poe_py.plan(...)` give identical metric keys, values equal to 1e-12 (timings excluded)
and identical joint trajectories; the same for `poe simulate` and `poe_py.simulate`.

Both faces build the library's one request (poe_ik::planner) from their arguments; this test is
what keeps them from drifting. A new option goes into both faces and into CASES here.

The binary is $POE_BIN (run_tests.sh builds target/debug/poe and sets it).
"""

import csv
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import poe_py

ROOT = pathlib.Path(__file__).resolve().parents[3]
ASSETS = ROOT / "assets"
BEZIER = str(ASSETS / "paths" / "bezier_demo.toml")
SCENE_PATH = str(ASSETS / "scenarios" / "thesis_path.toml")
SPHERES = str(ASSETS / "scenarios" / "thesis_spheres.toml")
BENT = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0]
BENT_FLAG = ",".join(str(x) for x in BENT)

# Keys measured in wall-clock time: never equal between two runs.
TIMINGS = {"compute_time_s", "fit_time_s", "simulation_time_s"}
# Keys only the CLI has: the obstacle file or the joint-path file as given, and the files written.
CLI_ONLY = {"obstacles", "input", "outputs"}


def poe_bin() -> str:
    path = os.environ.get("POE_BIN")
    assert path, "set POE_BIN to the poe binary (crates/poe-py/run_tests.sh does)"
    assert os.access(path, os.X_OK), f"POE_BIN={path} is not an executable"
    return path


def run_cli(args, tmp_path):
    out_csv = tmp_path / "cli.csv"
    proc = subprocess.run(
        [poe_bin(), *args, "--json", "--csv", str(out_csv)], capture_output=True, text=True, cwd=tmp_path
    )
    assert proc.returncode == 0, f"poe {' '.join(args)} failed:\n{proc.stderr}"
    return json.loads(proc.stdout), read_csv(out_csv)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def same(a, b, where=""):
    """a == b for JSON-like values, numbers to 1e-12 (relative for large ones)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), f"{where}: {a!r} vs {b!r}"
        assert set(a) == set(b), f"{where}: keys differ: {sorted(set(a) ^ set(b))}"
        for k in a:
            if k not in TIMINGS:
                same(a[k], b[k], f"{where}.{k}")
        return
    if isinstance(b, np.ndarray):
        b = b.tolist()
    if isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: {a!r} vs {b!r}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
        return
    if isinstance(a, bool) or a is None or isinstance(a, str):
        assert a == b, f"{where}: {a!r} vs {b!r}"
        return
    assert isinstance(b, (int, float)) and not isinstance(b, bool), f"{where}: {a!r} vs {b!r}"
    if math.isinf(a) or math.isnan(a):
        assert a == b or (math.isnan(a) and math.isnan(b)), f"{where}: {a!r} vs {b!r}"
    else:
        assert abs(a - b) <= 1e-12 * max(1.0, abs(a)), f"{where}: {a!r} vs {b!r}"


def as_json(d):
    """The wheel's metrics (arrays, numpy ints) as the JSON the CLI prints."""
    return json.loads(json.dumps(d, default=lambda x: x.tolist() if hasattr(x, "tolist") else str(x)))


def check(cli_args, wheel, tmp_path):
    doc, (header, rows) = run_cli(cli_args, tmp_path)
    assert doc.pop("schema_version") == wheel.metrics["schema_version"] == 1
    assert "outputs" in doc and ("obstacles" in doc or "input" in doc), sorted(doc)
    for k in CLI_ONLY:
        doc.pop(k, None)
    # The CLI's JSON carries the notes (the robot's, then the command's); the wheel has them as
    # Robot.notes, compared in test_lock_gives_the_same_robot_in_both_faces.
    notes = doc.pop("notes")
    assert isinstance(notes, list) and all(isinstance(n, str) for n in notes), notes
    metrics = as_json(wheel.metrics)
    metrics.pop("schema_version")
    same(doc, metrics, "metrics")
    wheel_csv = tmp_path / "wheel.csv"
    wheel.to_csv(wheel_csv)
    wheel_header, wheel_rows = read_csv(wheel_csv)
    assert header == wheel_header
    assert rows.shape == wheel_rows.shape
    # Identical joint trajectories: t, θ, θ̇, θ̈ (the first 1 + 3n columns) bit for bit.
    n = len(wheel.joint_names)
    assert np.array_equal(rows[:, : 1 + 3 * n], wheel_rows[:, : 1 + 3 * n])
    assert np.array_equal(wheel_rows[:, 1 : 1 + n], wheel.q)
    np.testing.assert_allclose(rows, wheel_rows, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def sawyer():
    return poe_py.Robot.sawyer()


@pytest.fixture(scope="module")
def collision_urdf(tmp_path_factory):
    """The built-in Sawyer written as a URDF with its collision primitives (<collision>
    elements), so both faces take the URDF geometry path."""
    path = tmp_path_factory.mktemp("urdf") / "sawyer_collision.urdf"
    path.write_text(poe_py.Robot.sawyer().to_urdf())
    assert "<collision" in path.read_text()
    return path


def test_nr_line(sawyer, tmp_path):
    cli = ["plan", "--method", "nr", "--to", "0.85,0.25,0.45", "--start-joints", BENT_FLAG, "--duration", "2", "--dt", "0.02"]
    p = poe_py.plan(sawyer, method="nr", to=(0.85, 0.25, 0.45), start_joints=BENT, duration=2, dt=0.02)
    check(cli, p, tmp_path)


def test_nr_bezier_rates(sawyer, tmp_path):
    cli = ["plan", "--path", BEZIER, "--derivatives", "bezier", "--bezier-order", "7"]
    p = poe_py.plan(sawyer, path=BEZIER, derivatives="bezier", bezier_order=7)
    check(cli, p, tmp_path)


def test_nr_with_obstacles_reports_clearance(sawyer, tmp_path):
    cli = ["plan", "--method", "nr", "--path", SCENE_PATH, "--obstacles", SPHERES]
    with pytest.warns(UserWarning, match="does not avoid obstacles"):
        p = poe_py.plan(sawyer, method="nr", path=SCENE_PATH, obstacles=SPHERES)
    check(cli, p, tmp_path)
    assert p.clearance is not None and p.metrics["min_clearance_m"] == min(p.clearance)


@pytest.mark.parametrize("faithful", [False, True])
def test_si_poe_built_in(sawyer, tmp_path, faithful):
    cli = ["plan", "--method", "si-poe", "--path", SCENE_PATH, "--obstacles", SPHERES, "--seed", "11"]
    if faithful:
        cli.append("--faithful")
    p = poe_py.plan(sawyer, method="si-poe", path=SCENE_PATH, obstacles=SPHERES, seed=11, faithful=faithful)
    check(cli, p, tmp_path)
    assert p.metrics["mode"] == ("faithful" if faithful else "default")


# The SI-PoE smoothing stage (#17 item 2): --smoothing-window = SiPoeOptions(smoothing_window=).
@pytest.mark.parametrize("window", [0.0, 0.1])
def test_si_poe_smoothing_window(sawyer, tmp_path, window):
    cli = ["plan", "--method", "si-poe", "--path", SCENE_PATH, "--obstacles", SPHERES, "--seed", "11",
           "--smoothing-window", str(window)]  # fmt: skip
    p = poe_py.plan(
        sawyer, method="si-poe", path=SCENE_PATH, obstacles=SPHERES, seed=11,
        options=poe_py.SiPoeOptions(smoothing_window=window),
    )  # fmt: skip
    check(cli, p, tmp_path)
    if window == 0.0:
        assert p.metrics["smoothing"] is None
    else:
        s = p.metrics["smoothing"]
        assert s["window_s"] in (0.1, 0.05, 0.025, 0.0125), s
        assert s["peak_jerk"] < s["peak_jerk_before"], s


@pytest.mark.parametrize("faithful", [False, True])
def test_si_poe_urdf_with_collisions(collision_urdf, tmp_path, faithful):
    robot = poe_py.Robot.from_urdf(collision_urdf)
    assert not any("capsule" in n for n in robot.notes), robot.notes
    cli = [
        "plan", "--method", "si-poe", "--urdf", str(collision_urdf), "--to", "0.8,0.25,0.5",
        "--start-joints", BENT_FLAG, "--duration", "2", "--dt", "0.1", "--obstacles", SPHERES, "--seed", "11",
    ]  # fmt: skip
    if faithful:
        cli.append("--faithful")
    p = poe_py.plan(
        robot, method="si-poe", to=(0.8, 0.25, 0.5), start_joints=BENT, duration=2, dt=0.1,
        obstacles=SPHERES, seed=11, faithful=faithful,
    )  # fmt: skip
    check(cli, p, tmp_path)


@pytest.mark.parametrize("solver", ["pso", "q", "dqn"])
def test_csa(sawyer, tmp_path, solver):
    cli = ["plan", "--method", "csa", "--path", BEZIER, "--solver", solver, "--seed", "3"]
    p = poe_py.plan(sawyer, method="csa", path=BEZIER, solver=solver, seed=3)
    check(cli, p, tmp_path)


def test_dqn_ik_short(sawyer, tmp_path):
    cli = ["plan", "--method", "dqn", "--to", "0.94,0.16,0.33", "--start-joints", BENT_FLAG, "--duration", "1", "--dt", "0.1", "--seed", "5"]
    p = poe_py.plan(sawyer, method="dqn", to=(0.94, 0.16, 0.33), start_joints=BENT, duration=1, dt=0.1, seed=5)
    check(cli, p, tmp_path)
    assert p.action_histogram is not None and int(p.action_histogram.sum()) == p.metrics["actions"]


def test_simulate_ctc(sawyer, tmp_path):
    cli = ["simulate", "--controller", "ctc", "--path", BEZIER, "--uncertainty", "0.02", "--seed", "4"]
    s = poe_py.simulate(sawyer, "ctc", path=BEZIER, uncertainty=0.02, seed=4)
    check(cli, s, tmp_path)
    assert s.method == "simulate-ctc" and s.reference is not None and s.reference.method == "nr"


@pytest.mark.parametrize(
    "flags,kwargs",
    [
        (["--uncertainty-model", "chained"], dict(uncertainty_model="chained")),
        (["--integral-start", "zero"], dict(integral_start="zero")),
        (["--uncertainty-model", "chained", "--integral-start", "zero"], dict(uncertainty_model="chained", integral_start="zero")),
    ],
)
def test_simulate_uncertainty_model_and_integral_start(sawyer, tmp_path, flags, kwargs):
    cli = ["simulate", "--controller", "ctc", "--path", BEZIER, "--uncertainty", "0.02", "--seed", "4", *flags]
    s = poe_py.simulate(sawyer, "ctc", path=BEZIER, uncertainty=0.02, seed=4, **kwargs)
    check(cli, s, tmp_path)
    assert s.metrics["uncertainty_model"] == kwargs.get("uncertainty_model", "per-link")
    assert s.metrics["integral_start"] == kwargs.get("integral_start", "settled")
    default = poe_py.simulate(sawyer, "ctc", path=BEZIER, uncertainty=0.02, seed=4)
    assert s.metrics["max_joint_error_deg"] != default.metrics["max_joint_error_deg"]


# #17: --control-period = control_period= (0: once per sample, the thesis's sample-and-hold).
@pytest.mark.parametrize("period, steps", [("0", 1), ("0.002", 5), ("0.003", 4)])
def test_simulate_control_period(sawyer, tmp_path, period, steps):
    cli = ["simulate", "--controller", "ctc", "--path", BEZIER, "--control-period", period]
    s = poe_py.simulate(sawyer, "ctc", path=BEZIER, control_period=float(period))
    check(cli, s, tmp_path)
    assert s.metrics["control_steps"] == steps
    assert s.metrics["control_period_s"] == pytest.approx(0.01 / steps, rel=1e-12)


@pytest.mark.parametrize(
    "controller, period, words",
    [("none", "0.01", "applies to controller ctc only"), ("ctc", "0.000001", "more than 1000 control updates")],
)
def test_control_period_refusals_say_the_same(sawyer, controller, period, words):
    task = ["--to", "0.85,0.25,0.45"] if controller == "ctc" else []
    line = cli_error(["simulate", "--controller", controller, *task, "--duration", "1", "--control-period", period])
    with pytest.raises(ValueError) as e:
        kwargs = dict(to=(0.85, 0.25, 0.45)) if controller == "ctc" else {}
        poe_py.simulate(sawyer, controller, duration=1, control_period=float(period), **kwargs)
    assert words in line and words in str(e.value), (line, str(e.value))


def test_simulate_none(sawyer, tmp_path):
    cli = ["simulate", "--controller", "none", "--duration", "2", "--dt", "0.01"]
    s = poe_py.simulate(sawyer, "none", duration=2, dt=0.01)
    check(cli, s, tmp_path)
    assert s.reference is None and s.metrics["reference"] == "start posture"


# #17 items 3 and 4: --strict-limits = strict_limits=True, --saturate = saturate=True. The line
# from a bent start is within the limits over 4 s and too fast over 0.5 s (and 0.3 s).
LIMITS_LINE = ["--to", "0.6,0.3,0.6", "--start-joints", BENT_FLAG, "--dt", "0.01"]
LIMITS_KW = dict(to=(0.6, 0.3, 0.6), start_joints=BENT, dt=0.01)
VIOLATION = ("sample", "t", "joint", "joint_name", "quantity", "value", "limit", "unit")


def test_strict_limits_within_the_limits_plans_the_same(sawyer, tmp_path):
    cli = ["plan", "--method", "nr", *LIMITS_LINE, "--duration", "4", "--strict-limits"]
    p = poe_py.plan(sawyer, method="nr", duration=4, strict_limits=True, **LIMITS_KW)
    check(cli, p, tmp_path)
    assert p.metrics["first_limit_violation"] is None


@pytest.mark.parametrize("command", ["plan", "simulate"])
def test_strict_limits_refusals_say_the_same(sawyer, tmp_path, command):
    head = ["plan", "--method", "nr"] if command == "plan" else ["simulate", "--controller", "ctc"]
    cli = [*head, *LIMITS_LINE, "--duration", "0.5", "--strict-limits", "--json", "--csv", str(tmp_path / "x.csv")]
    proc = subprocess.run([poe_bin(), *cli], capture_output=True, text=True)
    assert proc.returncode == 1, proc
    assert not (tmp_path / "x.csv").exists()
    doc = json.loads(proc.stdout)
    assert doc["reason"] == "limits_exceeded" and proc.stderr.splitlines()[0] == f"error: {doc['error']}"
    with pytest.raises(poe_py.LimitsExceededError) as e:
        if command == "plan":
            poe_py.plan(sawyer, method="nr", duration=0.5, strict_limits=True, **LIMITS_KW)
        else:
            poe_py.simulate(sawyer, "ctc", duration=0.5, strict_limits=True, **LIMITS_KW)
    same(doc["first_limit_violation"], {k: getattr(e.value, k) for k in VIOLATION}, "first_limit_violation")
    assert e.value.reason == doc["reason"]
    # The same sentence after "not executable as is: ": the CLI adds that nothing was written.
    what = "plan" if command == "plan" else "reference plan"
    cli_says = doc["error"].split(f"the {what} is not executable as is: ", 1)[1].split("; nothing was written")[0]
    wheel_says = str(e.value).split(f"the {what} is not executable as is: ", 1)[1]
    assert cli_says == wheel_says and cli_says.startswith("joint "), (cli_says, wheel_says)


@pytest.mark.parametrize("duration", ["0.3", "3"])
def test_simulate_saturate(sawyer, tmp_path, duration):
    # 0.3 s: the torque is clipped; 3 s: within the limits, nothing is.
    cli = ["simulate", "--controller", "ctc", *LIMITS_LINE, "--duration", duration, "--saturate"]
    s = poe_py.simulate(sawyer, "ctc", duration=float(duration), saturate=True, **LIMITS_KW)
    check(cli, s, tmp_path)
    assert s.metrics["saturate"] is True
    assert (s.metrics["saturated_samples"] > 0) == (duration == "0.3")


# #18: --timing optimal and its flags = timing="optimal" and its keywords; poe retime = retime().
RETIME_CASES = [
    ([], {}),
    (["--max-acceleration", "4", "--max-jerk", "150"], dict(max_acceleration=4.0, max_jerk=150.0)),
    (
        ["--max-acceleration", "2,3,4,5,6,7,8", "--velocity-scale", "0.8", "--acceleration-scale", "0.9",
         "--effort-scale", "0.7", "--grid-points", "101"],
        dict(max_acceleration=[2, 3, 4, 5, 6, 7, 8], velocity_scale=0.8, acceleration_scale=0.9, effort_scale=0.7,
             grid_points=101),
    ),
    (["--no-effort-limits"], dict(effort_limits=False)),
]  # fmt: skip


@pytest.mark.parametrize("flags, kwargs", RETIME_CASES)
def test_optimal_timing_plans_the_same(sawyer, tmp_path, flags, kwargs):
    cli = ["plan", "--method", "nr", *LIMITS_LINE, "--duration", "4", "--timing", "optimal", *flags]
    p = poe_py.plan(sawyer, method="nr", duration=4, timing="optimal", **kwargs, **LIMITS_KW)
    check(cli, p, tmp_path)
    assert p.metrics["timing"] == "optimal" and p.metrics["duration_s"] < 4


def test_optimal_si_poe_plans_the_same(sawyer, tmp_path):
    cli = ["plan", "--method", "si-poe", "--path", SCENE_PATH, "--obstacles", SPHERES, "--seed", "11", "--timing", "optimal", "--max-jerk", "300"]
    p = poe_py.plan(sawyer, method="si-poe", path=SCENE_PATH, obstacles=SPHERES, seed=11, timing="optimal", max_jerk=300.0)
    check(cli, p, tmp_path)


@pytest.mark.parametrize("with_times", [True, False])
def test_retime_of_a_csv_is_retime_of_the_array(sawyer, tmp_path, with_times):
    fixed = poe_py.plan(sawyer, method="nr", duration=4, **LIMITS_KW)
    path = tmp_path / "joints.csv"
    if with_times:
        fixed.to_csv(path)  # the plan CSV as it is: t and q1..q7 are picked by name
    else:
        np.savetxt(path, fixed.q, delimiter=",", fmt="%.17g")
    p = poe_py.retime(sawyer, fixed.q, fixed.t if with_times else None, max_jerk=200.0, effort_scale=0.9)
    check(["retime", str(path), "--max-jerk", "200", "--effort-scale", "0.9"], p, tmp_path)


def test_infeasible_retiming_says_the_same(sawyer, tmp_path):
    cli = ["plan", "--method", "nr", *LIMITS_LINE, "--duration", "4", "--timing", "optimal", "--effort-scale", "0.05"]
    proc = subprocess.run([poe_bin(), *cli], capture_output=True, text=True)
    assert proc.returncode == 1 and "no admissible speed" in proc.stderr, proc
    with pytest.raises(poe_py.InfeasiblePlanError) as e:
        poe_py.plan(sawyer, method="nr", duration=4, timing="optimal", effort_scale=0.05, **LIMITS_KW)
    cli_says = proc.stderr.splitlines()[0].split("no admissible speed", 1)[1]
    assert cli_says == str(e.value).split("no admissible speed", 1)[1], (proc.stderr, str(e.value))


def test_raised_sample_limit_plans_the_same(sawyer, tmp_path):
    # 301 samples: over a limit of 300, planned once the limit is raised, in both faces.
    cli = ["plan", "--method", "nr", "--to", "0.85,0.25,0.45", "--duration", "3", "--dt", "0.01", "--max-samples", "301"]
    p = poe_py.plan(sawyer, method="nr", to=(0.85, 0.25, 0.45), duration=3, dt=0.01, max_samples=301)
    check(cli, p, tmp_path)


def cli_error(args):
    proc = subprocess.run([poe_bin(), *args], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == "", proc
    lines = proc.stderr.splitlines()
    assert lines[0].startswith("error: "), proc.stderr
    return lines[0]


@pytest.mark.parametrize(
    "flag, kwargs, words",
    [
        (["--max-samples", "300"], {"max_samples": 300}, "the task has 301 samples, more than the limit of 300"),
        (["--start-joints", "0,0,0,0,0,0,9"], {"start_joints": [0, 0, 0, 0, 0, 0, 9]}, "joint 7 (right_j6) is 9, outside its position limits"),
        (["--max-jerk", "10"], {"max_jerk": 10.0}, "needs timing 'optimal'"),
        (["--timing", "optimal", "--velocity-scale", "1.5"], {"timing": "optimal", "velocity_scale": 1.5}, "must be in (0, 1], got 1.5"),
    ],
)  # fmt: skip
def test_refusals_say_the_same(sawyer, flag, kwargs, words):
    line = cli_error(["plan", "--to", "0.85,0.25,0.45", "--duration", "3", "--dt", "0.01", *flag])
    with pytest.raises(ValueError) as e:
        poe_py.plan(sawyer, to=(0.85, 0.25, 0.45), duration=3, dt=0.01, **kwargs)
    assert words in line and words in str(e.value), (line, str(e.value))


LOCK_URDF = ROOT / "crates" / "poe-io" / "tests" / "data" / "lock_branches.urdf"


def test_lock_gives_the_same_robot_in_both_faces():
    # --lock (repeatable, comma lists) = lock={...}: same dynamics, same notes.
    q = "0.1,0.4,-0.7"
    proc = subprocess.run(
        [poe_bin(), "dynamics", "--urdf", str(LOCK_URDF), "--tip", "tool", "--joints", q, "--json",
         "--lock", "head_1_joint=0.5,head_2_joint=-0.4", "--lock", "finger_joint=0.7"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    robot = poe_py.Robot.from_urdf(
        LOCK_URDF, tip="tool", lock={"head_1_joint": 0.5, "head_2_joint": -0.4, "finger_joint": 0.7}
    )
    qv = [0.1, 0.4, -0.7]
    same(doc["gravity"], robot.gravity_torques(qv), "gravity")
    same(doc["mass_matrix"], robot.mass_matrix(qv), "mass_matrix")
    assert doc["notes"] == robot.notes


def test_a_bad_lock_says_the_same():
    line = cli_error(["fk", "--urdf", str(LOCK_URDF), "--tip", "tool", "--joints", "0,0,0", "--lock", "head_2_joint=3"])
    with pytest.raises(poe_py.InvalidInputError) as e:
        poe_py.Robot.from_urdf(LOCK_URDF, tip="tool", lock={"head_2_joint": 3.0})
    words = "joint 'head_2_joint' (line 53) value 3 rad is outside its limits [-1, 0.8] rad"
    assert words in line and words in str(e.value), (line, str(e.value))


MIMIC_URDF = ROOT / "crates" / "poe-core" / "tests" / "golden" / "mimic_arm.urdf"


def test_mimic_joints_are_the_same_in_both_faces():
    # #15 item 2: j3 mimics j2 on the chain, finger2_joint mimics finger1_joint on a branch; 4 DoF
    # of 6 joints. fk --json "all_joints" = Robot.all_joint_names / expand_positions, model --json
    # "all_joints" mimics = Robot.mimic_joints, and the coupled dynamics agree.
    q = "0.3,-0.4,0.05,0.02"
    qv = [0.3, -0.4, 0.05, 0.02]
    robot = poe_py.Robot.from_urdf(MIMIC_URDF)
    assert robot.dof == 4 and robot.joint_names == ["j1", "j2", "j4", "finger1_joint"]
    assert robot.all_joint_names == ["j1", "j2", "j3", "j4", "finger1_joint", "finger2_joint"]
    fk = subprocess.run([poe_bin(), "fk", "--urdf", str(MIMIC_URDF), "--joints", q, "--json"], capture_output=True, text=True)
    assert fk.returncode == 0, fk.stderr
    doc = json.loads(fk.stdout)
    assert doc["all_joints"]["name"] == robot.all_joint_names
    same(doc["all_joints"]["position"], robot.expand_positions(qv), "all_joints")
    assert abs(robot.expand_positions(qv)[2] - (0.5 * -0.4 + 0.1)) < 1e-15
    same(doc["T"], robot.fk_space(qv), "T")
    assert doc["notes"] == robot.notes
    model = subprocess.run([poe_bin(), "model", "--urdf", str(MIMIC_URDF), "--json"], capture_output=True, text=True)
    assert model.returncode == 0, model.stderr
    mimics = [(j["name"], j["mimic"]["master"], j["mimic"]["multiplier"], j["mimic"]["offset"])
              for j in json.loads(model.stdout)["all_joints"] if j["mimic"]]  # fmt: skip
    assert mimics == robot.mimic_joints == [("j3", "j2", 0.5, 0.1), ("finger2_joint", "finger1_joint", -1.5, 0.01)]
    dyn = subprocess.run([poe_bin(), "dynamics", "--urdf", str(MIMIC_URDF), "--joints", q, "--json"], capture_output=True, text=True)
    assert dyn.returncode == 0, dyn.stderr
    d = json.loads(dyn.stdout)
    same(d["gravity"], robot.gravity_torques(qv), "gravity")
    same(d["mass_matrix"], robot.mass_matrix(qv), "mass_matrix")


def _cube_stl(h):
    """An ASCII STL of the cube of half-size h (12 triangles)."""
    v = [(sx * h, sy * h, sz * h) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    faces = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
             (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]  # fmt: skip
    out = ["solid c"]
    for f in faces:
        out.append("facet normal 0 0 0\nouter loop")
        out += [f"vertex {v[i][0]} {v[i][1]} {v[i][2]}" for i in f]
        out.append("endloop\nendfacet")
    return "\n".join(out + ["endsolid c\n"])


def test_meshes_and_package_paths_give_the_same_shapes_in_both_faces(tmp_path, monkeypatch):
    # --package-path DIR = package_paths=[DIR]; `poe model --json`'s "shapes" = Robot.shapes().
    monkeypatch.setenv("POE_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "pkgs" / "cubes" / "meshes").mkdir(parents=True)
    (tmp_path / "pkgs" / "cubes" / "meshes" / "c.stl").write_text(_cube_stl(0.05))
    (tmp_path / "robot").mkdir()
    urdf = tmp_path / "robot" / "r.urdf"
    urdf.write_text(
        '<robot name="m"><link name="base"/>'
        '<link name="l1"><collision><geometry><mesh filename="package://cubes/meshes/c.stl" scale="2 1 1"/>'
        '</geometry></collision></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/>'
        '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>'
    )
    pkgs = tmp_path / "pkgs"
    for args, kwargs, fallback in [(["--package-path", str(pkgs)], {"package_paths": [pkgs]}, False), ([], {}, True)]:
        proc = subprocess.run(
            [poe_bin(), "model", "--urdf", str(urdf), "--json", *args], capture_output=True, text=True
        )
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(proc.stdout)
        robot = poe_py.Robot.from_urdf(urdf, **kwargs)
        assert doc["shapes"] == robot.shapes()
        assert doc["notes"] == robot.notes
        (s,) = robot.shapes()
        assert s["fallback"] is fallback and s["link"] == "l1" and s["body"] == 1
        if fallback:
            assert s["kind"] == "capsule" and s["mesh"] == "package://cubes/meshes/c.stl"
            assert any("package://cubes/meshes/c.stl" in n and "not found" in n for n in robot.notes)
        else:
            assert s["kind"] == "convex-hull" and s["vertices"] == 8
            assert s["mesh"] == str(pkgs / "cubes" / "meshes" / "c.stl")
            v, planes = robot.shape_hull(0)
            assert np.allclose(np.sort(np.abs(v[:, 0])), 0.1) and np.allclose(v[:, 2].min(), 0.25)
            # Every vertex on or inside every face plane.
            assert (v @ planes[:, :3].T - planes[:, 3]).max() < 1e-9


# Self-collision (#16 item 2): --self-collision / --self-margin = SiPoeOptions(self_collision=,
# self_margin=); --srdf = Robot.from_urdf(srdf=).
def test_si_poe_self_collision_options(collision_urdf, tmp_path):
    robot = poe_py.Robot.from_urdf(collision_urdf)
    cli = [
        "plan", "--method", "si-poe", "--urdf", str(collision_urdf), "--to", "0.8,0.25,0.5",
        "--start-joints", BENT_FLAG, "--duration", "2", "--dt", "0.1", "--obstacles", SPHERES, "--seed", "11",
        "--self-collision", "--self-margin", "0.005",
    ]  # fmt: skip
    p = poe_py.plan(
        robot, method="si-poe", to=(0.8, 0.25, 0.5), start_joints=BENT, duration=2, dt=0.1, obstacles=SPHERES,
        seed=11, options=poe_py.SiPoeOptions(self_collision=True, self_margin=0.005),
    )  # fmt: skip
    check(cli, p, tmp_path)
    assert p.metrics["self_margin_m"] == 0.005
    assert p.metrics["min_self_clearance_m"] >= 0.005 - 0.001


SRDF_TEXT = """<?xml version="1.0"?>
<robot name="sawyer">
  <disable_collisions link1="right_l0" link2="right_l2" reason="Never"/>
  <disable_collisions link1="right_l0" link2="no_such_link" reason="Never"/>
</robot>
"""


def test_srdf_gives_the_same_robot_and_plan_in_both_faces(collision_urdf, tmp_path):
    srdf = tmp_path / "sawyer.srdf"
    srdf.write_text(SRDF_TEXT)
    robot = poe_py.Robot.from_urdf(collision_urdf, srdf=srdf)
    assert any(n.startswith("self-collision: 1 pairs allowed from the SRDF") for n in robot.notes), robot.notes
    assert any("no_such_link" in n for n in robot.notes), robot.notes
    cli = ["plan", "--method", "nr", "--urdf", str(collision_urdf), "--srdf", str(srdf), "--to", "0.85,0.25,0.45",
           "--start-joints", BENT_FLAG, "--duration", "1", "--dt", "0.1"]  # fmt: skip
    p = poe_py.plan(robot, method="nr", to=(0.85, 0.25, 0.45), start_joints=BENT, duration=1, dt=0.1)
    check(cli, p, tmp_path)
    proc = subprocess.run([poe_bin(), *cli, "--json"], capture_output=True, text=True)
    assert json.loads(proc.stdout)["notes"] == robot.notes
    # Only right_l0–right_l2 is allowed: the adjacent links (touching at their joints) are
    # checked now, so the plan's self-clearance is below that under the default rule.
    default = poe_py.plan(poe_py.Robot.from_urdf(collision_urdf), method="nr", to=(0.85, 0.25, 0.45),
                          start_joints=BENT, duration=1, dt=0.1)  # fmt: skip
    assert p.metrics["min_self_clearance_at"]["parts"] != ["right_l0", "right_l2"]
    assert p.metrics["min_self_clearance_m"] < default.metrics["min_self_clearance_m"]


def test_a_bad_srdf_says_the_same(collision_urdf, tmp_path):
    bad = tmp_path / "bad.srdf"
    bad.write_text('<robot>\n<disable_collisions link1="a"/>\n</robot>\n')
    line = cli_error(["fk", "--urdf", str(collision_urdf), "--srdf", str(bad), "--joints", "0,0,0,0,0,0,0"])
    with pytest.raises(poe_py.InvalidInputError) as e:
        poe_py.Robot.from_urdf(collision_urdf, srdf=bad)
    words = "line 2: <disable_collisions> has no link2 attribute"
    assert words in line and words in str(e.value), (line, str(e.value))


def page_data(html):
    """The POE_DATA object of a page (#19)."""
    start = html.index("const POE_DATA = ") + len("const POE_DATA = ")
    end = html.index(";\n", start)
    return json.loads(html[start:end].replace("<\\/", "</"))


def test_view_of_one_file_is_the_same_page_in_both_faces(sawyer, tmp_path):
    # One plan file, two faces: `poe view` and poe_py.view write the same bytes.
    plan = poe_py.plan(sawyer, method="si-poe", path=SCENE_PATH, obstacles=SPHERES, seed=11)
    mcap = tmp_path / "plan.mcap"
    plan.to_mcap(mcap)
    proc = subprocess.run([poe_bin(), "view", str(mcap), "-o", str(tmp_path / "cli.html")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    size = poe_py.view(mcap, tmp_path / "wheel.html")
    cli = (tmp_path / "cli.html").read_bytes()
    assert cli == (tmp_path / "wheel.html").read_bytes() and size == len(cli)


def test_plan_html_is_the_page_of_the_plan_in_both_faces(sawyer, tmp_path):
    # `poe plan --html` and Plan.to_html draw the same plan: equal POE_DATA but the title's file
    # name and the MCAP's library (which the page does not show).
    subprocess.run([poe_bin(), "plan", "--method", "nr", "--path", BEZIER, "--html", str(tmp_path / "cli.html")],
                   check=True, capture_output=True)
    plan = poe_py.plan(sawyer, method="nr", path=BEZIER)
    plan.to_html(tmp_path / "wheel.html")
    a, b = (page_data((tmp_path / f).read_text()) for f in ("cli.html", "wheel.html"))
    a.pop("title"), b.pop("title")
    same(a, b, "POE_DATA")
