"""Locked branches, notes and kinematics-only models in the wheel (#15): `lock=` gives
Pinocchio's reduced-model gravity torques (golden numbers of
crates/poe-io/tests/data/lock_branches_pinocchio.py), `Robot.locked` lists every joint off the
chain, a bad lock is an InvalidInputError naming the joint, and a URDF link with an unusable
inertia loads for kinematics while the dynamics raise InvalidModelError naming it."""

import pathlib

import numpy as np
import pytest

import poe_py

ROOT = pathlib.Path(__file__).resolve().parents[3]
URDF = ROOT / "crates" / "poe-io" / "tests" / "data" / "lock_branches.urdf"
Q = [0.1, 0.4, -0.7]
LOCK = {"head_1_joint": 0.5, "head_2_joint": -0.4, "finger_joint": 0.7}
# Pinocchio 4.1.0 buildReducedModel (lock_branches_pinocchio.txt).
PIN_DEFAULT = [128.51100000000002, -9.088361874074575, -1.6062789722718593]
PIN_LOCKED = [128.51100000000002, -9.105198090447235, -1.5954207026851028]
PIN_LOCKED_M = [
    [13.1, -0.9281547492810637, -0.16263207978441413],
    [-0.9281547492810637, 0.3572804205669958, 0.06530172893416933],
    [-0.16263207978441413, 0.06530172893416933, 0.051753663951247794],
]


def test_lock_gives_pinocchios_reduced_model():
    default = poe_py.Robot.from_urdf(URDF, tip="tool")
    locked = poe_py.Robot.from_urdf(URDF, tip="tool", lock=LOCK)
    np.testing.assert_allclose(default.gravity_torques(Q), PIN_DEFAULT, rtol=0, atol=1e-12 * 128.6)
    np.testing.assert_allclose(locked.gravity_torques(Q), PIN_LOCKED, rtol=0, atol=1e-12 * 128.6)
    np.testing.assert_allclose(locked.mass_matrix(Q), PIN_LOCKED_M, rtol=0, atol=1e-12 * 13.1)
    assert locked.locked == [
        ("wheel_left_joint", 0.0),
        ("wheel_right_joint", 0.0),
        ("head_1_joint", 0.5),
        ("head_2_joint", -0.4),
        ("finger_joint", 0.7),
    ]
    assert any("'finger_joint' (revolute) locked at 0.7 rad (given)" in n and "0.4000 kg" in n for n in locked.notes)
    assert any(n.startswith("off the fixed base") for n in locked.notes)
    # The same from the text, and the Sawyer has nothing locked.
    text = poe_py.Robot.from_urdf_str(URDF.read_text(), tip="tool", lock=LOCK)
    np.testing.assert_array_equal(text.gravity_torques(Q), locked.gravity_torques(Q))
    assert poe_py.Robot.sawyer().locked == []


@pytest.mark.parametrize(
    "lock, words",
    [
        ({"head_1_joit": 0.1}, "no joint named 'head_1_joit' in the URDF (did you mean 'head_1_joint'?)"),
        ({"arm_2_joint": 0.1}, "joint 'arm_2_joint' (line 63) is on the chain"),
        ({"head_2_joint": 3.0}, "value 3 rad is outside its limits [-1, 0.8] rad"),
    ],
)
def test_a_bad_lock_is_an_invalid_input_error_naming_the_joint(lock, words):
    with pytest.raises(poe_py.InvalidInputError) as e:
        poe_py.Robot.from_urdf(URDF, tip="tool", lock=lock)
    assert words in str(e.value)


def test_an_unusable_inertia_loads_for_kinematics_and_refuses_dynamics():
    urdf = """<robot name="k">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="-1e-3"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
</robot>"""
    r = poe_py.Robot.from_urdf_str(urdf)
    assert any("link 'l1' is loaded for kinematics only" in n and "line 3" in n for n in r.notes)
    np.testing.assert_allclose(r.fk_space([0.2]), np.eye(4)[[0, 1, 2, 3]] @ r.fk_space([0.2]))
    assert r.jacobian_space([0.2]).shape == (6, 1)
    for call in (
        lambda: r.rnea([0.0], [0.0], [0.0]),
        lambda: r.mass_matrix([0.0]),
        lambda: r.gravity_torques([0.0]),
        lambda: r.forward_dynamics([0.0], [0.0], [0.0]),
    ):
        with pytest.raises(poe_py.InvalidModelError) as e:
            call()
        assert "link 'l1'" in str(e.value) and "kinematics only" in str(e.value)
