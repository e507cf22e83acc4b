"""robot_models/ and scenarios/ ship inside the wheel and resolve through one function."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    wheels = list(out.glob("impctl-*.whl"))
    assert len(wheels) == 1
    return wheels[0]


def test_wheel_contains_models_and_scenarios(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "impctl/_data/robot_models/planar_2dof/planar_2dof.urdf" in names
    assert "impctl/_data/robot_models/wam_4dof/wam_4dof.urdf" in names
    assert "impctl/_data/scenarios/quickstart.yaml" in names
    assert "impctl/cli.py" in names


def test_installed_wheel_resolves_bundled_data(wheel, tmp_path):
    target = tmp_path / "site"
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    code = (
        "from impctl.resources import data_dir; from impctl.model import load_robot; "
        "print(data_dir('scenarios')); print(load_robot('planar_2dof').urdf_path)"
    )
    env = dict(os.environ, PYTHONPATH=str(target))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    scen_dir, urdf = proc.stdout.split()
    assert Path(scen_dir) == target / "impctl" / "_data" / "scenarios"
    assert Path(urdf).is_relative_to(target / "impctl" / "_data" / "robot_models")
