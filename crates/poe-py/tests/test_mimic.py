"""Mimic joints in the wheel (#15 item 2): names, values, shapes and refusals of a tree model."""

import pathlib

import numpy as np
import pytest

import poe_py

ROOT = pathlib.Path(__file__).resolve().parents[3]
MIMIC_URDF = ROOT / "crates" / "poe-core" / "tests" / "golden" / "mimic_arm.urdf"


@pytest.fixture(scope="module")
def arm():
    return poe_py.Robot.from_urdf(MIMIC_URDF)


def test_expand_positions_couples_every_mimic_joint(arm):
    q = np.array([0.3, -0.4, 0.05, 0.02])
    full = arm.expand_positions(q)
    assert full.shape == (6,)
    # j3 = 0.5·j2 + 0.1, finger2 = −1.5·finger1 + 0.01; the DoFs themselves unchanged.
    np.testing.assert_array_equal(full[[0, 1, 3, 4]], q)
    assert abs(full[2] - (0.5 * -0.4 + 0.1)) < 1e-15 and abs(full[5] - (-1.5 * 0.02 + 0.01)) < 1e-15
    batch = arm.expand_positions(np.stack([q, 2 * q]))
    assert batch.shape == (2, 6)
    np.testing.assert_array_equal(batch[0], full)


def test_per_link_arrays_have_one_row_per_link_and_mr_form_is_refused(arm):
    assert arm.dof == 4 and len(arm.link_names) == 6
    assert arm.inertias.shape == (6, 3, 3) and arm.cg_home_poses.shape == (6, 4, 4)
    assert arm.spatial_inertias.shape == (6, 6, 6) and arm.masses.shape == (6,)
    assert arm.screw_axes.shape == (4, 6)
    with pytest.raises(poe_py.InvalidModelError, match="serial chain"):
        arm.to_mr()


def test_a_wrong_size_is_the_usual_error(arm):
    with pytest.raises(ValueError, match="q"):
        arm.expand_positions([0.1, 0.2, 0.3])
    with pytest.raises(ValueError):
        arm.expand_positions([0.1, float("nan"), 0.3, 0.0])


def test_a_chain_without_mimics_has_none():
    s = poe_py.Robot.sawyer()
    assert s.mimic_joints == [] and s.all_joint_names == s.joint_names
    np.testing.assert_array_equal(s.expand_positions(np.arange(7) * 0.1), np.arange(7) * 0.1)
