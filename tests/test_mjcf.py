"""MJCF robots through Pinocchio's loader: the bundled planar arm in MJCF against its URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from impctl.exceptions import ModelError
from impctl.model import load_robot
from impctl.resources import data_dir


@pytest.fixture(scope="module")
def pair():
    folder = data_dir("robot_models") / "planar_2dof"
    g = [0.0, -9.81, 0.0]  # the vertical-plane case: gravity acts in the arm's plane
    return (
        load_robot(str(folder / "planar_2dof.xml"), gravity_mps2=g),
        load_robot(str(folder / "planar_2dof.urdf"), gravity_mps2=g),
    )


def test_mjcf_planar_arm_matches_the_urdf(pair):
    mjcf, urdf = pair
    assert (mjcf.nq, mjcf.nv) == (urdf.nq, urdf.nv) == (2, 2)
    assert mjcf.tool_frame == "ee"
    np.testing.assert_allclose(mjcf.effort_limit, urdf.effort_limit)
    rng = np.random.default_rng(1)
    dm, du = mjcf.create_data(), urdf.create_data()
    fm, fu = mjcf.frame_id("ee"), urdf.frame_id("ee")
    for q in rng.uniform(-np.pi, np.pi, (20, 2)):
        v = rng.normal(size=2)
        Mm, Mu = pin.crba(mjcf.model, dm, q), pin.crba(urdf.model, du, q)
        np.testing.assert_allclose(np.triu(Mm), np.triu(Mu), atol=1e-12)
        gm = pin.computeGeneralizedGravity(mjcf.model, dm, q)
        np.testing.assert_allclose(gm, pin.computeGeneralizedGravity(urdf.model, du, q), atol=1e-12)
        np.testing.assert_allclose(pin.rnea(mjcf.model, dm, q, v, 0 * v), pin.rnea(urdf.model, du, q, v, 0 * v),
                                   atol=1e-12)
        pin.framesForwardKinematics(mjcf.model, dm, q)
        pin.framesForwardKinematics(urdf.model, du, q)
        np.testing.assert_allclose(dm.oMf[fm].translation, du.oMf[fu].translation, atol=1e-12)
    # closed form of the planar arm at q2 = 0 (Li & Ge section 4 values): M11 = 2I + m lc² + m(l² + lc² + 2 l lc)
    M = pin.crba(mjcf.model, dm, np.array([0.4, 0.0]))
    assert M[0, 0] == pytest.approx(0.02 + 0.01 + (0.04 + 0.01 + 0.04), abs=1e-12)
    g = pin.computeGeneralizedGravity(mjcf.model, dm, np.array([0.0, 0.0]))  # stretched along +x
    np.testing.assert_allclose(g, [9.81 * (0.1 + 0.3), 9.81 * 0.1], atol=1e-12)


def test_mjcf_robot_geometry_and_errors(pair, tmp_path):
    mjcf, _ = pair
    _, visual = mjcf.geometry_models()
    assert visual.ngeoms == 2
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='hinge'/></body></worldbody>")
    with pytest.raises(ModelError, match="MJCF file"):
        load_robot(str(bad))
    with pytest.raises(ModelError, match=r"an MJCF robot is a path to an existing \.xml or \.mjcf file"):
        load_robot(str(tmp_path / "missing.xml"))
