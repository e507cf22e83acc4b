"""Small builders shared by the tests."""

from __future__ import annotations

import numpy as np

from impctl.controllers.base import ControllerContext


def context(robot, reference, *, model="same", duration_s=1.0, dt=1e-3, friction=None, q0=None):
    q0 = robot.q_home if q0 is None else np.asarray(q0, float)
    return ControllerContext(
        model=robot if model == "same" else model,
        friction=friction,
        control_dt_s=dt,
        tool_frame=robot.tool_frame,
        reference=reference,
        duration_s=duration_s,
        n_steps=int(round(duration_s / dt)),
        nq=robot.nq,
        nv=robot.nv,
        q0=q0,
    )
