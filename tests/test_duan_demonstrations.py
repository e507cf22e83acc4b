"""Duan demonstrations: simulated teachers, the Butterworth filter, CSV/NPZ files, IK."""

from __future__ import annotations

import numpy as np
import pytest

from impctl.duan.demonstrations import (
    DOLL_BOX_TIMES_S,
    DOLL_BOX_WAYPOINTS_M,
    Demonstration,
    butterworth_lowpass,
    doll_box_teacher,
    load_demonstrations,
    placement_teacher,
    position_ik,
    save_demonstrations,
)
from impctl.exceptions import LogFormatError, ModelError
from impctl.model import load_robot


def test_doll_box_teacher_timeline_rate_and_force_directions():
    d = doll_box_teacher(np.random.default_rng(3))
    assert d.dt_s == pytest.approx(0.002) and d.t[-1] == pytest.approx(27.2)
    for name in ("obstacle_right_top", "obstacle_left_top", "box_target"):
        k = int(round(DOLL_BOX_TIMES_S[name] / 0.002))
        np.testing.assert_allclose(d.position[k], DOLL_BOX_WAYPOINTS_M[name], atol=1e-12)
    rms = {}
    for name, (a, b) in d.phases.items():
        sel = (d.t >= a + 1.0) & (d.t < b - 1.0)
        rms[name] = np.sqrt(np.mean(d.force[sel] ** 2, axis=0))
    assert rms["approach"].max() < 0.2                        # only filtered sensor noise
    over, box = rms["over_obstacle"], rms["at_box"]
    assert over[2] > 2.0 and over[2] > 5 * over[:2].max()     # z pushes over the obstacle
    assert box[:2].min() > 2.0 and box[:2].min() > 3 * box[2]  # x, y pushes at the box
    again = doll_box_teacher(np.random.default_rng(3))
    np.testing.assert_array_equal(again.force, d.force)


def test_butterworth_is_third_order_10hz():
    fs = 500.0
    t = np.arange(0, 4.0, 1 / fs)
    gains = []
    for f in (1.0, 10.0, 40.0):
        y = butterworth_lowpass(np.sin(2 * np.pi * f * t)[:, None], fs, 10.0, 3)
        gains.append(np.abs(y[len(t) // 2:]).max())
    assert gains[0] == pytest.approx(1.0, abs=0.01)
    assert gains[1] == pytest.approx(1 / np.sqrt(2), abs=0.01)         # −3 dB at the cut-off
    # 3rd-order roll-off of the bilinear-transform Butterworth (frequencies pre-warped)
    ratio = np.tan(np.pi * 40.0 / fs) / np.tan(np.pi * 10.0 / fs)
    assert gains[2] == pytest.approx(1 / np.sqrt(1 + ratio**6), rel=0.02)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_demonstration_files_round_trip(tmp_path, suffix):
    demos = placement_teacher(np.random.default_rng(0), n_demos=2)
    demos[0].force[:] = np.random.default_rng(1).normal(size=demos[0].force.shape)
    path = tmp_path / f"demo{suffix}"
    save_demonstrations(path, demos)
    back = load_demonstrations(path)
    assert len(back) == 2
    for a, b in zip(demos, back, strict=True):
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.force, b.force)
    filtered = load_demonstrations(path, filter_cutoff_hz=10.0)
    assert np.std(filtered[0].force) < 0.5 * np.std(back[0].force)


def test_demonstration_file_errors(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x,y,fx,fy,fz\n0,0,0,0,0,0\n")
    with pytest.raises(LogFormatError, match=r"missing column\(s\) \['z'\].*got \['time', 'x', 'y', 'fx', 'fy', 'fz'\]"):
        load_demonstrations(bad)
    back = tmp_path / "back.csv"
    back.write_text("t,x,y,z,fx,fy,fz\n0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n0.05,0,0,0,0,0,0\n")
    with pytest.raises(LogFormatError, match="time must increase"):
        load_demonstrations(back)
    npz = tmp_path / "x.npz"
    np.savez(npz, t=np.arange(3.0), position=np.zeros((3, 3)))
    with pytest.raises(LogFormatError, match=r"missing array\(s\) \['force'\]"):
        load_demonstrations(npz)
    with pytest.raises(LogFormatError, match="expected .csv or .npz"):
        load_demonstrations(tmp_path.joinpath("a.txt").write_text("x") and tmp_path / "a.txt")
    with pytest.raises(LogFormatError, match=r"position \(N, 3\)"):
        Demonstration(t=np.arange(3.0), position=np.zeros((3, 2)), force=np.zeros((3, 3)))


def test_position_ik_reaches_the_doll_box_start_on_the_wam():
    robot = load_robot("wam_4dof")
    q = position_ik(robot, DOLL_BOX_WAYPOINTS_M["start"], [0, 1.0, 0, 1.6])
    from impctl.dynamics import RobotDynamics

    p = RobotDynamics(robot).frame_placement(q, "tool").translation_m
    np.testing.assert_allclose(p, DOLL_BOX_WAYPOINTS_M["start"], atol=1e-9)
    with pytest.raises(ModelError, match="did not reach"):
        position_ik(robot, [3.0, 0, 0], [0, 1.0, 0, 1.6])
