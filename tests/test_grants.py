"""Grants by construction: a controller granted ``model: none`` gets the kinematics only."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from impctl.build import build
from impctl.exceptions import ModelError
from impctl.loading import load_scenario
from impctl.model import load_robot


def test_model_none_gives_a_kinematics_only_model_that_refuses_dynamics():
    exp = build(load_scenario("li_ge_free"))  # model: none
    ctx = exp.controller.context
    assert ctx.model is None
    kin = ctx.kinematics
    for ask in (lambda: kin.model, lambda: kin.gravity, kin.inertial_parameters, kin.mass_matrix,
                lambda: kin.perturbed(mass_scale=1.1)):
        with pytest.raises(ModelError, match="granted the kinematics of 'planar_2dof' only"):
            ask()
    # the Pinocchio model it hands out for kinematic calls carries no inertias: dynamics are NaN
    m = kin.kinematic_model
    q = exp.q0
    assert np.all(np.isnan(pin.rnea(m, m.createData(), q, np.zeros(m.nv), np.zeros(m.nv))))
    assert np.all(np.isnan(pin.crba(m, m.createData(), q)))
    # ... while its kinematics are the robot's
    truth = load_robot("planar_2dof")
    d = truth.model.createData()
    pin.framesForwardKinematics(truth.model, d, q)
    np.testing.assert_allclose(kin.frame_position(q, "ee"), d.oMf[truth.model.getFrameId("ee")].translation,
                               atol=1e-15)


def test_a_robot_model_given_as_kinematics_is_wrapped():
    from impctl.controllers.base import ControllerContext
    from impctl.kinematics import KinematicsOnlyModel

    robot = load_robot("ur10")
    ctx = ControllerContext(model=None, friction=None, control_dt_s=1e-3, tool_frame="tool0", reference=None,
                            duration_s=1.0, n_steps=1000, nq=6, nv=6, q0=robot.q_home, kinematics=robot)
    assert isinstance(ctx.kinematics, KinematicsOnlyModel)
    with pytest.raises(ModelError):
        ctx.kinematics.model  # noqa: B018


def test_version_comes_from_the_installed_metadata():
    from importlib.metadata import version

    import impctl

    assert impctl.__version__ == version("impctl")
